//! The WGSL of depthrelief, as strings, and the pipeline shader's method dispatch.
//!
//! The files in `shaders/` (inside this crate, so it packages with them; the repository's
//! top-level `shaders/` points here):
//!
//! | file | what | CPU twin |
//! | --- | --- | --- |
//! | `common.wgsl` | `ViewRay`, `Trace`, the gathers, `sample_height`, `fetch_height`, the linear and binary searches, `view_ray_from_tangent` | `depthrelief_bake::methods::common` |
//! | `relief.wgsl`, `pom.wgsl`, `depthmap.wgsl`, `maxmip.wgsl`, `depthmap_exact.wgsl`, `cone.wgsl` | each method's `trace_*` (the registry's [`GpuEntry::function`] and [`GpuEntry::file`]) and its helpers | the module of the same name in `depthrelief_bake::methods` |
//! | `method.wgsl` | `MethodUniforms` and one `method_*` per method ([`GpuEntry::entry`]): the method's textures, the ray and the parameter struct | [`crate::MethodUniforms`] |
//! | `shadow.wgsl` | `light_slope`, the shadow tests | `depthrelief_bake::shadow` |
//! | `ao.wgsl` | run-time and baked ambient occlusion | `depthrelief_bake::ao` |
//! | `curved.wgsl` | every method along the curved ray of a mesh's curvature (`trace_*_shell`) | `depthrelief_bake::curved` |
//! | `shading.wgsl` | `tangent_normal`, `albedo`, `shade`, `shade_with` | `depthrelief_bake::shade` |
//! | `heatmap.wgsl` | `heatmap_color` (its table generated from `depthrelief_bake::heatmap::HEATMAP_STOPS`) | `depthrelief_bake::heatmap` |
//! | `main.wgsl` | the renderer's pipeline: `ReliefUniforms`, bindings, `vs_main`, one `run_<name>` per method; the fragment entry points of every method are generated from the registry ([`method_dispatch_wgsl`]) | `depthrelief-render` |
//!
//! [`GpuEntry::function`]: depthrelief_bake::methods::GpuEntry::function
//! [`GpuEntry::file`]: depthrelief_bake::methods::GpuEntry::file
//! [`GpuEntry::entry`]: depthrelief_bake::methods::GpuEntry::entry

use depthrelief_bake::methods::MethodId;

/// `shaders/common.wgsl`.
pub const COMMON_WGSL: &str = include_str!("../shaders/common.wgsl");
/// `shaders/relief.wgsl`.
pub const RELIEF_WGSL: &str = include_str!("../shaders/relief.wgsl");
/// `shaders/pom.wgsl`.
pub const POM_WGSL: &str = include_str!("../shaders/pom.wgsl");
/// `shaders/depthmap.wgsl`.
pub const DEPTHMAP_WGSL: &str = include_str!("../shaders/depthmap.wgsl");
/// `shaders/maxmip.wgsl`.
pub const MAXMIP_WGSL: &str = include_str!("../shaders/maxmip.wgsl");
/// `shaders/depthmap_exact.wgsl`.
pub const DEPTHMAP_EXACT_WGSL: &str = include_str!("../shaders/depthmap_exact.wgsl");
/// `shaders/cone.wgsl`.
pub const CONE_WGSL: &str = include_str!("../shaders/cone.wgsl");
/// `lod.wgsl`: footprint-aware tracing and shading (the mip atlas, the level, the visible
/// means).
pub const LOD_WGSL: &str = include_str!("../shaders/lod.wgsl");
/// `shaders/method.wgsl`.
pub const METHOD_WGSL: &str = include_str!("../shaders/method.wgsl");
/// `shaders/shadow.wgsl`.
pub const SHADOW_WGSL: &str = include_str!("../shaders/shadow.wgsl");
/// `shaders/ao.wgsl`.
pub const AO_WGSL: &str = include_str!("../shaders/ao.wgsl");
/// `shaders/curved.wgsl`.
pub const CURVED_WGSL: &str = include_str!("../shaders/curved.wgsl");
/// `shaders/shading.wgsl`.
pub const SHADING_WGSL: &str = include_str!("../shaders/shading.wgsl");
/// `shaders/heatmap.wgsl` (without its table: see [`heatmap_table_wgsl`]).
pub const HEATMAP_WGSL: &str = include_str!("../shaders/heatmap.wgsl");
/// `shaders/main.wgsl`.
pub const MAIN_WGSL: &str = include_str!("../shaders/main.wgsl");

