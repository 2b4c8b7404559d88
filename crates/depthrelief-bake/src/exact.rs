//! The exact ground-truth intersector (`docs/method.md` §1).
//!
//! The first hit of a ray is the smallest `d` in `[0, 1]` with `H(p(d)) <= d`. Between texel
//! centres `H` is a bilinear patch, so along the part of the ray inside one cell `H(p(d)) - d` is
//! a quadratic in `d`. [`first_hit`] walks the cells the ray's footprint crosses, in order
//! (a 2D DDA in texel space, `x = u W - 0.5`), and solves that quadratic in each: the answer is
//! exact to floating point (`f64`) and costs O(cells crossed). One always exists, since `H <= 1`.

use crate::height::HeightField;
use crate::ray::ViewRay;

/// The exact first hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactHit {
    /// Depth of the hit, in `[0, 1]`.
    pub d: f64,
    /// Texture coordinates of the hit (not wrapped).
    pub u: f64,
    /// Texture coordinates of the hit (not wrapped).
    pub v: f64,
    /// Number of cells (bilinear patches) visited: the cost.
    pub cells: u32,
}

/// The four corner depths of one cell and where the ray is in it: the segment
/// `x = px + qx d`, `y = py + qy d` in the cell's local coordinates (0..1 across the cell).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CellPatch {
    pub h00: f64,
    pub h10: f64,
    pub h01: f64,
    pub h11: f64,
    pub px: f64,
    pub qx: f64,
    pub py: f64,
    pub qy: f64,
}

impl CellPatch {
    /// `f(s) = H(p(s)) - (s - bend s²) = A s² + B s + C` on this cell (`bend` 0: the flat
    /// ray, `f(d) = H(p(d)) - d`): the ray bent by `bend` (a curved ray,
    /// [`crate::curved::ShellRay::bend`]), its parameter `s`; `bend` 0 is the flat ray.
    #[inline]
    fn bent_coefficients(&self, bend: f64) -> (f64, f64, f64) {
        let e1 = self.h10 - self.h00;
        let e2 = self.h01 - self.h00;
        let k = self.h00 - self.h10 - self.h01 + self.h11;
        let a = k * self.qx * self.qy + bend;
        let b = e1 * self.qx + e2 * self.qy + k * (self.px * self.qy + self.qx * self.py) - 1.0;
        let c = self.h00 + e1 * self.px + e2 * self.py + k * self.px * self.py;
        (a, b, c)
    }

    /// The smallest `d` in `[d0, d1]` with `H(p(d)) <= d` on this cell, if any.
    #[inline]
    pub fn solve(&self, d0: f64, d1: f64) -> Option<f64> {
        self.solve_bent(d0, d1, 0.0)
    }

