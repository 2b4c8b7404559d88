//! The per-pixel ray record (`docs/method.md` §6) and its OpenEXR file.
//!
//! One row per image row, 32-bit float channels named exactly `entry_u`, `entry_v`, `slope_u`,
//! `slope_v`, `hit_d`, `height_fetches`, `depthmap_fetches`, and, when shadows or ambient
//! occlusion are on, `light_slope_u`, `light_slope_v`, `lit`, `ao` (`docs/method.md` §6), with
//! the fetch counts of the shadow ray and of the AO, `shadow_fetches` and `ao_fetches` (both
//! optional too, counted apart from the view ray's). `hit_d` is NaN where the pixel shows no
//! relief surface; `light_slope_u`, `light_slope_v` are NaN where the light is below the
//! macro surface's horizon (no shadow ray: `lit` is 0).

use crate::ray::ViewRay;
use glam::Vec2;
use std::path::Path;
use thiserror::Error;

/// Errors reading or writing a ray record.
#[derive(Debug, Error)]
pub enum RecordError {
    /// I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The EXR library refused the file.
    #[error("{path}: {reason}")]
    Exr {
        /// The file.
        path: String,
        /// What it said.
        reason: String,
    },
    /// A required channel is missing or has the wrong size.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// The names of the required channels, in file order.
pub const CHANNELS: [&str; 7] = [
    "entry_u",
    "entry_v",
    "slope_u",
    "slope_v",
    "hit_d",
    "height_fetches",
    "depthmap_fetches",
];

/// The names of the optional shadow / AO channels: the four of `docs/method.md` §6 and the
/// shadow ray's and the AO's fetch counts.
pub const OPTIONAL_CHANNELS: [&str; 6] = [
    "light_slope_u",
    "light_slope_v",
    "lit",
    "ao",
    "shadow_fetches",
    "ao_fetches",
];

/// [`RayRecord::group_fetches`]' model of lavapipe's SIMD group: 8 lanes (256-bit vectors of
/// `f32`) as 4 × 2 pixels.
pub const SIMD_GROUP_8: (u32, u32) = (4, 2);
/// [`RayRecord::group_fetches`]' model of a 32-lane GPU warp as 8 × 4 pixels.
pub const SIMD_GROUP_32: (u32, u32) = (8, 4);

/// The ray record of a render: per pixel, row-major, row 0 at the top of the image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RayRecord {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `entry_u`.
    pub entry_u: Vec<f32>,
    /// `entry_v`.
    pub entry_v: Vec<f32>,
    /// `slope_u`.
    pub slope_u: Vec<f32>,
    /// `slope_v`.
    pub slope_v: Vec<f32>,
    /// `hit_d` (NaN: no relief surface).
    pub hit_d: Vec<f32>,
    /// `height_fetches`.
    pub height_fetches: Vec<u32>,
    /// `depthmap_fetches`.
    pub depthmap_fetches: Vec<u32>,
    /// Optional channels present, each `width * height` values: `(name, values)`.
    pub optional: Vec<(String, Vec<f32>)>,
}