/// The engine-agnostic library, file by file, in the order they are concatenated: plain
/// functions that bind nothing (textures are parameters) and use no derivatives. Every `.wgsl`
/// file of this crate is here but `main.wgsl`, the renderer's pipeline (a test checks it).
pub const LIBRARY_FILES: [(&str, &str); 14] = [
    ("common.wgsl", COMMON_WGSL),
    ("lod.wgsl", LOD_WGSL),
    ("relief.wgsl", RELIEF_WGSL),
    ("pom.wgsl", POM_WGSL),
    ("depthmap.wgsl", DEPTHMAP_WGSL),
    ("maxmip.wgsl", MAXMIP_WGSL),
    ("depthmap_exact.wgsl", DEPTHMAP_EXACT_WGSL),
    ("cone.wgsl", CONE_WGSL),
    ("method.wgsl", METHOD_WGSL),
    ("shadow.wgsl", SHADOW_WGSL),
    ("ao.wgsl", AO_WGSL),
    ("curved.wgsl", CURVED_WGSL),
    ("shading.wgsl", SHADING_WGSL),
    ("heatmap.wgsl", HEATMAP_WGSL),
];

/// The heatmap table as WGSL constants: [`depthrelief_bake::heatmap::heatmap_table_wgsl`].
#[must_use]
pub fn heatmap_table_wgsl() -> String {
    depthrelief_bake::heatmap::heatmap_table_wgsl()
}

/// The whole library as one WGSL source: [`LIBRARY_FILES`] in order, the generated heatmap
/// table just before `heatmap.wgsl`. Prepend it to a shader of your own, or register it as a
/// module (the Bevy plugin puts a `#define_import_path` line in front).
#[must_use]
pub fn library_wgsl() -> String {
    let mut out = String::new();
    for (name, source) in LIBRARY_FILES {
        if name == "heatmap.wgsl" {
            out.push_str(&heatmap_table_wgsl());
            out.push('\n');
        }
        out.push_str("// ---- ");
        out.push_str(name);
        out.push('\n');
        out.push_str(source);
        out.push('\n');
    }
    out
}

/// `run_<name>`: the pipeline shader's function that traces a fragment with the method (its
/// flat or, with `SILHOUETTES`, curved ray).
#[must_use]
pub fn run_function(id: MethodId) -> String {
    format!("run_{}", id.name().replace('-', "_"))
}

/// The four fragment entry points of a method, as `(suffix, output, body)`: the colour pass and
/// the light record, each with and without `frag_depth`.
const ENTRY_KINDS: [(&str, &str, &str); 4] = [
    ("", "FragOut", "return finish(f, RUN(f));"),
    (
        "_depth",
        "FragOutDepth",
        "let t = RUN(f);\n    return with_depth(finish(f, t), hit_depth(f, in, t, scale));",
    ),
    ("_light", "FragLight", "return finish_light(f, RUN(f));"),
    (
        "_light_depth",
        "FragLightDepth",
        "let t = RUN(f);\n    return light_with_depth(finish_light(f, t), hit_depth(f, in, t, scale));",
    ),
];

/// The method dispatch of the pipeline shader, generated from the registry: per method, the
/// four fragment entry points ([`fragment_entry`], [`light_fragment_entry`]) that call its
/// [`run_function`]. Each pipeline is one method's entry point, so the driver compiles that
/// method alone and the hot loop never branches on the method; nothing of it is written by hand.
#[must_use]
pub fn method_dispatch_wgsl() -> String {
    let mut out = String::from(
        "// ---- the method dispatch, generated from depthrelief_bake::methods::REGISTRY\n",
    );
    for id in MethodId::ALL {
        let run = run_function(id);
        for (suffix, output, body) in ENTRY_KINDS {
            // The derivatives of `world_per_uv` come first, in uniform control flow.
            let scale = if suffix.ends_with("_depth") {
                "    let scale = world_per_uv(in);\n"
            } else {
                ""
            };
            out.push_str(&format!(
                "@fragment\nfn {}{suffix}(in: VertexOut) -> {output} {{\n{scale}    let f = fragment(in);\n    if !f.valid {{\n        discard;\n    }}\n    {}\n}}\n\n",
                entry_stem(id),
                body.replace("RUN", &run)
            ));
        }
    }
    out
}

