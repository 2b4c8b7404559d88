//! Stability of the CPU reference methods where relief mapping is known to break: grazing views
//! on thin features, the sanity of every hit, and popping when the depth-map direction bin
//! changes under a moving camera. Every figure is measured and printed (`cargo test --release
//! --test stability -- --nocapture` shows the tables); only relations that the data supports
//! and properties that must hold by construction are asserted.
//!
//! Set-up shared by all tests: the built-in maps thin-walls (one texel wide), spikes, terraces
//! and pyramids at 256², depth scale 0.1, wrap addressing; relief and depthmap at 32 linear + 6
//! binary steps, POM with 16 layers; depth maps baked with the defaults (32 × 16 directions,
//! 32², 8 bits, oversampled at 512²). On the project's 2-core machine the four bakes take
//! 10.9 s alone (3.8, 3.3, 1.3, 2.6 s) against 4.9 s at oversample 256, and the whole file
//! about 28 s, so the default is kept.
//!
//! What the data says about the claim "the accelerated method is never worse than relief at
//! equal linear step": for the paper's method it does not hold at grazing angles.
//! Depthmap's wrong-surface share exceeds relief's by more than 0.5 pp in 11 of the 24 cases
//! (max +2.51 pp: pyramids, az 0°, θ 85°; mean over the cases +0.645 pp). Most of those extra
//! failures start in front of the true hit: the forward 1/32 step from the depth-map start,
//! which sits just in front of a surface, skips a thin front feature that relief's lattice from
//! depth 0 happened to sample; the rest start past the true hit (1.64 % of pixels on average:
//! eq. 1 is not conservative, and the nearest bin is chosen by a midpoint). The asserted
//! relation for the paper's method is the measured one ([`MEASURED_EXCESS_BOUND`],
//! [`MEASURED_MEAN_EXCESS_BOUND`]).
//!
//! Both causes have a fix, measured here as variants of the depth-map method (same 32 + 6
//! steps, same bake):
//!
//! | variant | mean excess over relief | worst | cases > +0.5 pp |
//! | --- | --- | --- | --- |
//! | `depthmap` (the paper) | +0.645 pp | +2.510 pp | 11 |
//! | `dm-grid` (grid-aligned march) | +0.13 pp | +2.10 pp | |
//! | `dm-bracket` (start: shallowest of the four bracketing directions) | +0.247 pp | +1.719 pp | 5 |
//! | `dm-safe` (both) | −0.006 pp | +0.083 pp | 0 |
//!
//! The bracket start lies past the exact hit on 0.141 % of pixels instead of 1.638 %, and with
//! the grid-aligned march a start in front of the hit finds exactly relief's hit. `dm-safe` is
//! asserted never worse than relief by more than 0.5 pp ([`RELIEF_TOLERANCE`]). In the popping
//! sweeps (test 3) it pops as often as relief itself (+0.02 pp of frame pairs in each sweep),
//! while the paper's variant pops measurably more in the polar sweeps (+0.18 and +0.42 pp).

use depthrelief::bake::baked::pyramid::CELL_SNAP;
use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::exact;
use depthrelief::bake::methods::depthmap::{bracket_start, depthmap_start};
use depthrelief::bake::methods::{
    ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams, Precomputed,
    ReliefParams, StartFilter, Tracer,
};
use depthrelief::bake::metrics::pixel_error;
use depthrelief::bake::scene::{self, SceneKind, SceneParams};
use depthrelief::bake::{Bake, BitDepth, DepthMapSet, Directions, HeightField, ViewRay};
use glam::DVec2;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::sync::OnceLock;
use std::time::Instant;

const DEPTH_SCALE: f32 = 0.1;
const FIELD_SIZE: u32 = 256;
const OVERSAMPLE: u32 = 512;
const FIELDS: [Builtin; 4] = [
    Builtin::ThinWalls,
    Builtin::Spikes,
    Builtin::Terraces,
    Builtin::Pyramids,
];
const AZIMUTHS: [f32; 2] = [0.0, 30.0];
const THETAS: [f32; 3] = [80.0, 85.0, 88.0];
const GRAZING_SIZE: (u32, u32) = (160, 120);
const METHOD_NAMES: [&str; N_METHODS] = [
    "relief",
    "depthmap",
    "pom",
    "exact",
    "dm-grid",
    "dm-bracket",
    "dm-safe",
    "dm-exact",
];
const N_METHODS: usize = 8;
const RELIEF: usize = 0;
const POM: usize = 2;
const EXACT: usize = 3;
/// `depthmap-exact` (safe start, then the exact min-pyramid walk): held to no back-surface hole
/// beyond `CELL_SNAP` and to no more pops than [`DM_EXACT_POP_BOUND_PP`].
const DM_EXACT: usize = 7;
/// The depth-map variants, in [`METHOD_NAMES`] order: the paper (`depthmap`), the grid-aligned
/// march, the bracket start, and both (`dm-safe`, the conservative variant).
const DM_VARIANTS: [usize; 4] = [1, 4, 5, 6];

