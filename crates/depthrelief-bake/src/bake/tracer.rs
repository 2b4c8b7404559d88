//! The bake's tracer (the parent module's "How the first hits are found"): exact first hits
//! (the cell solver of [`crate::exact`], in `f64`) through a min-depth mip pyramid of the height
//! field's cells, and lower bounds of the first hits of bundles of parallel rays (`Leaf::Bound`
//! over the dilated pyramids of [`Bundles`]) that the downscaled bake starts its rays from.

use crate::exact::CellPatch;
use crate::height::{Addressing, HeightField};

/// One axis of the cell grid seen by the mip tracer. Cells are the bilinear patches between
/// texel centres. With wrap, `n` cells per period, cell `c` spans `[c, c + 1]` (texel space,
/// reduced into the period) with corner texels `c` and `c + 1 mod n`. With clamp, `n + 1` cells:
/// cell 0 is the half-line left of texel 0, cell `c` spans `[c − 1, c]`, cell `n` the half-line
/// right of texel `n − 1`.
#[derive(Clone, Copy, Debug)]
struct Axis {
    n: i64,
    inv_n: f64,
    wrap: bool,
}

/// Where a coordinate lies on an [`Axis`]: the cell and the offset of the period it is in.
#[derive(Clone, Copy, Debug)]
struct Located {
    cell: i64,
    base: f64,
}

impl Axis {
    fn cells(&self) -> i64 {
        if self.wrap {
            self.n
        } else {
            self.n + 1
        }
    }

    /// The cell containing `x` for a ray moving with sign `dir` (on a boundary, the cell it
    /// moves into).
    #[inline]
    fn locate(&self, x: f64, dir: f64) -> Located {
        // floor without a libm call (this is the bake's hottest line); snap to a boundary within
        // 1e-9 texel so a ray that just reached a boundary is not placed back behind it.
        let mut f = fast_floor(x);
        let frac = x - f as f64;
        if frac > 1.0 - 1e-9 {
            f += 1;
        }
        let on_boundary = !(1e-9..=1.0 - 1e-9).contains(&frac);
        if dir < 0.0 && on_boundary {
            f -= 1;
        }
        if self.wrap {
            // Euclidean division without an integer divide (slow on x86).
            let mut base = fast_floor(f as f64 * self.inv_n) * self.n;
            let mut cell = f - base;
            if cell < 0 {
                cell += self.n;
                base -= self.n;
            } else if cell >= self.n {
                cell -= self.n;
                base += self.n;
            }
            Located {
                cell,
                base: base as f64,
            }
        } else {
            Located {
                cell: (f + 1).clamp(0, self.n),
                base: 0.0,
            }
        }
    }

    /// Texel-space extent `[lo, hi]` of cells `c0..c1` in the period at `base`.
    #[inline]
    fn extent(&self, c0: i64, c1: i64, base: f64) -> (f64, f64) {
        if self.wrap {
            (base + c0 as f64, base + c1 as f64)
        } else {
            let lo = if c0 == 0 {
                f64::NEG_INFINITY
            } else {
                (c0 - 1) as f64
            };
            let hi = if c1 > self.n {
                f64::INFINITY
            } else {
                (c1 - 1) as f64
            };
            (lo, hi)
        }
    }

    /// Corner texels of a cell and its local origin (texel-space coordinate of local 0), or
    /// `None` for the origin of a clamp half-line cell (constant along this axis).
    #[inline]
    fn corners(&self, cell: i64, base: f64) -> (usize, usize, Option<f64>) {
        if self.wrap {
            (
                cell as usize,
                ((cell + 1) % self.n) as usize,
                Some(base + cell as f64),
            )
        } else {
            let a = (cell - 1).clamp(0, self.n - 1) as usize;
            let b = cell.clamp(0, self.n - 1) as usize;
            let origin = (cell >= 1 && cell < self.n).then(|| (cell - 1) as f64);
            (a, b, origin)
        }
    }
}