/// `fs_<name>`, the stem of a method's entry points.
fn entry_stem(id: MethodId) -> String {
    format!("fs_{}", id.name().replace('-', "_"))
}

/// The whole pipeline shader: the library (shadows and AO included), `main.wgsl` and the
/// generated method dispatch.
#[must_use]
pub fn pipeline_wgsl() -> String {
    [library_wgsl(), MAIN_WGSL.to_owned(), method_dispatch_wgsl()].join("\n")
}

/// The colour pass's fragment entry point of `id`: `fs_<name>`, or `fs_<name>_depth` when the
/// pipeline writes `frag_depth`.
#[must_use]
pub fn fragment_entry(id: MethodId, write_depth: bool) -> String {
    format!(
        "{}{}",
        entry_stem(id),
        if write_depth { "_depth" } else { "" }
    )
}

/// The light-record pass's fragment entry point of `id` (`fs_<name>_light`, or
/// `fs_<name>_light_depth` when it writes `frag_depth`): the same trace, shadow and AO as the
/// colour pass, written to the light targets instead.
#[must_use]
pub fn light_fragment_entry(id: MethodId, write_depth: bool) -> String {
    format!(
        "{}_light{}",
        entry_stem(id),
        if write_depth { "_depth" } else { "" }
    )
}

/// The names a shader gives the textures and the sampler the methods read, for
/// [`entry_call`] and [`shader_def_dispatch_wgsl`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bindings<'a> {
    /// The height texture (`texture_2d<f32>` of depth).
    pub height: &'a str,
    /// The sampler of every gather (repeat, nearest).
    pub gather_sampler: &'a str,
    /// The depth maps (`texture_2d_array<u32>`).
    pub depth_maps: &'a str,
    /// The min pyramid (`texture_2d<f32>`, one mip level per level).
    pub pyramid: &'a str,
    /// The safe starts (`texture_2d_array<u32>`).
    pub safe_starts: &'a str,
    /// The cone map (`texture_2d<f32>`, `Rg32Float`).
    pub cone_map: &'a str,
}

/// The WGSL call of `id`'s engine function ([`GpuEntry::entry`] in `method.wgsl`) on the ray
/// expression `ray` with the `MethodUniforms` expression `params`: the height and the sampler,
/// then the textures the method reads ([`MethodInfo::reads`]) in the order depth maps, pyramid,
/// safe starts, cone map, which is the order of every `method_*` signature (a test checks it).
///
/// [`GpuEntry::entry`]: depthrelief_bake::methods::GpuEntry::entry
/// [`MethodInfo::reads`]: depthrelief_bake::methods::MethodInfo::reads
#[must_use]
pub fn entry_call(id: MethodId, bindings: &Bindings<'_>, ray: &str, params: &str) -> String {
    let mut args = vec![bindings.height, bindings.gather_sampler];
    args.extend(baked_args(id, bindings));
    args.extend([ray, params]);
    format!("{}({})", id.info().gpu.entry, args.join(", "))
}

/// The baked textures `id` reads ([`MethodInfo::reads`](depthrelief_bake::methods::MethodInfo::reads)),
/// in the order of every `method_*` signature: depth maps, pyramid, safe starts, cone map.
fn baked_args<'a>(id: MethodId, bindings: &Bindings<'a>) -> Vec<&'a str> {
    let reads = id.info().reads;
    [
        (reads.depth_maps, bindings.depth_maps),
        (reads.pyramid, bindings.pyramid),
        (reads.safe_starts, bindings.safe_starts),
        (reads.cones.is_some(), bindings.cone_map),
    ]
    .into_iter()
    .filter(|(read, _)| *read)
    .map(|(_, name)| name)
    .collect()
}

/// The name of `id`'s footprint-aware engine function in `method.wgsl` (`{entry}_at`), `None`
/// for the exact methods, which trace level 0 at every level (`Tracer::traces_levels` on the
/// CPU).
#[must_use]
pub fn lod_entry(id: MethodId) -> Option<String> {
    (!id.info().exact).then(|| format!("{}_at", id.info().gpu.entry))
}

