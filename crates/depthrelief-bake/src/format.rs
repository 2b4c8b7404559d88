//! The file format of a bake: **DRDM**, one [`DepthMapSet`] per file.
//!
//! A file is a fixed 80-byte header, the payload (the stored codes) and an 8-byte trailer. Every
//! integer is **little-endian**; offsets are in bytes from the start of the file.
//!
//! | offset | size | field | meaning |
//! | ---: | ---: | --- | --- |
//! | 0 | 8 | magic | `b"DRDM\0\r\n\x1a"` ([`MAGIC`]; the `\r\n`, `\0` and `^Z` catch text-mode mangling) |
//! | 8 | 4 | version | format version, `u32`, [`VERSION`] = 1 |
//! | 12 | 4 | header length | `u32`, bytes before the payload: [`HEADER_LEN`] = 80 in version 1 |
//! | 16 | 4 | azimuth | `u32`, azimuth bins of [`Directions`], at least 1 |
//! | 20 | 4 | polar | `u32`, polar bins, at least 1; `azimuth · polar` ≤ [`MAX_DIRECTIONS`] |
//! | 24 | 4 | resolution | `u32`, side `R` of every stored map, 1 to [`MAX_RESOLUTION`] |
//! | 28 | 4 | oversample | `u32`, side of the oversampled maps: `R · 2^k`, at most [`MAX_OVERSAMPLE`] |
//! | 32 | 4 | bits | `u32`, bits per code: 8 or 16 ([`BitDepth`]) |
//! | 36 | 4 | addressing | `u32`, 0 = wrap, 1 = clamp ([`Addressing`]) |
//! | 40 | 4 | depth scale | `f32` bit pattern, finite and > 0 |
//! | 44 | 4 | height width | `u32`, width of the height field baked, 1 to [`MAX_DIMENSION`] |
//! | 48 | 4 | height height | `u32`, its height, 1 to [`MAX_DIMENSION`] (and `W · H` ≤ the height-field texel cap) |
//! | 52 | 8 | height hash | `u64`, [`HeightField::content_hash`] of the field baked |
//! | 60 | 4 | layer order | `u32`, [`LAYER_ORDER_POLAR_MAJOR`] = 0: layer `= polar_bin · azimuth + azimuth_bin` (see [`crate::directions`]) |
//! | 64 | 8 | payload length | `u64`, bytes of payload `P`; must equal `azimuth · polar · R² · bits / 8` |
//! | 72 | 8 | header checksum | `u64`, XXH3-64 (seed 0) of bytes `0..72` |
//! | 80 | `P` | payload | the codes, layer-major, then row (row 0 first), then column; 16-bit codes little-endian |
//! | 80 + `P` | 8 | payload checksum | `u64`, XXH3-64 (seed 0) of the payload bytes `80..80 + P` |
//!
//! The file is exactly `80 + P + 8` bytes: anything after the payload checksum is refused. The
//! total stored texels `azimuth · polar · R²` are capped at [`MAX_TEXELS`] (2^30), so a valid
//! payload is at most 2 GiB and a valid file at most [`MAX_FILE_LEN`] bytes.
//!
//! The encoding is canonical: every field is determined by the [`DepthMapSet`], so a file that
//! [`from_bytes`] accepts is byte-identical to [`to_bytes`] of what it returns.
//!
//! ## Reading
//!
//! [`from_bytes`] checks, in this order, and stops at the first failure: the magic
//! ([`FormatError::BadMagic`], or [`FormatError::Truncated`] for a file shorter than the magic
//! that starts like it), the version ([`FormatError::UnsupportedVersion`]), that the whole header
//! is present ([`FormatError::Truncated`]), the header checksum ([`FormatError::Corrupt`]), every
//! header field in table order ([`FormatError::InvalidField`]), the payload length against the
//! parameters (checked arithmetic, [`FormatError::InvalidField`]), the file length against the
//! payload length ([`FormatError::Truncated`], or [`FormatError::InvalidField`] for trailing
//! bytes) and the payload checksum ([`FormatError::Corrupt`]). Only then is memory allocated: one
//! buffer of exactly the payload length, which by then is known to be no larger than the input.
//! No input makes it panic.

use crate::atomic::write_bytes_atomic;
use crate::bake::{BakeError, BitDepth, DepthData, DepthMapSet};
use crate::directions::Directions;
use crate::height::{Addressing, HeightField, MAX_DIMENSION};
use std::io::Read;
use std::path::Path;
use thiserror::Error;

