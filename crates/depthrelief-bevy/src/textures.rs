//! The relief's textures as Bevy [`Image`]s: the height field, the depth maps, the min
//! pyramid, the cone map, the safe starts, the mean mip chain's atlas and the mean shading
//! normals, in the formats `depthrelief-render` uploads them in, and the way back from a loaded
//! height image to a [`HeightField`].

use bevy::asset::{Assets, Handle, RenderAssetUsages};
use bevy::image::{Image, ImageAddressMode, ImageFilterMode, ImageSampler, ImageSamplerDescriptor};
use bevy::render::render_resource::{
    Extent3d, TextureDimension, TextureFormat, TextureViewDescriptor, TextureViewDimension,
};
use depthrelief_bake::baked::{ConeMap, MeanMips, MeanNormals, MinPyramid, SafeStarts};
use depthrelief_bake::load::Convention;
use depthrelief_bake::methods::Precomputed;
use depthrelief_bake::{Addressing, DepthMapSet, HeightError, HeightField};
use depthrelief_shaders::MipAtlas;

use crate::ReliefError;

/// What the shader needs to know of the baked textures besides their texels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReliefLayout {
    /// Azimuth bins of the depth maps (and of the safe starts' cells).
    pub dirs_azimuth: u32,
    /// Polar bins.
    pub dirs_polar: u32,
    /// Largest code of the depth maps (255 or 65535).
    pub map_max_code: f32,
    /// Largest code of the safe starts.
    pub safe_max_code: f32,
    /// The height field's addressing (the depth maps and pyramid follow it).
    pub addressing: Addressing,
}

impl Default for ReliefLayout {
    fn default() -> Self {
        Self {
            dirs_azimuth: 1,
            dirs_polar: 1,
            map_max_code: 255.0,
            safe_max_code: 255.0,
            addressing: Addressing::Wrap,
        }
    }
}

/// The textures of one height map, as handles into `Assets<Image>`. The data a method does not
/// need is a one-texel placeholder of the right format, so every material has the same layout.
#[derive(Clone, Debug, Default)]
pub struct ReliefTextures {
    /// Depth, `R8Unorm` or `R32Float` ([`height_image`]).
    pub height: Handle<Image>,
    /// The depth maps (`R8Uint` or `R16Uint`, a 2D array).
    pub depth_maps: Handle<Image>,
    /// The min pyramid (`R32Float`, one mip level per pyramid level).
    pub pyramid: Handle<Image>,
    /// The cone map (`Rg32Float`).
    pub cone_map: Handle<Image>,
    /// The safe starts (as the depth maps).
    pub safe_starts: Handle<Image>,
    /// The carrier of the gather sampler ([`gather_image`]).
    pub gather: Handle<Image>,
    /// The mean mip chain's atlas ([`mip_atlas_image`]), for footprint-aware tracing.
    pub mip_atlas: Handle<Image>,
    /// The mean shading normals ([`mean_normals_image`]), for footprint-aware shading.
    pub mean_normals: Handle<Image>,
    /// Their layout.
    pub layout: ReliefLayout,
}

/// The precomputed data of one height field, in memory: what [`ReliefTextures::add`] uploads.
#[derive(Clone, Debug)]
pub struct ReliefData {
    /// The height field.
    pub field: HeightField,
    /// Its depth maps, if baked.
    pub maps: Option<DepthMapSet>,
    /// Its min pyramid, if built.
    pub pyramid: Option<MinPyramid>,
    /// Its cone map, if built.
    pub cones: Option<ConeMap>,
    /// Its safe starts, if baked.
    pub starts: Option<SafeStarts>,
    /// Its mean shading normals at the material's depth scale (`MeanNormals::build`), the
    /// normal a footprint-aware trace shades with at its level. Without them every level
    /// shades with level 0's normal at the hit. Built for one depth scale: a material drawn at
    /// another shades its levels above 0 with normals of the wrong steepness.
    pub normals: Option<MeanNormals>,
}

