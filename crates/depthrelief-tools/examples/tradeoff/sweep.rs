//! What the sweep covers: the scenes, the view angles and every method's settings.

use depthrelief::bake::baked::{ConeGenerator, ConeKind};
use depthrelief::bake::load::{self, Convention};
use depthrelief::bake::methods::{
    ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams, ReliefParams,
    StartFilter,
};
use depthrelief::bake::scene::SceneKind;
use depthrelief::bake::{builtin::Builtin, BitDepth, HeightField};

use anyhow::{Context, Result};

/// One scene of the sweep.
pub struct SceneSpec {
    /// Short name (CSV `scene`).
    pub name: &'static str,
    /// The analytic scene (CPU rays and GPU camera).
    pub kind: SceneKind,
    /// What the height map is (CSV `height_map`).
    pub height_map: &'static str,
    /// How to get the field.
    pub source: Source,
}

/// Where a scene's field comes from.
pub enum Source {
    Builtin(Builtin),
    /// A file under the repository, and whether it is in the depth convention.
    File(&'static str, Convention),
}

impl SceneSpec {
    pub fn load(&self) -> Result<HeightField> {
        match &self.source {
            Source::Builtin(b) => Ok(b.build(b.default_size())),
            Source::File(rel, convention) => {
                let path = depthrelief_tools::repo_root().join(rel);
                load::load(&path, *convention).with_context(|| format!("{}", path.display()))
            }
        }
    }
}

/// The three scenes of the issue: the default scene of `render` (pyramids on the sphere), and
/// the plane with the rocks and with Bevy's cube (depth convention).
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

/// The view angles θ of the issue. On the plane θ is the polar angle of the view from the
/// normal; on the sphere it is the camera's latitude (the sphere shows every incidence at once).
pub const THETAS: [f32; 5] = [0.0, 45.0, 70.0, 80.0, 85.0];

/// One depth-map bake of the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BakeSpec {
    pub azimuth: u32,
    pub polar: u32,
    pub resolution: u32,
    pub bits: BitDepth,
}

impl BakeSpec {
    pub fn label(&self) -> String {
        format!(
            "dirs={}x{} maps={} bits={}",
            self.azimuth,
            self.polar,
            self.resolution,
            self.bits.bits()
        )
    }
}

/// One cone map of the sweep: its kind and the generator that builds it (always
/// [`ConeGenerator::Exact`] for conservative cones, which have one generator).
pub type ConeSpec = (ConeKind, ConeGenerator);

/// One point of the sweep: a method with its settings (and, for the depth-map points, its
/// bake; for the cone points, the cone map's generator; the other baked data, one piece per
/// scene, follows from the method: `Method::needs_pyramid`, `Method::cone_kind`).
#[derive(Clone, Debug)]
pub struct PointSpec {
    /// The series: relief, pom, depthmap, depthmap-safe, depthmap-exact, maxmip, cone,
    /// cone-dummer, relaxed-cone, relaxed-cone-original.
    pub series: &'static str,
    pub method: Method,
    pub bake: Option<BakeSpec>,
    /// The generator of the cone map the point reads (`None` for the methods without cones).
    pub cone_generator: Option<ConeGenerator>,
}

impl PointSpec {
    /// The cone map the point reads, if any.
    pub fn cone_map(&self) -> Option<ConeSpec> {
        let kind = self.method.cone_kind()?;
        Some((kind, self.cone_generator.unwrap_or(ConeGenerator::Exact)))
    }

    pub fn params(&self) -> String {
        let m = match self.method {
            Method::Relief(p) => format!("linear={} binary={}", p.linear, p.binary),
            Method::Pom(p) => format!("layers={}", p.max_layers),
            Method::DepthMap(p) => format!("linear={} binary={}", p.linear, p.binary),
            Method::MaxMip(p) => format!("max_iterations={}", p.max_iterations),
            Method::DepthMapExact(p) => format!("max_iterations={}", p.max_iterations),
            Method::Cone(p) | Method::RelaxedCone(p) => {
                let mut m = format!("steps={} binary={}", p.max_steps, p.binary);
                if !p.min_step {
                    m.push_str(" min_step=off");
                }
                if self.cone_generator == Some(ConeGenerator::Original) {
                    m.push_str(" generator=original");
                }
                m
            }
            Method::Exact => String::new(),
        };
        match self.bake {
            Some(b) => format!("{m} {}", b.label()),
            None => m,
        }
    }
}

/// A cone series of [`Grid::points`]: its name, its `(cone steps, binary)`, the minimum step,
/// its cone map.
type ConeSeries<'a> = (&'static str, &'a [(u32, u32)], bool, ConeSpec);

/// Every `(a, b)` of two lists.
fn cross(a: &[u32], b: &[u32]) -> Vec<(u32, u32)> {
    a.iter()
        .flat_map(|&x| b.iter().map(move |&y| (x, y)))
        .collect()
}