/// The WGSL call of `id`'s footprint-aware engine function ([`lod_entry`]) on the surface
/// expression `surface` (a `Surface` of `lod.wgsl`), the mean mip chain's atlas being `mips`:
/// the height, `mips`, the sampler, the baked textures as in [`entry_call`], the ray,
/// `surface`, the parameters; [`entry_call`] itself for the exact methods.
#[must_use]
pub fn lod_entry_call(
    id: MethodId,
    bindings: &Bindings<'_>,
    mips: &str,
    ray: &str,
    surface: &str,
    params: &str,
) -> String {
    let Some(entry) = lod_entry(id) else {
        return entry_call(id, bindings, ray, params);
    };
    let mut args = vec![bindings.height, mips, bindings.gather_sampler];
    args.extend(baked_args(id, bindings));
    args.extend([ray, surface, params]);
    format!("{entry}({})", args.join(", "))
}

/// `#ifdef` over every method's shader def, `call` in each branch, `fallback`'s when none is set.
fn def_dispatch(
    header: &str,
    def: impl Fn(MethodId) -> String,
    fallback: MethodId,
    call: impl Fn(MethodId) -> String,
) -> String {
    let mut out = format!(
        "// ---- the method dispatch, generated from depthrelief_bake::methods::REGISTRY\n{header} {{\n"
    );
    let mut first = true;
    for id in MethodId::ALL.into_iter().filter(|m| *m != fallback) {
        let keyword = if first { "#ifdef" } else { "#else ifdef" };
        first = false;
        out.push_str(&format!(
            "{keyword} {}\n    return {};\n",
            def(id),
            call(id)
        ));
    }
    out.push_str(&format!(
        "#else\n    return {};\n#endif\n}}\n",
        call(fallback)
    ));
    out
}

/// A WGSL function `fn {name}(ray: ViewRay, p: MethodUniforms) -> Trace` that traces with the
/// method whose shader def (`def(id)`) is set, by `#ifdef` (naga_oil's preprocessor, as Bevy
/// composes shaders), `fallback` when none is: generated from the registry, so a new method
/// needs no edit of the shader that includes it.
#[must_use]
pub fn shader_def_dispatch_wgsl(
    name: &str,
    def: impl Fn(MethodId) -> String,
    bindings: &Bindings<'_>,
    fallback: MethodId,
) -> String {
    def_dispatch(
        &format!("fn {name}(ray: ViewRay, p: MethodUniforms) -> Trace"),
        def,
        fallback,
        |id| entry_call(id, bindings, "ray", "p"),
    )
}

/// As [`shader_def_dispatch_wgsl`], footprint-aware: `fn {name}(ray: ViewRay, p: MethodUniforms,
/// s: Surface) -> Trace` traces surface `s` of the mean mip chain whose atlas is `mips`
/// ([`lod_entry_call`]).
#[must_use]
pub fn shader_def_dispatch_lod_wgsl(
    name: &str,
    def: impl Fn(MethodId) -> String,
    bindings: &Bindings<'_>,
    mips: &str,
    fallback: MethodId,
) -> String {
    def_dispatch(
        &format!("fn {name}(ray: ViewRay, p: MethodUniforms, s: Surface) -> Trace"),
        def,
        fallback,
        |id| lod_entry_call(id, bindings, mips, "ray", "s", "p"),
    )
}