/// `floor(x)` as an integer, for finite `x` well inside the `i64` range.
#[inline]
fn fast_floor(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// A min pyramid over a grid of per-cell values: `levels[k]` = (blocks in x, blocks in y,
/// minimum per `2^k × 2^k` block).
pub(super) struct MinMip {
    levels: Vec<(i64, i64, Vec<f32>)>,
}

impl MinMip {
    fn new(cw: i64, ch: i64, base: Vec<f32>) -> Self {
        let mut levels = vec![(cw, ch, base)];
        loop {
            let (bw, bh, prev) = &levels[levels.len() - 1];
            if *bw <= 1 && *bh <= 1 {
                break;
            }
            let (nw, nh) = ((bw + 1) / 2, (bh + 1) / 2);
            let mut next = vec![f32::INFINITY; (nw * nh) as usize];
            for y in 0..*bh {
                for x in 0..*bw {
                    let i = ((y / 2) * nw + x / 2) as usize;
                    next[i] = next[i].min(prev[(y * bw + x) as usize]);
                }
            }
            levels.push((nw, nh, next));
        }
        Self { levels }
    }
}

/// What a traversal does in a level-0 cell it cannot skip.
#[derive(Clone, Copy)]
pub(super) enum Leaf {
    /// Solve the bilinear patch exactly (a single ray).
    Exact,
    /// The cell's value is a lower bound of the surface depth over the cell (a bundle): the
    /// "hit" is where the ray reaches it.
    Bound,
}

/// Exact first hits of rays, and lower bounds of the first hits of bundles of parallel rays,
/// through min pyramids of the height field's cells.
pub(crate) struct MipTracer<'a> {
    field: &'a HeightField,
    ax: Axis,
    ay: Axis,
    /// Per-cell shallowest corner, and its pyramid.
    pub(super) cells: MinMip,
}

impl<'a> MipTracer<'a> {
    pub(crate) fn new(field: &'a HeightField) -> Self {
        let wrap = field.addressing() == Addressing::Wrap;
        let ax = Axis {
            n: i64::from(field.width()),
            inv_n: 1.0 / f64::from(field.width()),
            wrap,
        };
        let ay = Axis {
            n: i64::from(field.height()),
            inv_n: 1.0 / f64::from(field.height()),
            wrap,
        };
        let (cw, ch) = (ax.cells(), ay.cells());
        let w = field.width() as usize;
        let d = field.depths();
        let mut base = vec![0f32; (cw * ch) as usize];
        for cy in 0..ch {
            let (y0, y1, _) = ay.corners(cy, 0.0);
            for cx in 0..cw {
                let (x0, x1, _) = ax.corners(cx, 0.0);
                base[(cy * cw + cx) as usize] = d[y0 * w + x0]
                    .min(d[y0 * w + x1])
                    .min(d[y1 * w + x0])
                    .min(d[y1 * w + x1]);
            }
        }
        Self {
            field,
            ax,
            ay,
            cells: MinMip::new(cw, ch, base),
        }
    }

    /// A pyramid of *dilated* cell minima for bundles: the value of cell `c` is the minimum over
    /// cells `c − 1 ..= c + wx` (and likewise in y), so that a bundle whose rays span `wx − 1`
    /// texels ahead of its corner is covered whatever cell its corner is in.
    fn dilated(&self, wx: i64, wy: i64) -> MinMip {
        let (cw, ch, base) = &self.cells.levels[0];
        let (cw, ch) = (*cw, *ch);
        let pick = |axis: &Axis, c: i64, cells: i64| -> Option<i64> {
            if axis.wrap {
                Some(c.rem_euclid(cells))
            } else {
                (0..cells).contains(&c).then_some(c)
            }
        };
        let mut rows = vec![f32::INFINITY; (cw * ch) as usize];
        for y in 0..ch {
            for x in 0..cw {
                let mut m = f32::INFINITY;
                for k in x - 1..=x + wx {
                    if let Some(k) = pick(&self.ax, k, cw) {
                        m = m.min(base[(y * cw + k) as usize]);
                    }
                }
                rows[(y * cw + x) as usize] = m;
            }
        }
        let mut out = vec![f32::INFINITY; (cw * ch) as usize];
        for y in 0..ch {
            for x in 0..cw {
                let mut m = f32::INFINITY;
                for k in y - 1..=y + wy {
                    if let Some(k) = pick(&self.ay, k, ch) {
                        m = m.min(rows[(k * cw + x) as usize]);
                    }
                }
                out[(y * cw + x) as usize] = m;
            }
        }
        MinMip::new(cw, ch, out)
    }

    /// The exact first hit depth of the ray from `(u0, v0)` with slope `(a, b)`.
    pub(crate) fn first_hit(&self, u0: f64, v0: f64, a: f64, b: f64) -> f64 {
        let (x0, y0, sx, sy) = self.to_texels(u0, v0, a, b);
        self.traverse(&self.cells, Leaf::Exact, x0, y0, sx, sy, 0.0, 1.0)
    }

    /// Texel-space start and slope of a ray.
    #[inline]
    pub(super) fn to_texels(&self, u0: f64, v0: f64, a: f64, b: f64) -> (f64, f64, f64, f64) {
        let w = f64::from(self.field.width());
        let h = f64::from(self.field.height());
        (u0 * w - 0.5, v0 * h - 0.5, a * w, b * h)
    }

