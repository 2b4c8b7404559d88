//! What every renderer starts from: the bake the flags describe, the height field and its baked
//! data (depth maps, safe starts, min pyramid, cone maps, baked AO), and the method, shadow and
//! AO parameters.

use crate::{AoArg, Args, ShadowArg};
use anyhow::{Context, Result};
use depthrelief::bake::ao::{AoParams, AoTracer, BakedAo};
use depthrelief::bake::baked::{
    BakedFileError, ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts,
};
use depthrelief::bake::horizon::{visible_base, LodData};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::{
    format::{self, FormatError},
    methods::{Method, MethodData, MethodId, MethodSettings, Precomputed},
    shade,
    shadow::{ShadowParams, ShadowTracer},
    Bake, BakeError, DepthMapSet, HeightField,
};
use depthrelief_tools::args::default_oversample;
use std::path::Path;
use std::time::Instant;

/// The bake the flags describe.
pub(crate) fn bake_of(args: &Args) -> Bake {
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    Bake::new(args.depth_scale)
        .directions(args.dirs.azimuth, args.dirs.polar)
        .resolution(args.maps)
        .oversample(oversample)
        .bits(args.bits)
}

/// What every renderer starts from: the height field and, where needed, its depth maps.
pub(crate) struct Prepared {
    pub(crate) field: HeightField,
    pub(crate) maps: Option<DepthMapSet>,
    pub(crate) bake_ms: f64,
    pub(crate) oversample: u32,
    /// The min pyramid of the cells (`--method maxmip`, `depthmap-exact`; built for every run,
    /// a few ms).
    pub(crate) pyramid: MinPyramid,
    /// The safe starts (`--method depthmap-exact`) with their bake time, ms.
    pub(crate) starts: Option<(SafeStarts, f64)>,
    /// Its build time, ms.
    pub(crate) pyramid_ms: f64,
    /// The cone maps the methods of the run read (one per kind), with their build time, ms.
    pub(crate) cones: Vec<(ConeMap, f64)>,
    /// The baked AO texture (`--ao baked`).
    pub(crate) baked_ao: Option<BakedAo>,
    pub(crate) ao_bake_ms: f64,
    /// `--lod`: the parameters and the data footprint-aware tracing reads (the mip chain, the
    /// mean normals, the visible means), with their build time, ms.
    pub(crate) lod: Option<(LodParams, MethodData, f64)>,
}

impl Prepared {
    /// The baked data, for a `Tracer`.
    pub(crate) fn precomputed(&self, method: &Method) -> Precomputed<'_> {
        Precomputed {
            maps: self.maps.as_ref(),
            pyramid: Some(&self.pyramid),
            starts: self.starts.as_ref().map(|s| &s.0),
            cones: self.cone_map(method).map(|c| &c.0),
            mips: self.lod.as_ref().and_then(|l| l.1.mips.as_ref()),
        }
    }

    /// `--lod`: its parameters and data.
    pub(crate) fn lod(&self) -> Option<(&LodParams, LodData<'_>)> {
        let (params, data, _) = self.lod.as_ref()?;
        Some((params, data.lod_data()?))
    }

    /// The cone map `method` reads, with its build time.
    pub(crate) fn cone_map(&self, method: &Method) -> Option<&(ConeMap, f64)> {
        let kind = method.cone_kind()?;
        self.cones.iter().find(|c| c.0.kind() == kind)
    }
}

/// The methods of the run: `--method`, or both of `--compare`.
pub(crate) fn run_methods(args: &Args) -> Vec<MethodId> {
    match args.compare {
        Some((a, b)) => vec![a, b],
        None => vec![args.method],
    }
}