    /// The smallest `s` in `[s0, s1]` where the ray bent by `bend` is at or below the patch.
    #[inline]
    pub fn solve_bent(&self, d0: f64, d1: f64, bend: f64) -> Option<f64> {
        let (a, b, c) = self.bent_coefficients(bend);
        let f = |d: f64| (a * d + b) * d + c;
        if f(d0) <= 0.0 {
            return Some(d0);
        }
        let f1 = f(d1);
        // Roots of a d² + b d + c, the numerically stable way.
        let mut best: Option<f64> = None;
        let mut consider = |r: f64| {
            if r.is_finite() && r >= d0 && r <= d1 && best.is_none_or(|b| r < b) {
                best = Some(r);
            }
        };
        let scale = b.abs().max(c.abs()).max(1e-300);
        if a.abs() <= 1e-14 * scale {
            if b != 0.0 {
                consider(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                if q != 0.0 {
                    consider(q / a);
                    consider(c / q);
                } else {
                    consider(0.0);
                }
            }
        }
        match best {
            Some(r) => Some(r),
            // Rounding put the crossing a hair outside the segment: the end is inside.
            None if f1 <= 0.0 => Some(d1),
            None => None,
        }
    }
}

/// The cell `(i, j)` (texel-space square `[i, i+1] × [j, j+1]`) as a patch for the ray
/// `x = x0 + ax d`, `y = y0 + ay d` (texel coordinates).
#[inline]
pub(crate) fn cell_patch(
    field: &HeightField,
    i: i64,
    j: i64,
    x0: f64,
    ax: f64,
    y0: f64,
    ay: f64,
) -> CellPatch {
    CellPatch {
        h00: f64::from(field.texel(i, j)),
        h10: f64::from(field.texel(i + 1, j)),
        h01: f64::from(field.texel(i, j + 1)),
        h11: f64::from(field.texel(i + 1, j + 1)),
        px: x0 - i as f64,
        qx: ax,
        py: y0 - j as f64,
        qy: ay,
    }
}

/// First cell index along one axis, and the DDA state: `(cell, t_max, t_delta, step)`.
#[inline]
fn axis_start(x0: f64, ax: f64) -> (i64, f64, f64, i64) {
    let mut i = x0.floor();
    if ax < 0.0 && x0 == i {
        // On a boundary moving toward −x: the ray lives in the cell to the left.
        i -= 1.0;
    }
    if ax > 0.0 {
        (i as i64, (i + 1.0 - x0) / ax, 1.0 / ax, 1)
    } else if ax < 0.0 {
        (i as i64, (i - x0) / ax, -1.0 / ax, -1)
    } else {
        (i as i64, f64::INFINITY, f64::INFINITY, 0)
    }
}

/// The exact first hit of `ray` on `field` (`f64` throughout).
#[must_use]
pub fn first_hit(field: &HeightField, ray: &ViewRay) -> ExactHit {
    first_hit_from(
        field,
        f64::from(ray.entry.x),
        f64::from(ray.entry.y),
        f64::from(ray.slope.x),
        f64::from(ray.slope.y),
    )
}

/// The exact first hit of the ray entering at `(u0, v0)` with slope `(a, b)`, in `f64`.
#[must_use]
pub fn first_hit_from(field: &HeightField, u0: f64, v0: f64, a: f64, b: f64) -> ExactHit {
    let hit = first_hit_bent(field, u0, v0, a, b, 0.0);
    hit.unwrap_or(ExactHit {
        d: 1.0,
        u: u0 + a,
        v: v0 + b,
        cells: 0,
    })
}

/// The exact first hit of the curved ray entering at `(u0, v0)` with slope `(a, b)` and bend
/// `bend` (its depth `s − bend s²` at parameter `s`, its uv `(u0, v0) + (a, b) s`:
/// [`crate::curved::ShellRay`]), in `f64`: the same cell walk, each cell's quadratic gaining
/// `bend` on its square term. `ExactHit::d` is the parameter `s` of the hit. `None` where a
/// convex ray rises back to depth 0 before meeting the relief (it leaves the shell); the walk
/// ends at the bottom (depth 1, solid) otherwise.
#[must_use]
pub fn first_hit_bent(
    field: &HeightField,
    u0: f64,
    v0: f64,
    a: f64,
    b: f64,
    bend: f64,
) -> Option<ExactHit> {
    let disc = 1.0 - 4.0 * bend;
    let bottom = if disc >= 0.0 {
        2.0 / (1.0 + disc.sqrt())
    } else {
        f64::INFINITY
    };
    let exit = if bend > 0.0 {
        1.0 / bend
    } else {
        f64::INFINITY
    };
    let end = bottom.min(exit);
    let w = f64::from(field.width());
    let h = f64::from(field.height());
    let x0 = u0 * w - 0.5;
    let y0 = v0 * h - 0.5;
    let ax = a * w;
    let ay = b * h;
    let (mut i, mut tx, dtx, sx) = axis_start(x0, ax);
    let (mut j, mut ty, dty, sy) = axis_start(y0, ay);
    let mut d = 0.0;
    let mut cells = 0u32;
    loop {
        cells += 1;
        let d_exit = tx.min(ty).min(end);
        let patch = cell_patch(field, i, j, x0, ax, y0, ay);
        if let Some(hit) = patch.solve_bent(d, d_exit.max(d), bend) {
            return Some(ExactHit {
                d: hit,
                u: u0 + a * hit,
                v: v0 + b * hit,
                cells,
            });
        }
        if d_exit >= end {
            // At the bottom: unreachable for a valid field (H <= 1 makes f <= 0 there); kept
            // total. At the exit: the ray left the shell.
            return (end == bottom).then_some(ExactHit {
                d: end,
                u: u0 + a * end,
                v: v0 + b * end,
                cells,
            });
        }
        d = d_exit;
        if tx <= ty {
            i += sx;
            tx += dtx;
        } else {
            j += sy;
            ty += dty;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn flat_field_hits_its_depth() {
        let f = HeightField::from_depths(4, 3, vec![0.25; 12]).unwrap();
        for slope in [Vec2::ZERO, Vec2::new(0.3, -0.7), Vec2::new(-5.0, 2.0)] {
            let hit = first_hit(&f, &ViewRay::new(Vec2::new(0.1, 0.9), slope));
            assert!((hit.d - 0.25).abs() < 1e-12, "{hit:?}");
        }
    }

    #[test]
    fn straight_down_is_the_bilinear_sample() {
        let f = HeightField::from_fn(7, 5, |u, v| {
            0.5 + 0.4 * (std::f64::consts::TAU * u).sin() * v
        });
        let hit = first_hit_from(&f, 0.37, 0.61, 0.0, 0.0);
        assert!((hit.d - f.sample_f64(0.37, 0.61)).abs() < 1e-12);
        assert_eq!(hit.cells, 1);
    }

    #[test]
    fn wall_in_front_is_found() {
        // One wall column at depth 0 in a field of depth 1: a ray crossing it hits its face.
        let mut d = vec![1.0f32; 16];
        d[8] = 0.0; // texel (8, 0) of a 16 x 1 field
        let f = HeightField::from_depths(16, 1, d).unwrap();
        // Enter at texel centre 4, slope such that depth 1 is reached at texel centre 12.
        let u0 = 4.5 / 16.0;
        let a = 8.0 / 16.0;
        let hit = first_hit_from(&f, u0, 0.5, a, 0.0);
        // Rising face from texel 7 (depth 1) to 8 (depth 0): H(x) = 1 - (x - 7), ray x = 4 + 8 d.
        // 1 - (4 + 8d - 7) = d  =>  d = 4 / 9.
        assert!((hit.d - 4.0 / 9.0).abs() < 1e-12, "{hit:?}");
    }
}
