//! `tradeoff.svg` and `tradeoff.png` (plotters; text in the PNG drawn with the bundled DejaVu
//! Sans through the pure-Rust ab_glyph backend, so no system font library is needed).
//!
//! One row of three panels per scene, every point one setting of one method, its figures
//! averaged over the scene's view angles: wrong-surface share (log) against mean fetches,
//! against GPU ms, and, for the methods with baked data (depth maps, min pyramid, cone maps),
//! against its memory. Each method's Pareto front (no other setting of that method is both cheaper and more
//! accurate) is drawn as a line.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;

use crate::sweep::series_names;
use crate::Row;

/// Width, and height of the title (its line and the legend's) and of one scene's row of panels.
const WIDTH: u32 = 1800;
const TITLE: u32 = 64;
const ROW: u32 = 560;
/// Shares below this are drawn at it (a log axis has no zero).
const FLOOR: f64 = 1e-4;

/// Bytes for an axis: B, KiB or MiB.
fn bytes_label(x: f64) -> String {
    if x >= f64::from(1u32 << 20) {
        format!("{:.0} MiB", x / f64::from(1u32 << 20))
    } else if x >= 1024.0 {
        format!("{:.0} KiB", x / 1024.0)
    } else {
        format!("{x:.0} B")
    }
}

/// One setting, averaged over the views.
struct Point {
    fetches: f64,
    gpu_ms: Option<f64>,
    memory: f64,
    wrong: f64,
}

/// Per series, per setting: the means over every view of the run.
fn averaged(rows: &[Row]) -> BTreeMap<&'static str, Vec<Point>> {
    let mut acc: BTreeMap<(&'static str, &str), Vec<&Row>> = BTreeMap::new();
    for r in rows {
        acc.entry((r.method, r.params.as_str()))
            .or_default()
            .push(r);
    }
    let mut out: BTreeMap<&'static str, Vec<Point>> = BTreeMap::new();
    for ((series, _), rs) in acc {
        let n = rs.len() as f64;
        let mean = |f: &dyn Fn(&Row) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n;
        let gpu = rs
            .iter()
            .map(|r| r.gpu_ms)
            .collect::<Option<Vec<f64>>>()
            .map(|v| v.iter().sum::<f64>() / n);
        out.entry(series).or_default().push(Point {
            fetches: mean(&|r| r.mean_fetches),
            gpu_ms: gpu,
            memory: mean(&|r| r.memory_bytes as f64),
            wrong: mean(&|r| r.wrong_surface_share).max(FLOOR),
        });
    }
    out
}

/// The Pareto front of `(x, y)` points, both to be minimised, sorted by `x`.
fn pareto(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in pts {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// The series' colours, by their position in `sweep::series` (the tab10 colours, then the
/// lighter tab20 ones; from the 21st series on they repeat), so a series added to the sweep
/// gets a colour without an edit here.
const PALETTE: [RGBColor; 20] = [
    RGBColor(0x1f, 0x77, 0xb4), // blue
    RGBColor(0x7f, 0x7f, 0x7f), // grey
    RGBColor(0xd6, 0x27, 0x28), // red
    RGBColor(0x2c, 0xa0, 0x2c), // green
    RGBColor(0xe3, 0x77, 0xc2), // pink
    RGBColor(0x94, 0x67, 0xbd), // purple
    RGBColor(0xff, 0x7f, 0x0e), // orange
    RGBColor(0x8c, 0x56, 0x4b), // brown
    RGBColor(0x17, 0xbe, 0xcf), // cyan
    RGBColor(0xbc, 0xbd, 0x22), // olive
    RGBColor(0xae, 0xc7, 0xe8),
    RGBColor(0xff, 0xbb, 0x78),
    RGBColor(0x98, 0xdf, 0x8a),
    RGBColor(0xff, 0x98, 0x96),
    RGBColor(0xc5, 0xb0, 0xd5),
    RGBColor(0xc4, 0x9c, 0x94),
    RGBColor(0xf7, 0xb6, 0xd2),
    RGBColor(0xc7, 0xc7, 0xc7),
    RGBColor(0xdb, 0xdb, 0x8d),
    RGBColor(0x9e, 0xda, 0xe5),
];

/// The colour of the series at `position` in `sweep::series`.
fn colour(position: usize) -> RGBColor {
    PALETTE[position % PALETTE.len()]
}

type Pick = fn(&Point) -> Option<f64>;

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    names: &[&'static str],
    data: &BTreeMap<&'static str, Vec<Point>>,
    title: &str,
    x_desc: &str,
    pick: Pick,
    log_x: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("chart: {e:?}");
    // Each series with its colour's position. Points at x = 0 are left out (a method without
    // baked data on the memory panel).
    let series: Vec<(usize, Vec<(f64, f64)>)> = names
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let pts: Vec<(f64, f64)> = data
                .get(s)?
                .iter()
                .filter_map(|p| Some((pick(p)?, p.wrong)))
                .filter(|p| p.0 > 0.0 && p.0.is_finite())
                .collect();
            (!pts.is_empty()).then_some((i, pts))
        })
        .collect();
    let all: Vec<(f64, f64)> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    if all.is_empty() {
        area.titled(&format!("{title}: no data"), ("sans-serif", 20))
            .map_err(err)?;
        return Ok(());
    }
    let (x0, x1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let y0 = all.iter().map(|p| p.1).fold(1.0, f64::min).max(FLOOR);
    let y1 = all.iter().map(|p| p.1).fold(FLOOR, f64::max);
    let (xa, xb) = if log_x {
        (x0 / 1.3, x1 * 1.3)
    } else {
        (0.0, x1 * 1.05)
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70);
    // At least a decade tall, at most up to 100 %.
    let top = if y1 * 1.5 < y0 * 10.0 {
        y0 * 10.0
    } else {
        y1 * 1.5
    };
    let y_range = (y0 / 1.5..top.min(1.0)).log_scale();
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("wrong-surface share (log)")
                .y_label_formatter(&|y| format!("{:.2}%", 100.0 * y))
                .x_label_formatter(&|x| {
                    if log_x {
                        bytes_label(*x)
                    } else {
                        format!("{x:.0}")
                    }
                })
                .draw()
                .map_err(err)?;
            for (i, pts) in &series {
                let c = colour(*i);
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.mix(0.45).filled())))
                    .map_err(err)?;
                let front = pareto(pts.clone());
                chart
                    .draw_series(LineSeries::new(front.clone(), c.stroke_width(2)))
                    .map_err(err)?;
                chart
                    .draw_series(front.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(err)?;
            }
        }};
    }
    if log_x {
        draw!(builder
            .build_cartesian_2d((xa..xb).log_scale(), y_range)
            .map_err(err)?);
    } else {
        draw!(builder.build_cartesian_2d(xa..xb, y_range).map_err(err)?);
    }
    Ok(())
}

