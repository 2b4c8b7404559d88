//! The colour scale of fetch-count heatmaps: **one** table shared by the CPU renders and (later)
//! the WGSL, so a CPU and a GPU heatmap of the same counts are the same picture.
//!
//! The ramp is viridis (van der Walt and Smith, matplotlib's default): perceptually uniform,
//! monotonic in lightness, readable in grey and by colour-blind viewers. It is tabulated at
//! 11 stops `t = k / 10` (sRGB, components in `[0, 1]`) and interpolated linearly between them,
//! in sRGB, which a shader reproduces exactly. Its dark end is purple, not black, so it stays
//! distinct from the dark grey of pixels without relief ([`NO_RELIEF_SRGB`]).
//!
//! The legend (text) is drawn by the callers; this module gives its pieces: the colour bar
//! ([`colour_bar`]), a round scale maximum ([`nice_scale_max`]) and its ticks ([`ticks`]).

use image::{Rgb, RgbImage};

/// Number of stops of [`HEATMAP_STOPS`].
pub const HEATMAP_STOP_COUNT: usize = 11;

/// The heatmap ramp: viridis at `t = k / (HEATMAP_STOP_COUNT − 1)`, sRGB, components in
/// `[0, 1]`.
pub const HEATMAP_STOPS: [[f32; 3]; HEATMAP_STOP_COUNT] = [
    [0.267_004, 0.004_874, 0.329_415],
    [0.282_327, 0.140_926, 0.457_517],
    [0.253_935, 0.265_254, 0.529_983],
    [0.206_756, 0.371_758, 0.553_117],
    [0.163_625, 0.471_133, 0.558_148],
    [0.127_568, 0.566_949, 0.550_556],
    [0.134_692, 0.658_636, 0.517_649],
    [0.266_941, 0.748_751, 0.440_573],
    [0.477_504, 0.821_444, 0.318_195],
    [0.741_388, 0.873_449, 0.149_561],
    [0.993_248, 0.906_157, 0.143_936],
];

/// The sRGB colour of pixels that show no relief: a dark grey.
pub const NO_RELIEF_SRGB: [u8; 3] = [48, 48, 48];

/// [`HEATMAP_STOPS`] as WGSL constants (`HEATMAP_STOP_COUNT`, `HEATMAP_STOPS`), which
/// `heatmap.wgsl` reads: every renderer's shader gets the table from here.
#[must_use]
pub fn heatmap_table_wgsl() -> String {
    let stops: Vec<String> = HEATMAP_STOPS
        .iter()
        .map(|[r, g, b]| format!("vec3<f32>({r:?}, {g:?}, {b:?})"))
        .collect();
    format!(
        "const HEATMAP_STOP_COUNT: u32 = {HEATMAP_STOP_COUNT}u;\n\
         const HEATMAP_STOPS = array<vec3<f32>, {HEATMAP_STOP_COUNT}>({});\n",
        stops.join(", ")
    )
}

/// The ramp at `t` (clamped to `[0, 1]`; NaN counts as 0) as floating-point sRGB in `[0, 1]`:
/// linear interpolation between the two stops around `t`.
#[must_use]
pub fn heatmap_color_f32(t: f32) -> [f32; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (HEATMAP_STOP_COUNT - 1) as f32;
    let i = (x.floor() as usize).min(HEATMAP_STOP_COUNT - 2);
    let f = x - i as f32;
    let (a, b) = (HEATMAP_STOPS[i], HEATMAP_STOPS[i + 1]);
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * f)
}

/// The ramp at `t` (clamped to `[0, 1]`; NaN counts as 0) as 8-bit sRGB (each component
/// `round(255 · c)`).
#[must_use]
pub fn heatmap_color(t: f32) -> [u8; 3] {
    heatmap_color_f32(t).map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8)
}

/// Colours per-pixel counts: pixel `i` gets `heatmap_color(values[i] / scale_max)` where
/// `mask[i]` is set and [`NO_RELIEF_SRGB`] where it is not. Row-major, row 0 at the top. A
/// `scale_max` of 0 is treated as 1.
///
/// # Panics
/// If `values` or `mask` does not hold `width · height` entries.
#[must_use]
pub fn heatmap_image(
    values: &[u32],
    mask: &[bool],
    width: u32,
    height: u32,
    scale_max: u32,
) -> RgbImage {
    let n = width as usize * height as usize;
    assert_eq!(
        values.len(),
        n,
        "heatmap_image: values for {width}x{height}"
    );
    assert_eq!(mask.len(), n, "heatmap_image: mask for {width}x{height}");
    let scale = scale_max.max(1) as f32;
    let mut img = RgbImage::new(width, height);
    for (k, p) in img.pixels_mut().enumerate() {
        *p = Rgb(if mask[k] {
            heatmap_color(values[k] as f32 / scale)
        } else {
            NO_RELIEF_SRGB
        });
    }
    img
}

/// A horizontal colour bar, `width × height` pixels: column `x` has the colour of
/// `t = x / (width − 1)` (the whole ramp, left to right).
#[must_use]
pub fn colour_bar(width: u32, height: u32) -> RgbImage {
    let span = width.saturating_sub(1).max(1) as f32;
    RgbImage::from_fn(width, height, |x, _| Rgb(heatmap_color(x as f32 / span)))
}

