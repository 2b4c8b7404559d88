//! The methods the `cpu_trace` and `gpu_frame` benches time, and the baked data they read
//! (included by each with `#[path]`).

use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts};
use depthrelief::bake::methods::{
    ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams, Precomputed,
    ReliefParams, StartFilter,
};
use depthrelief::bake::{Bake, BitDepth, DepthMapSet, Directions, HeightField};

/// The methods with their bench names: relief, POM, the paper's depth-map method, our
/// conservative variant (bracket start, grid-aligned march), ours beyond the paper
/// (`depthmap-exact`: safe start, exact pyramid walk), maximum-mipmap tracing (its default
/// cap, 4096, never reached here), conservative cone stepping and relaxed cone stepping (both
/// at their defaults: 15 cone steps, 6 binary, the minimum step; relaxed cones from the exact
/// generator) and the exact intersector.
pub fn methods() -> [(&'static str, Method); 9] {
    [
        (
            "relief",
            Method::Relief(ReliefParams {
                linear: 32,
                binary: 6,
            }),
        ),
        ("pom", Method::Pom(PomParams { max_layers: 16.0 })),
        ("depthmap", Method::DepthMap(DepthMapParams::default())),
        (
            "depthmap-safe",
            Method::DepthMap(DepthMapParams {
                start_filter: StartFilter::Bracket,
                grid_aligned: true,
                ..DepthMapParams::default()
            }),
        ),
        (
            "depthmap-exact",
            Method::DepthMapExact(DepthMapExactParams::default()),
        ),
        ("maxmip", Method::MaxMip(MaxMipParams::default())),
        ("cone", Method::Cone(ConeParams::default())),
        ("relaxed-cone", Method::RelaxedCone(ConeParams::default())),
        ("exact", Method::Exact),
    ]
}

/// Every piece of baked data the methods read, made once per field outside the timing.
pub struct Baked {
    /// The default bake: 32 × 16 directions stored at 32², 8 bits.
    pub maps: DepthMapSet,
    /// The min pyramid of the cells (`maxmip`, `depthmap-exact`).
    pub pyramid: MinPyramid,
    /// The safe starts of `depthmap-exact`: 32 × 16 cells at 32², 8 bits.
    pub starts: SafeStarts,
    /// The conservative cone map (`cone`).
    pub cones: ConeMap,
    /// The relaxed cone map, exact generator (`relaxed-cone`).
    pub relaxed_cones: ConeMap,
}

impl Baked {
    /// Bakes everything for `field` at `depth_scale`.
    pub fn new(field: &HeightField, depth_scale: f32) -> Self {
        Self {
            maps: Bake::new(depth_scale).build(field).expect("valid bake"),
            pyramid: MinPyramid::build(field),
            starts: SafeStarts::build(
                field,
                depth_scale,
                Directions::new(32, 16),
                32,
                BitDepth::Eight,
            )
            .expect("valid safe starts"),
            cones: ConeMap::build(field, ConeKind::Conservative, ConeGenerator::Exact),
            relaxed_cones: ConeMap::build(field, ConeKind::Relaxed, ConeGenerator::Exact),
        }
    }

    /// The cone map `method` reads (`None` for the methods that read none).
    pub fn cone_map(&self, method: &Method) -> Option<&ConeMap> {
        match method.cone_kind()? {
            ConeKind::Conservative => Some(&self.cones),
            ConeKind::Relaxed => Some(&self.relaxed_cones),
        }
    }

    /// The baked data for a CPU tracer of `method` (one cone map per tracer: the kind it reads).
    #[allow(dead_code)] // cpu_trace's; gpu_frame uploads the pieces
    pub fn precomputed(&self, method: &Method) -> Precomputed<'_> {
        Precomputed {
            maps: Some(&self.maps),
            pyramid: Some(&self.pyramid),
            starts: Some(&self.starts),
            cones: self.cone_map(method),
        }
    }
}