impl ReliefData {
    /// This data as the CPU tracer reads it (`Tracer::with_precomputed`), for checking what
    /// the GPU draws against the method's CPU twin; no mean mip chain (the CPU's footprint-aware
    /// trace needs `MeanMips::build` of the field beside it).
    #[must_use]
    pub fn precomputed(&self) -> Precomputed<'_> {
        Precomputed {
            maps: self.maps.as_ref(),
            pyramid: self.pyramid.as_ref(),
            starts: self.starts.as_ref(),
            cones: self.cones.as_ref(),
            mips: None,
        }
    }

    /// The layout of this data in the shader.
    #[must_use]
    pub fn layout(&self) -> ReliefLayout {
        let mut layout = ReliefLayout {
            addressing: self.field.addressing(),
            ..ReliefLayout::default()
        };
        if let Some(maps) = &self.maps {
            layout.dirs_azimuth = maps.directions.azimuth;
            layout.dirs_polar = maps.directions.polar;
            layout.map_max_code = maps.bits.max_code() as f32;
        }
        if let Some(starts) = &self.starts {
            layout.dirs_azimuth = starts.maps.directions.azimuth;
            layout.dirs_polar = starts.maps.directions.polar;
            layout.safe_max_code = starts.maps.bits.max_code() as f32;
        }
        layout
    }
}

impl ReliefTextures {
    /// Uploads `data` into `images` (placeholders for what it lacks).
    pub fn add(images: &mut Assets<Image>, data: &ReliefData) -> Self {
        Self {
            height: images.add(height_image(&data.field)),
            depth_maps: images.add(
                data.maps
                    .as_ref()
                    .map_or_else(placeholder_u32_array, depth_map_image),
            ),
            pyramid: images.add(
                data.pyramid
                    .as_ref()
                    .map_or_else(|| placeholder(TextureFormat::R32Float, 4), pyramid_image),
            ),
            cone_map: images.add(data.cones.as_ref().map_or_else(
                || placeholder(TextureFormat::Rg32Float, 8),
                |c| cone_image(c, &data.field),
            )),
            safe_starts: images.add(
                data.starts
                    .as_ref()
                    .map_or_else(placeholder_u32_array, |s| depth_map_image(&s.maps)),
            ),
            gather: images.add(gather_image()),
            mip_atlas: images.add(mip_atlas_image(&data.field)),
            mean_normals: images.add(data.normals.as_ref().map_or_else(flat_normals_image, |n| {
                mean_normals_image(n, data.field.addressing())
            })),
            layout: data.layout(),
        }
    }

    /// Placeholders only: a flat relief (depth 0 everywhere) until real textures arrive.
    pub fn placeholders(images: &mut Assets<Image>) -> Self {
        Self {
            height: images.add(placeholder(TextureFormat::R32Float, 4)),
            depth_maps: images.add(placeholder_u32_array()),
            pyramid: images.add(placeholder(TextureFormat::R32Float, 4)),
            cone_map: images.add(placeholder(TextureFormat::Rg32Float, 8)),
            safe_starts: images.add(placeholder_u32_array()),
            gather: images.add(gather_image()),
            mip_atlas: images.add(placeholder(TextureFormat::R32Float, 4)),
            mean_normals: images.add(flat_normals_image()),
            layout: ReliefLayout::default(),
        }
    }
}

fn image_2d(width: u32, height: u32, layers: u32, data: Vec<u8>, format: TextureFormat) -> Image {
    Image::new(
        Extent3d {
            width,
            height,
            depth_or_array_layers: layers,
        },
        TextureDimension::D2,
        data,
        format,
        RenderAssetUsages::RENDER_WORLD,
    )
}

/// A one-texel image of `format` (`texel_bytes` bytes of zeros).
fn placeholder(format: TextureFormat, texel_bytes: usize) -> Image {
    image_2d(1, 1, 1, vec![0; texel_bytes], format)
}

fn placeholder_u32_array() -> Image {
    let mut image = placeholder(TextureFormat::R8Uint, 1);
    image.texture_view_descriptor = Some(array_view());
    image
}

