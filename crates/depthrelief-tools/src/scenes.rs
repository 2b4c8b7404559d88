//! The measurement scenes the comparison and the trade-off sweep share: the default scene of
//! `render` (the built-in pyramids on the sphere) and the plane with the repository's rocks and
//! with Bevy's cube (depth convention).

use anyhow::{Context, Result};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::load::{self, Convention};
use depthrelief::bake::scene::SceneKind;
use depthrelief::bake::HeightField;

/// One measurement scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSpec {
    /// Short name (`--scenes`, the reports' `scene` column).
    pub name: &'static str,
    /// The analytic scene (CPU rays and GPU camera).
    pub kind: SceneKind,
    /// What the height map is (the reports' `height_map` column).
    pub height_map: &'static str,
    /// Where the field comes from.
    pub source: Source,
}

/// Where a scene's field comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// A built-in map at its default size.
    Builtin(Builtin),
    /// A file under the repository's root, and its convention.
    File(&'static str, Convention),
}

impl SceneSpec {
    /// The scene's height field.
    ///
    /// # Errors
    /// A file that cannot be read or decoded, named in the error.
    pub fn load(&self) -> Result<HeightField> {
        match &self.source {
            Source::Builtin(b) => Ok(b.build(b.default_size())),
            Source::File(rel, convention) => {
                let path = crate::repo_root().join(rel);
                load::load(&path, *convention).with_context(|| path.display().to_string())
            }
        }
    }
}

/// Every scene, in report order.
#[must_use]
pub fn scenes() -> Vec<SceneSpec> {
    vec![
        SceneSpec {
            name: "default",
            kind: SceneKind::Sphere,
            height_map: "builtin:pyramids",
            source: Source::Builtin(Builtin::Pyramids),
        },
        SceneSpec {
            name: "rocks",
            kind: SceneKind::Plane,
            height_map: "assets/gray_rocks_disp_512.png",
            source: Source::File("assets/gray_rocks_disp_512.png", Convention::Height),
        },
        SceneSpec {
            name: "bevy-cube",
            kind: SceneKind::Plane,
            height_map: "assets/bevy_cube_depth.png (depth)",
            source: Source::File("assets/bevy_cube_depth.png", Convention::Depth),
        },
    ]
}

/// The scenes named in `only` (every scene when it is empty), in report order.
///
/// # Errors
/// A name that is not a scene, with the names there are (for `--scenes`).
pub fn select<S: AsRef<str>>(only: &[S]) -> Result<Vec<SceneSpec>> {
    let all = scenes();
    for name in only.iter().map(AsRef::as_ref) {
        if !all.iter().any(|s| s.name == name) {
            let names: Vec<&str> = all.iter().map(|s| s.name).collect();
            anyhow::bail!("--scenes: '{name}' is not a scene ({})", names.join(", "));
        }
    }
    Ok(all
        .into_iter()
        .filter(|s| only.is_empty() || only.iter().any(|n| n.as_ref() == s.name))
        .collect())
}
