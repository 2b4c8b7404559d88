//! What the sweep covers: the scenes, the view angles, the series and their settings.
//!
//! The series are every method of the registry ([`MethodId::ALL`]) but the ground truth the
//! sweep measures against, each followed by its named [`VARIANTS`] (settings of a method that
//! the sweep charts as series of their own). The [`Grid`] says which settings of each series
//! are swept; a series it has no block for is swept over its method's registry ladder, so a
//! method added to the registry is swept, charted and reported without an edit here.

use depthrelief::bake::baked::{ConeGenerator, ConeKind};
use depthrelief::bake::methods::{Method, MethodId, MethodSettings, StartFilter};
use depthrelief::bake::BitDepth;

/// The view angles θ of the sweep. On the plane θ is the polar angle of the view from the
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
    /// The default bake of the registry's data (`Bake::new`, `DataSettings::new`): 32 × 16
    /// directions of 32² maps at 8 bits. A point of a method that reads depth maps reads it
    /// unless its grid block names other bakes.
    pub const DEFAULT: BakeSpec = BakeSpec {
        azimuth: 32,
        polar: 16,
        resolution: 32,
        bits: BitDepth::Eight,
    };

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

/// The series name of the conservative depth-map variant.
pub const DEPTHMAP_SAFE: &str = "depthmap-safe";
/// The series name of conservative cone stepping without the minimum step.
pub const CONE_DUMMER: &str = "cone-dummer";
/// The series name of relaxed cone stepping over the original generator's cones.
pub const RELAXED_CONE_ORIGINAL: &str = "relaxed-cone-original";

/// A series that is a setting of a registry method, not a method of its own: its name, its
/// method and what it changes from that method's defaults.
#[derive(Debug)]
pub struct Variant {
    /// The series name (CSV `method`).
    pub name: &'static str,
    /// The method it is a setting of; in [`series`] it follows that method.
    pub base: MethodId,
    /// One line: what it is.
    pub summary: &'static str,
    /// Changes the method's default settings; a point then sets its swept parameters on top.
    pub settings: fn(&mut MethodSettings),
    /// The generator of the relaxed cone map it reads (as `DataSettings::cone_generator`; a
    /// conservative cone map has one generator, [`ConeGenerator::Exact`]).
    pub cone_generator: ConeGenerator,
}

/// The variants the sweep charts beside the registry's methods.
pub static VARIANTS: [Variant; 3] = [
    Variant {
        name: DEPTHMAP_SAFE,
        base: MethodId::DepthMap,
        summary: "our conservative variant of the depth-map method: the bracket start over the \
                  four neighbouring directions and the grid-aligned march (never worse than \
                  relief, `tests/stability.rs`)",
        settings: |s| {
            s.start_filter = StartFilter::Bracket;
            s.grid_aligned = true;
        },
        cone_generator: ConeGenerator::Exact,
    },
    Variant {
        name: CONE_DUMMER,
        base: MethodId::Cone,
        summary: "conservative cone stepping without the minimum step (Dummer's stepping: never \
                  past the true hit, slow to converge)",
        settings: |s| s.min_step = false,
        cone_generator: ConeGenerator::Exact,
    },
    Variant {
        name: RELAXED_CONE_ORIGINAL,
        base: MethodId::RelaxedCone,
        summary: "relaxed cone stepping over the original generator's relaxed cones (the GPU \
                  Gems 3 chapter's, too wide: `docs/method.md` §8)",
        settings: |_| {},
        cone_generator: ConeGenerator::Original,
    },
];

/// Whether the sweep measures `id`: every registry method but the ground truth it measures
/// against (the one without a ladder, which the GPU draws with a stand-in).
pub fn swept(id: MethodId) -> bool {
    let info = id.info();
    info.ladder.is_some() && !info.gpu.stand_in
}