/// The scenes in row order.
fn scenes(rows: &[Row]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for r in rows {
        if !out.contains(&r.scene) {
            out.push(r.scene);
        }
    }
    out
}

fn size(rows: &[Row]) -> (u32, u32) {
    (WIDTH, TITLE + ROW * scenes(rows).len().max(1) as u32)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, rows: &[Row]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("chart: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (top, body) = root.split_vertically(TITLE);
    top.draw(&Text::new(
        "depthrelief: speed against accuracy. Each point is one setting, its figures averaged \
         over the scene's view angles; lines: each method's Pareto front"
            .to_owned(),
        (12, 8),
        ("sans-serif", 18),
    ))
    .map_err(err)?;
    // One legend for every panel, under the title (in the panels it hid their upper right).
    let font: TextStyle = ("sans-serif", 16).into_font().into();
    let names = series_names();
    let mut x = 12;
    for (i, s) in names.iter().copied().enumerate() {
        let c = colour(i);
        top.draw(&Circle::new((x + 6, 48), 6, c.filled()))
            .map_err(err)?;
        top.draw(&Text::new(s.to_owned(), (x + 16, 40), font.clone()))
            .map_err(err)?;
        let (w, _) = top.estimate_text_size(s, &font).map_err(err)?;
        x += 16 + w as i32 + 28;
    }
    let scene_names = scenes(rows);
    let bands = body.split_evenly((scene_names.len().max(1), 1));
    for (scene, band) in scene_names.iter().zip(&bands) {
        let own: Vec<Row> = rows.iter().filter(|r| r.scene == *scene).cloned().collect();
        let thetas: Vec<String> = {
            let mut t: Vec<f32> = own.iter().map(|r| r.theta).collect();
            t.sort_by(f32::total_cmp);
            t.dedup();
            t.iter().map(|x| format!("{x}")).collect()
        };
        let data = averaged(&own);
        let panels = band.split_evenly((1, 3));
        let label = format!("{scene} (θ {})", thetas.join(", "));
        panel(
            &panels[0],
            &names,
            &data,
            &format!("{label}: against mean fetches"),
            "mean fetches per relief pixel (height or cone + depth map or pyramid)",
            |p| Some(p.fetches),
            false,
        )?;
        panel(
            &panels[1],
            &names,
            &data,
            &format!("{scene}: against GPU time"),
            "GPU ms per frame (median)",
            |p| p.gpu_ms,
            false,
        )?;
        panel(
            &panels[2],
            &names,
            &data,
            &format!("{scene}: baked data against memory"),
            "bytes of depth maps, min pyramid or cone map (log)",
            |p| Some(p.memory),
            true,
        )?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Registers the bundled font: plotters measures text with it for both backends.
fn register_font() -> Result<()> {
    static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
    // Registering twice is harmless (the map entry is replaced).
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the bundled font assets/fonts/DejaVuSans.ttf is not a font"))
}

pub fn svg(rows: &[Row]) -> Result<String> {
    register_font()?;
    let mut buf = String::new();
    draw(
        SVGBackend::with_string(&mut buf, size(rows)).into_drawing_area(),
        rows,
    )?;
    Ok(buf)
}

pub fn png(rows: &[Row]) -> Result<Vec<u8>> {
    register_font()?;
    let (w, h) = size(rows);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(
        BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area(),
        rows,
    )?;
    let img = image::RgbImage::from_raw(w, h, rgb).ok_or_else(|| anyhow!("chart buffer size"))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| anyhow!("encoding tradeoff.png: {e}"))?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::pareto;

    #[test]
    fn pareto_keeps_the_non_dominated() {
        let f = pareto(vec![
            (3.0, 0.1),
            (1.0, 0.5),
            (2.0, 0.6),
            (4.0, 0.01),
            (5.0, 0.02),
        ]);
        assert_eq!(f, vec![(1.0, 0.5), (3.0, 0.1), (4.0, 0.01)]);
    }
}
