//! Height fields: the depth texture `H(u, v)` in `[0, 1]` and its bilinear sampling.

use thiserror::Error;

/// Largest width or height accepted for a height field (and checked before any allocation).
pub const MAX_DIMENSION: u32 = 16384;
/// Largest number of texels accepted for a height field (checked before any allocation).
pub const MAX_TEXELS: u64 = 64 * 1024 * 1024;

/// How texture coordinates outside `[0, 1)` are addressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Addressing {
    /// Repeat (tiling): texel `i` is texel `i mod W`. The default.
    #[default]
    Wrap,
    /// Clamp to edge: texel `i` is texel `clamp(i, 0, W - 1)`.
    Clamp,
}

impl Addressing {
    /// Maps a texel index (any integer) to a stored index in `0..n`.
    #[inline]
    #[must_use]
    pub fn resolve(self, i: i64, n: u32) -> usize {
        let n = i64::from(n);
        match self {
            Addressing::Wrap => i.rem_euclid(n) as usize,
            Addressing::Clamp => i.clamp(0, n - 1) as usize,
        }
    }

    /// Stable name used in files and on the command line (`wrap` or `clamp`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Addressing::Wrap => "wrap",
            Addressing::Clamp => "clamp",
        }
    }
}

/// Errors from building or loading a height field.
#[derive(Debug, Error)]
pub enum HeightError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not an image this crate can decode (or is truncated or corrupt).
    #[error("{path}: not a readable image: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// What the decoder said.
        reason: String,
    },
    /// The image has a zero dimension.
    #[error("{path}: image is empty ({width}x{height})")]
    Empty {
        /// The file (or `<memory>`).
        path: String,
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
    },
    /// The image is larger than [`MAX_DIMENSION`] or [`MAX_TEXELS`].
    #[error("{path}: image is too large ({width}x{height}; the limit is {MAX_DIMENSION} per side and {MAX_TEXELS} texels)")]
    TooLarge {
        /// The file (or `<memory>`).
        path: String,
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
    },
    /// The file is shorter than any encoding of the dimensions its header declares could be,
    /// even at the format's highest compression ratio: it is truncated, or its header lies.
    /// Checked after the dimensions and before any pixel is decoded, so that a small file
    /// cannot make the loader allocate for a large image.
    #[error("{path}: truncated or corrupt: {len} bytes cannot hold a {width}x{height} image (at least {min_len} bytes needed)")]
    Truncated {
        /// The file.
        path: String,
        /// Declared width in texels.
        width: u32,
        /// Declared height in texels.
        height: u32,
        /// Length of the file in bytes.
        len: u64,
        /// The least length a file of these dimensions can have.
        min_len: u64,
    },
    /// A texel is NaN, infinite, or outside `[0, 1]`.
    #[error("{path}: texel ({x}, {y}) has value {value}, outside [0, 1] or not finite")]
    BadValue {
        /// The file (or `<memory>`).
        path: String,
        /// Column of the first bad texel.
        x: u32,
        /// Row of the first bad texel.
        y: u32,
        /// Its value.
        value: f32,
    },
    /// The number of values does not match `width * height`.
    #[error("{path}: {got} values for a {width}x{height} field")]
    SizeMismatch {
        /// The file (or `<memory>`).
        path: String,
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
        /// Number of values given.
        got: usize,
    },
    /// The file has no channel this crate can read as a height (EXR: `Y` or `R`).
    #[error("{path}: {reason}")]
    Unsupported {
        /// The file.
        path: String,
        /// What is missing.
        reason: String,
    },
}

