//! Every WGSL source parsed and validated by naga (`ValidationFlags::all()`), and the uniform's
//! layout held against naga's.

use depthrelief_shaders::wgsl as shaders;
use depthrelief_shaders::{MethodUniforms, ReliefUniforms};

fn validate(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: parse error:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: invalid:\n{}", e.emit_to_string(src)));
    module
}

#[test]
fn every_shader_file_validates() {
    // Each file in the composition it is used in: the library alone (what other engines paste),
    // each method file on the common functions, and the whole pipeline.
    // common.wgsl and lod.wgsl need each other (the searches read a `Surface`), and lod.wgsl's
    // shading needs shading.wgsl: together they are the base every other file builds on.
    let base = [
        shaders::COMMON_WGSL,
        shaders::LOD_WGSL,
        shaders::SHADING_WGSL,
    ]
    .join("\n");
    validate("common.wgsl + lod.wgsl + shading.wgsl", &base);
    for (name, src) in [
        ("relief.wgsl", shaders::RELIEF_WGSL),
        ("pom.wgsl", shaders::POM_WGSL),
        ("depthmap.wgsl", shaders::DEPTHMAP_WGSL),
        ("maxmip.wgsl", shaders::MAXMIP_WGSL),
        (
            "cone.wgsl",
            &format!("{}\n{}", shaders::MAXMIP_WGSL, shaders::CONE_WGSL),
        ),
        (
            "depthmap_exact.wgsl",
            &format!(
                "{}\n{}\n{}",
                shaders::DEPTHMAP_WGSL,
                shaders::MAXMIP_WGSL,
                shaders::DEPTHMAP_EXACT_WGSL
            ),
        ),
        (
            "method.wgsl",
            &[
                shaders::RELIEF_WGSL,
                shaders::POM_WGSL,
                shaders::DEPTHMAP_WGSL,
                shaders::MAXMIP_WGSL,
                shaders::DEPTHMAP_EXACT_WGSL,
                shaders::CONE_WGSL,
                shaders::METHOD_WGSL,
            ]
            .join("\n"),
        ),
    ] {
        validate(name, &format!("{base}\n{src}"));
    }
    // The shadow and AO files on what they need: common, depth maps, the pyramid walk and the
    // safe starts (depthmap-exact shadows), and shadow for AO.
    let shadow_needs = format!(
        "{base}\n{}\n{}\n{}",
        shaders::DEPTHMAP_WGSL,
        shaders::MAXMIP_WGSL,
        shaders::DEPTHMAP_EXACT_WGSL
    );
    validate(
        "shadow.wgsl",
        &format!("{shadow_needs}\n{}", shaders::SHADOW_WGSL),
    );
    validate(
        "ao.wgsl",
        &format!(
            "{shadow_needs}\n{}\n{}",
            shaders::SHADOW_WGSL,
            shaders::AO_WGSL
        ),
    );
    // The curved traces on every method they bend: the depth maps, the pyramid walks, the cones.
    validate(
        "curved.wgsl",
        &format!(
            "{shadow_needs}\n{}\n{}",
            shaders::CONE_WGSL,
            shaders::CURVED_WGSL
        ),
    );
    validate(
        "heatmap.wgsl",
        &format!(
            "{}\n{}",
            shaders::heatmap_table_wgsl(),
            shaders::HEATMAP_WGSL
        ),
    );
    validate("library", &shaders::library_wgsl());
    let module = validate("pipeline", &shaders::pipeline_wgsl());
    assert!(module.entry_points.iter().any(|e| e.name == "vs_main"));
    for id in depthrelief_shaders::bake::methods::MethodId::ALL {
        for depth in [false, true] {
            for entry in [
                shaders::fragment_entry(id, depth),
                shaders::light_fragment_entry(id, depth),
            ] {
                assert!(
                    module.entry_points.iter().any(|e| e.name == entry),
                    "missing entry point {entry}"
                );
            }
        }
    }
}

#[test]
fn a_broken_shader_is_refused() {
    // Test of the test: a type error must fail validation.
    let bad = shaders::RELIEF_WGSL.replace("f32(linear_steps)", "linear_steps");
    let src = format!("{}\n{bad}", shaders::COMMON_WGSL);
    let parsed = naga::front::wgsl::parse_str(&src);
    let failed = match parsed {
        Err(_) => true,
        Ok(m) => naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&m)
        .is_err(),
    };
    assert!(failed, "a shader with a type error passed");
}

/// The members of the WGSL struct `name` of `module`: `(name, offset)` in order, and its size.
fn wgsl_layout(module: &naga::Module, name: &str) -> (Vec<(String, usize)>, usize) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no struct {name}"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let fields = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
        .collect();
    (fields, *span as usize)
}

/// `(field name, byte offset)` of a Rust struct value, for the fields listed.
macro_rules! offsets {
    ($v:expr, [$($f:ident),* $(,)?]) => {{
        let base = std::ptr::addr_of!($v) as usize;
        vec![$((stringify!($f).to_owned(), std::ptr::addr_of!($v.$f) as usize - base)),*]
    }};
}

#[test]
fn uniform_layouts_match_wgsl() {
    let module = validate("pipeline", &shaders::pipeline_wgsl());
    let m = MethodUniforms::default();
    let rust = offsets!(
        m,
        [
            depth_scale,
            linear_steps,
            binary_steps,
            pom_max_layers,
            dirs_azimuth,
            dirs_polar,
            polar_choice,
            map_max_code,
            addressing,
            grid_aligned,
            start_filter,
            max_iterations,
            cone_steps,
            cone_min_step,
            safe_max_code,
            reference_steps,
        ]
    );
    let (wgsl, size) = wgsl_layout(&module, "MethodUniforms");
    assert_eq!(
        size,
        std::mem::size_of::<MethodUniforms>(),
        "MethodUniforms size"
    );
    assert_eq!(wgsl, rust, "MethodUniforms fields and offsets");
    let u = ReliefUniforms::default();
    let rust = offsets!(
        u,
        [
            view_proj,
            camera_pos,
            light_dir,
            method,
            display,
            heatmap_max,
            shadow_mode,
            shadow_steps,
            shadow_tolerance,
            ao_mode,
            ao_rings,
            ao_azimuth_stride,
            ao_steps,
            ao_tolerance,
            lod_bias,
            lod_fade_start,
            lod_fade_width,
            visible_base,
            visible_azimuth,
            visible_polar,
        ]
    );
    let (wgsl, size) = wgsl_layout(&module, "ReliefUniforms");
    assert_eq!(
        size,
        std::mem::size_of::<ReliefUniforms>(),
        "ReliefUniforms size"
    );
    assert_eq!(wgsl, rust, "ReliefUniforms fields and offsets");
}