/// The kinds of cone map the run's methods read (`--method`, or both of `--compare`).
pub(crate) fn cone_kinds(args: &Args) -> Vec<ConeKind> {
    let mut kinds = Vec::new();
    for m in run_methods(args) {
        if let Some(k) = method_of(args, m).cone_kind() {
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
    }
    kinds
}

pub(crate) fn prepare(args: &Args, needs_maps: bool, bake: &Bake) -> Result<Prepared> {
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let field = args.height.load(args.depth_input)?;
    let mut bake_ms = 0.0;
    let maps: Option<DepthMapSet> = if let (true, Some(path)) = (needs_maps, &args.bake) {
        let set = load_bake(path, &field, args.depth_scale)?;
        eprintln!(
            "using the depth maps of {}: {}x{} directions, {}² -> {}², {} bits",
            path.display(),
            set.directions.azimuth,
            set.directions.polar,
            set.oversample,
            set.resolution,
            set.bits.bits()
        );
        Some(set)
    } else if needs_maps {
        eprintln!(
            "baking {}x{} directions, {oversample}² -> {}², {} bits ...",
            args.dirs.azimuth,
            args.dirs.polar,
            args.maps,
            args.bits.bits()
        );
        let t = Instant::now();
        let set = bake
            .build(&field)
            .context("depth maps (--dirs, --maps, --oversample)")?;
        bake_ms = t.elapsed().as_secs_f64() * 1e3;
        Some(set)
    } else {
        None
    };
    let mut ao_bake_ms = 0.0;
    let baked_ao = match (&maps, args.ao) {
        (Some(set), AoArg::Baked) => {
            eprintln!(
                "baking the AO texture ({}x{} texels, every baked direction) ...",
                field.width(),
                field.height()
            );
            let t = Instant::now();
            let ao = BakedAo::from_maps(&field, set, &ao_params(args)).context("--ao baked")?;
            ao_bake_ms = t.elapsed().as_secs_f64() * 1e3;
            Some(ao)
        }
        _ => None,
    };
    let t = Instant::now();
    let mut loaded_pyramid = None;
    let mut loaded_cones = None;
    if let Some(path) = &args.baked {
        match ConeMap::load_for(path, &field) {
            Ok(c) => loaded_cones = Some(c),
            Err(BakedFileError::WrongKind { .. }) => {
                loaded_pyramid = Some(
                    MinPyramid::load_for(path, &field)
                        .with_context(|| format!("--baked {}", path.display()))?,
                );
            }
            Err(e) => return Err(e).with_context(|| format!("--baked {}", path.display())),
        }
    }
    let pyramid = match loaded_pyramid {
        Some(p) => p,
        None => MinPyramid::build(&field),
    };
    let pyramid_ms = t.elapsed().as_secs_f64() * 1e3;
    let starts = if run_methods(args).iter().any(|m| m.info().reads.safe_starts)
        || args.shadows == ShadowArg::DepthmapExact
    {
        eprintln!(
            "baking the safe starts: {}x{} direction cells, {}² blocks, {} bits ...",
            args.dirs.azimuth,
            args.dirs.polar,
            args.maps,
            args.bits.bits()
        );
        let t = Instant::now();
        let s = SafeStarts::build(
            &field,
            args.depth_scale,
            depthrelief::bake::Directions::new(args.dirs.azimuth, args.dirs.polar),
            args.maps,
            args.bits,
        )
        .context("safe starts (--dirs, --maps, --bits)")?;
        Some((s, t.elapsed().as_secs_f64() * 1e3))
    } else {
        None
    };
    let mut cones = Vec::new();
    for kind in cone_kinds(args) {
        if let Some(c) = loaded_cones.take_if(|c| c.kind() == kind) {
            eprintln!(
                "using the {} cone map of {}",
                kind.name(),
                args.baked
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string())
            );
            cones.push((c, 0.0));
            continue;
        }
        let generator = match kind {
            ConeKind::Conservative => ConeGenerator::Exact,
            ConeKind::Relaxed => args.cone_generator,
        };
        eprintln!(
            "building the {} cone map ({} generator, {}x{} texels) ...",
            kind.name(),
            generator.name(),
            field.width(),
            field.height()
        );
        let t = Instant::now();
        let map = ConeMap::build(&field, kind, generator);
        cones.push((map, t.elapsed().as_secs_f64() * 1e3));
    }
    let lod = if args.lod {
        let params = lod_params(args);
        params
            .validate()
            .context("--lod-bias, --fade-start, --fade-width")?;
        eprintln!("building the mean mip chain, mean normals and visible means ...");
        let t = Instant::now();
        let data = MethodData {
            depth_scale: args.depth_scale,
            ..MethodData::default()
        }
        .with_lod(&field, visible_base(&field, &params));
        Some((params, data, t.elapsed().as_secs_f64() * 1e3))
    } else {
        None
    };
    Ok(Prepared {
        lod,
        field,
        maps,
        bake_ms,
        oversample,
        pyramid,
        pyramid_ms,
        starts,
        cones,
        baked_ao,
        ao_bake_ms,
    })
}

