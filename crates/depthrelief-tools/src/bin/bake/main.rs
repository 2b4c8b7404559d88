//! `bake`: bakes the depth maps of a height map (paper 3.1 and 3.3) and saves them as a DRDM
//! file (`depthrelief::bake::format`), for `render --bake FILE` and the renderers to come; with
//! `--data pyramid|cones|relaxed-cones`, the baked data of the peers instead (the min pyramid of
//! `maxmip`, the cone maps of `cone` and `relaxed-cone`), as a DRBK file
//! (`depthrelief::bake::baked::file`), for `render --baked FILE`.
//!
//! ```text
//! cargo run --release -p depthrelief-tools --bin bake -- --height builtin:pyramids --out pyramids.drdm
//! ```
//!
//! See this tool's `README.md` for the flags. The file is written atomically and only once
//! the bake has succeeded, so a failed run leaves no file (and never a partial one).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use depthrelief::bake::auto::AutoBudget;
use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid};
use depthrelief::bake::{format, Addressing, Bake, BitDepth, HeightField};
use depthrelief_tools::args::{
    default_oversample, parse_bits, parse_depth_scale, parse_dirs, parse_height, Dirs, HeightSource,
};

/// Progress updates on a terminal (`\r`-rewritten line) and in a log (one line each).
const TERMINAL_UPDATES: usize = 20;
const LOG_UPDATES: usize = 4;

/// Bakes the depth maps of a height map and saves them as a DRDM file.
///
/// A bake is tied to its height map (content hash and size), its depth scale and its addressing
/// mode: `render --bake FILE` refuses it for anything else.
#[derive(Debug, Parser)]
#[command(name = "bake", version)]
struct Args {
    /// Height map: a PNG (8/16-bit) or OpenEXR file, or `builtin:NAME` (pyramids, bricks,
    /// bumps, thin-walls, spikes, terraces; 256 x 256).
    #[arg(long, value_name = "FILE|builtin:NAME", default_value = "builtin:pyramids", value_parser = parse_height)]
    height: HeightSource,

    /// Read the height map file as depth (white = deep) instead of height (white = high).
    /// Built-ins are depth already and ignore it.
    #[arg(long)]
    depth_input: bool,

    /// Relief depth in uv units (> 0) the maps are baked for.
    #[arg(long, value_name = "S", default_value = "0.1", value_parser = parse_depth_scale, allow_negative_numbers = true)]
    depth_scale: f32,

    /// Depth-map sampling directions: azimuth x polar bins.
    #[arg(long, value_name = "AxP", default_value = "32x16", value_parser = parse_dirs)]
    dirs: Dirs,

    /// Depth-map resolution R (R x R per direction). The bake runs at R * 2^k, the largest such
    /// size not above max(512, R), unless --oversample says otherwise.
    #[arg(long, value_name = "R", default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    maps: u32,

    /// Oversampled bake resolution: R times a power of two, at most 8192 (default: see --maps).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=8192))]
    oversample: Option<u32>,

    /// Bits per stored depth-map texel.
    #[arg(long, value_name = "8|16", default_value = "8", value_parser = parse_bits)]
    bits: BitDepth,

    /// Clamp-to-edge addressing of the height map and the depth maps (default: wrap, tiling).
    #[arg(long)]
    clamp: bool,

    /// Choose the directions, resolution and bits with `Bake::auto`: the smallest set whose
    /// wrong-surface share stays within 0.5 pp of relief mapping's at 32 + 6 steps in every
    /// sampled view angle up to --theta-max, among those within 5 % of the fewest fetches
    /// (prints what it chose and why).
    #[arg(long, conflicts_with_all = ["dirs", "maps", "oversample", "bits"])]
    auto: bool,

    /// With --auto: search the reduced candidate set (directions up to 32x16, maps up to 64²;
    /// `AutoBudget::quick`), about a quarter of the time.
    #[arg(long, requires = "auto")]
    auto_quick: bool,

    /// With --auto: the largest view angle from the normal the scene presents, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 80.0, requires = "auto", value_parser = parse_theta_max)]
    theta_max: f32,

    /// What to bake: `depthmaps` (the paper's, a DRDM file), or for the peers a DRBK file:
    /// `pyramid` (the min pyramid of maxmip), `cones` (conservative cone map of cone),
    /// `relaxed-cones` (relaxed cone map of relaxed-cone). The peers' data does not depend on
    /// the depth scale or the direction flags.
    #[arg(long, value_name = "KIND", default_value = "depthmaps", value_parser = ["depthmaps", "pyramid", "cones", "relaxed-cones"])]
    data: String,

    /// With `--data relaxed-cones`: `exact` (Bán et al.'s relaxed cones) or `original`
    /// (Policarpo & Oliveira's generator).
    #[arg(long, value_name = "exact|original", default_value = "exact", value_parser = ["exact", "original"])]
    cone_generator: String,

    /// The file to write (replaced atomically if it exists): DRDM for depth maps, DRBK for the
    /// others.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

fn parse_theta_max(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if (0.0..=89.0).contains(&t) => Ok(t),
        _ => Err(format!("'{s}' is not an angle in 0..=89")),
    }
}

/// Reports bake progress on stderr at most `updates` times, in increasing order, whatever order
/// the worker threads finish their directions in.
struct ProgressLine {
    terminal: bool,
    step: usize,
    shown: Mutex<usize>,
}

