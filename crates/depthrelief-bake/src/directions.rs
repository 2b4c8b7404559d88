//! The sampling directions of the bake: points on the hemisphere over the height field, split
//! evenly in azimuth `φ` and polar angle `θ` (paper 3.1, Fig. 3).
//!
//! ## Layout (one truth for CPU and WGSL)
//!
//! - Polar bin `j` in `0..polar` has `θ_j = j · Δθ`, `Δθ = 90° / polar`: bin 0 is the zenith
//!   (straight down), the last bin is `90° − Δθ` (the horizon itself is not sampled).
//! - Azimuth bin `k` in `0..azimuth` has `φ_k = k · Δφ`, `Δφ = 360° / azimuth`, measured from the
//!   `+u` axis toward `+v`.
//! - The direction of bin `(j, k)` in tangent space points *into* the relief:
//!   `s = (sin θ_j cos φ_k, sin θ_j sin φ_k, −cos θ_j)`.
//! - **Layer index** `= j · azimuth + k`: all azimuths of the zenith ring first, then ring by ring
//!   toward the horizon. (The `j = 0` layers all sample the same direction; they are kept so the
//!   layout stays a plain grid, and the bake computes them once.)
//!
//! ## Selection at render time (paper 3.2)
//!
//! The view vector `V` is turned into `(θ, φ)`. The polar bin is `floor(θ / Δθ)` — the sampled
//! ring at or *above* `V` (nearer the zenith), which the paper prefers so that the start point
//! stays in front of the front-most feature — and the azimuth bin is the nearest one,
//! `round(φ / Δφ) mod azimuth`. [`PolarChoice::Nearest`] (round in `θ` too) is kept for
//! comparison.

use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, TAU};

/// How the polar bin is chosen from the view direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PolarChoice {
    /// `floor(θ / Δθ)`: the ring at or nearer the zenith than `V` (the paper's choice).
    #[default]
    ZenithSide,
    /// `round(θ / Δθ)`: the nearest ring, either side.
    Nearest,
}

/// The grid of sampling directions: `azimuth × polar` bins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Directions {
    /// Number of azimuth bins (`φ`), at least 1.
    pub azimuth: u32,
    /// Number of polar bins (`θ`), at least 1.
    pub polar: u32,
}

impl Default for Directions {
    /// The paper's 32 × 16.
    fn default() -> Self {
        Self {
            azimuth: 32,
            polar: 16,
        }
    }
}

impl Directions {
    /// A grid of `azimuth × polar` directions.
    ///
    /// # Panics
    /// If either count is zero.
    #[must_use]
    pub fn new(azimuth: u32, polar: u32) -> Self {
        Self::try_new(azimuth, polar).expect("direction counts must be at least 1")
    }

    /// As [`Directions::new`], `None` if either count is zero or the total exceeds 65536.
    #[must_use]
    pub fn try_new(azimuth: u32, polar: u32) -> Option<Self> {
        (azimuth >= 1 && polar >= 1 && u64::from(azimuth) * u64::from(polar) <= 65536)
            .then_some(Self { azimuth, polar })
    }

    /// Number of directions (= layers of a depth-map set).
    #[must_use]
    pub fn count(&self) -> u32 {
        self.azimuth * self.polar
    }

    /// Polar angle step `Δθ` in radians.
    #[must_use]
    pub fn polar_step(&self) -> f32 {
        FRAC_PI_2 / self.polar as f32
    }

    /// Azimuth step `Δφ` in radians.
    #[must_use]
    pub fn azimuth_step(&self) -> f32 {
        TAU / self.azimuth as f32
    }

    /// Layer index of bin `(j, k)`: `j · azimuth + k`.
    #[must_use]
    pub fn layer(&self, polar_bin: u32, azimuth_bin: u32) -> u32 {
        polar_bin * self.azimuth + azimuth_bin
    }

    /// `(polar_bin, azimuth_bin)` of a layer.
    #[must_use]
    pub fn bins(&self, layer: u32) -> (u32, u32) {
        (layer / self.azimuth, layer % self.azimuth)
    }

    /// `(θ, φ)` of a layer, in radians (computed in `f64` and rounded, so the bake and the
    /// renderer use the very same angles).
    #[must_use]
    pub fn angles(&self, layer: u32) -> (f64, f64) {
        let (j, k) = self.bins(layer);
        (
            f64::from(j) * std::f64::consts::FRAC_PI_2 / f64::from(self.polar),
            f64::from(k) * std::f64::consts::TAU / f64::from(self.azimuth),
        )
    }

    /// The unit tangent-space direction of a layer, pointing into the relief (`z <= 0`).
    #[must_use]
    pub fn tangent_dir(&self, layer: u32) -> Vec3 {
        let (t, p) = self.angles(layer);
        Vec3::new(
            (t.sin() * p.cos()) as f32,
            (t.sin() * p.sin()) as f32,
            -(t.cos() as f32),
        )
    }

    /// The layer whose direction serves the tangent-space view direction `v` (`v.z < 0`, any
    /// length), with the paper's zenith-side polar choice. Mirrors `select_direction` in the WGSL.
    #[must_use]
    pub fn select(&self, v: Vec3) -> u32 {
        self.select_with(v, PolarChoice::ZenithSide)
    }

