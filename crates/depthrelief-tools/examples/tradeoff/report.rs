//! `tradeoff.csv` and `report.md`.

use anyhow::{Context, Result};
use std::fmt::Write as _;

use depthrelief::bake::methods::MethodId;

use crate::sweep::{self, Series, DEPTHMAP_SAFE};
use crate::{Row, RunInfo};

/// The wrong-surface share a setting must reach to count in the report.
pub const WRONG_LIMIT: f64 = 0.01;

pub fn csv(rows: &[Row]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).context("tradeoff.csv")?;
    }
    let bytes = w.into_inner().context("tradeoff.csv")?;
    String::from_utf8(bytes).context("tradeoff.csv")
}

/// The (scene, θ) pairs in row order.
fn views(rows: &[Row]) -> Vec<(&'static str, f32)> {
    let mut out: Vec<(&'static str, f32)> = Vec::new();
    for r in rows {
        if !out.contains(&(r.scene, r.theta)) {
            out.push((r.scene, r.theta));
        }
    }
    out
}

/// The wrong-surface limits tried, in order, for views where relief never reaches 1 %.
const LIMITS: [f64; 6] = [WRONG_LIMIT, 0.02, 0.05, 0.10, 0.20, 0.50];

/// The cheapest row of a series at one view with wrong-surface ≤ 1 %, by mean fetches (height
/// plus depth-map), ties by GPU ms.
pub fn cheapest<'a>(rows: &'a [Row], scene: &str, theta: f32, series: &str) -> Option<&'a Row> {
    cheapest_at(rows, scene, theta, series, WRONG_LIMIT)
}

/// As [`cheapest`] with wrong-surface ≤ `limit`.
fn cheapest_at<'a>(
    rows: &'a [Row],
    scene: &str,
    theta: f32,
    series: &str,
    limit: f64,
) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.scene == scene && r.theta == theta && r.method == series)
        .filter(|r| r.wrong_surface_share <= limit)
        .min_by(|a, b| {
            a.mean_fetches
                .total_cmp(&b.mean_fetches)
                .then(a.gpu_ms.unwrap_or(0.0).total_cmp(&b.gpu_ms.unwrap_or(0.0)))
        })
}

fn most_accurate<'a>(rows: &'a [Row], scene: &str, theta: f32, series: &str) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.scene == scene && r.theta == theta && r.method == series)
        .min_by(|a, b| a.wrong_surface_share.total_cmp(&b.wrong_surface_share))
}

fn ms(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.2}"))
}

/// Bake milliseconds: whole above 10 ms, one decimal below (the pyramid's few ms, a small cone
/// map's), `–` for none.
fn bake_ms(x: Option<f64>) -> String {
    match x {
        None => "–".into(),
        Some(v) if v == 0.0 || v >= 10.0 => format!("{v:.0}"),
        Some(v) => format!("{v:.1}"),
    }
}

/// One line of the report's list of series: its name, what it is and what its two counters
/// count (the registry's `counters` of its method).
fn series_line(s: &Series) -> String {
    let info = s.id.info();
    let of = match s.variant {
        Some(_) => format!(" (a setting of `{}`)", s.id.name()),
        None => String::new(),
    };
    let fetches = match info.counters.baked {
        Some(baked) => format!("{} + {baked} fetches", info.counters.height),
        None => format!("{} fetches + 0", info.counters.height),
    };
    format!("- `{}`{of}: {}; counted: {fetches}.", s.name, s.summary())
}

fn bytes(n: usize) -> String {
    if n == 0 {
        "0".into()
    } else if n >= 1 << 20 {
        format!("{:.1} MiB", n as f64 / f64::from(1u32 << 20))
    } else {
        format!("{:.1} KiB", n as f64 / 1024.0)
    }
}