impl ProgressLine {
    fn new(total: usize) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let updates = if terminal {
            TERMINAL_UPDATES
        } else {
            LOG_UPDATES
        };
        Self {
            terminal,
            step: total.div_ceil(updates).max(1),
            shown: Mutex::new(0),
        }
    }

    /// As [`ProgressLine::report`], for a build that counts rows.
    fn report_rows(&self, done: usize, total: usize) {
        self.report_what(done, total, "rows");
    }

    fn report(&self, done: usize, total: usize) {
        self.report_what(done, total, "directions");
    }

    fn report_what(&self, done: usize, total: usize, what: &str) {
        if done != total && !done.is_multiple_of(self.step) {
            return;
        }
        let mut shown = self.shown.lock().unwrap_or_else(|e| e.into_inner());
        if done <= *shown {
            return;
        }
        *shown = done;
        let mut err = std::io::stderr().lock();
        // Progress is best effort: a closed stderr must not stop the bake.
        let _ = if self.terminal {
            let end = if done == total { "\n" } else { "" };
            write!(err, "\rbaking: {done}/{total} {what}{end}")
        } else {
            writeln!(err, "baking: {done}/{total} {what}")
        };
        let _ = err.flush();
    }
}

/// Refuses, before the bake, an `--out` that cannot be written: a folder, or a file in a folder
/// that does not exist (nothing is created).
fn check_out(out: &Path) -> Result<()> {
    if out.as_os_str().is_empty() {
        anyhow::bail!("--out: empty path");
    }
    if out.is_dir() {
        anyhow::bail!("--out {}: is a folder, expected a file", out.display());
    }
    match out.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(dir) if !dir.is_dir() => anyhow::bail!(
            "--out {}: folder {} does not exist",
            out.display(),
            dir.display()
        ),
        _ => Ok(()),
    }
}

/// `--data pyramid|cones|relaxed-cones`: the peers' baked data, saved as a DRBK file.
fn bake_peer_data(args: &Args, field: &HeightField) -> Result<()> {
    let t = Instant::now();
    let (what, bytes, gpu_bytes) = match args.data.as_str() {
        "pyramid" => {
            let p = MinPyramid::build(field);
            p.save(&args.out)
                .with_context(|| format!("--out {}", args.out.display()))?;
            ("min pyramid".to_owned(), p.to_bytes().len(), p.byte_size())
        }
        kind => {
            let (kind, generator) = if kind == "cones" {
                (ConeKind::Conservative, ConeGenerator::Exact)
            } else {
                let g =
                    ConeGenerator::from_name(&args.cone_generator).context("--cone-generator")?;
                (ConeKind::Relaxed, g)
            };
            let rows = field.height() as usize;
            let progress = ProgressLine::new(rows);
            let c = ConeMap::build_with_progress(field, kind, generator, &|done, total| {
                progress.report_rows(done, total)
            });
            c.save(&args.out)
                .with_context(|| format!("--out {}", args.out.display()))?;
            (
                format!("{} cone map ({} generator)", kind.name(), generator.name()),
                c.to_bytes().len(),
                c.byte_size(),
            )
        }
    };
    println!(
        "bake: {what} of {} {}x{} ({} addressing): {gpu_bytes} bytes on the GPU ({bytes} on disk), {:.1} ms -> {}",
        args.height.name(),
        field.width(),
        field.height(),
        field.addressing().name(),
        t.elapsed().as_secs_f64() * 1e3,
        args.out.display()
    );
    Ok(())
}

fn main() -> Result<()> {
    let args = Args::parse();
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let bake = Bake::new(args.depth_scale)
        .directions(args.dirs.azimuth, args.dirs.polar)
        .resolution(args.maps)
        .oversample(oversample)
        .bits(args.bits);
    bake.validate()
        .context("depth maps (--dirs, --maps, --oversample)")?;
    check_out(&args.out)?;

    let addressing = if args.clamp {
        Addressing::Clamp
    } else {
        Addressing::Wrap
    };
    let field = args
        .height
        .load(args.depth_input)?
        .with_addressing(addressing);
    if args.data != "depthmaps" {
        if args.auto {
            anyhow::bail!("--auto chooses depth maps: it needs --data depthmaps");
        }
        return bake_peer_data(&args, &field);
    }

    let t = Instant::now();
    let set = if args.auto {
        let budget = if args.auto_quick {
            AutoBudget::quick()
        } else {
            AutoBudget::default()
        }
        .with_theta_range(0.0, args.theta_max);
        eprintln!(
            "choosing a bake: {} candidates over {} view angles up to {}° ...",
            budget.directions.len() * budget.resolutions.len() * budget.bits.len(),
            budget.theta_deg.len(),
            args.theta_max
        );
        let choice = Bake::auto(&field, args.depth_scale, &budget).context("--auto")?;
        eprintln!("{}", choice.reason);
        choice.set
    } else {
        let total = args.dirs.azimuth as usize * args.dirs.polar as usize;
        let progress = ProgressLine::new(total);
        bake.build_with_progress(&field, &|done, total| progress.report(done, total))
            .context("depth maps (--dirs, --maps, --oversample)")?
    };
    let bake_ms = t.elapsed().as_secs_f64() * 1e3;

    format::save(&set, &args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let file_bytes = std::fs::metadata(&args.out).map_or(0, |m| m.len());

    println!(
        "bake: {} on {}x{} ({} addressing, depth scale {}): {}x{} directions, {}² -> {}², {} bits, {} bytes of maps ({} on disk), bake {:.1} ms -> {}",
        args.height.name(),
        field.width(),
        field.height(),
        set.addressing.name(),
        set.depth_scale,
        set.directions.azimuth,
        set.directions.polar,
        set.oversample,
        set.resolution,
        set.bits.bits(),
        set.byte_size(),
        file_bytes,
        bake_ms,
        args.out.display()
    );
    Ok(())
}
