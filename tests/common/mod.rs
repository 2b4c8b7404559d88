//! Shared pieces of the integration tests.
#![allow(dead_code)]

pub mod snapshot;
pub mod tools;

use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::load::{load, Convention};
use depthrelief::bake::scene::SceneKind;
use depthrelief::bake::HeightField;
use std::path::Path;

/// The real rocks map (`assets/gray_rocks_disp_512.png`, height convention).
pub fn rocks() -> HeightField {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gray_rocks_disp_512.png");
    load(&p, Convention::Height).expect("assets/gray_rocks_disp_512.png")
}

/// The acceptance scenes of the shadow and AO tests: the rocks plane at the plane's default
/// view (0, 45) and the default scene of `render` (pyramids on the sphere, view 0, 0).
pub fn light_scenes() -> Vec<(&'static str, HeightField, SceneKind, (f32, f32))> {
    vec![
        ("rocks-plane", rocks(), SceneKind::Plane, (0.0, 45.0)),
        (
            "pyramids-sphere",
            Builtin::Pyramids.build(256),
            SceneKind::Sphere,
            (0.0, 0.0),
        ),
    ]
}
