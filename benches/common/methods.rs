//! The methods the `cpu_trace` and `gpu_frame` benches time, and the baked data they read
//! (included by each with `#[path]`).

use depthrelief::bake::methods::{
    DataSettings, DepthMapParams, Method, MethodData, MethodId, StartFilter,
};
use depthrelief::bake::HeightField;

/// Every method of the registry at its defaults, by its registry name (relief 32 + 6, POM 16
/// layers, the paper's depth maps, `depthmap-exact`, `maxmip` and both cone kinds at their
/// caps, the exact intersector), and one more setting after the paper's: `depthmap-safe`, the
/// depth maps with the bracket start and the grid-aligned march.
pub fn methods() -> Vec<(String, Method)> {
    let mut out = Vec::new();
    for id in MethodId::ALL {
        out.push((id.name().to_owned(), id.default_method()));
        if id == MethodId::DepthMap {
            out.push((
                "depthmap-safe".to_owned(),
                Method::DepthMap(DepthMapParams {
                    start_filter: StartFilter::Bracket,
                    grid_aligned: true,
                    ..DepthMapParams::default()
                }),
            ));
        }
    }
    out
}

/// Every piece of baked data the methods read, made once per field outside the timing: the
/// default bake (32 × 16 directions stored at 32², 8 bits; the safe starts on the same grid),
/// the min pyramid and both cone maps (exact generator).
pub fn baked(field: &HeightField, depth_scale: f32) -> MethodData {
    MethodData::build_for(MethodId::ALL, field, &DataSettings::new(depth_scale))
        .expect("the default bake is valid")
}