/// A WGSL function `fn {name}() -> bool`, dispatched as [`shader_def_dispatch_wgsl`]: whether
/// the method whose shader def is set traces the levels of the mean mip chain when tracing
/// footprint-aware (the searching methods, which have a [`lod_entry`]; the exact ones trace
/// level 0 at every footprint, `Tracer::traces_levels` on the CPU), so a shader shades the hit
/// with the normal of the surface it lies on.
#[must_use]
pub fn shader_def_traces_levels_wgsl(
    name: &str,
    def: impl Fn(MethodId) -> String,
    fallback: MethodId,
) -> String {
    def_dispatch(&format!("fn {name}() -> bool"), def, fallback, |id| {
        lod_entry(id).is_some().to_string()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `.wgsl` file of the crate is in the library but the pipeline's own, each once.
    #[test]
    fn the_library_holds_every_file_but_main() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .expect("shaders/")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl") && n != "main.wgsl")
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = LIBRARY_FILES.iter().map(|(n, _)| (*n).to_owned()).collect();
        listed.sort();
        assert_eq!(listed, on_disk);
    }

    /// `call` (of `entry` in `method.wgsl`) passes, parameter by parameter, the argument that
    /// `roles` gives the signature's parameter name: the textures by role.
    fn assert_call_matches(id: MethodId, entry: &str, call: &str, roles: &[(&str, &str)]) {
        let sig = METHOD_WGSL
            .split(&format!("fn {entry}("))
            .nth(1)
            .and_then(|s| s.split(')').next())
            .unwrap_or_else(|| panic!("{id}: no fn {entry}"));
        let params: Vec<&str> = sig
            .split(',')
            .map(|p| p.split(':').next().unwrap_or("").trim())
            .collect();
        let args: Vec<&str> = call
            .trim_start_matches(entry)
            .trim_matches(|c| c == '(' || c == ')')
            .split(", ")
            .collect();
        assert_eq!(args.len(), params.len(), "{id}: {call} against ({sig})");
        for (a, p) in args.iter().zip(&params) {
            let want = roles
                .iter()
                .find(|(name, _)| name == p)
                .map(|(_, arg)| *arg)
                .unwrap_or_else(|| panic!("{id}: unexpected parameter {p}"));
            assert_eq!(*a, want, "{id}: {call} against ({sig})");
        }
    }

    /// Each generated call passes exactly the arguments its `method_*` signature takes.
    #[test]
    fn entry_calls_match_the_signatures() {
        let b = Bindings {
            height: "h",
            gather_sampler: "s",
            depth_maps: "dm",
            pyramid: "py",
            safe_starts: "ss",
            cone_map: "cm",
        };
        for id in MethodId::ALL {
            let entry = id.info().gpu.entry;
            let roles = [
                ("height", "h"),
                ("gather_sampler", "s"),
                ("maps", "dm"),
                ("pyramid", "py"),
                ("starts", "ss"),
                ("cones", "cm"),
                ("ray", "ray"),
                ("p", "p"),
            ];
            assert_call_matches(id, entry, &entry_call(id, &b, "ray", "p"), &roles);
        }
        // The footprint-aware entries of the methods that trace a level's surface.
        for (id, entry) in MethodId::ALL
            .into_iter()
            .filter_map(|m| lod_entry(m).map(|e| (m, e)))
        {
            let roles = [
                ("height", "h"),
                ("mips", "mm"),
                ("gather_sampler", "s"),
                ("maps", "dm"),
                ("cones", "cm"),
                ("ray", "ray"),
                ("s", "su"),
                ("p", "p"),
            ];
            let call = lod_entry_call(id, &b, "mm", "ray", "su", "p");
            assert_call_matches(id, &entry, &call, &roles);
        }
        for id in MethodId::ALL.into_iter().filter(|m| m.info().exact) {
            assert_eq!(
                lod_entry_call(id, &b, "mm", "ray", "su", "p"),
                entry_call(id, &b, "ray", "p"),
                "{id}: an exact method traces level 0"
            );
        }
        let d = shader_def_dispatch_wgsl("t", |m| format!("D_{}", m.name()), &b, MethodId::Relief);
        assert_eq!(d.matches("#ifdef").count(), 1);
        assert_eq!(d.matches("#else ifdef").count(), MethodId::ALL.len() - 2);
        assert!(d.contains("#else\n    return method_relief(h, s, ray, p);"));
    }

    /// The dispatch has every method's four entry points, each calling its run function, and
    /// each registry entry's WGSL functions exist in the file the registry names.
    #[test]
    fn dispatch_and_entries_follow_the_registry() {
        let dispatch = method_dispatch_wgsl();
        for id in MethodId::ALL {
            let run = format!("{}(f)", run_function(id));
            assert_eq!(dispatch.matches(&run).count(), 4, "{id}");
            for depth in [false, true] {
                for entry in [fragment_entry(id, depth), light_fragment_entry(id, depth)] {
                    assert_eq!(
                        dispatch.matches(&format!("fn {entry}(")).count(),
                        1,
                        "{entry}"
                    );
                }
            }
            assert!(
                MAIN_WGSL.contains(&format!("fn {}(", run_function(id))),
                "{id}"
            );
            let gpu = id.info().gpu;
            let file = LIBRARY_FILES
                .iter()
                .find(|(n, _)| *n == gpu.file)
                .unwrap_or_else(|| panic!("{id}: no file {}", gpu.file));
            assert!(file.1.contains(&format!("fn {}(", gpu.function)), "{id}");
            assert!(METHOD_WGSL.contains(&format!("fn {}(", gpu.entry)), "{id}");
        }
    }
}
