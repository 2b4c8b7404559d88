//! The methods the `cpu_trace` and `gpu_frame` benches time (included by each with `#[path]`).

use depthrelief::bake::methods::{DepthMapParams, Method, PomParams, ReliefParams, StartFilter};

/// The methods with their bench names: relief, POM, the paper's depth-map method, our
/// conservative variant (bracket start, grid-aligned march) and the exact intersector.
pub fn methods() -> [(&'static str, Method); 5] {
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
        ("exact", Method::Exact),
    ]
}
