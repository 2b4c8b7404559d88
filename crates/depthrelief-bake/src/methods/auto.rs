//! A method chosen for the surface: [`Method::auto`] measures every setting of every candidate
//! method's ladder on a sample of views of the height field and picks the cheapest one that
//! keeps the wrong-surface share within a budget in every view, and says why.
//!
//! ## The sample
//!
//! Per view angle of [`AutoMethodBudget::theta_deg`] and each of
//! [`AutoMethodBudget::azimuths`] azimuths (spread evenly, off the depth maps' bins), the plane
//! scene ([`SceneKind::Plane`], or the sphere, [`AutoMethodBudget::scene`]) at
//! [`AutoMethodBudget::frame_size`]² pixels, the density of a frame; of its pixels only every [`AutoMethodBudget::tile_stride`]-th tile of 8 × 4 pixels
//! (a 32-lane SIMD group, which holds two 8-lane ones) is traced, in a fixed pattern spread over
//! the frame. A traced tile is whole, so the fetches charged by SIMD groups
//! ([`RayRecord::group_fetches`]) are those a frame's groups pay, and the tiles spread over the
//! whole frame, so the wrong-surface share is the frame's, up to sampling.
//!
//! ## The rule
//!
//! A candidate meets the budget when its wrong-surface share (`docs/method.md` §5, against
//! [`exact::first_hit`]) is at most [`AutoMethodBudget::safety`] × [`AutoMethodBudget::max_wrong_share`]
//! in **every** view of the sample (the safety leaves room for the pixels the sample does not
//! see), or, where the views are seen at once as on a curved mesh
//! ([`AutoMethodBudget::views_at_once`]), on their mean weighted by a sphere's screen area per
//! view angle ([`area_weights`]). Among those, the choice is the one of least predicted cost ([`AutoCost`]): by default
//! the fetches charged by 8-lane groups, the device-independent proxy; with a cost fitted from
//! GPU timings ([`AutoCost::fitted`]), milliseconds. A method whose ladder has no setting within
//! budget is reported with its most accurate setting and not chosen.

use std::time::Instant;

use rayon::prelude::*;

use super::{Method, MethodData, MethodError, MethodId, MethodSettings};
use crate::exact;
use crate::height::HeightField;
use crate::metrics::pixel_error_from;
use crate::ray::ViewRay;
use crate::record::{RayRecord, SIMD_GROUP_32, SIMD_GROUP_8};
use crate::scene::{self, SceneKind, SceneParams, PLANE_TILES_ACROSS};

/// The side of a traced tile: 8 × 4 pixels, one 32-lane group ([`SIMD_GROUP_32`]).
const TILE: (u32, u32) = SIMD_GROUP_32;

/// The frame side whose pixel density the comparison's plane views have (512² pixels with
/// [`PLANE_TILES_ACROSS`] tiles across).
pub const AUTO_FRAME_SIZE: u32 = 512;

/// What [`Method::auto`] must meet, and where it looks.
#[derive(Clone, Debug, PartialEq)]
pub struct AutoMethodBudget {
    /// The largest wrong-surface share allowed in every view (default 0.01 = 1 %).
    pub max_wrong_share: f64,
    /// The share of the budget a candidate must meet on the sample (default 0.7): a frame has
    /// pixels the sample does not trace.
    pub safety: f64,
    /// The polar view angles (degrees from the normal) the surface is seen at; each is one
    /// view per azimuth. Default: 0°, 30°, 45°, 60°, 70°, 80°.
    pub theta_deg: Vec<f32>,
    /// Azimuths per view angle, evenly spread (default 2).
    pub azimuths: u32,
    /// The side of each sampled frame, pixels (default [`AUTO_FRAME_SIZE`]); the plane spans
    /// [`PLANE_TILES_ACROSS`] tiles across it.
    pub frame_size: u32,
    /// One tile of 8 × 4 pixels in this many is traced (default 16).
    pub tile_stride: u32,
    /// The methods searched, each over its registry ladder at its default other parameters
    /// (default: every method with a ladder the GPU draws itself).
    pub methods: Vec<MethodId>,
    /// The scene each view of the sample is a frame of (default [`SceneKind::Plane`], the
    /// stand-in for any surface seen at one view angle; [`SceneKind::Sphere`] for the sphere
    /// itself, whose frame at a latitude shows every incidence, so its views are frames of
    /// what is drawn, judged one by one). The ground is not a sample scene.
    pub scene: SceneKind,
    /// Whether the view angles are seen at once, as on a curved mesh, rather than one at a time,
    /// as on a plane (default false). At once, the budget and the cost are on the mean over the
    /// views, each weighted by the share of a sphere's screen area its angle stands for
    /// ([`area_weights`]); one at a time, the budget holds in every view and the cost is the
    /// plain mean.
    pub views_at_once: bool,
}

