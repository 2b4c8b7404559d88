//! The legend under a heatmap: the shared colour bar of `depthrelief::bake::heatmap`, tick
//! marks with their values, and a title, in the 8 × 8 bitmap font of `font8x8`. Text is
//! clipped to the image; tick labels that would overlap are left out (the two ends first).

use depthrelief::bake::heatmap;
use image::{Rgb, RgbImage};

/// Height of the legend band below the map, pixels.
pub const LEGEND_HEIGHT: u32 = 40;

const BAND: Rgb<u8> = Rgb([16, 16, 16]);
const INK: Rgb<u8> = Rgb([230, 230, 230]);
const GLYPH: i64 = 8;
/// Rows inside the band.
const BAR_TOP: i64 = 3;
const BAR_BOTTOM: i64 = 15; // exclusive
const TICK_BOTTOM: i64 = 18; // exclusive
const LABEL_TOP: i64 = 20;
const TITLE_TOP: i64 = 30;

/// `map` with a legend band of [`LEGEND_HEIGHT`] pixels below it: a colour bar from 0 to
/// `scale_max`, ticks from [`heatmap::ticks`], and the first of `titles` that fits the width
/// (the last one, clipped, if none does).
pub fn with_legend(map: &RgbImage, scale_max: u32, titles: &[&str]) -> RgbImage {
    let (w, h) = map.dimensions();
    let mut img = RgbImage::from_pixel(w, h + LEGEND_HEIGHT, BAND);
    image::imageops::replace(&mut img, map, 0, 0);
    let top = i64::from(h);
    let w = i64::from(w);

    // Colour bar, with a small margin so the end labels sit under the ends.
    let margin = (w / 8).min(8);
    let (x0, x1) = (margin, (w - margin).max(margin + 1)); // x1 exclusive
    let bar = heatmap::colour_bar((x1 - x0) as u32, (BAR_BOTTOM - BAR_TOP) as u32);
    image::imageops::replace(&mut img, &bar, x0, top + BAR_TOP);

    // Ticks and their labels.
    let span = (x1 - x0 - 1).max(1) as f64;
    let scale = f64::from(scale_max.max(1));
    let ticks = heatmap::ticks(scale_max);
    let mut placed: Vec<(i64, i64)> = Vec::new();
    let mut order: Vec<usize> = (0..ticks.len()).collect();
    // Ends first, then the inner ticks left to right.
    if ticks.len() > 1 {
        order = std::iter::once(0)
            .chain(std::iter::once(ticks.len() - 1))
            .chain(1..ticks.len() - 1)
            .collect();
    }
    for k in order {
        let t = ticks[k];
        let x = x0 + (f64::from(t) / scale * span).round() as i64;
        for y in BAR_BOTTOM..TICK_BOTTOM {
            put(&mut img, x, top + y, INK);
        }
        let text = t.to_string();
        let tw = text_width(&text);
        let lx = (x - tw / 2).clamp(0, (w - tw).max(0));
        let (a, b) = (lx, lx + tw);
        if placed.iter().all(|&(pa, pb)| b + 3 <= pa || a >= pb + 3) {
            draw_text(&mut img, lx, top + LABEL_TOP, &text, INK);
            placed.push((a, b));
        }
    }

    // Title.
    let title = titles
        .iter()
        .find(|t| text_width(t) <= w)
        .or(titles.last())
        .copied()
        .unwrap_or("");
    let tx = ((w - text_width(title)) / 2).max(0);
    draw_text(&mut img, tx, top + TITLE_TOP, title, INK);
    img
}

fn text_width(text: &str) -> i64 {
    text.chars().count() as i64 * GLYPH
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && x < i64::from(img.width()) && y < i64::from(img.height()) {
        img.put_pixel(x as u32, y as u32, c);
    }
}

/// Draws ASCII `text` with its top-left corner at `(x, y)`, clipped; other characters show
/// as `?`.
fn draw_text(img: &mut RgbImage, x: i64, y: i64, text: &str, c: Rgb<u8>) {
    for (k, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            '?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let gx = x + k as i64 * GLYPH;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    put(img, gx + col, y + row as i64, c);
                }
            }
        }
    }
}