/// One series of the sweep (CSV `method`, one colour of the charts, one row of each view's
/// table in the report): a registry method, or a [`Variant`] of one.
#[derive(Clone, Copy, Debug)]
pub struct Series {
    /// Its name: the method's registry name or the variant's.
    pub name: &'static str,
    /// The method it draws.
    pub id: MethodId,
    /// The variant, `None` for the method at its defaults.
    pub variant: Option<&'static Variant>,
}

/// Every series in chart and report order: the methods [`swept`], in [`MethodId::ALL`] order,
/// each followed by its [`VARIANTS`].
pub fn series() -> Vec<Series> {
    MethodId::ALL
        .into_iter()
        .filter(|&id| swept(id))
        .flat_map(|id| {
            let own = Series {
                name: id.name(),
                id,
                variant: None,
            };
            let variants = VARIANTS
                .iter()
                .filter(move |v| v.base == id)
                .map(move |v| Series {
                    name: v.name,
                    id,
                    variant: Some(v),
                });
            std::iter::once(own).chain(variants)
        })
        .collect()
}

/// The names of [`series`], in its order.
pub fn series_names() -> Vec<&'static str> {
    series().into_iter().map(|s| s.name).collect()
}

impl Series {
    /// The settings its points start from: the registry defaults, changed by the variant.
    pub fn settings(&self) -> MethodSettings {
        let mut s = MethodSettings::default();
        if let Some(v) = self.variant {
            (v.settings)(&mut s);
        }
        s
    }

    /// The generator of the relaxed cone map it reads (the default, exact, but for a variant
    /// that names another).
    pub fn cone_generator(&self) -> ConeGenerator {
        self.variant
            .map_or(ConeGenerator::default(), |v| v.cone_generator)
    }

    /// One line: what it is (the registry's summary, or the variant's).
    pub fn summary(&self) -> &'static str {
        self.variant.map_or(self.id.info().summary, |v| v.summary)
    }

    /// The point of this series that draws `method` (one of its method's settings) on `bake`
    /// (the default bake when `None`); the baked data it reads follows the registry's `reads`.
    fn point(&self, method: Method, bake: Option<BakeSpec>) -> PointSpec {
        debug_assert_eq!(method.id(), self.id);
        let reads = method.info().reads;
        PointSpec {
            series: self.name,
            method,
            bake: reads
                .depth_maps
                .then_some(bake.unwrap_or(BakeSpec::DEFAULT)),
            cone_generator: reads.cones.map(|_| self.cone_generator()),
        }
    }
}

/// The whole-number parameters ([`MethodSettings::set`]'s fields, the registry's
/// `Param::field`), each with its name in the `params` text and its value in [`MethodSettings`].
type Whole = (&'static str, &'static str, fn(&MethodSettings) -> u32);
const WHOLE: [Whole; 5] = [
    ("linear", "linear", |s| s.linear),
    ("binary", "binary", |s| s.binary),
    ("max_layers", "layers", |s| s.layers as u32),
    ("max_iterations", "max_iterations", |s| s.max_iterations),
    ("max_steps", "steps", |s| s.cone_steps),
];

/// The registry field of the cone methods' minimum step, the one on/off parameter the `params`
/// text shows (as `min_step=off`, when off).
const MIN_STEP: &str = "min_step";