/// The "never worse than relief" tolerance: a depth-map variant's wrong-surface share may exceed
/// relief's at equal steps by at most this much (0.5 pp). The conservative variant is held to it;
/// the paper's method is not (it breaks it at grazing views) and is held to the measured bounds
/// below instead.
const RELIEF_TOLERANCE: f64 = 0.005;
/// What the data supports instead (see `grazing_views_wrong_surface`): the largest measured
/// excess of depthmap's wrong-surface share over relief's is +2.510 pp (pyramids, az 0°, θ 85°,
/// oversample 512); this bound keeps a little room for libm differences between platforms.
const MEASURED_EXCESS_BOUND: f64 = 0.03;
/// The measured mean excess over the 24 grazing cases is +0.645 pp (oversample 512).
const MEASURED_MEAN_EXCESS_BOUND: f64 = 0.0075;

struct Fixture {
    builtin: Builtin,
    field: HeightField,
    maps: DepthMapSet,
    bake_s: f64,
    pyramid: MinPyramid,
    /// The safe starts of `depthmap-exact`: 32 x 16 cells, 32² blocks, 8 bits.
    starts: SafeStarts,
}

/// The four fields and their bakes, built once for all tests.
fn fixtures() -> &'static [Fixture] {
    static F: OnceLock<Vec<Fixture>> = OnceLock::new();
    F.get_or_init(|| {
        FIELDS
            .iter()
            .map(|&builtin| {
                let field = builtin.build(FIELD_SIZE);
                let t = Instant::now();
                let maps = Bake::new(DEPTH_SCALE)
                    .directions(32, 16)
                    .resolution(32)
                    .oversample(OVERSAMPLE)
                    .build(&field)
                    .unwrap();
                let bake_s = t.elapsed().as_secs_f64();
                let pyramid = MinPyramid::build(&field);
                let starts = SafeStarts::build(
                    &field,
                    DEPTH_SCALE,
                    Directions::new(32, 16),
                    32,
                    BitDepth::Eight,
                )
                .unwrap();
                Fixture {
                    builtin,
                    field,
                    maps,
                    bake_s,
                    pyramid,
                    starts,
                }
            })
            .collect()
    })
}

/// The methods in the order of [`METHOD_NAMES`].
fn methods() -> [Method; N_METHODS] {
    let dm = |grid_aligned, start_filter| {
        Method::DepthMap(DepthMapParams {
            linear: 32,
            binary: 6,
            grid_aligned,
            start_filter,
            ..DepthMapParams::default()
        })
    };
    [
        Method::Relief(ReliefParams {
            linear: 32,
            binary: 6,
        }),
        Method::DepthMap(DepthMapParams {
            linear: 32,
            binary: 6,
            ..DepthMapParams::default()
        }),
        Method::Pom(PomParams { max_layers: 16.0 }),
        Method::Exact,
        dm(true, StartFilter::Single),
        dm(false, StartFilter::Bracket),
        dm(true, StartFilter::Bracket),
        Method::DepthMapExact(DepthMapExactParams::default()),
    ]
}

/// The view rays of the plane scene (`None` where a pixel shows no relief).
fn plane_rays(size: (u32, u32), az: f32, theta: f32) -> Vec<Option<ViewRay>> {
    let params = SceneParams::new(SceneKind::Plane, size.0, size.1)
        .with_view(az, theta)
        .with_depth_scale(DEPTH_SCALE);
    scene::pixel_rays(&params)
        .unwrap()
        .into_iter()
        .map(|p| p.map(|p| p.ray))
        .collect()
}

fn trace_all(fx: &Fixture, method: Method, rays: &[Option<ViewRay>]) -> Vec<Option<f32>> {
    let data = Precomputed {
        maps: Some(&fx.maps),
        pyramid: Some(&fx.pyramid),
        starts: Some(&fx.starts),
        cones: None,
        mips: None,
    };
    let tracer = Tracer::with_precomputed(&fx.field, DEPTH_SCALE, method, data).unwrap();
    rays.par_iter()
        .map(|r| r.map(|r| tracer.trace(&r).hit_d))
        .collect()
}

/// The depth-map start `d_P` (eq. 1) that the depthmap method uses for `ray`.
fn depthmap_start_of(fx: &Fixture, ray: &ViewRay) -> f32 {
    let v = ray.tangent_dir(DEPTH_SCALE);
    let layer = fx.maps.directions.select(v);
    let s = fx.maps.directions.tangent_dir(layer);
    depthmap_start(fx.maps.fetch(layer, ray.entry), s, v)
}

/// One grazing case: a field, a view, its rays and every method's hits.
struct GrazingCase {
    fixture: &'static Fixture,
    az: f32,
    theta: f32,
    rays: Vec<Option<ViewRay>>,
    /// Per method (order of [`METHOD_NAMES`]), per pixel.
    hits: Vec<Vec<Option<f32>>>,
}

/// Every field × view of the grazing set, traced once with every method.
fn grazing_cases() -> &'static [GrazingCase] {
    static C: OnceLock<Vec<GrazingCase>> = OnceLock::new();
    C.get_or_init(|| {
        let mut cases = Vec::new();
        for fixture in fixtures() {
            for &az in &AZIMUTHS {
                for &theta in &THETAS {
                    let rays = plane_rays(GRAZING_SIZE, az, theta);
                    let hits = methods()
                        .into_iter()
                        .map(|m| trace_all(fixture, m, &rays))
                        .collect();
                    cases.push(GrazingCase {
                        fixture,
                        az,
                        theta,
                        rays,
                        hits,
                    });
                }
            }
        }
        cases
    })
}