impl Default for AutoMethodBudget {
    fn default() -> Self {
        Self {
            max_wrong_share: 0.01,
            safety: 0.7,
            theta_deg: vec![0.0, 30.0, 45.0, 60.0, 70.0, 80.0],
            azimuths: 2,
            frame_size: AUTO_FRAME_SIZE,
            tile_stride: 16,
            methods: MethodId::gpu_methods()
                .into_iter()
                .filter(|m| m.info().ladder.is_some())
                .collect(),
            scene: SceneKind::Plane,
            views_at_once: false,
        }
    }
}

/// The share of a sphere's screen area each view angle of `theta_deg` stands for: the angles
/// sorted, each owning the band of incidences up to the midpoints with its neighbours (the first
/// from 0°, the last to 90°); a sphere seen from afar shows incidence θ on a share
/// `sin 2θ dθ` of its disc, so a band `[a, b]` weighs `sin² b − sin² a`. The weights sum to 1;
/// they are returned in the order of `theta_deg`.
#[must_use]
pub fn area_weights(theta_deg: &[f32]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..theta_deg.len()).collect();
    order.sort_by(|&a, &b| theta_deg[a].total_cmp(&theta_deg[b]));
    let sorted: Vec<f64> = order.iter().map(|&i| f64::from(theta_deg[i])).collect();
    let sin2 = |deg: f64| deg.to_radians().sin().powi(2);
    let mut weights = vec![0.0; theta_deg.len()];
    for (k, &i) in order.iter().enumerate() {
        let lo = if k == 0 {
            0.0
        } else {
            0.5 * (sorted[k - 1] + sorted[k])
        };
        let hi = if k + 1 == sorted.len() {
            90.0
        } else {
            0.5 * (sorted[k] + sorted[k + 1])
        };
        weights[i] = sin2(hi) - sin2(lo);
    }
    weights
}

impl AutoMethodBudget {
    /// The default budget with another wrong-surface share.
    #[must_use]
    pub fn with_max_wrong_share(mut self, share: f64) -> Self {
        self.max_wrong_share = share;
        self
    }

    /// The same budget at these view angles only.
    #[must_use]
    pub fn with_thetas(mut self, theta_deg: &[f32]) -> Self {
        self.theta_deg = theta_deg.to_vec();
        self
    }

    /// Checks the budget.
    ///
    /// # Errors
    /// [`MethodError::Auto`] naming the bad field.
    pub fn validate(&self) -> Result<(), MethodError> {
        let bad = |what: String| Err(MethodError::Auto(what));
        if !(self.max_wrong_share.is_finite() && (0.0..=1.0).contains(&self.max_wrong_share)) {
            return bad(format!(
                "wrong-surface budget {} (0 to 1)",
                self.max_wrong_share
            ));
        }
        if !(self.safety.is_finite() && self.safety > 0.0 && self.safety <= 1.0) {
            return bad(format!("safety {} (above 0, at most 1)", self.safety));
        }
        if self.theta_deg.is_empty()
            || self
                .theta_deg
                .iter()
                .any(|t| !(t.is_finite() && (0.0..=scene::PLANE_MAX_THETA_DEG).contains(t)))
        {
            return bad(format!(
                "view angles {:?} (at least one, each 0 to {}°)",
                self.theta_deg,
                scene::PLANE_MAX_THETA_DEG
            ));
        }
        if self.azimuths == 0 || self.tile_stride == 0 {
            return bad("azimuths and tile stride must be at least 1".into());
        }
        if self.frame_size < TILE.0 || self.frame_size > scene::MAX_SIDE {
            return bad(format!(
                "frame size {} ({} to {})",
                self.frame_size,
                TILE.0,
                scene::MAX_SIDE
            ));
        }
        if self.methods.is_empty() {
            return bad("no method to choose from".into());
        }
        if self.scene == SceneKind::Ground {
            return bad("the ground is no sample scene (its views are fixed)".into());
        }
        if let Some(m) = self.methods.iter().find(|m| m.info().ladder.is_none()) {
            return bad(format!("{} has no ladder to search", m.name()));
        }
        Ok(())
    }
}