/// One point of the sweep: a method with its settings, the series it is charted in, and the
/// sweep's own choices of the baked data it reads: the depth-map bake (`Some` exactly when the
/// method reads depth maps) and the cone map's generator (`Some` exactly when it reads a cone
/// map). The other baked data, one piece per scene, follows from the method's registry
/// `reads`.
#[derive(Clone, Debug)]
pub struct PointSpec {
    /// The series ([`series`]).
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
        Some((kind, self.cone_generator.unwrap_or_default()))
    }

    /// Whether the point's method has the registry parameter `field`.
    fn has(&self, field: &str) -> bool {
        self.method.info().params.iter().any(|p| p.field == field)
    }

    /// The value of the whole-number parameter `field` (a registry `Param::field`: `linear`,
    /// `binary`, `max_layers`, `max_iterations`, `max_steps`), `None` when the point's method
    /// has no such parameter.
    pub fn value(&self, field: &str) -> Option<u32> {
        let (_, _, get) = WHOLE.iter().find(|w| w.0 == field)?;
        self.has(field)
            .then(|| get(&MethodSettings::of(&self.method)))
    }

    /// The minimum step of the cone methods, `None` for a method without one.
    pub fn min_step(&self) -> Option<bool> {
        self.has(MIN_STEP)
            .then(|| MethodSettings::of(&self.method).min_step)
    }

    /// The point's settings as text (CSV `params`): its method's whole-number parameters in
    /// registry order (`linear=32 binary=6`, `layers=8`, `steps=16 binary=6`), `min_step=off`
    /// where the minimum step is off, the cone generator where it is not the default, and the
    /// bake. The other parameters (the depth-map start and march) are told by the series name.
    pub fn params(&self) -> String {
        let s = MethodSettings::of(&self.method);
        let mut parts: Vec<String> = Vec::new();
        for param in self.method.info().params {
            if let Some((_, label, get)) = WHOLE.iter().find(|w| w.0 == param.field) {
                parts.push(format!("{label}={}", get(&s)));
            } else if param.field == MIN_STEP && !s.min_step {
                parts.push("min_step=off".into());
            }
        }
        if let Some(g) = self
            .cone_generator
            .filter(|&g| g != ConeGenerator::default())
        {
            parts.push(format!("generator={}", g.name()));
        }
        if let Some(b) = self.bake {
            parts.push(b.label());
        }
        parts.join(" ")
    }
}

/// Every `(a, b)` of two lists.
fn cross(a: &[u32], b: &[u32]) -> Vec<(u32, u32)> {
    a.iter()
        .flat_map(|&x| b.iter().map(move |&y| (x, y)))
        .collect()
}

/// The linear and binary steps of the marching methods.
const LINEAR_BINARY: &[&str] = &["linear", "binary"];
/// The cone steps and binary halvings of the cone methods.
const STEPS_BINARY: &[&str] = &["max_steps", "binary"];

/// One block of the grid: points of one series, one per row of `values` (each row sets
/// `params` in turn, on the series' settings), on each bake of `bakes` in turn.
#[derive(Clone, Debug)]
pub struct Block {
    /// The series' name ([`series`]).
    pub series: &'static str,
    /// The whole-number parameters each row sets (registry `Param::field`s of the series'
    /// method).
    pub params: &'static [&'static str],
    /// One value per parameter, per point.
    pub values: Vec<Vec<u32>>,
    /// The depth-map bakes, each with every row (outer); empty: [`BakeSpec::DEFAULT`] for a
    /// method that reads depth maps, none for the others.
    pub bakes: Vec<BakeSpec>,
}