fn array_view() -> TextureViewDescriptor<'static> {
    TextureViewDescriptor {
        dimension: Some(TextureViewDimension::D2Array),
        ..TextureViewDescriptor::default()
    }
}

/// The height field as an image of depths, read with `textureGather` through
/// [`gather_sampler`]: `R8Unorm`
/// when every depth is exactly `k / 255` (an 8-bit source: a quarter of the bytes, the same
/// values), else `R32Float`; `depthrelief-render` chooses the same way.
#[must_use]
pub fn height_image(field: &HeightField) -> Image {
    let eight_bit = field.depths().iter().all(|&d| {
        let k = (d * 255.0).round();
        k / 255.0 == d
    });
    let (data, format) = if eight_bit {
        let codes = field.depths().iter().map(|&d| (d * 255.0).round() as u8);
        (codes.collect(), TextureFormat::R8Unorm)
    } else {
        (
            bytemuck::cast_slice(field.depths()).to_vec(),
            TextureFormat::R32Float,
        )
    };
    image_2d(field.width(), field.height(), 1, data, format)
}

/// The mean mip chain of `field` (`MeanMips`: each level the mean of the one below) as the
/// footprint-aware trace reads it: its levels from 1 up side by side in one `R32Float` atlas,
/// each with a border of its addressed neighbours (`depthrelief_shaders::MipAtlas`), gathered
/// through [`gather_sampler`] so the surface traced is the CPU's bit for bit. Built in
/// milliseconds; a height field with no level above 0 gives a one-texel atlas.
#[must_use]
pub fn mip_atlas_image(field: &HeightField) -> Image {
    let atlas = MipAtlas::new(&MeanMips::build(field));
    image_2d(
        atlas.width,
        atlas.height,
        1,
        bytemuck::cast_slice(&atlas.texels).to_vec(),
        TextureFormat::R32Float,
    )
}

/// The mean shading normals (`MeanNormals`: level 0 the per-texel normals, each level above
/// the mean of the four below, not renormalised) as one `Rgba16Float` image with a mip level per
/// level, `(x, y, z, 0)` in the tangent frame, and a trilinear sampler addressed as the height
/// field (`addressing`, the field's): what the shader's `mean_normal` reads
/// (`depthrelief-render` uploads the same).
#[must_use]
pub fn mean_normals_image(normals: &MeanNormals, addressing: Addressing) -> Image {
    let (w, h, _) = normals.level(0);
    let mut bytes = Vec::new();
    for l in 0..=normals.top() {
        let (_, _, texels) = normals.level(l);
        for n in texels {
            for c in [n[0], n[1], n[2], 0.0] {
                bytes.extend(f32_to_f16(c).to_le_bytes());
            }
        }
    }
    let mut image = mip_chain_image(
        w,
        h,
        normals.top() + 1,
        bytes,
        TextureFormat::Rgba16Float,
        8,
    );
    image.sampler = normals_sampler(addressing);
    image
}

/// The one-level chain of the flat normal `(0, 0, 1)`: with it the shader's `mean_normal` is
/// level 0's normal at every level.
fn flat_normals_image() -> Image {
    let bytes = [0.0, 0.0, 1.0, 0.0]
        .into_iter()
        .flat_map(|c: f32| f32_to_f16(c).to_le_bytes())
        .collect();
    let mut image = image_2d(1, 1, 1, bytes, TextureFormat::Rgba16Float);
    image.sampler = normals_sampler(Addressing::Wrap);
    image
}

/// Linear in uv and between mip levels, repeating or clamped as `addressing` says.
fn normals_sampler(addressing: Addressing) -> ImageSampler {
    let mode = match addressing {
        Addressing::Wrap => ImageAddressMode::Repeat,
        Addressing::Clamp => ImageAddressMode::ClampToEdge,
    };
    ImageSampler::Descriptor(ImageSamplerDescriptor {
        label: Some("depthrelief mean normals".to_owned()),
        address_mode_u: mode,
        address_mode_v: mode,
        address_mode_w: mode,
        ..ImageSamplerDescriptor::linear()
    })
}