/// The 8 bytes every DRDM file starts with.
pub const MAGIC: [u8; 8] = *b"DRDM\0\r\n\x1a";
/// The format version this module writes and reads.
pub const VERSION: u32 = 1;
/// Bytes before the payload (the header, its checksum included).
pub const HEADER_LEN: usize = 80;
/// Bytes after the payload (the payload checksum).
pub const TRAILER_LEN: usize = 8;
/// Layer order code 0: layer `= polar_bin · azimuth + azimuth_bin`, the only one defined.
pub const LAYER_ORDER_POLAR_MAJOR: u32 = 0;
/// Largest stored resolution accepted.
pub const MAX_RESOLUTION: u32 = 4096;
/// Largest oversampled resolution accepted.
pub const MAX_OVERSAMPLE: u32 = 8192;
/// Largest number of directions (layers) accepted.
pub const MAX_DIRECTIONS: u32 = 65536;
/// Largest number of stored texels (all layers together) accepted.
pub const MAX_TEXELS: u64 = 1 << 30;
/// Largest valid file: [`MAX_TEXELS`] 16-bit codes plus header and trailer.
pub const MAX_FILE_LEN: u64 = HEADER_LEN as u64 + 2 * MAX_TEXELS + TRAILER_LEN as u64;

/// Byte offsets of the fields of the header (see the table in the module docs).
pub mod offset {
    /// Magic, 8 bytes.
    pub const MAGIC: usize = 0;
    /// Format version, `u32`.
    pub const VERSION: usize = 8;
    /// Header length, `u32`.
    pub const HEADER_LEN: usize = 12;
    /// Azimuth bins, `u32`.
    pub const AZIMUTH: usize = 16;
    /// Polar bins, `u32`.
    pub const POLAR: usize = 20;
    /// Stored resolution, `u32`.
    pub const RESOLUTION: usize = 24;
    /// Oversampled resolution, `u32`.
    pub const OVERSAMPLE: usize = 28;
    /// Bits per code, `u32`.
    pub const BITS: usize = 32;
    /// Addressing code, `u32`.
    pub const ADDRESSING: usize = 36;
    /// Depth scale, `f32` bits.
    pub const DEPTH_SCALE: usize = 40;
    /// Height field width, `u32`.
    pub const HEIGHT_WIDTH: usize = 44;
    /// Height field height, `u32`.
    pub const HEIGHT_HEIGHT: usize = 48;
    /// Height field content hash, `u64`.
    pub const HEIGHT_HASH: usize = 52;
    /// Layer order code, `u32`.
    pub const LAYER_ORDER: usize = 60;
    /// Payload length in bytes, `u64`.
    pub const PAYLOAD_LEN: usize = 64;
    /// Header checksum (XXH3-64 of bytes `0..HEADER_CHECKSUM`), `u64`.
    pub const HEADER_CHECKSUM: usize = 72;
    /// First payload byte.
    pub const PAYLOAD: usize = 80;
}