/// The cost of one method's frame, predicted from its fetches charged by 8-lane groups:
/// `fixed + per_fetch × charged`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodCost {
    /// The method.
    pub id: MethodId,
    /// The cost of its frame at no fetch (with a fitted cost, ms).
    pub fixed: f64,
    /// The cost of one charged fetch (with a fitted cost, ms).
    pub per_fetch: f64,
}

/// How [`Method::auto`] weighs candidates: per method, a line in its charged fetches.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AutoCost {
    /// The fitted methods; a method not listed costs its charged fetches (fixed 0, 1 a fetch).
    pub methods: Vec<MethodCost>,
    /// What the unit is, for reports: `"charged fetches"` or where the fit came from.
    pub unit: String,
}

impl AutoCost {
    /// The device-independent cost: fetches charged by 8-lane groups, the same for every
    /// method.
    #[must_use]
    pub fn fetches() -> Self {
        Self {
            methods: Vec::new(),
            unit: "fetches charged by 8-lane groups".into(),
        }
    }

    /// A cost fitted from timings: per method, the least-squares line through its
    /// `(charged fetches, ms)` samples (a slope below 0, from noise, is taken as 0 and the
    /// fixed part as the mean; a single sample gives a line through it and the origin's
    /// slope). `unit` names the timings (the adapter).
    #[must_use]
    pub fn fitted(samples: &[(MethodId, f64, f64)], unit: impl Into<String>) -> Self {
        let mut methods = Vec::new();
        for id in MethodId::ALL {
            let pts: Vec<(f64, f64)> = samples
                .iter()
                .filter(|s| s.0 == id)
                .map(|s| (s.1, s.2))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let n = pts.len() as f64;
            let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
            let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
            let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let (fixed, per_fetch) = if sxx > 1e-9 {
                let b = (sxy / sxx).max(0.0);
                (my - b * mx, b)
            } else if mx > 0.0 {
                (0.0, my / mx)
            } else {
                (my, 0.0)
            };
            methods.push(MethodCost {
                id,
                fixed,
                per_fetch,
            });
        }
        Self {
            methods,
            unit: unit.into(),
        }
    }

    /// The predicted cost of `id` at `charged` fetches charged by 8-lane groups.
    #[must_use]
    pub fn predict(&self, id: MethodId, charged: f64) -> f64 {
        match self.methods.iter().find(|m| m.id == id) {
            Some(m) => m.fixed + m.per_fetch * charged,
            None => charged,
        }
    }
}

/// One setting, measured on the sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoMethodCandidate {
    /// The method and its setting.
    pub method: Method,
    /// Its largest wrong-surface share over the views of the sample.
    pub worst_wrong_share: f64,
    /// Its wrong-surface share, the mean over the views (weighted as
    /// [`AutoMethodBudget::views_at_once`] says).
    pub wrong_share: f64,
    /// Mean fetches per traced pixel (height and baked data), the same mean.
    pub mean_fetches: f64,
    /// Fetches charged by 8-lane groups, per traced pixel, the same mean.
    pub charged_8: f64,
    /// The same by 32-lane groups.
    pub charged_32: f64,
    /// Its predicted cost ([`AutoCost::predict`] of the mean over the views).
    pub cost: f64,
    /// Whether it meets the budget in every view.
    pub within_budget: bool,
}