/// The height field as a depth map for Bevy's own parallax mapping
/// (`StandardMaterial::depth_map`, white = deep, the field's depths as they are): `R16Float`
/// (filterable everywhere, about 11 bits of precision), sampled bilinearly and repeating, as
/// the plugin reads its height. For comparing Bevy's Occlusion and Relief methods with the
/// plugin's on the same surface.
#[must_use]
pub fn parallax_depth_image(field: &HeightField) -> Image {
    let data = field
        .depths()
        .iter()
        .flat_map(|&d| f32_to_f16(d).to_le_bytes())
        .collect();
    let mut image = image_2d(
        field.width(),
        field.height(),
        1,
        data,
        TextureFormat::R16Float,
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        mag_filter: ImageFilterMode::Linear,
        min_filter: ImageFilterMode::Linear,
        ..ImageSamplerDescriptor::default()
    });
    image
}

/// IEEE half of `x`, rounded to nearest (ties away from zero), for building `f16` images:
/// infinities and NaN kept, values beyond the half range to infinity, below its smallest
/// normal to zero.
#[must_use]
pub fn f32_to_f16(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    if x.is_nan() {
        return sign | 0x7e00;
    }
    let exp = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    let mant = bits & 0x7f_ffff;
    if exp >= 31 {
        return sign | 0x7c00;
    }
    if exp <= 0 {
        return sign;
    }
    // Rounding may carry into the exponent, which is the right result (up to infinity).
    let h = ((exp as u32) << 10) | (mant >> 13);
    sign | (h + ((mant >> 12) & 1)) as u16
}

/// One `R8Uint` texel whose only use is its sampler, [`gather_sampler`]: the material binds it
/// as the shader's `gather_sampler` ([`crate::DepthReliefExtension::gather`]). An integer
/// format, because Bevy binds a non-filtering sampler only from an image the device cannot
/// filter.
#[must_use]
pub fn gather_image() -> Image {
    let mut image = placeholder(TextureFormat::R8Uint, 1);
    image.sampler = gather_sampler();
    image
}

/// The sampler of the library's gathers (`gather_sampler` in the WGSL), carried by
/// [`gather_image`]: repeat on u, v and w, nearest filtering. The shader wraps or clamps by the layout's
/// addressing itself; a gather reads texels as stored.
#[must_use]
pub fn gather_sampler() -> ImageSampler {
    ImageSampler::Descriptor(ImageSamplerDescriptor {
        label: Some("depthrelief gather".to_owned()),
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        address_mode_w: ImageAddressMode::Repeat,
        ..ImageSamplerDescriptor::nearest()
    })
}

/// A depth-map set (or the safe starts' maps) as a 2D-array image, `R8Uint` or `R16Uint` by its
/// bit depth, one layer per direction, viewed as an array even with one layer.
#[must_use]
pub fn depth_map_image(set: &DepthMapSet) -> Image {
    let format = match set.bits {
        depthrelief_bake::BitDepth::Eight => TextureFormat::R8Uint,
        depthrelief_bake::BitDepth::Sixteen => TextureFormat::R16Uint,
    };
    let mut image = image_2d(
        set.resolution,
        set.resolution,
        set.layers(),
        set.data.to_le_bytes(),
        format,
    );
    image.texture_view_descriptor = Some(array_view());
    image
}

/// The min pyramid as one `R32Float` image whose mip level `k` is pyramid level `k`.
#[must_use]
pub fn pyramid_image(pyramid: &MinPyramid) -> Image {
    let levels = pyramid.levels();
    let mut data = Vec::new();
    for level in levels {
        data.extend_from_slice(bytemuck::cast_slice(&level.mins));
    }
    let (w, h) = (levels[0].width, levels[0].height);
    mip_chain_image(w, h, levels.len() as u32, data, TextureFormat::R32Float, 4)
}

