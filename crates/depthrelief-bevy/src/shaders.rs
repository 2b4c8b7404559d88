//! The WGSL of the plugin: depthrelief's own library, composed as the naga_oil module
//! `depthrelief::library`, and the material's fragment shader.
//!
//! The library is **the same files** as `depthrelief-render` uses
//! (`crates/depthrelief-render/shaders/*.wgsl`, also reachable as the repository's `shaders/`),
//! concatenated in the renderer's order with the heatmap table generated from
//! [`depthrelief_bake::heatmap::HEATMAP_STOPS`], under one `#define_import_path` line: every
//! function of those files takes its textures as parameters and binds nothing, so they need no
//! change to be imported. From your own Bevy shader:
//!
//! ```wgsl
//! #import depthrelief::library::{view_ray_from_tangent, trace_depthmap}
//!
//! let ray = view_ray_from_tangent(uv, v_tangent, depth_scale);
//! let t = trace_depthmap(height, gather_sampler, maps, ray, depth_scale, 32u, 6u, 32u, 16u, 0u, false, 1u, 255.0, 0u);
//! let parallaxed_uv = ray.entry + ray.slope * t.hit_d;
//! ```
//!
//! The material shader (`shaders/depthrelief_material.wgsl` in this crate) is the plugin's
//! glue: the tangent frame from Bevy's vertex output, the trace chosen by shader defs, then
//! Bevy's own PBR at the hit.

use bevy::asset::{uuid_handle, Handle};
use bevy::shader::Shader;

/// The import path of the library module.
pub const LIBRARY_IMPORT_PATH: &str = "depthrelief::library";

/// The handle the library module is registered under (kept alive by the plugin).
pub const LIBRARY_SHADER: Handle<Shader> = uuid_handle!("4f0c5a8e-3d21-4a77-9b1e-6c2d8e5a1f30");

/// The handle of the material's fragment shader.
pub const MATERIAL_SHADER: Handle<Shader> = uuid_handle!("9a6e2b14-7c3f-4d58-8e09-1b5f3c7d2a41");

/// The library files, in the order `depthrelief-render` concatenates them (its
/// `RELIEF_LIBRARY_WGSL`, then `shading.wgsl`, the generated heatmap table and `heatmap.wgsl`).
pub const LIBRARY_FILES: [(&str, &str); 12] = [
    (
        "common.wgsl",
        include_str!("../../depthrelief-render/shaders/common.wgsl"),
    ),
    (
        "relief.wgsl",
        include_str!("../../depthrelief-render/shaders/relief.wgsl"),
    ),
    (
        "pom.wgsl",
        include_str!("../../depthrelief-render/shaders/pom.wgsl"),
    ),
    (
        "depthmap.wgsl",
        include_str!("../../depthrelief-render/shaders/depthmap.wgsl"),
    ),
    (
        "maxmip.wgsl",
        include_str!("../../depthrelief-render/shaders/maxmip.wgsl"),
    ),
    (
        "depthmap_exact.wgsl",
        include_str!("../../depthrelief-render/shaders/depthmap_exact.wgsl"),
    ),
    (
        "cone.wgsl",
        include_str!("../../depthrelief-render/shaders/cone.wgsl"),
    ),
    (
        "shadow.wgsl",
        include_str!("../../depthrelief-render/shaders/shadow.wgsl"),
    ),
    (
        "ao.wgsl",
        include_str!("../../depthrelief-render/shaders/ao.wgsl"),
    ),
    (
        "curved.wgsl",
        include_str!("../../depthrelief-render/shaders/curved.wgsl"),
    ),
    (
        "shading.wgsl",
        include_str!("../../depthrelief-render/shaders/shading.wgsl"),
    ),
    (
        "heatmap.wgsl",
        include_str!("../../depthrelief-render/shaders/heatmap.wgsl"),
    ),
];

/// The material's fragment shader source.
pub const MATERIAL_WGSL: &str = include_str!("shaders/depthrelief_material.wgsl");

/// The source of the `depthrelief::library` module: the import path line, then the library
/// files (the heatmap table just before `heatmap.wgsl`).
#[must_use]
pub fn library_wgsl() -> String {
    let mut out = format!("#define_import_path {LIBRARY_IMPORT_PATH}\n\n");
    for (name, source) in LIBRARY_FILES {
        if name == "heatmap.wgsl" {
            out.push_str(&depthrelief_bake::heatmap::heatmap_table_wgsl());
            out.push('\n');
        }
        out.push_str(&format!("// ---- {name}\n"));
        out.push_str(source);
        out.push('\n');
    }
    out
}

/// The library as a Bevy [`Shader`] (WGSL, with its import path).
#[must_use]
pub fn library_shader() -> Shader {
    Shader::from_wgsl(library_wgsl(), "depthrelief/library.wgsl")
}

/// The material's fragment shader as a Bevy [`Shader`].
#[must_use]
pub fn material_shader() -> Shader {
    Shader::from_wgsl(MATERIAL_WGSL, "depthrelief/depthrelief_material.wgsl")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every library file of the renderer is in the module (only the renderer's pipeline shader
    /// `main.wgsl` is not), each once, so a new method's WGSL cannot be left out.
    #[test]
    fn the_module_holds_every_library_file() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../depthrelief-render/shaders");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl") && n != "main.wgsl")
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = LIBRARY_FILES
            .iter()
            .map(|(n, _)| (*n).to_string())
            .collect();
        listed.sort();
        assert_eq!(listed, on_disk);
        let wgsl = library_wgsl();
        assert!(wgsl.starts_with("#define_import_path depthrelief::library\n"));
        for (name, source) in LIBRARY_FILES {
            assert!(wgsl.contains(source), "{name}");
        }
    }
}