/// Errors of reading or writing a DRDM file; each names the file (or the name given to
/// [`from_bytes`]).
#[derive(Debug, Error)]
pub enum FormatError {
    /// The file could not be read or written.
    #[error("{path}: I/O error: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file does not start with [`MAGIC`]: it is not a depth-map file.
    #[error("{path}: not a DRDM depth-map file (bad magic)")]
    BadMagic {
        /// The file.
        path: String,
    },
    /// The file has a format version this build does not read.
    #[error("{path}: DRDM format version {found} is not supported (this build reads version {supported})")]
    UnsupportedVersion {
        /// The file.
        path: String,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The file ends early.
    #[error("{path}: truncated: {expected} bytes needed, {got} present")]
    Truncated {
        /// The file.
        path: String,
        /// Bytes needed: the header's length while the header is incomplete, else the whole
        /// file's length as the header states it.
        expected: u64,
        /// Bytes present.
        got: u64,
    },
    /// A checksum does not match: the header or the payload was altered.
    #[error("{path}: corrupt {part}: checksum {stored:016x} stored, {computed:016x} computed")]
    Corrupt {
        /// Which part: `"header"` or `"payload"`.
        part: &'static str,
        /// The file.
        path: String,
        /// Checksum stored in the file.
        stored: u64,
        /// Checksum of the bytes present.
        computed: u64,
    },
    /// A header field (with a valid checksum) holds a value out of range or inconsistent with
    /// the rest of the file.
    #[error("{path}: invalid {field} {value} (expected {expected})")]
    InvalidField {
        /// The file.
        path: String,
        /// The field, as named in the format table (or `"trailing bytes"`, `"file size"`).
        field: &'static str,
        /// The value found.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// The bake is valid but was made for another height field, depth scale or addressing.
    #[error("{path}: {source}")]
    Incompatible {
        /// The file.
        path: String,
        /// What differs.
        source: BakeError,
    },
}

/// The checksum used for both the header and the payload: XXH3-64 with seed 0.
#[must_use]
pub fn checksum(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// The payload as stored: the codes' little-endian bytes.
fn payload_len_of(data: &DepthData) -> usize {
    match data {
        DepthData::U8(v) => v.len(),
        DepthData::U16(v) => v.len().saturating_mul(2),
    }
}

fn addressing_code(a: Addressing) -> u32 {
    match a {
        Addressing::Wrap => 0,
        Addressing::Clamp => 1,
    }
}

/// Encodes `set` as a DRDM file (see the module docs).
///
/// The set is not checked: a set whose fields are out of range, or whose data does not match
/// its bit depth and size, encodes to a file that [`from_bytes`] refuses. [`save`] checks.
#[must_use]
pub fn to_bytes(set: &DepthMapSet) -> Vec<u8> {
    let payload_len = payload_len_of(&set.data);
    let mut out = Vec::with_capacity(
        HEADER_LEN
            .saturating_add(payload_len)
            .saturating_add(TRAILER_LEN),
    );
    let put32 = |out: &mut Vec<u8>, x: u32| out.extend_from_slice(&x.to_le_bytes());
    let put64 = |out: &mut Vec<u8>, x: u64| out.extend_from_slice(&x.to_le_bytes());
    out.extend_from_slice(&MAGIC);
    put32(&mut out, VERSION);
    put32(&mut out, HEADER_LEN as u32);
    put32(&mut out, set.directions.azimuth);
    put32(&mut out, set.directions.polar);
    put32(&mut out, set.resolution);
    put32(&mut out, set.oversample);
    put32(&mut out, set.bits.bits());
    put32(&mut out, addressing_code(set.addressing));
    put32(&mut out, set.depth_scale.to_bits());
    put32(&mut out, set.height_width);
    put32(&mut out, set.height_height);
    put64(&mut out, set.height_hash);
    put32(&mut out, LAYER_ORDER_POLAR_MAJOR);
    put64(&mut out, payload_len as u64);
    debug_assert_eq!(out.len(), offset::HEADER_CHECKSUM);
    let header_sum = checksum(&out);
    put64(&mut out, header_sum);
    debug_assert_eq!(out.len(), HEADER_LEN);
    match &set.data {
        DepthData::U8(v) => out.extend_from_slice(v),
        DepthData::U16(v) => {
            for x in v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    let payload_sum = out.get(HEADER_LEN..).map_or(0, checksum);
    put64(&mut out, payload_sum);
    out
}

/// Writes `set` to `path` as a DRDM file, atomically (all or nothing, see
/// [`crate::atomic::write_atomic`]).
///
/// # Errors
/// [`FormatError::InvalidField`] if the set could not be read back (a field out of range, or data
/// that does not match its bit depth or size; nothing is written then), [`FormatError::Io`] if
/// writing fails.
pub fn save(set: &DepthMapSet, path: &Path) -> Result<(), FormatError> {
    let name = path.display().to_string();
    let data_bits = match set.data {
        DepthData::U8(_) => 8,
        DepthData::U16(_) => 16,
    };
    if data_bits != set.bits.bits() {
        return Err(invalid(
            &name,
            "bits",
            set.bits.bits(),
            format!("{data_bits}, the width of the codes held"),
        ));
    }
    let bytes = to_bytes(set);
    // Refuse to write what could not be read back.
    parse(&bytes, &name)?;
    write_bytes_atomic(path, &bytes).map_err(|source| FormatError::Io { path: name, source })
}

/// Reads a DRDM file (see [`from_bytes`]). Reads at most [`MAX_FILE_LEN`] + 1 bytes.
///
/// # Errors
/// [`FormatError::Io`] if the file cannot be read, [`FormatError::InvalidField`] (`file size`)
/// if it is larger than any valid file, else as [`from_bytes`].
pub fn load(path: &Path) -> Result<DepthMapSet, FormatError> {
    let name = path.display().to_string();
    let io = |source| FormatError::Io {
        path: name.clone(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let hint = file
        .metadata()
        .map(|m| m.len().min(MAX_FILE_LEN + 1))
        .unwrap_or(0);
    let mut bytes = Vec::with_capacity(usize::try_from(hint).unwrap_or(0));
    file.take(MAX_FILE_LEN + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_LEN {
        return Err(invalid(
            &name,
            "file size",
            format!("above {MAX_FILE_LEN} bytes"),
            format!("at most {MAX_FILE_LEN} bytes"),
        ));
    }
    from_bytes(&bytes, &name)
}

/// Reads a DRDM file and checks that it was baked for `field` and `depth_scale`
/// ([`DepthMapSet::check_compatible`]): a bake is never used with another height map, depth
/// scale or addressing mode.
///
/// # Errors
/// As [`load`], and [`FormatError::Incompatible`] if the bake does not match.
pub fn load_for(
    path: &Path,
    field: &HeightField,
    depth_scale: f32,
) -> Result<DepthMapSet, FormatError> {
    let set = load(path)?;
    set.check_compatible(field, depth_scale)
        .map_err(|source| FormatError::Incompatible {
            path: path.display().to_string(),
            source,
        })?;
    Ok(set)
}

/// Decodes a DRDM file held in memory; `name` names it in errors. Never panics, and allocates
/// no more than the payload length, only once the file has been checked to hold it.
///
/// # Errors
/// [`FormatError::BadMagic`], [`FormatError::UnsupportedVersion`],
/// [`FormatError::Truncated`], [`FormatError::Corrupt`] or [`FormatError::InvalidField`], in
/// the order given in the module docs.
pub fn from_bytes(bytes: &[u8], name: &str) -> Result<DepthMapSet, FormatError> {
    let (h, payload) = parse(bytes, name)?;
    let data = match h.bits {
        BitDepth::Eight => DepthData::U8(payload.to_vec()),
        BitDepth::Sixteen => DepthData::U16(
            payload
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]]))
                .collect(),
        ),
    };
    Ok(DepthMapSet {
        directions: h.directions,
        resolution: h.resolution,
        oversample: h.oversample,
        depth_scale: h.depth_scale,
        bits: h.bits,
        addressing: h.addressing,
        height_hash: h.height_hash,
        height_width: h.height_width,
        height_height: h.height_height,
        data,
    })
}

/// The checked header fields.
struct Header {
    directions: Directions,
    resolution: u32,
    oversample: u32,
    bits: BitDepth,
    addressing: Addressing,
    depth_scale: f32,
    height_width: u32,
    height_height: u32,
    height_hash: u64,
}

/// Sequential little-endian reads from a byte slice.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u32(&mut self) -> Option<u32> {
        let (a, rest) = self.0.split_first_chunk::<4>()?;
        self.0 = rest;
        Some(u32::from_le_bytes(*a))
    }

    fn u64(&mut self) -> Option<u64> {
        let (a, rest) = self.0.split_first_chunk::<8>()?;
        self.0 = rest;
        Some(u64::from_le_bytes(*a))
    }
}

fn invalid(
    name: &str,
    field: &'static str,
    value: impl std::fmt::Display,
    expected: impl Into<String>,
) -> FormatError {
    FormatError::InvalidField {
        path: name.to_owned(),
        field,
        value: value.to_string(),
        expected: expected.into(),
    }
}

/// Checks everything (header, sizes, both checksums) without allocating, and returns the
/// header and the payload bytes.
fn parse<'a>(bytes: &'a [u8], name: &str) -> Result<(Header, &'a [u8]), FormatError> {
    let got = bytes.len() as u64;
    let truncated = |expected: u64| FormatError::Truncated {
        path: name.to_owned(),
        expected,
        got,
    };
    let bad_magic = || FormatError::BadMagic {
        path: name.to_owned(),
    };

    // Magic and version, readable before the whole header is.
    let Some((magic, rest)) = bytes.split_first_chunk::<8>() else {
        return Err(if MAGIC.starts_with(bytes) {
            truncated(HEADER_LEN as u64)
        } else {
            bad_magic()
        });
    };
    if *magic != MAGIC {
        return Err(bad_magic());
    }
    let version = Reader(rest)
        .u32()
        .ok_or_else(|| truncated(HEADER_LEN as u64))?;
    if version != VERSION {
        return Err(FormatError::UnsupportedVersion {
            path: name.to_owned(),
            found: version,
            supported: VERSION,
        });
    }

    // The whole header and its checksum.
    let Some((head, after)) = bytes.split_first_chunk::<HEADER_LEN>() else {
        return Err(truncated(HEADER_LEN as u64));
    };
    let Some((sealed, stored)) = head.split_last_chunk::<8>() else {
        return Err(truncated(HEADER_LEN as u64));
    };
    let stored = u64::from_le_bytes(*stored);
    let computed = checksum(sealed);
    if stored != computed {
        return Err(FormatError::Corrupt {
            part: "header",
            path: name.to_owned(),
            stored,
            computed,
        });
    }

    // The fields, in table order.
    let mut r = Reader(sealed.get(offset::HEADER_LEN..).unwrap_or_default());
    let mut next32 = || r.u32().ok_or_else(|| truncated(HEADER_LEN as u64));
    let header_len = next32()?;
    let azimuth = next32()?;
    let polar = next32()?;
    let resolution = next32()?;
    let oversample = next32()?;
    let bits = next32()?;
    let addressing = next32()?;
    let depth_scale = f32::from_bits(next32()?);
    let height_width = next32()?;
    let height_height = next32()?;
    let height_hash = r.u64().ok_or_else(|| truncated(HEADER_LEN as u64))?;
    let layer_order = r.u32().ok_or_else(|| truncated(HEADER_LEN as u64))?;
    let payload_len = r.u64().ok_or_else(|| truncated(HEADER_LEN as u64))?;

    if header_len as usize != HEADER_LEN {
        return Err(invalid(
            name,
            "header length",
            header_len,
            format!("{HEADER_LEN} in version {VERSION}"),
        ));
    }
    let Some(directions) = Directions::try_new(azimuth, polar) else {
        return Err(invalid(
            name,
            "directions",
            format!("{azimuth}x{polar}"),
            format!("each at least 1, at most {MAX_DIRECTIONS} in all"),
        ));
    };
    if resolution == 0 || resolution > MAX_RESOLUTION {
        return Err(invalid(
            name,
            "resolution",
            resolution,
            format!("1 to {MAX_RESOLUTION}"),
        ));
    }
    if oversample < resolution
        || oversample % resolution != 0
        || !(oversample / resolution).is_power_of_two()
        || oversample > MAX_OVERSAMPLE
    {
        return Err(invalid(
            name,
            "oversample",
            oversample,
            format!("the resolution {resolution} times a power of two, at most {MAX_OVERSAMPLE}"),
        ));
    }
    let Some(bits) = BitDepth::from_bits(bits) else {
        return Err(invalid(name, "bits", bits, "8 or 16"));
    };
    let addressing = match addressing {
        0 => Addressing::Wrap,
        1 => Addressing::Clamp,
        other => return Err(invalid(name, "addressing", other, "0 (wrap) or 1 (clamp)")),
    };
    if !(depth_scale.is_finite() && depth_scale > 0.0) {
        return Err(invalid(
            name,
            "depth scale",
            depth_scale,
            "a finite number > 0",
        ));
    }
    for (field, v) in [
        ("height width", height_width),
        ("height height", height_height),
    ] {
        if v == 0 || v > MAX_DIMENSION {
            return Err(invalid(name, field, v, format!("1 to {MAX_DIMENSION}")));
        }
    }
    let height_texels = u64::from(height_width) * u64::from(height_height);
    if height_texels > crate::height::MAX_TEXELS {
        return Err(invalid(
            name,
            "height width",
            format!("{height_width}x{height_height}"),
            format!(
                "at most {} texels in the height field",
                crate::height::MAX_TEXELS
            ),
        ));
    }
    if layer_order != LAYER_ORDER_POLAR_MAJOR {
        return Err(invalid(
            name,
            "layer order",
            layer_order,
            format!("{LAYER_ORDER_POLAR_MAJOR} (polar-major)"),
        ));
    }

    // Sizes, with checked arithmetic, before anything is allocated.
    let texels = u64::from(directions.count())
        .checked_mul(u64::from(resolution))
        .and_then(|t| t.checked_mul(u64::from(resolution)))
        .filter(|&t| t <= MAX_TEXELS);
    let Some(texels) = texels else {
        return Err(invalid(
            name,
            "resolution",
            format!(
                "{resolution} with {} layers",
                u64::from(azimuth) * u64::from(polar)
            ),
            format!("at most {MAX_TEXELS} stored texels in all"),
        ));
    };
    let want = texels.checked_mul(u64::from(bits.bits() / 8));
    if want != Some(payload_len) {
        return Err(invalid(
            name,
            "payload length",
            payload_len,
            format!(
                "{} = {} layers x {resolution}^2 texels x {} bytes",
                want.map_or_else(|| "overflow".to_owned(), |w| w.to_string()),
                directions.count(),
                bits.bits() / 8
            ),
        ));
    }
    let total = payload_len
        .checked_add((HEADER_LEN + TRAILER_LEN) as u64)
        .ok_or_else(|| invalid(name, "payload length", payload_len, "a size that fits"))?;
    if got < total {
        return Err(truncated(total));
    }
    if got > total {
        return Err(invalid(
            name,
            "trailing bytes",
            got - total,
            format!("none: the file ends at byte {total}"),
        ));
    }
    let payload_len = usize::try_from(payload_len)
        .map_err(|_| invalid(name, "payload length", payload_len, "a size that fits"))?;
    let Some((payload, trailer)) = after.split_at_checked(payload_len) else {
        return Err(truncated(total));
    };
    let Some(stored) = trailer.first_chunk::<TRAILER_LEN>() else {
        return Err(truncated(total));
    };
    let stored = u64::from_le_bytes(*stored);
    let computed = checksum(payload);
    if stored != computed {
        return Err(FormatError::Corrupt {
            part: "payload",
            path: name.to_owned(),
            stored,
            computed,
        });
    }
    Ok((
        Header {
            directions,
            resolution,
            oversample,
            bits,
            addressing,
            depth_scale,
            height_width,
            height_height,
            height_hash,
        },
        payload,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bake::Bake;

    fn field() -> HeightField {
        HeightField::from_fn(16, 16, |u, v| {
            let t = std::f64::consts::TAU;
            (0.5 + 0.3 * (t * 2.0 * u).sin() * (t * v).cos()).clamp(0.0, 1.0)
        })
    }

    fn baked(bits: BitDepth) -> DepthMapSet {
        Bake::new(0.1)
            .directions(4, 2)
            .oversample(16)
            .resolution(8)
            .bits(bits)
            .build(&field())
            .expect("bake")
    }

    /// A synthetic set whose codes use the whole range (both bytes of 16-bit codes).
    fn synthetic(bits: BitDepth) -> DepthMapSet {
        let n = 3 * 2 * 5 * 5;
        let data = match bits {
            BitDepth::Eight => DepthData::U8((0..n).map(|i| (i * 37 % 256) as u8).collect()),
            BitDepth::Sixteen => {
                DepthData::U16((0..n).map(|i| (i * 4099 % 65536) as u16).collect())
            }
        };
        DepthMapSet {
            directions: Directions::new(3, 2),
            resolution: 5,
            oversample: 20,
            depth_scale: 0.0625,
            bits,
            addressing: Addressing::Clamp,
            height_hash: 0x0123_4567_89ab_cdef,
            height_width: 7,
            height_height: 9,
            data,
        }
    }

    fn put32(b: &mut [u8], off: usize, v: u32) {
        b[off..off + 4].copy_from_slice(&v.to_le_bytes());
    }

    fn put64(b: &mut [u8], off: usize, v: u64) {
        b[off..off + 8].copy_from_slice(&v.to_le_bytes());
    }

    /// Rewrites the header checksum after editing a field.
    fn reseal(b: &mut [u8]) {
        let s = checksum(&b[..offset::HEADER_CHECKSUM]);
        put64(b, offset::HEADER_CHECKSUM, s);
    }

    fn with32(set: &DepthMapSet, off: usize, v: u32) -> Vec<u8> {
        let mut b = to_bytes(set);
        put32(&mut b, off, v);
        reseal(&mut b);
        b
    }

    fn invalid_field(b: &[u8]) -> &'static str {
        match from_bytes(b, "t.drdm") {
            Err(FormatError::InvalidField { field, path, .. }) => {
                assert_eq!(path, "t.drdm");
                field
            }
            other => panic!("expected InvalidField, got {other:?}"),
        }
    }

    #[test]
    fn layout_matches_the_table() {
        let set = synthetic(BitDepth::Sixteen);
        let b = to_bytes(&set);
        let p = 3 * 2 * 5 * 5 * 2;
        assert_eq!(b.len(), HEADER_LEN + p + TRAILER_LEN);
        assert_eq!(&b[..8], b"DRDM\0\r\n\x1a");
        let r32 = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
        let r64 = |o: usize| u64::from_le_bytes(b[o..o + 8].try_into().unwrap());
        assert_eq!(r32(offset::VERSION), 1);
        assert_eq!(r32(offset::HEADER_LEN), 80);
        assert_eq!(r32(offset::AZIMUTH), 3);
        assert_eq!(r32(offset::POLAR), 2);
        assert_eq!(r32(offset::RESOLUTION), 5);
        assert_eq!(r32(offset::OVERSAMPLE), 20);
        assert_eq!(r32(offset::BITS), 16);
        assert_eq!(r32(offset::ADDRESSING), 1);
        assert_eq!(f32::from_bits(r32(offset::DEPTH_SCALE)), 0.0625);
        assert_eq!(r32(offset::HEIGHT_WIDTH), 7);
        assert_eq!(r32(offset::HEIGHT_HEIGHT), 9);
        assert_eq!(r64(offset::HEIGHT_HASH), 0x0123_4567_89ab_cdef);
        assert_eq!(r32(offset::LAYER_ORDER), 0);
        assert_eq!(r64(offset::PAYLOAD_LEN), p as u64);
        assert_eq!(
            r64(offset::HEADER_CHECKSUM),
            xxhash_rust::xxh3::xxh3_64(&b[..72])
        );
        assert_eq!(
            &b[offset::PAYLOAD..offset::PAYLOAD + p],
            set.data.to_le_bytes()
        );
        assert_eq!(r64(80 + p), xxhash_rust::xxh3::xxh3_64(&b[80..80 + p]));
    }

    #[test]
    fn round_trip_8_and_16_bit() {
        for set in [
            baked(BitDepth::Eight),
            baked(BitDepth::Sixteen),
            synthetic(BitDepth::Eight),
            synthetic(BitDepth::Sixteen),
        ] {
            let b = to_bytes(&set);
            let back = from_bytes(&b, "mem").expect("round trip");
            assert_eq!(back, set);
            assert_eq!(to_bytes(&back), b, "byte-identical");
        }
    }

    #[test]
    fn save_load_and_load_for() {
        let dir = tempfile::tempdir().unwrap();
        let f = field();
        for bits in [BitDepth::Eight, BitDepth::Sixteen] {
            let set = baked(bits);
            let p = dir.path().join(format!("b{}.drdm", bits.bits()));
            save(&set, &p).unwrap();
            assert_eq!(std::fs::read(&p).unwrap(), to_bytes(&set));
            assert_eq!(load(&p).unwrap(), set);
            assert_eq!(load_for(&p, &f, 0.1).unwrap(), set);
        }
        // Only the file itself is left: the write was atomic.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn incompatible_bakes_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.drdm");
        save(&baked(BitDepth::Eight), &p).unwrap();
        let other = HeightField::from_fn(16, 16, |u, _| u);
        let cases = [
            (load_for(&p, &other, 0.1), "height"),
            (load_for(&p, &field(), 0.2), "depth scale"),
            (
                load_for(&p, &field().with_addressing(Addressing::Clamp), 0.1),
                "addressing",
            ),
        ];
        for (r, what) in cases {
            match r {
                Err(FormatError::Incompatible { path, source }) => {
                    assert!(path.ends_with("b.drdm"));
                    let ok = match what {
                        "height" => matches!(source, BakeError::HeightMismatch { .. }),
                        "depth scale" => matches!(source, BakeError::DepthScaleMismatch { .. }),
                        _ => matches!(source, BakeError::AddressingMismatch { .. }),
                    };
                    assert!(ok, "{what}: {source:?}");
                }
                other => panic!("{what}: expected Incompatible, got {other:?}"),
            }
        }
    }

    #[test]
    fn io_error_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing.drdm");
        match load(&p) {
            Err(FormatError::Io { path, .. }) => assert!(path.ends_with("missing.drdm")),
            other => panic!("{other:?}"),
        }
        let q = dir.path().join("no-such-dir").join("x.drdm");
        assert!(matches!(
            save(&synthetic(BitDepth::Eight), &q),
            Err(FormatError::Io { .. })
        ));
        let msg = load(&p).unwrap_err().to_string();
        assert!(msg.contains("missing.drdm"), "{msg}");
    }

    #[test]
    fn save_refuses_an_unreadable_set() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.drdm");
        let mut set = synthetic(BitDepth::Eight);
        set.bits = BitDepth::Sixteen;
        assert_eq!(
            match save(&set, &p) {
                Err(FormatError::InvalidField { field, .. }) => field,
                other => panic!("{other:?}"),
            },
            "bits"
        );
        let mut set = synthetic(BitDepth::Eight);
        set.resolution = 0;
        assert!(matches!(
            save(&set, &p),
            Err(FormatError::InvalidField { .. })
        ));
        let mut set = synthetic(BitDepth::Eight);
        set.depth_scale = f32::NAN;
        assert!(matches!(
            save(&set, &p),
            Err(FormatError::InvalidField { .. })
        ));
        assert!(!p.exists());
    }

