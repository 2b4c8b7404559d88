//! The WGSL of the plugin: depthrelief's own library, composed as the naga_oil module
//! `depthrelief::library`, and the material's fragment shader.
//!
//! The library is the WGSL of the shader-contract crate `depthrelief-shaders`
//! ([`depthrelief_shaders::library_wgsl`], the same files `depthrelief-render` draws with),
//! under one `#define_import_path` line: every function takes its textures as parameters and
//! binds nothing, so the files need no change to be imported. From your own Bevy shader, with
//! a `MethodUniforms` filled on the Rust side by `depthrelief_shaders::MethodUniforms::for_data`:
//!
//! ```wgsl
//! #import depthrelief::library::{MethodUniforms, view_ray_from_tangent, method_depthmap}
//!
//! let ray = view_ray_from_tangent(uv, v_tangent, params.depth_scale);
//! let t = method_depthmap(height, gather_sampler, maps, ray, params);
//! let parallaxed_uv = ray.entry + ray.slope * t.hit_d;
//! ```
//!
//! The material shader ([`material_wgsl`]: `shaders/depthrelief_material.wgsl` in this crate and
//! the method dispatch generated from the registry) is the plugin's glue: the tangent frame
//! from Bevy's vertex output, the trace chosen by the key's shader def, then Bevy's own PBR at
//! the hit.

use bevy::asset::{uuid_handle, Handle};
use bevy::shader::Shader;

/// The import path of the library module.
pub const LIBRARY_IMPORT_PATH: &str = "depthrelief::library";

/// The handle the library module is registered under (kept alive by the plugin).
pub const LIBRARY_SHADER: Handle<Shader> = uuid_handle!("4f0c5a8e-3d21-4a77-9b1e-6c2d8e5a1f30");

/// The handle of the material's fragment shader.
pub const MATERIAL_SHADER: Handle<Shader> = uuid_handle!("9a6e2b14-7c3f-4d58-8e09-1b5f3c7d2a41");

/// The hand-written part of the material's fragment shader (see [`material_wgsl`]).
pub const MATERIAL_WGSL: &str = include_str!("shaders/depthrelief_material.wgsl");

/// The names the material shader gives its bindings.
const BINDINGS: depthrelief_shaders::Bindings<'static> = depthrelief_shaders::Bindings {
    height: "relief_height",
    gather_sampler: "gather_sampler",
    depth_maps: "relief_depth_maps",
    pyramid: "relief_pyramid",
    safe_starts: "relief_safe_starts",
    cone_map: "relief_cone_map",
};

/// The material's binding of the mean mip chain's atlas.
const MIP_ATLAS: &str = "relief_mip_atlas";

/// The material's fragment shader: an import of every method's engine function (and the
/// footprint-aware `_at` ones), then [`MATERIAL_WGSL`], then `trace_method`, the dispatch on
/// the key's shader def ([`crate::method_shader_def`]) generated from the method registry,
/// relief when none is set, and with `DEPTHRELIEF_LOD` its footprint-aware twin
/// `trace_method_at` and `method_traces_levels` (whether the hit lies on the traced level).
#[must_use]
pub fn material_wgsl() -> String {
    use depthrelief_bake::methods::MethodId;
    let mut entries: Vec<String> = MethodId::ALL
        .into_iter()
        .map(|m| m.info().gpu.entry.to_owned())
        .collect();
    entries.extend(
        MethodId::ALL
            .into_iter()
            .filter_map(depthrelief_shaders::lod_entry),
    );
    format!(
        "#import {LIBRARY_IMPORT_PATH}::{{{}}}\n{MATERIAL_WGSL}\n{}#ifdef DEPTHRELIEF_LOD\n{}{}#endif\n",
        entries.join(", "),
        depthrelief_shaders::shader_def_dispatch_wgsl(
            "trace_method",
            crate::method_shader_def,
            &BINDINGS,
            MethodId::Relief,
        ),
        depthrelief_shaders::shader_def_dispatch_lod_wgsl(
            "trace_method_at",
            crate::method_shader_def,
            &BINDINGS,
            MIP_ATLAS,
            MethodId::Relief,
        ),
        depthrelief_shaders::shader_def_traces_levels_wgsl(
            "method_traces_levels",
            crate::method_shader_def,
            MethodId::Relief,
        )
    )
}

/// The source of the `depthrelief::library` module: the import path line, then
/// [`depthrelief_shaders::library_wgsl`] (every library file of `depthrelief-shaders`, the
/// heatmap table generated just before `heatmap.wgsl`).
#[must_use]
pub fn library_wgsl() -> String {
    format!(
        "#define_import_path {LIBRARY_IMPORT_PATH}\n\n{}",
        depthrelief_shaders::library_wgsl()
    )
}

/// The library as a Bevy [`Shader`] (WGSL, with its import path).
#[must_use]
pub fn library_shader() -> Shader {
    Shader::from_wgsl(library_wgsl(), "depthrelief/library.wgsl")
}

/// The material's fragment shader as a Bevy [`Shader`].
#[must_use]
pub fn material_shader() -> Shader {
    Shader::from_wgsl(material_wgsl(), "depthrelief/depthrelief_material.wgsl")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every library file of `depthrelief-shaders` is in the module, under its import path.
    #[test]
    fn the_module_holds_every_library_file() {
        let wgsl = library_wgsl();
        assert!(wgsl.starts_with("#define_import_path depthrelief::library\n"));
        for (name, source) in depthrelief_shaders::LIBRARY_FILES {
            assert!(wgsl.contains(source), "{name}");
        }
    }
}