/// Test 1: wrong-surface share against the exact intersector at θ = 80°, 85°, 88°.
#[test]
fn grazing_views_wrong_surface() {
    let t0 = Instant::now();
    let cases = grazing_cases();
    let mut table = String::new();
    let mut relief_fails = Vec::new();
    // Per depth-map variant (DM_VARIANTS): excess over relief, summed and worst, and the
    // cases where it exceeds RELIEF_TOLERANCE.
    let mut excess_sum = [0.0f64; DM_VARIANTS.len()];
    let mut excess_max = [f64::NEG_INFINITY; DM_VARIANTS.len()];
    let mut worse: Vec<Vec<String>> = vec![Vec::new(); DM_VARIANTS.len()];
    let mut past_share = [0.0f64; 2];
    writeln!(
        table,
        "\n== 1. grazing views: plane {}x{}, depth scale {DEPTH_SCALE}, maps {FIELD_SIZE}^2; \
         wrong-surface share (%) vs exact (relief and every depthmap variant 32+6, pom 16 \
         layers; bake 32x16 dirs, 32^2, oversample {OVERSAMPLE}) ==",
        GRAZING_SIZE.0, GRAZING_SIZE.1
    )
    .unwrap();
    write!(
        table,
        "{:<10} {:>3} {:>5} {:>6} | {:>7} {:>7}",
        "field", "az", "theta", "pixels", "relief", "pom"
    )
    .unwrap();
    for &k in &DM_VARIANTS {
        write!(table, " {:>10}", METHOD_NAMES[k]).unwrap();
    }
    writeln!(table, " | {:>9} {:>9}", "start>ex", "brk>ex").unwrap();
    writeln!(
        table,
        "(start>ex, brk>ex: share of pixels whose depth-map start, the paper's single bin and \
         the bracket minimum, lies past the exact hit)"
    )
    .unwrap();
    for case in cases {
        let fx = case.fixture;
        let pixels = case.rays.iter().flatten().count();
        assert!(pixels > 0);
        // Per pixel: wrong surface per method (exact's slot unused), then the two start checks.
        let flags: Vec<([bool; N_METHODS], [bool; 2])> = (0..case.rays.len())
            .into_par_iter()
            .filter_map(|p| {
                let ray = case.rays[p]?;
                let mut f = [false; N_METHODS];
                for (k, flag) in f.iter_mut().enumerate() {
                    if k != EXACT {
                        let hit = case.hits[k][p].expect("a relief pixel has a hit");
                        *flag = pixel_error(&fx.field, &ray, hit).wrong_surface();
                    }
                }
                let e = exact::first_hit(&fx.field, &ray);
                let v = ray.tangent_dir(DEPTH_SCALE);
                let starts = [
                    depthmap_start_of(fx, &ray),
                    bracket_start(&fx.maps, ray.entry, v),
                ];
                Some((f, starts.map(|d| f64::from(d) > e.d + 1e-6)))
            })
            .collect();
        let share = |k: usize| flags.iter().filter(|f| f.0[k]).count() as f64 / pixels as f64;
        let relief = share(RELIEF);
        let name = fx.builtin.name();
        let (az, theta) = (case.az, case.theta);
        write!(
            table,
            "{:<10} {:>3} {:>5} {:>6} | {:>7.3} {:>7.3}",
            name,
            az,
            theta,
            pixels,
            100.0 * relief,
            100.0 * share(POM)
        )
        .unwrap();
        for (i, &k) in DM_VARIANTS.iter().enumerate() {
            let dm = share(k);
            write!(table, " {:>10.3}", 100.0 * dm).unwrap();
            excess_sum[i] += dm - relief;
            excess_max[i] = excess_max[i].max(dm - relief);
            if dm > relief + RELIEF_TOLERANCE {
                worse[i].push(format!(
                    "{name} az {az} θ {theta}: {:.3} % vs relief {:.3} % (+{:.3} pp)",
                    100.0 * dm,
                    100.0 * relief,
                    100.0 * (dm - relief)
                ));
            }
        }
        let past = |j: usize| flags.iter().filter(|f| f.1[j]).count() as f64 / pixels as f64;
        past_share[0] += past(0) / cases.len() as f64;
        past_share[1] += past(1) / cases.len() as f64;
        writeln!(
            table,
            " | {:>9.3} {:>9.3}",
            100.0 * past(0),
            100.0 * past(1)
        )
        .unwrap();
        if relief > 0.01 {
            relief_fails.push(format!("{name} az {az} θ {theta}: {:.3} %", 100.0 * relief));
        }
    }
    let n = cases.len() as f64;
    for (i, &k) in DM_VARIANTS.iter().enumerate() {
        writeln!(
            table,
            "{:<10} - relief over {} cases: mean {:+.3} pp, max {:+.3} pp; worse than relief by \
             more than {:.1} pp in {} cases",
            METHOD_NAMES[k],
            cases.len(),
            100.0 * excess_sum[i] / n,
            100.0 * excess_max[i],
            100.0 * RELIEF_TOLERANCE,
            worse[i].len()
        )
        .unwrap();
        for w in &worse[i] {
            writeln!(table, "    {w}").unwrap();
        }
    }
    writeln!(
        table,
        "start past the exact hit, mean over the cases: single bin {:.3} %, bracket {:.3} %",
        100.0 * past_share[0],
        100.0 * past_share[1]
    )
    .unwrap();
    writeln!(
        table,
        "relief fails (wrong share > 1 %) in {} cases:",
        relief_fails.len()
    )
    .unwrap();
    for f in &relief_fails {
        writeln!(table, "  {f}").unwrap();
    }
    let bakes: Vec<String> = fixtures()
        .iter()
        .map(|f| format!("{} {:.2} s", f.builtin.name(), f.bake_s))
        .collect();
    writeln!(
        table,
        "bakes in this run (32x16 dirs, 32^2, oversample {OVERSAMPLE}): {}",
        bakes.join(", ")
    )
    .unwrap();
    writeln!(table, "test time {:.2} s", t0.elapsed().as_secs_f64()).unwrap();
    eprintln!("{table}");
    // The paper's variant: held to the measured relation, since "never worse than relief"
    // does not hold for it at grazing views.
    let paper = 0;
    assert!(
        excess_max[paper] <= MEASURED_EXCESS_BOUND,
        "paper depthmap worse than relief by {} pp",
        100.0 * excess_max[paper]
    );
    assert!(
        excess_sum[paper] / n <= MEASURED_MEAN_EXCESS_BOUND,
        "mean excess {}",
        excess_sum[paper] / n
    );
    // The conservative variant (bracket start, grid-aligned march): never worse than relief by
    // more than RELIEF_TOLERANCE in any case.
    let safe = DM_VARIANTS.len() - 1;
    assert!(
        worse[safe].is_empty(),
        "{} worse than relief: {:?}",
        METHOD_NAMES[DM_VARIANTS[safe]],
        worse[safe]
    );
}