impl Block {
    /// The points setting the two `params` to each pair of `values`.
    fn pairs(series: &'static str, params: &'static [&'static str], values: &[(u32, u32)]) -> Self {
        debug_assert_eq!(params.len(), 2);
        Self {
            series,
            params,
            values: values.iter().map(|&(a, b)| vec![a, b]).collect(),
            bakes: Vec::new(),
        }
    }

    /// The points setting `param` to each of `values`.
    fn list(series: &'static str, param: &'static &'static str, values: &[u32]) -> Self {
        Self {
            series,
            params: std::slice::from_ref(param),
            values: values.iter().map(|&v| vec![v]).collect(),
            bakes: Vec::new(),
        }
    }

    /// These points on each of `bakes`.
    fn on(mut self, bakes: Vec<BakeSpec>) -> Self {
        self.bakes = bakes;
        self
    }
}

/// POM's layers.
const MAX_LAYERS: &str = "max_layers";
/// The iteration cap of the pyramid walks.
const MAX_ITERATIONS: &str = "max_iterations";

/// The settings swept: blocks of points, in the order of the CSV's rows. A series without a
/// block is swept over its method's registry ladder, after the blocks.
pub struct Grid {
    pub blocks: Vec<Block>,
}

/// The 192 KB bakes (192 directions of 32² maps at 8 bits).
fn paper_192k(dirs: &[(u32, u32)]) -> Vec<BakeSpec> {
    dirs.iter()
        .map(|&(azimuth, polar)| BakeSpec {
            azimuth,
            polar,
            ..BakeSpec::DEFAULT
        })
        .collect()
}

impl Grid {
    /// The full sweep: relief linear 4 to 128 × binary 0 to 8; POM 4 to 128 layers;
    /// depth maps 8² to 128² × directions 8×4 to 64×32 × 8 and 16 bits × linear 8 to 64;
    /// the conservative depth-map variant at linear 8 to 128 on the default bake; the paper's
    /// 192 KB settings; depthmap-exact and maxmip capped at 8 to 4096 iterations (the default,
    /// 4096, is never reached on these views: exact; the smaller caps show what a cap costs in
    /// accuracy); both cone methods at 4 to 64 cone steps × binary 0 to 8, Dummer's (no
    /// minimum step) at 8 to 128 steps and the original relaxed generator at 8 to 64 steps,
    /// binary 6.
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
        let caps = [8, 16, 32, 64, 128, 256, 512, 4096];
        let cone_steps = cross(&[4, 8, 16, 32, 64], &[0, 2, 4, 6, 8]);
        Self {
            blocks: vec![
                Block::pairs(
                    MethodId::Relief.name(),
                    LINEAR_BINARY,
                    &cross(&[4, 8, 16, 32, 64, 128], &[0, 2, 4, 6, 8]),
                ),
                Block::list(MethodId::Pom.name(), &MAX_LAYERS, &[4, 8, 16, 32, 64, 128]),
                Block::pairs(
                    MethodId::DepthMap.name(),
                    LINEAR_BINARY,
                    &cross(&[8, 16, 32, 64], &[3, 4, 6]),
                )
                .on(bakes),
                Block::pairs(
                    DEPTHMAP_SAFE,
                    LINEAR_BINARY,
                    &cross(&[8, 16, 32, 64, 128], &[6]),
                ),
                Block::pairs(MethodId::DepthMap.name(), LINEAR_BINARY, &[(32, 6)])
                    .on(paper_192k(&[(16, 12), (24, 8), (32, 6)])),
                // depthmap-exact reads the safe starts of the default bake and the pyramid.
                Block::list(MethodId::DepthMapExact.name(), &MAX_ITERATIONS, &caps),
                Block::list(MethodId::MaxMip.name(), &MAX_ITERATIONS, &caps),
                Block::pairs(MethodId::Cone.name(), STEPS_BINARY, &cone_steps),
                Block::pairs(
                    CONE_DUMMER,
                    STEPS_BINARY,
                    &cross(&[8, 16, 32, 64, 128], &[6]),
                ),
                Block::pairs(MethodId::RelaxedCone.name(), STEPS_BINARY, &cone_steps),
                Block::pairs(
                    RELAXED_CONE_ORIGINAL,
                    STEPS_BINARY,
                    &cross(&[8, 16, 32, 64], &[6]),
                ),
            ],
        }
    }