/// The settings swept.
pub struct Grid {
    /// Relief mapping's `(linear, binary)` steps.
    pub relief_steps: Vec<(u32, u32)>,
    pub pom_layers: Vec<u32>,
    /// The bakes of the depth-map points (each with every `depthmap_linear`).
    pub bakes: Vec<BakeSpec>,
    /// The depth-map points' `(linear, binary)` steps, on every bake of `bakes`.
    pub depthmap_steps: Vec<(u32, u32)>,
    /// The conservative variant (bracket start, grid-aligned march): its linear steps, on the
    /// default bake.
    pub safe_linear: Vec<u32>,
    /// The 192 KB settings (192 directions at 32², 8 bits), at the default steps.
    pub paper_192k_dirs: Vec<(u32, u32)>,
    /// Maximum-mipmap tracing's iteration caps (the default, 4096, is never reached on these
    /// views: exact; the smaller ones show what a cap costs in accuracy).
    pub maxmip_iterations: Vec<u32>,
    /// Conservative cone stepping with the minimum step (`cone`): `(cone steps, binary)`.
    pub cone_steps: Vec<(u32, u32)>,
    /// Conservative cone stepping without the minimum step (`cone-dummer`, Dummer's):
    /// `(cone steps, binary)`.
    pub cone_dummer_steps: Vec<(u32, u32)>,
    /// Relaxed cone stepping, exact generator, minimum step (`relaxed-cone`):
    /// `(cone steps, binary)`.
    pub relaxed_steps: Vec<(u32, u32)>,
    /// Relaxed cone stepping over the original generator's map, minimum step
    /// (`relaxed-cone-original`): `(cone steps, binary)`.
    pub relaxed_original_steps: Vec<(u32, u32)>,
}

impl Grid {
    /// The full sweep: relief linear 4 to 128 × binary 0 to 8; POM 4 to 128 layers;
    /// depth maps 8² to 128² × directions 8×4 to 64×32 × 8 and 16 bits × linear 8 to 64;
    /// maxmip capped at 8 to 4096 iterations; both cone methods at 4 to 64 cone steps × binary
    /// 0 to 8, Dummer's (no minimum step) at 8 to 128 steps and the original relaxed generator
    /// at 8 to 64 steps, binary 6.
    pub fn full() -> Self {
        let mut bakes = Vec::new();
        for resolution in [8, 16, 32, 64, 128] {
            for (azimuth, polar) in [(8, 4), (16, 8), (32, 16), (64, 32)] {
                for bits in [BitDepth::Eight, BitDepth::Sixteen] {
                    bakes.push(BakeSpec {
                        azimuth,
                        polar,
                        resolution,
                        bits,
                    });
                }
            }
        }
        Self {
            relief_steps: cross(&[4, 8, 16, 32, 64, 128], &[0, 2, 4, 6, 8]),
            pom_layers: vec![4, 8, 16, 32, 64, 128],
            bakes,
            depthmap_steps: cross(&[8, 16, 32, 64], &[3, 4, 6]),
            safe_linear: vec![8, 16, 32, 64, 128],
            paper_192k_dirs: vec![(16, 12), (24, 8), (32, 6)],
            maxmip_iterations: vec![8, 16, 32, 64, 128, 256, 512, 4096],
            cone_steps: cross(&[4, 8, 16, 32, 64], &[0, 2, 4, 6, 8]),
            cone_dummer_steps: cross(&[8, 16, 32, 64, 128], &[6]),
            relaxed_steps: cross(&[4, 8, 16, 32, 64], &[0, 2, 4, 6, 8]),
            relaxed_original_steps: cross(&[8, 16, 32, 64], &[6]),
        }
    }

    /// `--quick`: every method, fewer settings.
    pub fn quick() -> Self {
        Self {
            // The binary counts where the cheapest accurate settings lie (measured on the full
            // sweep's ancestors: 3 to 6), every linear count up to 128 for the grazing views.
            relief_steps: vec![
                (8, 6),
                (16, 3),
                (16, 4),
                (16, 6),
                (32, 3),
                (32, 4),
                (32, 6),
                (64, 6),
                (128, 6),
            ],
            pom_layers: vec![8, 32, 128],
            bakes: [
                (16, 8, 16, BitDepth::Eight),
                (32, 16, 32, BitDepth::Eight),
                (32, 16, 32, BitDepth::Sixteen),
                (32, 16, 64, BitDepth::Eight),
            ]
            .into_iter()
            .map(|(azimuth, polar, resolution, bits)| BakeSpec {
                azimuth,
                polar,
                resolution,
                bits,
            })
            .collect(),
            depthmap_steps: vec![(8, 6), (16, 3), (16, 6), (32, 3), (32, 4), (32, 6), (64, 6)],
            safe_linear: vec![16, 32, 64, 128],
            paper_192k_dirs: vec![(16, 12)],
            maxmip_iterations: vec![16, 32, 64, 128, 4096],
            // Both cone methods: the full sweep's step counts but 4, at 6 halvings (the
            // chapter's), and 32 steps with 3; Dummer's and the original generator at two step
            // counts. (16, 2) was dropped after a first quick run: on no view within 1 % wrong
            // surface, where (16, 6) was on two (cone) and three (relaxed-cone).
            cone_steps: vec![(8, 6), (16, 6), (32, 3), (32, 6), (64, 6)],
            cone_dummer_steps: vec![(16, 6), (64, 6)],
            relaxed_steps: vec![(8, 6), (16, 6), (32, 3), (32, 6), (64, 6)],
            relaxed_original_steps: vec![(16, 6), (32, 6)],
        }
    }