/// Per method, what test 2 counts.
#[derive(Default, Clone, Copy)]
struct Sanity {
    pixels: usize,
    nan: usize,
    out_of_range: usize,
    uv_not_finite: usize,
    in_free_space: usize,
    worst_free: f32,
}

/// Test 2: no NaN hit, every `hit_d` in `[0, 1]`, a finite hit `uv`, and no back-surface hole.
///
/// A **back-surface hole** is a relief pixel whose reported hit is not on or in the relief:
/// `H(hit uv) > hit_d + 1e-4`, a point in free space (the pixel shades a point that is not a
/// surface, and whatever it takes from the relief there belongs to what lies behind). relief
/// and depthmap are checked in their own `f32` arithmetic (`H` sampled at `ray.uv_at(hit_d)`,
/// as they sample: both return the final solid bound of their search, so this holds by
/// construction), exact in its own `f64` at the exact hit's `(u, v)` (its `f32` figure is
/// printed too: rounding `d` and `uv` to `f32` on a one-texel wall moves `H` by up to a few
/// 1e-4). POM is checked and printed, not asserted: Bevy's interpolation between the last two
/// layers does not return a solid point, and the measured share of its hits in free space is
/// large (see the table).
#[test]
fn every_hit_is_sane() {
    let t0 = Instant::now();
    let cases = grazing_cases();
    let mut totals = [Sanity::default(); N_METHODS];
    let mut exact_f64_worst = f64::NEG_INFINITY;
    let mut exact_f32_worst = f32::NEG_INFINITY;
    let mut exact_f32_free = 0usize;
    let mut table = String::new();
    writeln!(
        table,
        "\n== 2. hit sanity over the {} grazing cases of test 1 (per method: NaN, hit_d outside \
         [0, 1], non-finite uv, hits in free space H(hit) > hit_d + 1e-4) ==",
        cases.len()
    )
    .unwrap();
    writeln!(
        table,
        "{:<10} {:>3} {:>5} {:<9} {:>6} {:>4} {:>5} {:>6} {:>6} {:>12}",
        "field", "az", "theta", "method", "pixels", "nan", "range", "uv-inf", "free", "max H-hit_d"
    )
    .unwrap();
    for case in cases {
        let fx = case.fixture;
        for (k, name) in METHOD_NAMES.iter().enumerate() {
            let mut s = Sanity::default();
            for (ray, hit) in case.rays.iter().zip(&case.hits[k]) {
                let (Some(ray), Some(hit_d)) = (ray, hit) else {
                    assert!(ray.is_none() && hit.is_none());
                    continue;
                };
                s.pixels += 1;
                if hit_d.is_nan() {
                    s.nan += 1;
                    continue;
                }
                if !(0.0..=1.0).contains(hit_d) {
                    s.out_of_range += 1;
                }
                let uv = ray.uv_at(*hit_d);
                if !uv.is_finite() {
                    s.uv_not_finite += 1;
                    continue;
                }
                let over = fx.field.sample(uv.x, uv.y) - hit_d;
                if k == EXACT {
                    exact_f32_worst = exact_f32_worst.max(over);
                    exact_f32_free += usize::from(over > 1e-4);
                    // The exact hit in its own precision.
                    let e = exact::first_hit(&fx.field, ray);
                    let over = fx.field.sample_f64(e.u, e.v) - e.d;
                    exact_f64_worst = exact_f64_worst.max(over);
                    s.in_free_space += usize::from(over > 1e-4);
                    s.worst_free = s.worst_free.max(over as f32);
                } else {
                    s.in_free_space += usize::from(over > 1e-4);
                    s.worst_free = s.worst_free.max(over);
                }
            }
            let show = s.nan + s.out_of_range + s.uv_not_finite + s.in_free_space > 0;
            if show {
                writeln!(
                    table,
                    "{:<10} {:>3} {:>5} {:<9} {:>6} {:>4} {:>5} {:>6} {:>6} {:>12.3e}",
                    fx.builtin.name(),
                    case.az,
                    case.theta,
                    name,
                    s.pixels,
                    s.nan,
                    s.out_of_range,
                    s.uv_not_finite,
                    s.in_free_space,
                    s.worst_free
                )
                .unwrap();
            }
            let t = &mut totals[k];
            t.pixels += s.pixels;
            t.nan += s.nan;
            t.out_of_range += s.out_of_range;
            t.uv_not_finite += s.uv_not_finite;
            t.in_free_space += s.in_free_space;
            t.worst_free = t.worst_free.max(s.worst_free);
        }
    }
    writeln!(table, "(rows only for cases with a finding; totals:)").unwrap();
    for (k, t) in totals.iter().enumerate() {
        writeln!(
            table,
            "{:<20} {:<9} {:>6} {:>4} {:>5} {:>6} {:>6} {:>12.3e}  ({:.3} % in free space)",
            "all",
            METHOD_NAMES[k],
            t.pixels,
            t.nan,
            t.out_of_range,
            t.uv_not_finite,
            t.in_free_space,
            t.worst_free,
            100.0 * t.in_free_space as f64 / t.pixels as f64
        )
        .unwrap();
    }
    writeln!(
        table,
        "exact: max H - d = {exact_f64_worst:.3e} in f64 (asserted); in f32 at ray.uv_at(hit_d as \
         f32): {exact_f32_free} pixels over 1e-4, max {exact_f32_worst:.3e} (rounding, not asserted)"
    )
    .unwrap();
    writeln!(table, "test time {:.2} s", t0.elapsed().as_secs_f64()).unwrap();
    eprintln!("{table}");

    for (k, t) in totals.iter().enumerate() {
        let name = METHOD_NAMES[k];
        assert!(t.pixels > 0);
        assert_eq!(t.nan, 0, "{name}: NaN hits");
        assert_eq!(t.out_of_range, 0, "{name}: hit_d outside [0, 1]");
        assert_eq!(t.uv_not_finite, 0, "{name}: non-finite hit uv");
        if k == DM_EXACT {
            // The pyramid walk counts a border within CELL_SNAP (1/256 texel) as crossed and
            // solves the cell's patch that far past its edge: at a wall one texel wide (depth
            // gradient up to 1 per texel) the hit is up to 1/256 above the neighbouring patch.
            // Measured: 0.92 % of pixels over 1e-4, at most 3.86e-3. Not a hole (those are
            // H - d of order 0.1 to 1).
            assert!(
                t.worst_free <= CELL_SNAP + 1e-4,
                "{name}: a hit {} in free space",
                t.worst_free
            );
        } else if name != "pom" {
            assert_eq!(t.in_free_space, 0, "{name}: back-surface holes");
        }
    }
    assert!(exact_f64_worst <= 1e-9, "{exact_f64_worst}");
}