    /// `--quick`: every series, fewer settings.
    pub fn quick() -> Self {
        let bakes = [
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
        .collect();
        let caps = [16, 32, 64, 128, 4096];
        // Both cone methods: the full sweep's step counts but 4, at 6 halvings (the chapter's),
        // and 32 steps with 3; Dummer's and the original generator at two step counts. (16, 2)
        // was dropped after a first quick run: on no view within 1 % wrong surface, where
        // (16, 6) was on two (cone) and three (relaxed-cone).
        let cone_steps = [(8, 6), (16, 6), (32, 3), (32, 6), (64, 6)];
        Self {
            blocks: vec![
                // The binary counts where the cheapest accurate settings lie (measured on the
                // full sweep's ancestors: 3 to 6), every linear count up to 128 for the grazing
                // views.
                Block::pairs(
                    MethodId::Relief.name(),
                    LINEAR_BINARY,
                    &[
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
                ),
                Block::list(MethodId::Pom.name(), &MAX_LAYERS, &[8, 32, 128]),
                Block::pairs(
                    MethodId::DepthMap.name(),
                    LINEAR_BINARY,
                    &[(8, 6), (16, 3), (16, 6), (32, 3), (32, 4), (32, 6), (64, 6)],
                )
                .on(bakes),
                Block::pairs(
                    DEPTHMAP_SAFE,
                    LINEAR_BINARY,
                    &cross(&[16, 32, 64, 128], &[6]),
                ),
                Block::pairs(MethodId::DepthMap.name(), LINEAR_BINARY, &[(32, 6)])
                    .on(paper_192k(&[(16, 12)])),
                Block::list(MethodId::DepthMapExact.name(), &MAX_ITERATIONS, &caps),
                Block::list(MethodId::MaxMip.name(), &MAX_ITERATIONS, &caps),
                Block::pairs(MethodId::Cone.name(), STEPS_BINARY, &cone_steps),
                Block::pairs(CONE_DUMMER, STEPS_BINARY, &[(16, 6), (64, 6)]),
                Block::pairs(MethodId::RelaxedCone.name(), STEPS_BINARY, &cone_steps),
                Block::pairs(RELAXED_CONE_ORIGINAL, STEPS_BINARY, &[(16, 6), (32, 6)]),
            ],
        }
    }

    /// Every point, in a fixed order: the blocks' in turn, then, for each series without a
    /// block, its method's registry ladder from the series' settings. One point per distinct
    /// `(series, params)`.
    ///
    /// # Panics
    /// If a block names no series of [`series`], or sets a parameter that is not a
    /// whole-number one (the grid is this file's data; a test checks it).
    pub fn points(&self) -> Vec<PointSpec> {
        let all = series();
        let mut out = Vec::new();
        for block in &self.blocks {
            let series = all
                .iter()
                .find(|s| s.name == block.series)
                .unwrap_or_else(|| panic!("the grid's block '{}' is no series", block.series));
            let bakes: Vec<Option<BakeSpec>> = if block.bakes.is_empty() {
                vec![None]
            } else {
                block.bakes.iter().copied().map(Some).collect()
            };
            for bake in bakes {
                for row in &block.values {
                    let mut settings = series.settings();
                    for (field, &value) in block.params.iter().zip(row) {
                        settings
                            .set(field, value)
                            .unwrap_or_else(|e| panic!("the grid's block '{}': {e}", series.name));
                    }
                    out.push(series.point(series.id.with_settings(&settings), bake));
                }
            }
        }
        for series in &all {
            if !self.blocks.iter().any(|b| b.series == series.name) {
                for method in series.id.ladder(&series.settings()) {
                    out.push(series.point(method, None));
                }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every swept registry method is a series, in registry order, each variant right after
    /// its method, every name once.
    #[test]
    fn series_are_the_registry_and_the_variants() {
        let all = series();
        let methods: Vec<MethodId> = all
            .iter()
            .filter(|s| s.variant.is_none())
            .map(|s| s.id)
            .collect();
        let swept_ids: Vec<MethodId> = MethodId::ALL.into_iter().filter(|&m| swept(m)).collect();
        assert_eq!(methods, swept_ids);
        assert!(!swept_ids.is_empty() && swept_ids.len() < MethodId::ALL.len());
        assert_eq!(all.len(), swept_ids.len() + VARIANTS.len());
        let mut names = std::collections::HashSet::new();
        for (i, s) in all.iter().enumerate() {
            assert!(names.insert(s.name), "{} twice", s.name);
            if let Some(v) = s.variant {
                assert_eq!(v.base, s.id);
                assert!(swept(v.base), "{}: its method is not swept", v.name);
                assert_eq!(
                    all[..i]
                        .iter()
                        .rev()
                        .find(|p| p.variant.is_none())
                        .unwrap()
                        .id,
                    s.id
                );
                // A variant is a setting of its method, not the method again.
                let base = MethodSettings::default();
                let changed = s.id.with_settings(&s.settings()) != s.id.with_settings(&base)
                    || s.cone_generator() != ConeGenerator::default();
                assert!(changed, "{}: changes nothing", v.name);
                if s.cone_generator() != ConeGenerator::default() {
                    assert_eq!(
                        s.id.info().reads.cones,
                        Some(ConeKind::Relaxed),
                        "{}",
                        v.name
                    );
                }
            }
        }
    }

    /// Every block names a series, sets parameters its method has, and bakes depth maps only
    /// for a method that reads them.
    #[test]
    fn blocks_set_their_own_methods_parameters() {
        for grid in [Grid::full(), Grid::quick()] {
            let all = series();
            for block in &grid.blocks {
                let s = all.iter().find(|s| s.name == block.series).unwrap();
                let info = s.id.info();
                for field in block.params {
                    assert!(
                        info.params.iter().any(|p| p.field == *field),
                        "{}: {field}",
                        s.name
                    );
                    assert!(WHOLE.iter().any(|w| w.0 == *field), "{}: {field}", s.name);
                }
                assert!(block.values.iter().all(|r| r.len() == block.params.len()));
                assert!(
                    block.bakes.is_empty() || info.reads.depth_maps,
                    "{}",
                    s.name
                );
            }
        }
    }

    /// Every series has points in both grids, each reading what its method reads.
    #[test]
    fn every_series_has_points_reading_what_its_method_reads() {
        for grid in [Grid::full(), Grid::quick()] {
            let points = grid.points();
            for s in series() {
                assert!(
                    points.iter().any(|p| p.series == s.name),
                    "no {} point",
                    s.name
                );
            }
            for p in &points {
                let reads = p.method.info().reads;
                assert_eq!(p.bake.is_some(), reads.depth_maps, "{p:?}");
                assert_eq!(p.cone_generator.is_some(), reads.cones.is_some(), "{p:?}");
            }
        }
    }

    /// A series without a block is swept over its method's registry ladder (on the default
    /// bake where it reads depth maps), with its variant's settings.
    #[test]
    fn a_series_without_a_block_gets_its_ladder() {
        let points = Grid { blocks: Vec::new() }.points();
        for s in series() {
            let own: Vec<Method> = points
                .iter()
                .filter(|p| p.series == s.name)
                .map(|p| p.method)
                .collect();
            assert_eq!(own, s.id.ladder(&s.settings()), "{}", s.name);
        }
        let dm = points.iter().find(|p| p.method.needs_depth_maps()).unwrap();
        assert_eq!(dm.bake, Some(BakeSpec::DEFAULT));
    }

    /// The `params` text: the whole-number parameters in registry order, the minimum step
    /// when off, a generator other than the default, the bake.
    #[test]
    fn params_text() {
        let points = Grid::quick().points();
        let text = |series: &str| points.iter().find(|p| p.series == series).unwrap().params();
        assert_eq!(text("relief"), "linear=8 binary=6");
        assert_eq!(text("pom"), "layers=8");
        assert_eq!(
            text("depthmap"),
            "linear=8 binary=6 dirs=16x8 maps=16 bits=8"
        );
        assert_eq!(
            text(DEPTHMAP_SAFE),
            "linear=16 binary=6 dirs=32x16 maps=32 bits=8"
        );
        assert_eq!(text("maxmip"), "max_iterations=16");
        assert_eq!(text(CONE_DUMMER), "steps=16 binary=6 min_step=off");
        assert_eq!(
            text(RELAXED_CONE_ORIGINAL),
            "steps=16 binary=6 generator=original"
        );
    }
}