pub fn markdown(rows: &[Row], info: &RunInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Speed against accuracy\n");
    let _ = writeln!(
        s,
        "Made by `cargo run --release -p depthrelief-tools --example tradeoff -- {}` ({} sweep) in {:.0} s (bakes \
         {:.0} s, CPU traces {:.0} s, GPU {:.0} s, `Bake::auto` {:.0} s): {} points, {}×{} pixels per view, depth scale {}. Fetches and errors are the CPU \
         reference's on every relief pixel of the view, against the exact intersector; GPU ms \
         is the median of {} alternated rounds on {} (timestamp queries). Memory is the bytes \
         of the baked data a method reads (its registry `reads`: depth maps, min pyramid, safe \
         starts, cone map, the last at 8 bytes a texel, `Rg32Float` depth and ratio), and bake \
         ms the time it took to make (the pyramid's: the median of {} builds; any other \
         piece's: one build, timed once per scene); a method that reads none bakes nothing \
         (0). The height map, the same for every method, is not counted. On the \
         sphere (`default`) θ is the camera's latitude; on the planes it is the view's angle \
         from the normal. Wrong surface: more than one texel or 0.05 in depth from the exact \
         hit (`docs/method.md` §5).\n",
        info.command,
        if info.quick { "quick" } else { "full" },
        info.seconds,
        info.phases[0],
        info.phases[1],
        info.phases[2],
        info.auto.iter().map(|a| a.2).sum::<f64>(),
        rows.len(),
        info.size.0,
        info.size.1,
        info.depth_scale,
        info.frames,
        info.adapter.as_deref().unwrap_or("no GPU (not timed)"),
        crate::PYRAMID_BUILDS
    );

    // The acceptance figure first.
    let _ = writeln!(
        s,
        "## Depth maps against relief at wrong-surface ≤ 1 %\n\nFor each view, the cheapest \
         setting (fewest mean fetches) of relief mapping, of the paper's depth-map method \
         (`depthmap`) and of our conservative variant (`depthmap-safe`) that keeps the \
         wrong-surface share at or under the limit, and their height fetches as a share of \
         relief's. The limit is 1 %; where no relief setting of the sweep reaches 1 % (grazing \
         views of the rocks and the cube: the linear search misses thin features at any step \
         count swept), it is the smallest of 2, 5, 10, 20, 50 % that relief reaches, marked \
         with *.\n"
    );
    let _ = writeln!(
        s,
        "| scene | θ | limit | relief | fetches | depthmap | height (+ map) fetches | share \
         | depthmap-safe | height (+ map) fetches | share | GPU ms relief / depthmap / safe |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    let relief = MethodId::Relief.name();
    let depthmap = MethodId::DepthMap.name();
    for (scene, theta) in views(rows) {
        let limit = LIMITS
            .iter()
            .copied()
            .find(|&l| cheapest_at(rows, scene, theta, relief, l).is_some());
        let Some(limit) = limit else { continue };
        let rel = cheapest_at(rows, scene, theta, relief, limit);
        let mut cells = Vec::new();
        let mut gpu = vec![ms(rel.and_then(|r| r.gpu_ms))];
        for series in [depthmap, DEPTHMAP_SAFE] {
            let d = cheapest_at(rows, scene, theta, series, limit);
            cells.push(match (rel, d) {
                (Some(r), Some(d)) => format!(
                    "`{}` | {:.2} (+{:.0}) | {:.1} %",
                    d.params,
                    d.mean_height_fetches,
                    d.mean_depthmap_fetches,
                    100.0 * d.mean_height_fetches / r.mean_height_fetches
                ),
                _ => "none | – | –".into(),
            });
            gpu.push(ms(d.and_then(|d| d.gpu_ms)));
        }
        let _ = writeln!(
            s,
            "| {scene} | {theta} | {:.0} %{} | {} | {} | {} | {} | {} |",
            100.0 * limit,
            if limit > WRONG_LIMIT { "*" } else { "" },
            rel.map_or("–".into(), |r| format!("`{}`", r.params)),
            rel.map_or("–".into(), |r| format!("{:.2}", r.mean_height_fetches)),
            cells[0],
            cells[1],
            gpu.join(" / ")
        );
    }

    // Per view, every series.
    let series = sweep::series();
    let _ = writeln!(
        s,
        "\n## The cheapest setting of each method at wrong-surface ≤ 1 %\n\nFetches: the \
         means per relief pixel of a method's two counters, its height-texture fetches + its \
         baked-data fetches. A method none of whose settings reaches ≤ 1 % is said so, with \
         its most accurate setting. The series, from the method registry and the sweep's \
         variants:\n"
    );
    for sr in &series {
        let _ = writeln!(s, "{}", series_line(sr));
    }
    let _ = writeln!(s);
    for (scene, theta) in views(rows) {
        let _ = writeln!(s, "### {scene}, θ = {theta}°\n");
        let _ = writeln!(
            s,
            "| method | setting | fetches | GPU ms | memory | bake ms | mean err (texels) | \
             p99 err | wrong surface |"
        );
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
        for series in series.iter().map(|sr| sr.name) {
            match cheapest(rows, scene, theta, series) {
                Some(r) => {
                    let _ = writeln!(
                        s,
                        "| {series} | `{}` | {:.2} + {:.0} | {} | {} | {} | {:.3} | {:.3} | \
                         {:.3} % |",
                        r.params,
                        r.mean_height_fetches,
                        r.mean_depthmap_fetches,
                        ms(r.gpu_ms),
                        bytes(r.memory_bytes),
                        bake_ms(r.bake_ms),
                        r.mean_err_texels,
                        r.p99_err_texels,
                        100.0 * r.wrong_surface_share
                    );
                }
                None => {
                    if let Some(b) = most_accurate(rows, scene, theta, series) {
                        let _ = writeln!(
                            s,
                            "| {series} | none reaches ≤ 1 %; the most accurate: `{}` | {:.2} + \
                             {:.0} | {} | {} | – | {:.3} | {:.3} | {:.3} % |",
                            b.params,
                            b.mean_height_fetches,
                            b.mean_depthmap_fetches,
                            ms(b.gpu_ms),
                            bytes(b.memory_bytes),
                            b.mean_err_texels,
                            b.p99_err_texels,
                            100.0 * b.wrong_surface_share
                        );
                    }
                }
            }
        }
        let _ = writeln!(s);
    }

    // Bake::auto.
    if !info.auto.is_empty() {
        let _ = writeln!(
            s,
            "## Bakes sized to the scene (`Bake::auto`)\n\nThe smallest depth-map set whose \
             wrong-surface share stays within 0.5 pp of relief mapping's (same 32 linear + 6 \
             binary steps) in every sampled view angle, among those within 5 % of the fewest \
             fetches. Planes: view angles 0° to 80°; the sphere: the same set (it shows all of \
             them).{}\n",
            if info.quick {
                " Quick run: candidates up to 32×16 directions and 64²."
            } else {
                ""
            }
        );
        for (scene, choice, secs) in &info.auto {
            match choice {
                Ok(c) => {
                    let _ = writeln!(s, "- **{scene}** ({secs:.1} s): {}", c.reason);
                }
                Err(e) => {
                    let _ = writeln!(s, "- **{scene}** ({secs:.1} s): no choice: {e}");
                }
            }
        }
        let _ = writeln!(s);
        for (scene, choice, _) in &info.auto {
            let Ok(c) = choice else { continue };
            let _ = writeln!(
                s,
                "<details><summary>{scene}: all {} candidates</summary>\n",
                c.candidates.len()
            );
            let _ = writeln!(
                s,
                "| dirs | maps | bits | memory | fetches | wrong surface | worst excess over \
                 relief | within budget |"
            );
            let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- |");
            for k in &c.candidates {
                let _ = writeln!(
                    s,
                    "| {}x{} | {} | {} | {} | {:.2} | {:.3} % | {:+.3} pp | {} |",
                    k.directions.azimuth,
                    k.directions.polar,
                    k.resolution,
                    k.bits.bits(),
                    bytes(k.memory_bytes),
                    k.mean_fetches,
                    100.0 * k.wrong_surface_share,
                    100.0 * k.max_excess_wrong_share,
                    if k.within_budget { "yes" } else { "no" }
                );
            }
            let _ = writeln!(
                s,
                "\nRelief over the same rays: {:.2} fetches, {:.3} % wrong surface.\n</details>\n",
                c.relief_mean_fetches,
                100.0 * c.relief_wrong_surface_share
            );
        }
    }

    // The paper's 192 KB.
    let k192: Vec<&Row> = rows
        .iter()
        .filter(|r| r.method == depthmap && r.linear == Some(32) && r.binary == Some(6))
        .filter(|r| r.memory_bytes == 192 * 1024 || r.params.contains("dirs=32x16 maps=32 bits=8"))
        .collect();
    if !k192.is_empty() {
        let _ = writeln!(
            s,
            "## The paper's 192 KB\n\n32 × 16 directions of 32² 8-bit maps are 512 KiB. 192 KB = \
             196 608 bytes = 192 maps of 32² at 8 bits, the size of one 256² RGB texture: \
             16 × 12, 24 × 8 or 32 × 6 directions. At 32 linear + 6 binary steps, against \
             relief mapping at the same steps:\n"
        );
        let _ = writeln!(
            s,
            "| scene | θ | dirs | memory | fetches (share of relief's) | wrong surface (relief) \
             | GPU ms (relief) | relief / depthmap GPU time |"
        );
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- |");
        for r in k192 {
            let rel = rows.iter().find(|x| {
                x.scene == r.scene
                    && x.theta == r.theta
                    && x.method == relief
                    && x.linear == Some(32)
                    && x.binary == Some(6)
            });
            let Some(rel) = rel else { continue };
            let speed = match (rel.gpu_ms, r.gpu_ms) {
                (Some(a), Some(b)) => format!("{:.2}×", a / b),
                _ => "–".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2} ({:.1} %) | {:.3} % ({:.3} %) | {} ({}) | {speed} |",
                r.scene,
                r.theta,
                r.dirs.as_deref().unwrap_or("–"),
                bytes(r.memory_bytes),
                r.mean_fetches,
                100.0 * r.mean_height_fetches / rel.mean_height_fetches,
                100.0 * r.wrong_surface_share,
                100.0 * rel.wrong_surface_share,
                ms(r.gpu_ms),
                ms(rel.gpu_ms),
            );
        }
        let _ = writeln!(s);
    }
    s
}