/// What [`Method::auto`] chose, and the figures it chose by.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodChoice {
    /// The method and setting chosen.
    pub method: Method,
    /// Its figures.
    pub chosen: AutoMethodCandidate,
    /// Every setting measured, in budget order of methods, each method's ladder cheapest first.
    pub candidates: Vec<AutoMethodCandidate>,
    /// The budget it met.
    pub budget: AutoMethodBudget,
    /// The cost's unit.
    pub cost_unit: String,
    /// Views of the sample.
    pub views: usize,
    /// Pixels traced per candidate.
    pub rays: usize,
    /// Seconds the choice took (the exact hits and every candidate's traces).
    pub seconds: f64,
    /// One line: what was chosen and why.
    pub reason: String,
}

/// The sample: per view, its traced rays with their pixels and exact hits.
struct SampleView {
    rays: Vec<ViewRay>,
    pixels: Vec<usize>,
    exact: Vec<f64>,
}

/// The traced tiles of a `size`² frame: every `stride`-th tile in row-major order, shifted by
/// the tile row so the traced tiles form diagonals across the frame rather than columns.
fn sampled(pixel: usize, size: u32, stride: u32) -> bool {
    let (x, y) = (
        (pixel % size as usize) as u32,
        (pixel / size as usize) as u32,
    );
    let (tx, ty) = (x / TILE.0, y / TILE.1);
    let tiles_x = size.div_ceil(TILE.0);
    (ty * tiles_x + tx + ty * 5).is_multiple_of(stride)
}

fn sample_views(
    field: &HeightField,
    depth_scale: f32,
    budget: &AutoMethodBudget,
) -> Result<Vec<SampleView>, MethodError> {
    let mut views = Vec::new();
    for &theta in &budget.theta_deg {
        for k in 0..budget.azimuths {
            // Off the depth maps' azimuth bins and the axes.
            let azimuth = (k as f32 + 0.382) * 360.0 / budget.azimuths as f32;
            let params = SceneParams::new(budget.scene, budget.frame_size, budget.frame_size)
                .with_view(azimuth, theta)
                .with_depth_scale(depth_scale);
            let params = SceneParams {
                plane_tiles_across: PLANE_TILES_ACROSS * budget.frame_size as f32
                    / AUTO_FRAME_SIZE as f32,
                ..params
            };
            params
                .validate()
                .map_err(|e| MethodError::Auto(e.to_string()))?;
            let rays = scene::pixel_rays(&params).map_err(|e| MethodError::Auto(format!("{e}")))?;
            let (pixels, rays): (Vec<usize>, Vec<ViewRay>) = rays
                .into_iter()
                .enumerate()
                .filter(|(i, _)| sampled(*i, budget.frame_size, budget.tile_stride))
                .filter_map(|(i, p)| p.map(|p| (i, p.ray)))
                .unzip();
            let exact = rays
                .par_iter()
                .map(|r| exact::first_hit(field, r).d)
                .collect();
            views.push(SampleView {
                rays,
                pixels,
                exact,
            });
        }
    }
    Ok(views)
}

/// One setting on every view: (wrong share, mean fetches, charged 8, charged 32) per view.
fn measure(
    field: &HeightField,
    data: &MethodData,
    method: Method,
    views: &[SampleView],
    size: u32,
) -> Result<Vec<(f64, f64, f64, f64)>, MethodError> {
    let tracer = data.tracer(field, method)?;
    Ok(views
        .iter()
        .map(|v| {
            let per: Vec<(bool, super::Trace)> = v
                .rays
                .par_iter()
                .zip(&v.exact)
                .map(|(r, &e)| {
                    let t = tracer.trace(r);
                    (pixel_error_from(field, r, t.hit_d, e).wrong_surface(), t)
                })
                .collect();
            let mut record = RayRecord::new(size, size);
            for ((&i, r), (_, t)) in v.pixels.iter().zip(&v.rays).zip(&per) {
                record.set(i, r, t.hit_d, t.height_fetches, t.depthmap_fetches);
            }
            let n = per.len().max(1) as f64;
            let wrong = per.iter().filter(|p| p.0).count() as f64 / n;
            let fetches = per
                .iter()
                .map(|p| f64::from(p.1.height_fetches + p.1.depthmap_fetches))
                .sum::<f64>()
                / n;
            (
                wrong,
                fetches,
                record.group_fetches(SIMD_GROUP_8),
                record.group_fetches(SIMD_GROUP_32),
            )
        })
        .collect())
}

