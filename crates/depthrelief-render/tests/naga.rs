//! Every WGSL source parsed and validated by naga (`ValidationFlags::all()`), and the uniform's
//! layout held against naga's.

use depthrelief_render::shaders;
use depthrelief_render::ReliefUniforms;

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
    validate("common.wgsl", shaders::COMMON_WGSL);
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
        ("shading.wgsl", shaders::SHADING_WGSL),
    ] {
        validate(name, &format!("{}\n{src}", shaders::COMMON_WGSL));
    }
    // The shadow and AO files on what they need: common, depth maps, the pyramid walk and the
    // safe starts (depthmap-exact shadows), and shadow for AO.
    let shadow_needs = format!(
        "{}\n{}\n{}\n{}",
        shaders::COMMON_WGSL,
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
    validate("library", shaders::RELIEF_LIBRARY_WGSL);
    let module = validate("pipeline", &shaders::pipeline_wgsl());
    for entry in [
        "vs_main",
        "fs_relief",
        "fs_pom",
        "fs_depthmap",
        "fs_maxmip",
        "fs_depthmap_exact",
        "fs_cone",
        "fs_relaxed_cone",
        "fs_reference",
        "fs_relief_depth",
        "fs_pom_depth",
        "fs_depthmap_depth",
        "fs_maxmip_depth",
        "fs_depthmap_exact_depth",
        "fs_cone_depth",
        "fs_relaxed_cone_depth",
        "fs_reference_depth",
        "fs_relief_light",
        "fs_pom_light",
        "fs_depthmap_light",
        "fs_maxmip_light",
        "fs_depthmap_exact_light",
        "fs_cone_light",
        "fs_relaxed_cone_light",
        "fs_reference_light",
        "fs_relief_light_depth",
        "fs_pom_light_depth",
        "fs_depthmap_light_depth",
        "fs_maxmip_light_depth",
        "fs_depthmap_exact_light_depth",
        "fs_cone_light_depth",
        "fs_relaxed_cone_light_depth",
        "fs_reference_light_depth",
    ] {
        assert!(
            module.entry_points.iter().any(|e| e.name == entry),
            "missing entry point {entry}"
        );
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

#[test]
fn uniform_layout_matches_wgsl() {
    let module = validate("pipeline", &shaders::pipeline_wgsl());
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("ReliefUniforms"))
        .map(|(_, t)| t)
        .expect("struct ReliefUniforms in main.wgsl");
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("ReliefUniforms is not a struct");
    };
    assert_eq!(
        *span as usize,
        std::mem::size_of::<ReliefUniforms>(),
        "size"
    );
    let u = ReliefUniforms::default();
    let base = std::ptr::addr_of!(u) as usize;
    let rust: Vec<(&str, usize)> = vec![
        ("view_proj", std::ptr::addr_of!(u.view_proj) as usize - base),
        (
            "camera_pos",
            std::ptr::addr_of!(u.camera_pos) as usize - base,
        ),
        ("light_dir", std::ptr::addr_of!(u.light_dir) as usize - base),
        (
            "depth_scale",
            std::ptr::addr_of!(u.depth_scale) as usize - base,
        ),
        (
            "linear_steps",
            std::ptr::addr_of!(u.linear_steps) as usize - base,
        ),
        (
            "binary_steps",
            std::ptr::addr_of!(u.binary_steps) as usize - base,
        ),
        (
            "pom_max_layers",
            std::ptr::addr_of!(u.pom_max_layers) as usize - base,
        ),
        (
            "dirs_azimuth",
            std::ptr::addr_of!(u.dirs_azimuth) as usize - base,
        ),
        (
            "dirs_polar",
            std::ptr::addr_of!(u.dirs_polar) as usize - base,
        ),
        (
            "polar_choice",
            std::ptr::addr_of!(u.polar_choice) as usize - base,
        ),
        (
            "map_max_code",
            std::ptr::addr_of!(u.map_max_code) as usize - base,
        ),
        (
            "addressing",
            std::ptr::addr_of!(u.addressing) as usize - base,
        ),
        ("display", std::ptr::addr_of!(u.display) as usize - base),
        (
            "heatmap_max",
            std::ptr::addr_of!(u.heatmap_max) as usize - base,
        ),
        (
            "reference_steps",
            std::ptr::addr_of!(u.reference_steps) as usize - base,
        ),
        (
            "grid_aligned",
            std::ptr::addr_of!(u.grid_aligned) as usize - base,
        ),
        (
            "start_filter",
            std::ptr::addr_of!(u.start_filter) as usize - base,
        ),
        (
            "max_iterations",
            std::ptr::addr_of!(u.max_iterations) as usize - base,
        ),
        (
            "cone_steps",
            std::ptr::addr_of!(u.cone_steps) as usize - base,
        ),
        (
            "shadow_mode",
            std::ptr::addr_of!(u.shadow_mode) as usize - base,
        ),
        (
            "shadow_steps",
            std::ptr::addr_of!(u.shadow_steps) as usize - base,
        ),
        (
            "shadow_tolerance",
            std::ptr::addr_of!(u.shadow_tolerance) as usize - base,
        ),
        ("ao_mode", std::ptr::addr_of!(u.ao_mode) as usize - base),
        ("ao_rings", std::ptr::addr_of!(u.ao_rings) as usize - base),
        (
            "ao_azimuth_stride",
            std::ptr::addr_of!(u.ao_azimuth_stride) as usize - base,
        ),
        ("ao_steps", std::ptr::addr_of!(u.ao_steps) as usize - base),
        (
            "ao_tolerance",
            std::ptr::addr_of!(u.ao_tolerance) as usize - base,
        ),
        (
            "cone_min_step",
            std::ptr::addr_of!(u.cone_min_step) as usize - base,
        ),
        (
            "safe_max_code",
            std::ptr::addr_of!(u.safe_max_code) as usize - base,
        ),
        ("_pad2", std::ptr::addr_of!(u._pad2) as usize - base),
        ("_pad3", std::ptr::addr_of!(u._pad3) as usize - base),
    ];
    assert_eq!(members.len(), rust.len(), "field count");
    for (m, (name, offset)) in members.iter().zip(rust) {
        assert_eq!(m.name.as_deref(), Some(name), "field order");
        assert_eq!(m.offset as usize, offset, "offset of {name}");
    }
}