    /// Every point, in a fixed order.
    pub fn points(&self) -> Vec<PointSpec> {
        let mut out = Vec::new();
        for &(linear, binary) in &self.relief_steps {
            out.push(PointSpec {
                series: "relief",
                method: Method::Relief(ReliefParams { linear, binary }),
                bake: None,
                cone_generator: None,
            });
        }
        for &layers in &self.pom_layers {
            out.push(PointSpec {
                series: "pom",
                method: Method::Pom(PomParams {
                    max_layers: layers as f32,
                }),
                bake: None,
                cone_generator: None,
            });
        }
        let dm = |linear, binary, start_filter, grid_aligned| {
            Method::DepthMap(DepthMapParams {
                linear,
                binary,
                start_filter,
                grid_aligned,
                ..DepthMapParams::default()
            })
        };
        for &bake in &self.bakes {
            for &(linear, binary) in &self.depthmap_steps {
                out.push(PointSpec {
                    series: "depthmap",
                    method: dm(linear, binary, StartFilter::Single, false),
                    bake: Some(bake),
                    cone_generator: None,
                });
            }
        }
        let default_bake = BakeSpec {
            azimuth: 32,
            polar: 16,
            resolution: 32,
            bits: BitDepth::Eight,
        };
        for &linear in &self.safe_linear {
            out.push(PointSpec {
                series: "depthmap-safe",
                method: dm(linear, 6, StartFilter::Bracket, true),
                bake: Some(default_bake),
                cone_generator: None,
            });
        }
        for &(azimuth, polar) in &self.paper_192k_dirs {
            out.push(PointSpec {
                series: "depthmap",
                method: dm(32, 6, StartFilter::Single, false),
                bake: Some(BakeSpec {
                    azimuth,
                    polar,
                    resolution: 32,
                    bits: BitDepth::Eight,
                }),
                cone_generator: None,
            });
        }
        // depthmap-exact reads the safe starts of the default grid (32 x 16 cells at 32², 8
        // bits, `SceneBaked::starts`) and the pyramid; the same caps as maxmip.
        for &max_iterations in &self.maxmip_iterations {
            out.push(PointSpec {
                series: "depthmap-exact",
                method: Method::DepthMapExact(DepthMapExactParams { max_iterations }),
                bake: None,
                cone_generator: None,
            });
        }
        for &max_iterations in &self.maxmip_iterations {
            out.push(PointSpec {
                series: "maxmip",
                method: Method::MaxMip(MaxMipParams { max_iterations }),
                bake: None,
                cone_generator: None,
            });
        }
        let cone = |max_steps, binary, min_step| ConeParams {
            max_steps,
            binary,
            min_step,
        };
        let cone_series: [ConeSeries<'_>; 4] = [
            (
                "cone",
                &self.cone_steps,
                true,
                (ConeKind::Conservative, ConeGenerator::Exact),
            ),
            (
                "cone-dummer",
                &self.cone_dummer_steps,
                false,
                (ConeKind::Conservative, ConeGenerator::Exact),
            ),
            (
                "relaxed-cone",
                &self.relaxed_steps,
                true,
                (ConeKind::Relaxed, ConeGenerator::Exact),
            ),
            (
                "relaxed-cone-original",
                &self.relaxed_original_steps,
                true,
                (ConeKind::Relaxed, ConeGenerator::Original),
            ),
        ];
        for (series, steps, min_step, (kind, generator)) in cone_series {
            for &(max_steps, binary) in steps {
                let p = cone(max_steps, binary, min_step);
                out.push(PointSpec {
                    series,
                    method: match kind {
                        ConeKind::Conservative => Method::Cone(p),
                        ConeKind::Relaxed => Method::RelaxedCone(p),
                    },
                    bake: None,
                    cone_generator: Some(generator),
                });
            }
        }
        // One point per distinct (series, params): the 192 KB points may repeat a swept one.
        let mut seen = std::collections::HashSet::new();
        out.retain(|p| seen.insert((p.series, p.params())));
        out
    }

    /// The distinct cone maps the points need, in first-use order.
    pub fn cone_maps_needed(points: &[PointSpec]) -> Vec<ConeSpec> {
        let mut out: Vec<ConeSpec> = Vec::new();
        for c in points.iter().filter_map(PointSpec::cone_map) {
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }

    /// The distinct bakes the points need, in first-use order.
    pub fn bakes_needed(points: &[PointSpec]) -> Vec<BakeSpec> {
        let mut out: Vec<BakeSpec> = Vec::new();
        for b in points.iter().filter_map(|p| p.bake) {
            if !out.contains(&b) {
                out.push(b);
            }
        }
        out
    }
}