/// One camera sweep of test 3.
struct Sweep {
    label: &'static str,
    /// `(azimuth, theta)` of frame `f`.
    view: fn(usize) -> (f32, f32),
    frames: usize,
}

const POP_SIZE: (u32, u32) = (64, 48);

/// One frame of a sweep: per pixel its depth-map layer, and per method (order of
/// [`METHOD_NAMES`]) per pixel the hit's `(u, v)` in texels.
type Frame = (Vec<Option<u32>>, Vec<Vec<Option<DVec2>>>);
/// A pop is a per-pixel jump this many texels beyond the exact hit's own jump.
const POP_TEXELS: f64 = 1.0;
/// How many more pops (percentage points of all frame pairs) the conservative depth-map
/// variant may have than relief in one sweep.
const POP_EXCESS_BOUND_PP: f64 = 0.1;

/// Pops (% of all pairs) `depthmap-exact` may have in one sweep: an exact method's hit moves as
/// the exact hit does; what is left is `f32` rounding at grazing tangencies.
const DM_EXACT_POP_BOUND_PP: f64 = 0.01;

fn sweeps() -> [Sweep; 3] {
    // 0.25° steps, 17 frames, ±2° around a bin boundary; the frame in the middle sits on it.
    [
        Sweep {
            label: "azimuth 26.125..30.125 @ θ 70 (bins 2|3 at 28.125)",
            view: |f| (26.125 + 0.25 * f as f32, 70.0),
            frames: 17,
        },
        Sweep {
            label: "θ 65.5..69.5 @ az 10 (polar bins 11|12 at 67.5)",
            view: |f| (10.0, 65.5 + 0.25 * f as f32),
            frames: 17,
        },
        Sweep {
            label: "θ 82.375..86.375 @ az 10 (polar bins 14|15 at 84.375)",
            view: |f| (10.0, 82.375 + 0.25 * f as f32),
            frames: 17,
        },
    ]
}