/// The smallest "round" number at least `max` (and at least 1), as the top of a heatmap
/// scale: `1, 2, 3, 4, 5, 6, 8, 10`, then `m · 10^k` for `m` in
/// `10, 12, 15, 20, 25, 30, 40, 50, 60, 80` (so the ramp is never less than about 80 % used).
#[must_use]
pub fn nice_scale_max(max: u32) -> u32 {
    const SMALL: [u32; 8] = [1, 2, 3, 4, 5, 6, 8, 10];
    const MANTISSAS: [u64; 10] = [10, 12, 15, 20, 25, 30, 40, 50, 60, 80];
    if let Some(&s) = SMALL.iter().find(|&&s| s >= max) {
        return s;
    }
    let max = u64::from(max);
    let mut p = 1u64;
    loop {
        if let Some(&m) = MANTISSAS.iter().find(|&&m| m * p >= max) {
            return u32::try_from(m * p).unwrap_or(u32::MAX);
        }
        p *= 10;
    }
}

/// Whether `x` is `1`, `2`, `2.5` or `5` times a power of ten (integers only: `25`, `250`, …).
fn is_round_step(mut x: u32) -> bool {
    if x == 0 {
        return false;
    }
    while x.is_multiple_of(10) {
        x /= 10;
    }
    matches!(x, 1 | 2 | 5 | 25)
}

/// Tick values `0, step, 2 step, …, scale_max` for a legend: the step divides `scale_max` into
/// 3 to 6 equal integer parts and is round (1, 2, 2.5 or 5 times a power of ten) where such a
/// division exists (tried in the order 5, 4, 6, 3 parts); otherwise halves, or just the two
/// ends. A `scale_max` of 0 gives `[0]`.
#[must_use]
pub fn ticks(scale_max: u32) -> Vec<u32> {
    if scale_max == 0 {
        return vec![0];
    }
    let parts = [5u32, 4, 6, 3]
        .into_iter()
        .find(|&n| scale_max.is_multiple_of(n) && is_round_step(scale_max / n))
        .unwrap_or(if scale_max.is_multiple_of(2) { 2 } else { 1 });
    let step = scale_max / parts;
    (0..=parts).map(|k| k * step).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_stops() {
        assert_eq!(heatmap_color(0.0), [68, 1, 84]);
        assert_eq!(heatmap_color(1.0), [253, 231, 37]);
        assert_eq!(heatmap_color(-3.0), heatmap_color(0.0));
        assert_eq!(heatmap_color(7.0), heatmap_color(1.0));
        assert_eq!(heatmap_color(f32::NAN), heatmap_color(0.0));
        assert_eq!(heatmap_color_f32(0.5), HEATMAP_STOPS[5]);
        // Halfway between two stops is their mean.
        let m = heatmap_color_f32(0.05);
        for c in 0..3 {
            let want = 0.5 * (HEATMAP_STOPS[0][c] + HEATMAP_STOPS[1][c]);
            assert!((m[c] - want).abs() < 1e-6);
        }
    }

    #[test]
    fn ramp_gets_lighter() {
        // Rec. 709 luma of the sRGB stops grows monotonically (a perceptual ramp).
        let luma = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        for w in HEATMAP_STOPS.windows(2) {
            assert!(luma(w[1]) > luma(w[0]));
        }
        let nr = NO_RELIEF_SRGB.map(f32::from);
        let first = heatmap_color(0.0).map(f32::from);
        assert!((0..3).map(|c| (nr[c] - first[c]).abs()).sum::<f32>() > 60.0);
    }

    #[test]
    fn image_and_mask() {
        let img = heatmap_image(&[0, 5, 10, 99], &[true, true, true, false], 2, 2, 10);
        assert_eq!(img.get_pixel(0, 0).0, heatmap_color(0.0));
        assert_eq!(img.get_pixel(1, 0).0, heatmap_color(0.5));
        assert_eq!(img.get_pixel(0, 1).0, heatmap_color(1.0));
        assert_eq!(img.get_pixel(1, 1).0, NO_RELIEF_SRGB);
        let bar = colour_bar(11, 3);
        assert_eq!(bar.get_pixel(0, 2).0, heatmap_color(0.0));
        assert_eq!(bar.get_pixel(10, 0).0, heatmap_color(1.0));
        assert_eq!(colour_bar(1, 1).get_pixel(0, 0).0, heatmap_color(0.0));
    }

    #[test]
    fn nice_numbers() {
        let cases = [
            (0, 1),
            (1, 1),
            (7, 8),
            (10, 10),
            (11, 12),
            (13, 15),
            (41, 50),
            (61, 80),
            (81, 100),
            (101, 120),
            (240, 250),
            (4001, 5000),
        ];
        for (max, want) in cases {
            assert_eq!(nice_scale_max(max), want, "{max}");
        }
        assert_eq!(nice_scale_max(u32::MAX), u32::MAX);
    }

    #[test]
    fn tick_steps() {
        assert_eq!(ticks(10), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(ticks(40), vec![0, 10, 20, 30, 40]);
        assert_eq!(ticks(30), vec![0, 5, 10, 15, 20, 25, 30]);
        assert_eq!(ticks(15), vec![0, 5, 10, 15]);
        assert_eq!(ticks(12), vec![0, 2, 4, 6, 8, 10, 12]);
        assert_eq!(ticks(250), vec![0, 50, 100, 150, 200, 250]);
        assert_eq!(ticks(2), vec![0, 1, 2]);
        assert_eq!(ticks(1), vec![0, 1]);
        assert_eq!(ticks(0), vec![0]);
        for m in 1..2000 {
            let s = nice_scale_max(m);
            let t = ticks(s);
            assert_eq!(*t.last().unwrap(), s);
            assert!(t.len() <= 7, "{s}: {t:?}");
        }
    }
}