impl Method {
    /// The method and setting that keeps the wrong-surface share of `field` within `budget` at
    /// the least `cost` (see the [module docs](crate::methods::auto)), measuring every setting
    /// of every candidate's ladder on the sample. `data` must hold the baked data of every
    /// method of the budget (`MethodData::build_for(budget.methods, ..)`), at the depth scale
    /// it was built for.
    ///
    /// # Errors
    /// [`MethodError::Auto`] for a bad budget, or when no setting of any candidate
    /// meets it (naming the most accurate one); the errors of [`MethodData::tracer`] for data
    /// that lacks a piece a candidate reads.
    pub fn auto(
        field: &HeightField,
        data: &MethodData,
        budget: &AutoMethodBudget,
        cost: &AutoCost,
    ) -> Result<MethodChoice, MethodError> {
        budget.validate()?;
        let t0 = Instant::now();
        let views = sample_views(field, data.depth_scale, budget)?;
        let rays: usize = views.iter().map(|v| v.rays.len()).sum();
        if rays == 0 {
            return Err(MethodError::Auto("the sample traced no pixel".into()));
        }
        // Each view's weight in the means: its view angle's share of a sphere's area when the
        // angles are seen at once (split over its azimuths), else equal.
        let angle_weights = area_weights(&budget.theta_deg);
        let weights: Vec<f64> = (0..views.len())
            .map(|i| {
                if budget.views_at_once {
                    angle_weights[i / budget.azimuths as usize] / f64::from(budget.azimuths)
                } else {
                    1.0 / views.len() as f64
                }
            })
            .collect();
        let mut candidates = Vec::new();
        for &id in &budget.methods {
            for method in id.ladder(&MethodSettings::default()) {
                let per = measure(field, data, method, &views, budget.frame_size)?;
                let worst = per.iter().map(|p| p.0).fold(0.0, f64::max);
                let mean = |f: fn(&(f64, f64, f64, f64)) -> f64| {
                    per.iter().zip(&weights).map(|(p, w)| f(p) * w).sum::<f64>()
                };
                let wrong = mean(|p| p.0);
                candidates.push(AutoMethodCandidate {
                    method,
                    worst_wrong_share: worst,
                    wrong_share: wrong,
                    mean_fetches: mean(|p| p.1),
                    charged_8: mean(|p| p.2),
                    charged_32: mean(|p| p.3),
                    cost: 0.0,
                    within_budget: false,
                });
            }
        }
        select(
            candidates,
            budget.clone(),
            cost,
            (views.len(), rays),
            t0.elapsed().as_secs_f64(),
        )
    }
}

impl MethodChoice {
    /// The choice the same measurements give under another wrong-surface budget and cost
    /// (nothing is traced again: every candidate's figures are kept).
    ///
    /// # Errors
    /// As [`Method::auto`]: a bad budget, or no setting within it.
    pub fn rechoose(
        &self,
        max_wrong_share: f64,
        cost: &AutoCost,
    ) -> Result<MethodChoice, MethodError> {
        let budget = AutoMethodBudget {
            max_wrong_share,
            ..self.budget.clone()
        };
        budget.validate()?;
        select(
            self.candidates.clone(),
            budget,
            cost,
            (self.views, self.rays),
            self.seconds,
        )
    }
}