/// The footprint-aware parameters of the flags (the fade start of `--method` where
/// `--fade-start` is not given).
pub(crate) fn lod_params(args: &Args) -> LodParams {
    LodParams {
        bias: args.lod_bias,
        fade_start: args
            .fade_start
            .unwrap_or_else(|| LodParams::for_method(args.method).fade_start),
        fade_width: args.fade_width,
    }
}

/// The AO parameters of the flags.
pub(crate) fn ao_params(args: &Args) -> AoParams {
    AoParams {
        rings: args.ao_rings,
        azimuth_stride: args.ao_stride,
        ..AoParams::default()
    }
}

/// The shadow parameters of the flags.
pub(crate) fn shadow_params(args: &Args) -> ShadowParams {
    ShadowParams {
        linear: args.shadow_linear,
        ..ShadowParams::default()
    }
}

/// The unit world direction toward the light of `--light AZ,THETA`.
pub(crate) fn light_world(args: &Args) -> glam::Vec3 {
    shade::light_direction(args.light.azimuth, 90.0 - args.light.theta)
}

/// The CPU shadow test and AO form of the flags.
pub(crate) fn light_tracers<'a>(
    args: &Args,
    prep: &'a Prepared,
) -> Result<(Option<ShadowTracer<'a>>, Option<AoTracer<'a>>)> {
    let shadow = args
        .shadows
        .method()
        .map(|m| {
            ShadowTracer::with_precomputed(
                &prep.field,
                args.depth_scale,
                m,
                shadow_params(args),
                Precomputed {
                    maps: prep.maps.as_ref(),
                    pyramid: Some(&prep.pyramid),
                    starts: prep.starts.as_ref().map(|s| &s.0),
                    cones: None,
                    mips: None,
                },
            )
        })
        .transpose()
        .context("--shadows")?;
    let ao = args
        .ao
        .method()
        .map(|m| {
            AoTracer::new(
                &prep.field,
                args.depth_scale,
                m,
                ao_params(args),
                prep.maps.as_ref(),
                prep.baked_ao.as_ref(),
            )
        })
        .transpose()
        .context("--ao")?;
    Ok((shadow, ao))
}

/// Reads the depth maps of `--bake FILE`, refusing a bake made for another height map, depth
/// scale or addressing mode, with a hint at what to change.
pub(crate) fn load_bake(path: &Path, field: &HeightField, depth_scale: f32) -> Result<DepthMapSet> {
    format::load_for(path, field, depth_scale).map_err(|e| {
        let hint = match &e {
            FormatError::Incompatible { source, .. } => match source {
                BakeError::HeightMismatch { .. } => {
                    ": not baked for this height map; bake it again (the `bake` tool) with the \
                     same --height and --depth-input"
                        .to_owned()
                }
                BakeError::DepthScaleMismatch { baked, got } => format!(
                    ": baked for --depth-scale {baked}; render with that, or bake it again with \
                     --depth-scale {got}"
                ),
                BakeError::AddressingMismatch { baked, got } => format!(
                    ": baked with {baked} addressing, this render uses {got}; bake it again \
                     without --clamp"
                ),
                _ => String::new(),
            },
            _ => String::new(),
        };
        // The library error names the file and says what differs; one line of it is enough.
        anyhow::anyhow!("{e}").context(format!("--bake {}{hint}", path.display()))
    })
}

/// The method parameters of the flags (`--linear`, `--binary`, `--layers`, `--grid-aligned`,
/// `--start`, `--max-iterations`, `--cone-steps`, `--no-min-step`), for every method.
pub(crate) fn method_settings(args: &Args) -> MethodSettings {
    MethodSettings {
        linear: args.linear,
        binary: args.binary,
        layers: args.layers as f32,
        grid_aligned: args.grid_aligned,
        start_filter: args.start,
        max_iterations: args.max_iterations,
        cone_steps: args.cone_steps,
        min_step: !args.no_min_step,
        ..MethodSettings::default()
    }
}

/// `method` with the parameters of the flags.
pub(crate) fn method_of(args: &Args, method: MethodId) -> Method {
    method.with_settings(&method_settings(args))
}