    /// As [`Directions::select`] with an explicit polar choice.
    #[must_use]
    pub fn select_with(&self, v: Vec3, choice: PolarChoice) -> u32 {
        let horizontal = (v.x * v.x + v.y * v.y).sqrt();
        let theta = horizontal.atan2(-v.z);
        let t = theta / self.polar_step();
        let j = match choice {
            PolarChoice::ZenithSide => t.floor(),
            PolarChoice::Nearest => t.round(),
        };
        let j = (j.max(0.0) as u32).min(self.polar - 1);
        let mut phi = v.y.atan2(v.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let k = ((phi / self.azimuth_step()).round() as u32) % self.azimuth;
        self.layer(j, k)
    }
}

impl Directions {
    /// The four layers whose directions bracket the tangent-space view direction `v`: polar
    /// rings `floor(θ / Δθ)` and the next one (clamped to the last ring), azimuth bins
    /// `floor(φ / Δφ)` and the next one (wrapping), in the order `(j0, k0), (j0, k1), (j1, k0),
    /// (j1, k1)`. The set is the same for every `v` between two sampled directions and changes
    /// only where `v` crosses a sampled direction itself. Mirrors `bracket_directions` in the
    /// WGSL.
    #[must_use]
    pub fn bracket(&self, v: Vec3) -> [u32; 4] {
        let horizontal = (v.x * v.x + v.y * v.y).sqrt();
        let theta = horizontal.atan2(-v.z);
        let j0 = ((theta / self.polar_step()).floor().max(0.0) as u32).min(self.polar - 1);
        let j1 = (j0 + 1).min(self.polar - 1);
        let mut phi = v.y.atan2(v.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let k0 = ((phi / self.azimuth_step()).floor().max(0.0) as u32) % self.azimuth;
        let k1 = (k0 + 1) % self.azimuth;
        [
            self.layer(j0, k0),
            self.layer(j0, k1),
            self.layer(j1, k0),
            self.layer(j1, k1),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_and_angles() {
        let d = Directions::default();
        assert_eq!(d.count(), 512);
        assert_eq!(d.bins(d.layer(3, 7)), (3, 7));
        let z = d.tangent_dir(0);
        assert!((z - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        let s = d.tangent_dir(d.layer(8, 8)); // θ = 45°, φ = 90°
        assert!((s - Vec3::new(0.0, 0.5f32.sqrt(), -(0.5f32.sqrt()))).length() < 1e-6);
    }

    #[test]
    fn bracket_surrounds_the_view() {
        let d = Directions::new(16, 8);
        let (dt, dp) = (d.polar_step(), d.azimuth_step());
        let v = |t: f32, p: f32| Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos());
        let b = d.bracket(v(2.5 * dt, 5.25 * dp));
        let bins: Vec<(u32, u32)> = b.iter().map(|&l| d.bins(l)).collect();
        assert_eq!(bins, vec![(2, 5), (2, 6), (3, 5), (3, 6)]);
        // Wraps in azimuth, clamps at the last ring.
        let b = d.bracket(v(7.5 * dt, TAU - 0.5 * dp));
        let bins: Vec<(u32, u32)> = b.iter().map(|&l| d.bins(l)).collect();
        assert_eq!(bins, vec![(7, 15), (7, 0), (7, 15), (7, 0)]);
        // The nearest bin of `select` is always one of the four.
        for i in 0..500 {
            let (t, p) = (0.0017 * i as f32 * 1.7, 0.0131 * i as f32);
            let w = v(t.min(1.5), p);
            assert!(d.bracket(w).contains(&d.select(w)), "{t} {p}");
        }
    }

    #[test]
    fn select_prefers_zenith_side() {
        let d = Directions::new(32, 16);
        // Exactly on every bin direction: select returns that bin (away from the φ seam).
        for layer in d.azimuth..d.count() {
            let v = d.tangent_dir(layer);
            let got = d.select(v);
            let (j, k) = d.bins(layer);
            let (gj, gk) = d.bins(got);
            assert_eq!(gk, k, "layer {layer}");
            assert!(gj == j || gj + 1 == j, "layer {layer}: got ring {gj}");
        }
        // Slightly below ring 5 (deeper θ) picks ring 5; slightly above picks ring 4.
        let step = d.polar_step();
        for (theta, want) in [(5.2 * step, 5), (4.9 * step, 4), (15.99 * step, 15)] {
            let v = Vec3::new(theta.sin(), 0.0, -theta.cos());
            assert_eq!(d.bins(d.select(v)).0, want);
        }
        // Nearest rounds.
        let v = Vec3::new((4.9 * step).sin(), 0.0, -(4.9 * step).cos());
        assert_eq!(d.bins(d.select_with(v, PolarChoice::Nearest)).0, 5);
        // Azimuth wraps to bin 0 just below 360°.
        let phi = TAU - 0.1 * d.azimuth_step();
        let v = Vec3::new(phi.cos(), phi.sin(), -1.0);
        assert_eq!(d.bins(d.select(v)).1, 0);
    }
}