/// Per method of one sweep: the largest excess jump and the number of pops, split by whether
/// the pixel's depth-map layer changed between the two frames.
#[derive(Default, Clone, Copy)]
struct PopStats {
    max_switch: f64,
    max_other: f64,
    pops_switch: usize,
    pops_other: usize,
    all_finite: bool,
}

/// Test 3: popping. The plane camera sweeps across a depth-map bin boundary in 0.25° steps; per
/// pixel and pair of consecutive frames, a method's **excess jump** is `max(0, |Δhit| −
/// |Δexact|)` in texels of `(u, v)`: how much further its hit moves than the true hit does.
/// Pairs are split by whether that pixel's depth-map layer changed between the two frames
/// ("switch" pairs, where depthmap could pop) or not. Measured and printed; asserted only that
/// every figure is finite and that each sweep does cross a boundary.
#[test]
fn popping_across_bin_boundaries() {
    let t0 = Instant::now();
    let mut table = String::new();
    writeln!(
        table,
        "\n== 3. popping: plane {}x{}, 0.25° steps; excess jump = max(0, |Δhit| - |Δexact|) in \
         texels between consecutive frames; 'switch' = pixel pairs whose depth-map layer \
         changed; pops = pairs with excess > {POP_TEXELS} texel ==",
        POP_SIZE.0, POP_SIZE.1
    )
    .unwrap();
    let n = f64::from(FIELD_SIZE);
    let mut summary = Vec::new();
    for sweep in sweeps() {
        writeln!(table, "-- sweep {}", sweep.label).unwrap();
        writeln!(
            table,
            "{:<10} {:>7} {:>7} | {:<10} {:>10} {:>10} {:>11} {:>11}",
            "field", "pairs", "switch", "method", "max sw", "max other", "pops sw %", "pops oth %"
        )
        .unwrap();
        // Pooled over the fields, per method: pops on switch pairs and on other pairs, and the
        // largest excess jump.
        let mut pooled = [[0usize; 2]; N_METHODS];
        let mut pooled_max = [0.0f64; N_METHODS];
        let (mut pooled_pairs, mut pooled_switches) = (0usize, 0usize);
        for fx in fixtures() {
            // Per frame: rays, layers, and per method the hit (u, v) in texels.
            let frames: Vec<Frame> = (0..sweep.frames)
                .map(|f| {
                    let (az, theta) = (sweep.view)(f);
                    let rays = plane_rays(POP_SIZE, az, theta);
                    let layers = rays
                        .iter()
                        .map(|r| r.map(|r| fx.maps.directions.select(r.tangent_dir(DEPTH_SCALE))))
                        .collect();
                    let hits = methods()
                        .into_iter()
                        .map(|m| {
                            if m == Method::Exact {
                                rays.par_iter()
                                    .map(|r| {
                                        r.map(|r| {
                                            let e = exact::first_hit(&fx.field, &r);
                                            DVec2::new(e.u, e.v) * n
                                        })
                                    })
                                    .collect()
                            } else {
                                let hits = trace_all(fx, m, &rays);
                                rays.iter()
                                    .zip(hits)
                                    .map(|(r, h)| Some(r.as_ref()?.uv_at_f64(f64::from(h?)) * n))
                                    .collect()
                            }
                        })
                        .collect();
                    (layers, hits)
                })
                .collect();
            let mut stats = [PopStats {
                all_finite: true,
                ..PopStats::default()
            }; N_METHODS];
            let (mut pairs, mut switches) = (0usize, 0usize);
            for w in frames.windows(2) {
                let ((l0, h0), (l1, h1)) = (&w[0], &w[1]);
                for p in 0..l0.len() {
                    let (Some(a), Some(b)) = (l0[p], l1[p]) else {
                        continue;
                    };
                    let switch = a != b;
                    pairs += 1;
                    switches += usize::from(switch);
                    let exact_jump = (h1[EXACT][p].unwrap() - h0[EXACT][p].unwrap()).length();
                    for (k, s) in stats.iter_mut().enumerate() {
                        let jump = (h1[k][p].unwrap() - h0[k][p].unwrap()).length();
                        let excess = (jump - exact_jump).max(0.0);
                        s.all_finite &= excess.is_finite() && jump.is_finite();
                        let pop = usize::from(excess > POP_TEXELS);
                        if switch {
                            s.max_switch = s.max_switch.max(excess);
                            s.pops_switch += pop;
                        } else {
                            s.max_other = s.max_other.max(excess);
                            s.pops_other += pop;
                        }
                    }
                }
            }
            for (k, s) in stats.iter().enumerate().filter(|&(k, _)| k != EXACT) {
                writeln!(
                    table,
                    "{:<10} {:>7} {:>7} | {:<10} {:>10.2} {:>10.2} {:>11.3} {:>11.3}",
                    if k == 0 { fx.builtin.name() } else { "" },
                    if k == 0 {
                        pairs.to_string()
                    } else {
                        String::new()
                    },
                    if k == 0 {
                        switches.to_string()
                    } else {
                        String::new()
                    },
                    METHOD_NAMES[k],
                    s.max_switch,
                    s.max_other,
                    100.0 * s.pops_switch as f64 / switches.max(1) as f64,
                    100.0 * s.pops_other as f64 / (pairs - switches).max(1) as f64
                )
                .unwrap();
                pooled[k][0] += s.pops_switch;
                pooled[k][1] += s.pops_other;
                pooled_max[k] = pooled_max[k].max(s.max_switch.max(s.max_other));
            }
            let rel = stats[RELIEF];
            pooled_pairs += pairs;
            pooled_switches += switches;
            assert!(
                pairs > 0 && switches > 0,
                "{}: no layer switch",
                sweep.label
            );
            for (k, s) in stats.iter().enumerate() {
                assert!(
                    s.all_finite,
                    "{} {}: non-finite jump",
                    sweep.label, METHOD_NAMES[k]
                );
            }
            assert!(rel.max_switch.is_finite() && rel.max_other.is_finite());
        }
        let pct = |x: usize, of: usize| 100.0 * x as f64 / of.max(1) as f64;
        let others = pooled_pairs - pooled_switches;
        writeln!(
            table,
            "pooled over the fields ({pooled_pairs} pairs, {pooled_switches} switch pairs): \
             method, pops on switch pairs %, on other pairs %, on all pairs %, largest excess \
             jump (texels)"
        )
        .unwrap();
        for k in (0..N_METHODS).filter(|&k| k != EXACT) {
            writeln!(
                table,
                "  {:<10} {:>8.3} {:>8.3} {:>8.3} {:>8.2}",
                METHOD_NAMES[k],
                pct(pooled[k][0], pooled_switches),
                pct(pooled[k][1], others),
                pct(pooled[k][0] + pooled[k][1], pooled_pairs),
                pooled_max[k]
            )
            .unwrap();
        }
        summary.push((sweep.label, pooled, pooled_pairs));
    }
    // The conservative variant pops no more than relief itself (measured: +0.024, +0.019 and
    // +0.021 pp of all pairs in the three sweeps); the paper's single bin does, measurably, in
    // at least one sweep (measured +0.18 pp and +0.42 pp in the polar sweeps), which shows the
    // bound tells the two apart.
    let all = |pooled: &[[usize; 2]; N_METHODS], k: usize, pairs: usize| {
        100.0 * (pooled[k][0] + pooled[k][1]) as f64 / pairs.max(1) as f64
    };
    let safe = DM_VARIANTS[DM_VARIANTS.len() - 1];
    let mut paper_pops_more = false;
    for (label, pooled, pairs) in &summary {
        let relief = all(pooled, RELIEF, *pairs);
        let excess = all(pooled, safe, *pairs) - relief;
        assert!(
            excess <= POP_EXCESS_BOUND_PP,
            "{label}: {} pops {excess:+.3} pp more than relief",
            METHOD_NAMES[safe]
        );
        paper_pops_more |= all(pooled, DM_VARIANTS[0], *pairs) - relief > POP_EXCESS_BOUND_PP;
    }
    assert!(
        paper_pops_more,
        "the paper's variant no longer pops more than relief in any sweep"
    );
    // depthmap-exact is exact: it pops as the exact hit moves, whatever cell the view is in.
    for (label, pooled, pairs) in &summary {
        let pops = all(pooled, DM_EXACT, *pairs);
        assert!(
            pops <= DM_EXACT_POP_BOUND_PP,
            "{label}: depthmap-exact pops on {pops:.3} % of pairs"
        );
    }
    writeln!(table, "test time {:.2} s", t0.elapsed().as_secs_f64()).unwrap();
    eprintln!("{table}");
}