/// A 2D image of `mips` mip levels whose `data` holds every level, level 0 (`width` ×
/// `height`) first, at `texel_bytes` a texel.
fn mip_chain_image(
    width: u32,
    height: u32,
    mips: u32,
    data: Vec<u8>,
    format: TextureFormat,
    texel_bytes: usize,
) -> Image {
    // `Image::new` checks one level's size; the mips follow it in the data (level-major).
    let mut image = image_2d(
        width,
        height,
        1,
        vec![0; width as usize * height as usize * texel_bytes],
        format,
    );
    image.texture_descriptor.mip_level_count = mips;
    image.data = Some(data);
    image
}

/// The cone map as an `Rg32Float` image of `[depth, ratio]` per texel.
#[must_use]
pub fn cone_image(cones: &ConeMap, field: &HeightField) -> Image {
    let texels = cones.gpu_texels(field);
    image_2d(
        cones.width(),
        cones.height(),
        1,
        bytemuck::cast_slice(&texels).to_vec(),
        TextureFormat::Rg32Float,
    )
}

/// The height field of a loaded image: the first channel of every texel, normalised (8-bit
/// values by 255, 16-bit by 65535, floats as they are), turned into depth by `convention`.
/// The bytes are read as data: an sRGB format's values are not decoded (a height map is not a
/// colour). `name` names the image in errors.
///
/// Formats: `R8Unorm`, `Rg8Unorm`, `Rgba8Unorm(Srgb)`, `Bgra8Unorm(Srgb)`, `R16Unorm`,
/// `Rg16Unorm`, `Rgba16Unorm`, `R16Float`, `Rgba16Float`, `R32Float`, `Rg32Float`,
/// `Rgba32Float`.
///
/// # Errors
/// [`ReliefError::ImageFormat`] for another format or an image without CPU data (loaded with
/// `RenderAssetUsages::RENDER_WORLD` only), [`ReliefError::Height`] for values outside
/// `[0, 1]` or not finite and for sizes the height field refuses.
pub fn height_field_from_image(
    image: &Image,
    convention: Convention,
    name: &str,
) -> Result<HeightField, ReliefError> {
    let format = image.texture_descriptor.format;
    let Some(data) = image.data.as_ref() else {
        return Err(ReliefError::ImageFormat {
            name: name.to_string(),
            detail: "the image holds no CPU data (load it with RenderAssetUsages::MAIN_WORLD)"
                .to_string(),
        });
    };
    let (width, height) = (image.width(), image.height());
    let n = width as usize * height as usize;
    let (texel, read): (usize, fn(&[u8]) -> f64) = match format {
        TextureFormat::R8Unorm => (1, |b| f64::from(b[0]) / 255.0),
        TextureFormat::Rg8Unorm => (2, |b| f64::from(b[0]) / 255.0),
        TextureFormat::Rgba8Unorm | TextureFormat::Rgba8UnormSrgb => {
            (4, |b| f64::from(b[0]) / 255.0)
        }
        TextureFormat::Bgra8Unorm | TextureFormat::Bgra8UnormSrgb => {
            (4, |b| f64::from(b[2]) / 255.0)
        }
        TextureFormat::R16Unorm => (2, |b| f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0),
        TextureFormat::Rg16Unorm => (4, |b| f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0),
        TextureFormat::Rgba16Unorm => {
            (8, |b| f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0)
        }
        TextureFormat::R16Float => (2, |b| {
            f64::from(f16_to_f32(u16::from_le_bytes([b[0], b[1]])))
        }),
        TextureFormat::Rgba16Float => (8, |b| {
            f64::from(f16_to_f32(u16::from_le_bytes([b[0], b[1]])))
        }),
        TextureFormat::R32Float => (4, read_f32),
        TextureFormat::Rg32Float => (8, read_f32),
        TextureFormat::Rgba32Float => (16, read_f32),
        other => {
            return Err(ReliefError::ImageFormat {
                name: name.to_string(),
                detail: format!("format {other:?} is not a height format"),
            })
        }
    };
    if image.texture_descriptor.size.depth_or_array_layers != 1 || data.len() < n * texel {
        return Err(ReliefError::ImageFormat {
            name: name.to_string(),
            detail: format!(
                "expected one {width}x{height} layer of {texel}-byte texels, the image holds {} bytes in {} layers",
                data.len(),
                image.texture_descriptor.size.depth_or_array_layers
            ),
        });
    }
    let mut depths = Vec::with_capacity(n);
    for (i, bytes) in data.chunks_exact(texel).take(n).enumerate() {
        let value = read(bytes);
        if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
            return Err(ReliefError::Height(HeightError::BadValue {
                path: name.to_string(),
                x: (i % width as usize) as u32,
                y: (i / width as usize) as u32,
                value: value as f32,
            }));
        }
        let depth = match convention {
            Convention::Height => 1.0 - value,
            Convention::Depth => value,
        };
        depths.push(depth as f32);
    }
    HeightField::from_depths_named(name, width, height, depths).map_err(ReliefError::Height)
}