/// Checks dimensions against the limits, before anything is allocated.
///
/// # Errors
/// [`HeightError::Empty`] or [`HeightError::TooLarge`], naming `path`.
pub fn check_dimensions(path: &str, width: u32, height: u32) -> Result<(), HeightError> {
    if width == 0 || height == 0 {
        return Err(HeightError::Empty {
            path: path.to_owned(),
            width,
            height,
        });
    }
    if width > MAX_DIMENSION
        || height > MAX_DIMENSION
        || u64::from(width) * u64::from(height) > MAX_TEXELS
    {
        return Err(HeightError::TooLarge {
            path: path.to_owned(),
            width,
            height,
        });
    }
    Ok(())
}

/// A depth texture `H(u, v)` in `[0, 1]` (0 = reference plane, 1 = bottom), `W x H` texels,
/// row 0 first, with its addressing mode.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    width: u32,
    height: u32,
    depth: Vec<f32>,
    addressing: Addressing,
}

impl HeightField {
    /// Builds a field from depths (row-major, row 0 first), wrap addressing.
    ///
    /// # Errors
    /// A zero or too large dimension, a length that is not `width * height`, or a value that is
    /// not finite or lies outside `[0, 1]` (the error names the first bad texel).
    pub fn from_depths(width: u32, height: u32, depth: Vec<f32>) -> Result<Self, HeightError> {
        Self::from_depths_named("<memory>", width, height, depth)
    }