    #[test]
    fn bad_magic() {
        let mut b = to_bytes(&synthetic(BitDepth::Eight));
        b[0] = b'X';
        assert!(matches!(
            from_bytes(&b, "m"),
            Err(FormatError::BadMagic { path }) if path == "m"
        ));
        assert!(matches!(
            from_bytes(b"PNG", "m"),
            Err(FormatError::BadMagic { .. })
        ));
        let mut b = to_bytes(&synthetic(BitDepth::Eight));
        b[7] = b'\n';
        assert!(matches!(
            from_bytes(&b, "m"),
            Err(FormatError::BadMagic { .. })
        ));
    }

    #[test]
    fn unsupported_version() {
        for v in [0, 2, u32::MAX] {
            let b = with32(&synthetic(BitDepth::Eight), offset::VERSION, v);
            match from_bytes(&b, "v") {
                Err(FormatError::UnsupportedVersion {
                    found, supported, ..
                }) => {
                    assert_eq!((found, supported), (v, 1));
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn truncated_anywhere() {
        let b = to_bytes(&synthetic(BitDepth::Sixteen));
        for n in 0..b.len() {
            match from_bytes(&b[..n], "t") {
                Err(FormatError::Truncated { expected, got, .. }) => {
                    assert_eq!(got, n as u64);
                    let want = if n < HEADER_LEN { HEADER_LEN } else { b.len() };
                    assert_eq!(expected, want as u64, "cut at {n}");
                }
                other => panic!("cut at {n}: {other:?}"),
            }
        }
    }

    #[test]
    fn corrupt_header_and_payload() {
        let set = synthetic(BitDepth::Sixteen);
        let b = to_bytes(&set);
        for i in (12..HEADER_LEN).chain([HEADER_LEN, HEADER_LEN + 101, b.len() - 1]) {
            let mut m = b.clone();
            m[i] ^= 0x10;
            let want = if i < HEADER_LEN { "header" } else { "payload" };
            match from_bytes(&m, "c") {
                Err(FormatError::Corrupt { part, .. }) => assert_eq!(part, want, "byte {i}"),
                other => panic!("byte {i}: {other:?}"),
            }
        }
    }

    #[test]
    fn invalid_fields() {
        let s8 = synthetic(BitDepth::Eight);
        let cases: Vec<(usize, u32, &str)> = vec![
            (offset::HEADER_LEN, 88, "header length"),
            (offset::AZIMUTH, 0, "directions"),
            (offset::POLAR, 0, "directions"),
            (offset::AZIMUTH, 65537, "directions"),
            (offset::RESOLUTION, 0, "resolution"),
            (offset::RESOLUTION, 4097, "resolution"),
            (offset::OVERSAMPLE, 4, "oversample"),
            (offset::OVERSAMPLE, 30, "oversample"),
            (offset::OVERSAMPLE, 15, "oversample"),
            (offset::OVERSAMPLE, 5 * 4096, "oversample"),
            (offset::BITS, 12, "bits"),
            (offset::BITS, 0, "bits"),
            (offset::ADDRESSING, 2, "addressing"),
            (offset::DEPTH_SCALE, f32::NAN.to_bits(), "depth scale"),
            (offset::DEPTH_SCALE, f32::INFINITY.to_bits(), "depth scale"),
            (offset::DEPTH_SCALE, (-0.1f32).to_bits(), "depth scale"),
            (offset::DEPTH_SCALE, 0, "depth scale"),
            (offset::DEPTH_SCALE, (-0.0f32).to_bits(), "depth scale"),
            (offset::HEIGHT_WIDTH, 0, "height width"),
            (offset::HEIGHT_HEIGHT, MAX_DIMENSION + 1, "height height"),
            (offset::LAYER_ORDER, 1, "layer order"),
            // Consistent by itself, but the payload holds 3x2x5x5 texels.
            (offset::AZIMUTH, 4, "payload length"),
            (offset::RESOLUTION, 10, "payload length"),
            (offset::BITS, 16, "payload length"),
        ];
        for (off, v, want) in cases {
            assert_eq!(
                invalid_field(&with32(&s8, off, v)),
                want,
                "offset {off} = {v}"
            );
        }
        // Both dimensions legal, the product too large.
        let mut b = with32(&s8, offset::HEIGHT_WIDTH, MAX_DIMENSION);
        put32(&mut b, offset::HEIGHT_HEIGHT, MAX_DIMENSION);
        reseal(&mut b);
        assert_eq!(invalid_field(&b), "height width");
        // Payload length fields.
        for v in [0, 149, 151, u64::MAX, 1 << 62] {
            let mut b = to_bytes(&s8);
            put64(&mut b, offset::PAYLOAD_LEN, v);
            reseal(&mut b);
            assert_eq!(invalid_field(&b), "payload length", "payload length {v}");
        }
        // Trailing bytes.
        for extra in [1usize, 8, 1000] {
            let mut b = to_bytes(&s8);
            b.extend(std::iter::repeat_n(0u8, extra));
            assert_eq!(invalid_field(&b), "trailing bytes");
        }
    }

    #[test]
    fn size_caps_hold_before_allocating() {
        // 65536 layers of 4096^2: 2^40 texels, refused by the texel cap.
        let mut b = with32(&synthetic(BitDepth::Eight), offset::AZIMUTH, 65536);
        put32(&mut b, offset::POLAR, 1);
        put32(&mut b, offset::RESOLUTION, 4096);
        put32(&mut b, offset::OVERSAMPLE, 8192);
        reseal(&mut b);
        assert_eq!(invalid_field(&b), "resolution");
        // Exactly at the cap with a consistent payload length: refused as truncated (the
        // 2 GiB it states are not there), with nothing allocated for it.
        let mut b = with32(&synthetic(BitDepth::Sixteen), offset::AZIMUTH, 64);
        put32(&mut b, offset::POLAR, 1);
        put32(&mut b, offset::RESOLUTION, 4096);
        put32(&mut b, offset::OVERSAMPLE, 4096);
        put64(&mut b, offset::PAYLOAD_LEN, 2 << 30);
        reseal(&mut b);
        match from_bytes(&b, "big") {
            Err(FormatError::Truncated { expected, got, .. }) => {
                assert_eq!(expected, (2u64 << 30) + 88);
                assert_eq!(got, b.len() as u64);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn messages_name_the_file() {
        let b = to_bytes(&synthetic(BitDepth::Eight));
        let errs = [
            from_bytes(&b[..3], "f.drdm").unwrap_err(),
            from_bytes(b"nope", "f.drdm").unwrap_err(),
            from_bytes(
                &with32(&synthetic(BitDepth::Eight), offset::BITS, 12),
                "f.drdm",
            )
            .unwrap_err(),
        ];
        for e in errs {
            assert!(e.to_string().starts_with("f.drdm: "), "{e}");
        }
    }
}