impl RayRecord {
    /// An empty record of `width x height` pixels, every `hit_d` NaN.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            entry_u: vec![0.0; n],
            entry_v: vec![0.0; n],
            slope_u: vec![0.0; n],
            slope_v: vec![0.0; n],
            hit_d: vec![f32::NAN; n],
            height_fetches: vec![0; n],
            depthmap_fetches: vec![0; n],
            optional: Vec::new(),
        }
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixels(&self) -> usize {
        self.hit_d.len()
    }

    /// Whether pixel `i` shows relief (its `hit_d` is a number).
    #[must_use]
    pub fn is_relief(&self, i: usize) -> bool {
        !self.hit_d[i].is_nan()
    }

    /// Mean fetches (height + depth-map) per relief pixel when each pixel pays for the slowest
    /// lane of its SIMD group: the image cut into tiles of `group = (width, height)` pixels,
    /// every relief pixel charged the most fetches of any relief pixel in its tile. A GPU runs
    /// a group of fragments in lock step, so a loop costs the group its longest trip: this is
    /// the per-pixel work the hardware does, where the mean over relief pixels is the work the
    /// rays ask for. Its ratio to the mean says how much a method's fetch savings shrink to
    /// divergence. [`SIMD_GROUP_8`] models lavapipe's 8 lanes, [`SIMD_GROUP_32`] a 32-lane GPU
    /// warp; the tile shapes are models, not what a given driver packs. 0 without relief.
    ///
    /// # Panics
    /// If either side of `group` is 0.
    #[must_use]
    pub fn group_fetches(&self, group: (u32, u32)) -> f64 {
        let (gw, gh) = group;
        assert!(
            gw > 0 && gh > 0,
            "SIMD group {gw} x {gh}: both sides must be at least 1"
        );
        let (w, h) = (self.width as usize, self.height as usize);
        let (gw, gh) = (gw as usize, gh as usize);
        let (mut charged, mut relief) = (0u64, 0u64);
        for ty in (0..h).step_by(gh) {
            for tx in (0..w).step_by(gw) {
                let (mut most, mut n) = (0u32, 0u64);
                for y in ty..(ty + gh).min(h) {
                    for x in tx..(tx + gw).min(w) {
                        let i = y * w + x;
                        if self.is_relief(i) {
                            most = most.max(self.height_fetches[i] + self.depthmap_fetches[i]);
                            n += 1;
                        }
                    }
                }
                charged += u64::from(most) * n;
                relief += n;
            }
        }
        if relief == 0 {
            0.0
        } else {
            charged as f64 / relief as f64
        }
    }

    /// The view ray of pixel `i`.
    #[must_use]
    pub fn ray(&self, i: usize) -> ViewRay {
        ViewRay::new(
            Vec2::new(self.entry_u[i], self.entry_v[i]),
            Vec2::new(self.slope_u[i], self.slope_v[i]),
        )
    }

    /// The optional channel `name`, if present.
    #[must_use]
    pub fn optional(&self, name: &str) -> Option<&[f32]> {
        self.optional
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Sets (adds or replaces) the optional channel `name`.
    ///
    /// # Panics
    /// If `values` does not hold one value per pixel.
    pub fn set_optional(&mut self, name: &str, values: Vec<f32>) {
        assert_eq!(values.len(), self.pixels(), "one value per pixel");
        if let Some(slot) = self.optional.iter_mut().find(|(n, _)| n == name) {
            slot.1 = values;
        } else {
            self.optional.push((name.to_owned(), values));
        }
    }

    /// Sets pixel `i`.
    pub fn set(&mut self, i: usize, ray: &ViewRay, hit_d: f32, height: u32, depthmap: u32) {
        self.entry_u[i] = ray.entry.x;
        self.entry_v[i] = ray.entry.y;
        self.slope_u[i] = ray.slope.x;
        self.slope_v[i] = ray.slope.y;
        self.hit_d[i] = hit_d;
        self.height_fetches[i] = height;
        self.depthmap_fetches[i] = depthmap;
    }

    /// Writes the record as an OpenEXR file (32-bit float channels, uncompressed scan lines
    /// are not required: ZIP compression, lossless), atomically.
    ///
    /// # Errors
    /// [`RecordError`] naming the file.
    pub fn write_exr(&self, path: &Path) -> Result<(), RecordError> {
        let name = path.display().to_string();
        let bytes = self.to_exr_bytes().map_err(|e| match e {
            RecordError::Exr { reason, .. } => RecordError::Exr {
                path: name.clone(),
                reason,
            },
            other => other,
        })?;
        crate::atomic::write_bytes_atomic(path, &bytes)
            .map_err(|source| RecordError::Io { path: name, source })
    }

    /// The record as the bytes of an OpenEXR file (what [`RayRecord::write_exr`] writes).
    ///
    /// # Errors
    /// [`RecordError::Exr`] if the EXR encoder refuses the image.
    pub fn to_exr_bytes(&self) -> Result<Vec<u8>, RecordError> {
        use exr::prelude::*;
        let name = "<memory>".to_owned();
        let size = (self.width as usize, self.height as usize);
        let mut list: Vec<AnyChannel<FlatSamples>> = Vec::new();
        let to_f = |v: &[u32]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let required: [(&str, Vec<f32>); 7] = [
            ("entry_u", self.entry_u.clone()),
            ("entry_v", self.entry_v.clone()),
            ("slope_u", self.slope_u.clone()),
            ("slope_v", self.slope_v.clone()),
            ("hit_d", self.hit_d.clone()),
            ("height_fetches", to_f(&self.height_fetches)),
            ("depthmap_fetches", to_f(&self.depthmap_fetches)),
        ];
        for (n, v) in required {
            list.push(AnyChannel::new(n, FlatSamples::F32(v)));
        }
        for (n, v) in &self.optional {
            list.push(AnyChannel::new(n.as_str(), FlatSamples::F32(v.clone())));
        }
        let channels = AnyChannels::sort(list.into());
        let layer = Layer::new(
            size,
            LayerAttributes::named("ray_record"),
            Encoding::SMALL_LOSSLESS,
            channels,
        );
        let image = Image::from_layer(layer);
        let mut buf = std::io::Cursor::new(Vec::new());
        image
            .write()
            .to_buffered(&mut buf)
            .map_err(|e| RecordError::Exr {
                path: name,
                reason: e.to_string(),
            })?;
        Ok(buf.into_inner())
    }

    /// Reads a record written by [`RayRecord::write_exr`] (or by any tool with the same
    /// channel names).
    ///
    /// # Errors
    /// [`RecordError`] naming the file and the missing channel.
    pub fn read_exr(path: &Path) -> Result<Self, RecordError> {
        use exr::prelude::*;
        let name = path.display().to_string();
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_file(path)
            .map_err(|e| RecordError::Exr {
                path: name.clone(),
                reason: e.to_string(),
            })?;
        let layer = &image.layer_data;
        let (w, h) = (layer.size.width(), layer.size.height());
        let get = |want: &str| -> Option<Vec<f32>> {
            layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == want)
                .map(|c| c.sample_data.values_as_f32().collect())
        };
        let need = |want: &str| {
            get(want).ok_or_else(|| RecordError::Format {
                path: name.clone(),
                reason: format!("missing channel {want}"),
            })
        };
        let to_u = |v: Vec<f32>| v.into_iter().map(|x| x as u32).collect::<Vec<u32>>();
        let mut rec = RayRecord {
            width: w as u32,
            height: h as u32,
            entry_u: need("entry_u")?,
            entry_v: need("entry_v")?,
            slope_u: need("slope_u")?,
            slope_v: need("slope_v")?,
            hit_d: need("hit_d")?,
            height_fetches: to_u(need("height_fetches")?),
            depthmap_fetches: to_u(need("depthmap_fetches")?),
            optional: Vec::new(),
        };
        for n in OPTIONAL_CHANNELS {
            if let Some(v) = get(n) {
                rec.optional.push((n.to_owned(), v));
            }
        }
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trip_keeps_every_channel() {
        let mut r = RayRecord::new(3, 2);
        r.set(
            4,
            &ViewRay::new(Vec2::new(1.5, -2.25), Vec2::new(0.125, 3.0)),
            0.75,
            17,
            1,
        );
        r.optional
            .push(("lit".into(), vec![1.0, 0.0, 1.0, 1.0, 0.0, 1.0]));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("aov.exr");
        r.write_exr(&p).unwrap();
        let back = RayRecord::read_exr(&p).unwrap();
        assert_eq!(back.width, 3);
        assert_eq!(back.entry_u, r.entry_u);
        assert_eq!(back.slope_v, r.slope_v);
        assert_eq!(back.height_fetches, r.height_fetches);
        assert!(back.hit_d[0].is_nan() && back.hit_d[4] == 0.75);
        assert_eq!(back.optional, r.optional);
    }

    #[test]
    fn group_fetches_charge_each_tile_its_slowest_relief_pixel() {
        // 5 x 3 pixels in 2 x 2 tiles: the last column and row make partial tiles.
        let mut r = RayRecord::new(5, 3);
        let ray = ViewRay::new(Vec2::ZERO, Vec2::ZERO);
        let fetches = [
            (0, 3, 1),
            (1, 7, 0),
            (5, 1, 0),
            (2, 4, 4),
            (4, 9, 0),
            (14, 2, 0),
        ];
        for (i, h, m) in fetches {
            r.set(i, &ray, 0.5, h, m);
        }
        // Pixel 6 (tile 0) shows no relief: it is neither charged nor counts as a lane.
        // Tile (0, 0): pixels 0, 1, 5 -> most 7, 3 pixels; tile (1, 0): pixel 2 -> 8;
        // tile (2, 0): pixel 4 -> 9; tile (2, 1): pixel 14 -> 2.
        let expected = (7.0 * 3.0 + 8.0 + 9.0 + 2.0) / 6.0;
        assert!((r.group_fetches((2, 2)) - expected).abs() < 1e-12);
        let mean = (4.0 + 7.0 + 1.0 + 8.0 + 9.0 + 2.0) / 6.0;
        // One-pixel groups pay exactly what each ray asks for.
        assert!((r.group_fetches((1, 1)) - mean).abs() < 1e-12);
        // A changed count changes the charge.
        r.set(5, &ray, 0.5, 12, 0);
        assert!(r.group_fetches((2, 2)) > expected + 1.0);
        assert_eq!(RayRecord::new(4, 4).group_fetches(SIMD_GROUP_8), 0.0);
    }
}