    /// As [`HeightField::from_depths`], naming `path` in errors.
    ///
    /// # Errors
    /// As [`HeightField::from_depths`].
    pub fn from_depths_named(
        path: &str,
        width: u32,
        height: u32,
        depth: Vec<f32>,
    ) -> Result<Self, HeightError> {
        check_dimensions(path, width, height)?;
        if depth.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(HeightError::SizeMismatch {
                path: path.to_owned(),
                width,
                height,
                got: depth.len(),
            });
        }
        if let Some(k) = depth
            .iter()
            .position(|v| !v.is_finite() || *v < 0.0 || *v > 1.0)
        {
            return Err(HeightError::BadValue {
                path: path.to_owned(),
                x: (k % width as usize) as u32,
                y: (k / width as usize) as u32,
                value: depth[k],
            });
        }
        Ok(Self {
            width,
            height,
            depth,
            addressing: Addressing::Wrap,
        })
    }

    /// Builds a field from a function of the texel centre `(u, v)` returning depth.
    ///
    /// # Panics
    /// If the dimensions are zero or too large, or `f` returns a value outside `[0, 1]`.
    #[must_use]
    pub fn from_fn(width: u32, height: u32, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut depth = Vec::with_capacity(width as usize * height as usize);
        for j in 0..height {
            for i in 0..width {
                let u = (f64::from(i) + 0.5) / f64::from(width);
                let v = (f64::from(j) + 0.5) / f64::from(height);
                depth.push(f(u, v) as f32);
            }
        }
        Self::from_depths(width, height, depth).expect("from_fn: invalid procedural field")
    }

    /// The same field with another addressing mode.
    #[must_use]
    pub fn with_addressing(mut self, addressing: Addressing) -> Self {
        self.addressing = addressing;
        self
    }

    /// Width in texels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The addressing mode.
    #[must_use]
    pub fn addressing(&self) -> Addressing {
        self.addressing
    }

    /// The depths, row-major, row 0 first.
    #[must_use]
    pub fn depths(&self) -> &[f32] {
        &self.depth
    }

    /// The depth of texel `(i, j)`, addressed (wrapped or clamped).
    #[inline]
    #[must_use]
    pub fn texel(&self, i: i64, j: i64) -> f32 {
        let x = self.addressing.resolve(i, self.width);
        let y = self.addressing.resolve(j, self.height);
        self.depth[y * self.width as usize + x]
    }

    /// The bilinear cell under `(u, v)`: its four corner depths `[h00, h10, h01, h11]` and the
    /// position in it `(fx, fy)`, computed the way a GPU linear sampler does (`x = u W - 0.5`,
    /// `i = floor(x)`, weights `x - i`). Mirrors `bilinear_cell` in the WGSL.
    #[inline]
    #[must_use]
    pub fn bilinear_cell(&self, u: f32, v: f32) -> ([f32; 4], f32, f32) {
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        (self.corners(x0 as i64, y0 as i64), x - x0, y - y0)
    }

    /// The depths of texels `(i, j)`, `(i + 1, j)`, `(i, j + 1)`, `(i + 1, j + 1)`, addressed:
    /// the four texels one `textureGather` reads. Mirrors `gather_corners` in the WGSL.
    #[inline]
    #[must_use]
    pub fn corners(&self, i: i64, j: i64) -> [f32; 4] {
        [
            self.texel(i, j),
            self.texel(i + 1, j),
            self.texel(i, j + 1),
            self.texel(i + 1, j + 1),
        ]
    }

    /// Bilinear depth at `(u, v)` in `f32`, as a GPU linear sampler computes it, and as the
    /// WGSL of this project does it: this is the sampling of every CPU reference method.
    #[inline]
    #[must_use]
    pub fn sample(&self, u: f32, v: f32) -> f32 {
        let ([h00, h10, h01, h11], fx, fy) = self.bilinear_cell(u, v);
        let top = h00 + (h10 - h00) * fx;
        let bottom = h01 + (h11 - h01) * fx;
        top + (bottom - top) * fy
    }

    /// Bilinear depth at `(u, v)` and its exact gradient `(∂H/∂u, ∂H/∂v)` on the bilinear cell
    /// that contains `(u, v)`: one fetch's worth of texels. Mirrors `sample_height_gradient`
    /// in the WGSL; the shading normal comes from it.
    #[inline]
    #[must_use]
    pub fn sample_with_gradient(&self, u: f32, v: f32) -> (f32, f32, f32) {
        let ([h00, h10, h01, h11], fx, fy) = self.bilinear_cell(u, v);
        let top = h00 + (h10 - h00) * fx;
        let bottom = h01 + (h11 - h01) * fx;
        let depth = top + (bottom - top) * fy;
        let ddx = (h10 - h00) + ((h11 - h01) - (h10 - h00)) * fy;
        let ddy = bottom - top;
        (depth, ddx * self.width as f32, ddy * self.height as f32)
    }

    /// Bilinear depth at `(u, v)` in `f64`: the same surface as [`HeightField::sample`], at
    /// double precision (used by the exact intersector and the tests).
    #[inline]
    #[must_use]
    pub fn sample_f64(&self, u: f64, v: f64) -> f64 {
        let x = u * f64::from(self.width) - 0.5;
        let y = v * f64::from(self.height) - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let i = x0 as i64;
        let j = y0 as i64;
        let h00 = f64::from(self.texel(i, j));
        let h10 = f64::from(self.texel(i + 1, j));
        let h01 = f64::from(self.texel(i, j + 1));
        let h11 = f64::from(self.texel(i + 1, j + 1));
        let top = h00 + (h10 - h00) * fx;
        let bottom = h01 + (h11 - h01) * fx;
        top + (bottom - top) * fy
    }

    /// A 64-bit content hash (XXH3) of the dimensions and depth values (not the addressing):
    /// a bake records it and refuses to be used with another field.
    #[must_use]
    pub fn content_hash(&self) -> u64 {
        let mut bytes = Vec::with_capacity(8 + self.depth.len() * 4);
        bytes.extend_from_slice(&self.width.to_le_bytes());
        bytes.extend_from_slice(&self.height.to_le_bytes());
        for v in &self.depth {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        xxhash_rust::xxh3::xxh3_64(&bytes)
    }

    /// Smallest and largest depth.
    #[must_use]
    pub fn depth_range(&self) -> (f32, f32) {
        self.depth
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Mean depth.
    #[must_use]
    pub fn mean_depth(&self) -> f64 {
        self.depth.iter().map(|&v| f64::from(v)).sum::<f64>() / self.depth.len() as f64
    }
}