/// Test 4: the peer methods (maximum mipmaps, cone stepping) and `depthmap-exact` on the same
/// grazing cases, asserting what each guarantees by construction and printing the rest beside
/// relief's and the paper's:
/// - `maxmip` and `depthmap-exact` are exact: wrong-surface share <= 0.1 % against
///   the exact intersector in every case, no ray reaching the iteration cap (measured: at most
///   0.010 %, spikes 88° az 30°, for both; `depthmap-exact` spends fewer fetches than `maxmip` in
///   all 24 cases, 12.5 to 99.7 against 17.2 to 120.5);
/// - conservative cone stepping without the minimum step (Dummer's) never places a hit past the
///   true first hit (beyond `f32` rounding, [`PAST_TOLERANCE`]);
/// - with Bán et al.'s minimum step, and relaxed cones, a hit can land past the true first one
///   (the step may cross a thin feature); how often is measured and printed, not asserted.
#[test]
fn peer_methods_keep_their_guarantees() {
    let names = [
        "relief", "depthmap", "dm-exact", "maxmip", "cone", "cone-dum", "relaxed",
    ];
    let cone = |min_step| ConeParams {
        max_steps: 15,
        binary: 6,
        min_step,
    };
    let peers = [
        Method::Relief(ReliefParams {
            linear: 32,
            binary: 6,
        }),
        Method::DepthMap(DepthMapParams::default()),
        Method::DepthMapExact(DepthMapExactParams::default()),
        Method::MaxMip(MaxMipParams::default()),
        Method::Cone(cone(true)),
        Method::Cone(cone(false)),
        Method::RelaxedCone(cone(true)),
    ];
    let mut table = String::new();
    writeln!(
        table,
        "\n== 4. peers on the grazing cases (plane {}x{}, maps {FIELD_SIZE}^2; relief and \
         depthmap 32+6, cones 15+6 (cone-dum: without the minimum step), relaxed: exact \
         generator): wrong-surface share (%) vs exact / share of hits past the exact hit (%) / \
         mean fetches (every texture instruction) ==",
        GRAZING_SIZE.0, GRAZING_SIZE.1
    )
    .unwrap();
    write!(table, "{:<10} {:>3} {:>5} |", "field", "az", "theta").unwrap();
    for n in names {
        write!(table, " {n:>20}").unwrap();
    }
    writeln!(table).unwrap();
    let mut failures = Vec::new();
    let mut worst_past = [0.0f64; 7];
    for fx in fixtures() {
        let pyramid = &fx.pyramid;
        let conservative = ConeMap::build(&fx.field, ConeKind::Conservative, ConeGenerator::Exact);
        let relaxed = ConeMap::build(&fx.field, ConeKind::Relaxed, ConeGenerator::Exact);
        let tracers: Vec<Tracer<'_>> = peers
            .iter()
            .map(|&m| {
                let cones = match m.cone_kind() {
                    Some(ConeKind::Conservative) => Some(&conservative),
                    Some(ConeKind::Relaxed) => Some(&relaxed),
                    None => None,
                };
                let data = Precomputed {
                    maps: Some(&fx.maps),
                    pyramid: Some(pyramid),
                    starts: Some(&fx.starts),
                    cones,
                    mips: None,
                };
                Tracer::with_precomputed(&fx.field, DEPTH_SCALE, m, data).unwrap()
            })
            .collect();
        for &az in &AZIMUTHS {
            for &theta in &THETAS {
                let rays = plane_rays(GRAZING_SIZE, az, theta);
                let name = fx.builtin.name();
                write!(table, "{name:<10} {az:>3} {theta:>5} |").unwrap();
                for (k, tracer) in tracers.iter().enumerate() {
                    let per: Vec<(bool, bool, u32)> = rays
                        .par_iter()
                        .flatten()
                        .map(|ray| {
                            let t = tracer.trace(ray);
                            let exact = exact::first_hit(&fx.field, ray).d;
                            (
                                pixel_error(&fx.field, ray, t.hit_d).wrong_surface(),
                                f64::from(t.hit_d) > exact + PAST_TOLERANCE,
                                t.height_fetches + t.depthmap_fetches,
                            )
                        })
                        .collect();
                    let n = per.len() as f64;
                    let wrong = per.iter().filter(|p| p.0).count() as f64 / n;
                    let past = per.iter().filter(|p| p.1).count() as f64 / n;
                    let mean = per.iter().map(|p| f64::from(p.2)).sum::<f64>() / n;
                    let most = per.iter().map(|p| p.2).max().unwrap_or(0);
                    worst_past[k] = worst_past[k].max(past);
                    write!(
                        table,
                        " {:>7.3}/{:>6.3}/{mean:>5.1}",
                        100.0 * wrong,
                        100.0 * past
                    )
                    .unwrap();
                    let case = format!("{name} az {az} θ {theta}: {}", names[k]);
                    match peers[k] {
                        Method::MaxMip(MaxMipParams { max_iterations })
                        | Method::DepthMapExact(DepthMapExactParams { max_iterations })
                            if wrong > 0.001 || most >= max_iterations =>
                        {
                            failures.push(format!(
                                "{case} wrong {:.3} %, most fetches {most}",
                                100.0 * wrong
                            ));
                        }
                        Method::Cone(p) if !p.min_step && past > 0.0 => {
                            failures.push(format!(
                                "{case} past the exact hit on {:.3} %",
                                100.0 * past
                            ));
                        }
                        _ => {}
                    }
                }
                writeln!(table).unwrap();
            }
        }
    }
    write!(table, "worst share past the exact hit (%):").unwrap();
    for (k, n) in names.iter().enumerate() {
        write!(table, " {n} {:.3}", 100.0 * worst_past[k]).unwrap();
    }
    writeln!(table).unwrap();
    eprintln!("{table}");
    assert!(failures.is_empty(), "{failures:#?}");
}

/// How far past the exact hit (in depth) a hit may lie and still count as not past it: `f32`
/// rounding of a cone step that ends on the surface, and a binary search's solid bound (at most
/// 1/32/2^6 behind the crossing for relief; a cone bracket is shorter).
const PAST_TOLERANCE: f64 = 1e-3;
