//! Command-line parsing shared by the tools and the viewer: the height-map source, `--dirs AxP`,
//! `--view`/`--light AZ,THETA`, `--depth-scale`, `--bits` and the default oversampled bake
//! resolution, so they all read the same flags the same way. The `parse_*` functions are clap
//! value parsers: each returns the value or the message clap prints after the flag's name.

use std::path::PathBuf;

use anyhow::{Context, Result};
use depthrelief::bake::{
    builtin::Builtin,
    load::{self, Convention},
    BitDepth, HeightField,
};

/// The oversampled bake resolution aimed at (see [`default_oversample`]).
pub const OVERSAMPLE_TARGET: u32 = 512;

/// Where the height field comes from (`--height`).
#[derive(Clone, Debug, PartialEq)]
pub enum HeightSource {
    /// `builtin:NAME`: a built-in height field, built at its default size.
    Builtin(Builtin),
    /// Any other value: an image file, read in the height convention unless asked otherwise.
    File(PathBuf),
}

impl HeightSource {
    /// `builtin:NAME` or the path, as given.
    pub fn name(&self) -> String {
        match self {
            HeightSource::Builtin(b) => format!("builtin:{}", b.name()),
            HeightSource::File(p) => p.display().to_string(),
        }
    }

    /// Builds or loads the field (`depth_input`: read a file as depth, white = deep; built-ins
    /// are depth already). Errors name `--height` and the source.
    pub fn load(&self, depth_input: bool) -> Result<HeightField> {
        match self {
            HeightSource::Builtin(b) => b
                .try_build(b.default_size())
                .with_context(|| format!("--height builtin:{}", b.name())),
            HeightSource::File(path) => {
                let convention = if depth_input {
                    Convention::Depth
                } else {
                    Convention::Height
                };
                load::load(path, convention).with_context(|| format!("--height {}", path.display()))
            }
        }
    }
}

/// Depth-map sampling directions (`--dirs AxP`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dirs {
    /// Directions around the normal (`A`), at least 1.
    pub azimuth: u32,
    /// Directions from the normal to the horizon (`P`), at least 1.
    pub polar: u32,
}

/// `--height`: `builtin:NAME` (one of [`Builtin::ALL`]) or a non-empty path.
pub fn parse_height(s: &str) -> Result<HeightSource, String> {
    if let Some(name) = s.strip_prefix("builtin:") {
        let names: Vec<&str> = Builtin::ALL.iter().map(|b| b.name()).collect();
        return Builtin::from_name(name)
            .map(HeightSource::Builtin)
            .ok_or_else(|| format!("unknown built-in '{name}' (known: {})", names.join(", ")));
    }
    if s.is_empty() {
        return Err("empty path".into());
    }
    Ok(HeightSource::File(PathBuf::from(s)))
}

/// `s` split at the first `sep`, each side trimmed; without `sep`, the error "expected
/// {what}".
pub fn parse_pair<'a>(s: &'a str, sep: char, what: &str) -> Result<(&'a str, &'a str), String> {
    s.split_once(sep)
        .map(|(a, b)| (a.trim(), b.trim()))
        .ok_or_else(|| format!("expected {what}"))
}

/// `AZ,THETA`: two finite angles in degrees (`--view`, `--light`), as given (each flag checks
/// its own range).
pub fn parse_angles(s: &str) -> Result<(f32, f32), String> {
    let (a, t) = parse_pair(s, ',', "AZ,THETA in degrees, e.g. 0,45")?;
    let angle = |x: &str| -> Result<f32, String> {
        let v: f32 = x.parse().map_err(|_| format!("'{x}' is not a number"))?;
        if !v.is_finite() {
            return Err(format!("'{x}' is not finite"));
        }
        Ok(v)
    };
    Ok((angle(a)?, angle(t)?))
}

/// `--dirs AxP` (`x` in either case): two whole numbers of at least 1, at most 65536
/// directions in all.
pub fn parse_dirs(s: &str) -> Result<Dirs, String> {
    let (a, p) = parse_pair(&s.to_ascii_lowercase(), 'x', "AxP, e.g. 32x16")
        .map(|(a, b)| (a.to_owned(), b.to_owned()))?;
    let count = |t: &str| -> Result<u32, String> {
        let v: u32 = t
            .parse()
            .map_err(|_| format!("'{t}' is not a whole number"))?;
        if v == 0 {
            return Err("each count must be at least 1".into());
        }
        Ok(v)
    };
    let (azimuth, polar) = (count(&a)?, count(&p)?);
    if u64::from(azimuth) * u64::from(polar) > 65536 {
        return Err(format!(
            "{azimuth}x{polar} is {} directions, at most 65536",
            u64::from(azimuth) * u64::from(polar)
        ));
    }
    Ok(Dirs { azimuth, polar })
}

/// `--depth-scale`: a finite number above 0.
pub fn parse_depth_scale(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err("must be finite and > 0".into());
    }
    Ok(v)
}

/// `--bits`: 8 or 16.
pub fn parse_bits(s: &str) -> Result<BitDepth, String> {
    s.trim()
        .parse::<u32>()
        .ok()
        .and_then(BitDepth::from_bits)
        .ok_or_else(|| "must be 8 or 16".into())
}

/// The default oversampled resolution for `--maps R`: `R · 2^k`, the largest not above
/// `max(512, R)`.
pub fn default_oversample(resolution: u32) -> u32 {
    let cap = OVERSAMPLE_TARGET.max(resolution);
    let mut o = resolution;
    while o * 2 <= cap {
        o *= 2;
    }
    o
}