/// The choice among measured `candidates` under `budget` and `cost` (their cost and
/// `within_budget` set here); `sample` is (views, traced pixels).
fn select(
    mut candidates: Vec<AutoMethodCandidate>,
    budget: AutoMethodBudget,
    cost: &AutoCost,
    sample: (usize, usize),
    seconds: f64,
) -> Result<MethodChoice, MethodError> {
    let limit = budget.safety * budget.max_wrong_share;
    for c in &mut candidates {
        c.cost = cost.predict(c.method.id(), c.charged_8);
        let judged = if budget.views_at_once {
            c.wrong_share
        } else {
            c.worst_wrong_share
        };
        c.within_budget = judged <= limit;
    }
    let best = candidates
        .iter()
        .filter(|c| c.within_budget)
        .min_by(|a, b| {
            a.cost
                .total_cmp(&b.cost)
                .then(a.charged_8.total_cmp(&b.charged_8))
        })
        .copied();
    let Some(chosen) = best else {
        let closest = candidates
            .iter()
            .min_by(|a, b| a.worst_wrong_share.total_cmp(&b.worst_wrong_share));
        return Err(MethodError::Auto(format!(
            "no setting keeps the wrong surface within {:.3} % {}; the most accurate, {}, \
             reaches {:.3} % in its worst view",
            100.0 * limit,
            if budget.views_at_once {
                "over the views seen at once"
            } else {
                "in every view"
            },
            closest.map_or("none".into(), |c| format!(
                "{} {}",
                c.method.name(),
                c.method.setting_label()
            )),
            100.0 * closest.map_or(1.0, |c| c.worst_wrong_share)
        )));
    };
    let reason = format!(
        "{} {}: the least cost ({:.2}, {}) of the {} settings of {} methods that keep the \
         wrong surface within {:.3} % ({:.0} % of the {:.3} % budget) {} of {} views ({} traced \
         pixels each setting); {:.3} % over the views, {:.3} % in its worst, {:.2} fetches \
         charged by 8 lanes",
        chosen.method.name(),
        chosen.method.setting_label(),
        chosen.cost,
        cost.unit,
        candidates.iter().filter(|c| c.within_budget).count(),
        budget.methods.len(),
        100.0 * limit,
        100.0 * budget.safety,
        100.0 * budget.max_wrong_share,
        if budget.views_at_once {
            "over the area-weighted mean"
        } else {
            "in each"
        },
        sample.0,
        sample.1,
        100.0 * chosen.wrong_share,
        100.0 * chosen.worst_wrong_share,
        chosen.charged_8,
    );
    Ok(MethodChoice {
        method: chosen.method,
        chosen,
        candidates,
        budget,
        cost_unit: cost.unit.clone(),
        views: sample.0,
        rays: sample.1,
        seconds,
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::methods::DataSettings;

    /// The bumps at 128², the small budget and every candidate's data.
    fn fixture() -> (HeightField, AutoMethodBudget, MethodData) {
        let field = Builtin::Bumps.build(128);
        let budget = small_budget();
        let data = MethodData::build_for(
            budget.methods.iter().copied(),
            &field,
            &DataSettings::new(0.1),
        )
        .unwrap();
        (field, budget, data)
    }

    fn small_budget() -> AutoMethodBudget {
        AutoMethodBudget {
            theta_deg: vec![0.0, 60.0],
            frame_size: 128,
            tile_stride: 4,
            ..AutoMethodBudget::default()
        }
    }

    #[test]
    fn the_choice_meets_the_budget_and_no_setting_within_it_is_cheaper() {
        let (field, budget, data) = fixture();
        let choice = Method::auto(&field, &data, &budget, &AutoCost::fetches()).unwrap();
        assert!(choice.chosen.worst_wrong_share <= budget.safety * budget.max_wrong_share);
        for c in choice.candidates.iter().filter(|c| c.within_budget) {
            assert!(
                c.cost >= choice.chosen.cost,
                "{c:?} is cheaper than the choice"
            );
        }
        // Every ladder step of every method was measured.
        let steps: usize = budget
            .methods
            .iter()
            .map(|m| m.info().ladder.map_or(0, |l| l.steps.len()))
            .sum();
        assert_eq!(choice.candidates.len(), steps);
        // A tighter budget never chooses a setting with more wrong surface, and choosing again
        // from the kept figures is choosing afresh.
        let tight = Method::auto(
            &field,
            &data,
            &budget.clone().with_max_wrong_share(0.001),
            &AutoCost::fetches(),
        )
        .unwrap();
        assert!(tight.chosen.worst_wrong_share <= 0.7 * 0.001);
        assert!(tight.chosen.cost >= choice.chosen.cost);
        let again = choice.rechoose(0.001, &AutoCost::fetches()).unwrap();
        assert_eq!(again.method, tight.method);
        assert_eq!(again.candidates, tight.candidates);
    }

    #[test]
    fn a_fitted_cost_changes_the_choice_to_the_cheapest_in_its_unit() {
        let (field, budget, data) = fixture();
        let by_fetches = Method::auto(&field, &data, &budget, &AutoCost::fetches()).unwrap();
        // Make the method chosen by fetches ten times dearer per fetch: the choice moves.
        let id = by_fetches.method.id();
        let samples = [(id, 0.0, 0.0), (id, 1.0, 10.0)];
        let cost = AutoCost::fitted(&samples, "test");
        assert_eq!(cost.predict(id, 2.0), 20.0);
        let moved = Method::auto(&field, &data, &budget, &cost).unwrap();
        assert_ne!(moved.method.id(), id, "{}", moved.reason);
        assert!(moved.chosen.worst_wrong_share <= budget.safety * budget.max_wrong_share);
    }

    #[test]
    fn a_bad_budget_is_refused_by_name() {
        let field = Builtin::Bumps.build(64);
        let data = MethodData::default();
        let budget = AutoMethodBudget {
            max_wrong_share: -1.0,
            ..AutoMethodBudget::default()
        };
        let e = Method::auto(&field, &data, &budget, &AutoCost::fetches()).unwrap_err();
        assert!(e.to_string().contains("wrong-surface budget"), "{e}");
        let budget = AutoMethodBudget {
            theta_deg: vec![89.5],
            ..AutoMethodBudget::default()
        };
        let e = Method::auto(&field, &data, &budget, &AutoCost::fetches()).unwrap_err();
        assert!(e.to_string().contains("view angles"), "{e}");
    }

    #[test]
    fn the_area_weights_are_a_spheres_bands() {
        let w = area_weights(&[0.0, 30.0, 45.0, 60.0, 70.0, 80.0]);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // The band of 45° is [37.5°, 52.5°]: sin² 52.5° − sin² 37.5°.
        let s2 = |d: f64| d.to_radians().sin().powi(2);
        assert!((w[2] - (s2(52.5) - s2(37.5))).abs() < 1e-12);
        // The order of the angles does not matter.
        let back = area_weights(&[80.0, 70.0, 60.0, 45.0, 30.0, 0.0]);
        assert!(w
            .iter()
            .rev()
            .zip(&back)
            .all(|(a, b)| (a - b).abs() < 1e-12));
        assert_eq!(area_weights(&[60.0]), vec![1.0]);
    }

    #[test]
    fn views_seen_at_once_judge_the_mean_not_the_worst() {
        let (field, budget, data) = fixture();
        let each = Method::auto(&field, &data, &budget, &AutoCost::fetches()).unwrap();
        let at_once = AutoMethodBudget {
            views_at_once: true,
            ..budget.clone()
        };
        let mean = Method::auto(&field, &data, &at_once, &AutoCost::fetches()).unwrap();
        assert!(mean.chosen.wrong_share <= 0.7 * 0.01);
        // Every setting within budget in every view is within it on the mean, so the choice
        // costs no more than the one judged view by view.
        for c in each.candidates.iter().filter(|c| c.within_budget) {
            let same = mean
                .candidates
                .iter()
                .find(|m| m.method == c.method)
                .unwrap();
            assert!(same.within_budget, "{c:?}");
        }
    }

    #[test]
    fn the_sampled_tiles_are_whole_and_spread() {
        let size = 64u32;
        let picked: Vec<usize> = (0..(size * size) as usize)
            .filter(|&i| sampled(i, size, 4))
            .collect();
        assert_eq!(picked.len(), (size * size / 4) as usize);
        // Whole 8 x 4 tiles: a tile is picked for all its pixels or none.
        for &i in &picked {
            let (x, y) = (i as u32 % size, i as u32 / size);
            let corner = ((y / 4) * 4 * size + (x / 8) * 8) as usize;
            assert!(sampled(corner, size, 4));
        }
        // Every tile column is visited.
        for tx in 0..size / 8 {
            assert!(picked.iter().any(|&i| (i as u32 % size) / 8 == tx));
        }
    }
}