fn read_f32(b: &[u8]) -> f64 {
    f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// IEEE half to single (no dependency on the `half` crate for two formats).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f32::from(h & 0x3ff);
    match exp {
        0 => sign * frac * 2f32.powi(-24),
        31 => {
            if frac == 0.0 {
                sign * f32::INFINITY
            } else {
                f32::NAN
            }
        }
        _ => sign * (1.0 + frac / 1024.0) * 2f32.powi(exp - 15),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f16_round_trips() {
        for x in [
            0.0f32,
            1.0,
            0.5,
            0.25,
            1.0 / 255.0,
            0.999,
            2048.0,
            -3.5,
            65504.0,
        ] {
            let back = f16_to_f32(f32_to_f16(x));
            assert!((back - x).abs() <= x.abs() / 2048.0, "{x} -> {back}");
        }
        assert_eq!(f16_to_f32(f32_to_f16(1e6)), f32::INFINITY);
        assert_eq!(f32_to_f16(1.0), 0x3c00);
        assert!(f16_to_f32(f32_to_f16(f32::NAN)).is_nan());
    }

    /// The mean normals' image holds every level, level 0 first, at 8 bytes a texel, with a
    /// mip level per level (built in a debug build too: `Image::new` checks level 0's size).
    #[test]
    fn the_mean_normals_image_holds_every_level() {
        let field = depthrelief_bake::builtin::Builtin::Bumps.build(16);
        let normals = MeanNormals::build(&field, 0.1);
        let image = mean_normals_image(&normals, field.addressing());
        let levels = normals.top() + 1;
        assert_eq!(levels, 5);
        assert_eq!(image.texture_descriptor.mip_level_count, levels);
        let texels: usize = (0..levels)
            .map(|l| {
                let (w, h, _) = normals.level(l);
                w as usize * h as usize
            })
            .sum();
        let data = image.data.as_ref().expect("data");
        assert_eq!(data.len(), texels * 8);
        // Level 0's first texel, then the top level's one texel at the end.
        let z = |o: usize| f16_to_f32(u16::from_le_bytes([data[o + 4], data[o + 5]]));
        assert!((z(0) - normals.level(0).2[0][2]).abs() < 1e-3);
        let top = normals.level(levels - 1).2[0];
        assert!((z(data.len() - 8) - top[2]).abs() < 1e-3);
    }

    fn image(width: u32, height: u32, format: TextureFormat, data: Vec<u8>) -> Image {
        let mut i = image_2d(width, height, 1, data, format);
        i.asset_usage = RenderAssetUsages::default();
        i
    }

    #[test]
    fn eight_and_sixteen_bit_images_read_their_first_channel_as_data() {
        let f = height_field_from_image(
            &image(2, 1, TextureFormat::R8Unorm, vec![0, 255]),
            Convention::Height,
            "a.png",
        )
        .unwrap();
        assert_eq!(f.depths(), &[1.0, 0.0]);
        // sRGB is not decoded: 128 is 128 / 255, and only red counts.
        let f = height_field_from_image(
            &image(1, 1, TextureFormat::Rgba8UnormSrgb, vec![128, 7, 9, 255]),
            Convention::Depth,
            "c.png",
        )
        .unwrap();
        assert_eq!(f.depths(), &[128.0 / 255.0]);
        let f = height_field_from_image(
            &image(
                1,
                1,
                TextureFormat::R16Unorm,
                65535u16.to_le_bytes().to_vec(),
            ),
            Convention::Depth,
            "d.png",
        )
        .unwrap();
        assert_eq!(f.depths(), &[1.0]);
    }

    #[test]
    fn a_float_image_round_trips_through_height_image() {
        let field = HeightField::from_fn(4, 3, |u, v| 0.1 + 0.5 * u * v);
        let mut img = height_image(&field);
        assert_eq!(img.texture_descriptor.format, TextureFormat::R32Float);
        img.asset_usage = RenderAssetUsages::default();
        let back = height_field_from_image(&img, Convention::Depth, "code").unwrap();
        assert_eq!(back.depths(), field.depths());
        // Exact 8-bit depths take R8Unorm and come back the same.
        let field = HeightField::from_depths(2, 1, vec![0.0, 51.0 / 255.0]).unwrap();
        let img = height_image(&field);
        assert_eq!(img.texture_descriptor.format, TextureFormat::R8Unorm);
        let back = height_field_from_image(&img, Convention::Depth, "code").unwrap();
        assert_eq!(back.depths(), field.depths());
    }

    #[test]
    fn bad_images_are_refused_with_their_name() {
        let e = height_field_from_image(
            &image(1, 1, TextureFormat::Rgba8Uint, vec![0; 4]),
            Convention::Height,
            "rocks.png",
        )
        .unwrap_err();
        assert!(e.to_string().contains("rocks.png"), "{e}");
        assert!(e.to_string().contains("Rgba8Uint"), "{e}");
        let e = height_field_from_image(
            &image(
                2,
                1,
                TextureFormat::R32Float,
                [0.5f32, 1.5].iter().flat_map(|v| v.to_le_bytes()).collect(),
            ),
            Convention::Depth,
            "hdr.exr",
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                ReliefError::Height(HeightError::BadValue { x: 1, y: 0, .. })
            ),
            "{e}"
        );
        let mut no_data = image(1, 1, TextureFormat::R8Unorm, vec![0]);
        no_data.data = None;
        let e = height_field_from_image(&no_data, Convention::Height, "gpu-only").unwrap_err();
        assert!(e.to_string().contains("MAIN_WORLD"), "{e}");
    }

    #[test]
    fn depth_maps_and_pyramid_images_hold_every_layer_and_level() {
        let field =
            HeightField::from_fn(16, 16, |u, v| 0.5 + 0.4 * (6.0 * u).sin() * (4.0 * v).cos());
        let set = depthrelief_bake::Bake::new(0.1)
            .directions(4, 2)
            .resolution(8)
            .oversample(16)
            .build(&field)
            .unwrap();
        let img = depth_map_image(&set);
        assert_eq!(img.texture_descriptor.size.depth_or_array_layers, 8);
        assert_eq!(img.data.as_ref().unwrap().len(), 8 * 8 * 8);
        assert_eq!(
            img.texture_view_descriptor.as_ref().unwrap().dimension,
            Some(TextureViewDimension::D2Array)
        );
        let pyramid = MinPyramid::build(&field);
        let img = pyramid_image(&pyramid);
        let texels: usize = pyramid.levels().iter().map(|l| l.mins.len()).sum();
        assert_eq!(
            img.texture_descriptor.mip_level_count as usize,
            pyramid.levels().len()
        );
        assert_eq!(img.data.as_ref().unwrap().len(), texels * 4);
        // Each level is the mip chain's size.
        let (w, h) = (pyramid.levels()[0].width, pyramid.levels()[0].height);
        for (k, l) in pyramid.levels().iter().enumerate() {
            assert_eq!(
                (l.width, l.height),
                ((w >> k).max(1), (h >> k).max(1)),
                "level {k}"
            );
        }
    }
}