    /// `min(first hit, cap)` of the ray `x = x0 + sx d`, `y = y0 + sy d` (texel space), known to
    /// be in free space before `d_start`; with [`Leaf::Bound`] over a dilated pyramid, a lower
    /// bound of the first hits of every ray of the bundle instead.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn traverse(
        &self,
        mip: &MinMip,
        leaf: Leaf,
        x0: f64,
        y0: f64,
        sx: f64,
        sy: f64,
        d_start: f64,
        cap: f64,
    ) -> f64 {
        let (inv_sx, inv_sy) = (1.0 / sx, 1.0 / sy);
        let top = mip.levels.len() - 1;
        let fw = self.field.width() as usize;
        let depths = self.field.depths();
        let (cw, ch) = (self.ax.cells(), self.ay.cells());
        let mut d = d_start;
        let mut level = 0usize;
        loop {
            if d >= cap {
                return cap;
            }
            let lx = self.ax.locate(x0 + sx * d, sx);
            let ly = self.ay.locate(y0 + sy * d, sy);
            let (bw, _, ref mins) = mip.levels[level];
            let (bx, by) = (lx.cell >> level, ly.cell >> level);
            let (xlo, xhi) = self
                .ax
                .extent(bx << level, ((bx + 1) << level).min(cw), lx.base);
            let (ylo, yhi) = self
                .ay
                .extent(by << level, ((by + 1) << level).min(ch), ly.base);
            let exit_x = if sx > 0.0 {
                (xhi - x0) * inv_sx
            } else if sx < 0.0 {
                (xlo - x0) * inv_sx
            } else {
                f64::INFINITY
            };
            let exit_y = if sy > 0.0 {
                (yhi - y0) * inv_sy
            } else if sy < 0.0 {
                (ylo - y0) * inv_sy
            } else {
                f64::INFINITY
            };
            let mut d_exit = exit_x.min(exit_y).min(cap);
            if d_exit <= d {
                // Rounding left us on the boundary: step a hair further.
                d_exit = (d + 1e-12).min(cap);
            }
            let block_min = f64::from(mins[(by * bw + bx) as usize]);
            if block_min > d_exit {
                // The ray leaves this block (or cell) above everything in it.
                d = d_exit;
                level = (level + 1).min(top);
                continue;
            }
            if level > 0 {
                level -= 1;
                continue;
            }
            match leaf {
                Leaf::Bound => return block_min.max(d),
                Leaf::Exact => {
                    let (tx0, tx1, ox) = self.ax.corners(lx.cell, lx.base);
                    let (ty0, ty1, oy) = self.ay.corners(ly.cell, ly.base);
                    let (px, qx) = ox.map_or((0.0, 0.0), |o| (x0 - o, sx));
                    let (py, qy) = oy.map_or((0.0, 0.0), |o| (y0 - o, sy));
                    let patch = CellPatch {
                        h00: f64::from(depths[ty0 * fw + tx0]),
                        h10: f64::from(depths[ty0 * fw + tx1]),
                        h01: f64::from(depths[ty1 * fw + tx0]),
                        h11: f64::from(depths[ty1 * fw + tx1]),
                        px,
                        qx,
                        py,
                        qy,
                    };
                    if let Some(hit) = patch.solve(d, d_exit) {
                        return hit.min(cap);
                    }
                    d = d_exit;
                    level = 1.min(top);
                }
            }
        }
    }
}

/// The bundles of one bake: for bundle sizes `s, s/2, …, 2` origins per side, the dilated
/// pyramid that bounds them.
pub(super) struct Bundles {
    /// `(origins per side, pyramid)`, largest first.
    sizes: Vec<(usize, MinMip)>,
}

impl Bundles {
    /// The pyramid for `k × k` bundles.
    pub(super) fn mip(&self, k: usize) -> &MinMip {
        &self
            .sizes
            .iter()
            .find(|(size, _)| *size == k)
            .expect("a pyramid for every bundle size")
            .1
    }
}

impl Bundles {
    pub(super) fn new(tracer: &MipTracer<'_>, oversample: u32, block: usize) -> Self {
        let mut sizes = Vec::new();
        let mut k = block / 2;
        while k >= 2 {
            // Origins of a k × k bundle span (k − 1) oversampled texels: in field texels
            // (k − 1) W / N on x; the window covers that plus one cell either side.
            let ex = (k - 1) as f64 * f64::from(tracer.field.width()) / f64::from(oversample);
            let ey = (k - 1) as f64 * f64::from(tracer.field.height()) / f64::from(oversample);
            let wx = ex.floor() as i64 + 1;
            let wy = ey.floor() as i64 + 1;
            sizes.push((k, tracer.dilated(wx, wy)));
            k /= 2;
        }
        Self { sizes }
    }
}
