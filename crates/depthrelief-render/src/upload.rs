//! Uploading a height field and its baked data: the textures bound at group 0 of `main.wgsl`
//! (1 the height field, 2 the depth maps, 3 the baked AO, 4 the min pyramid, 5 the cone texture).

use crate::context::{with_error_scopes, GpuError};
use depthrelief_bake::ao::BakedAo;
use depthrelief_bake::baked::{ConeMap, MinPyramid};
use depthrelief_bake::{BitDepth, DepthMapSet, HeightField};

/// Checks that a texture of `width × height` fits a device whose `max_texture_dimension_2d` is
/// `max` (each side 1 to `max`).
///
/// # Errors
/// [`GpuError::BadSize`].
pub fn check_size(width: u32, height: u32, max: u32) -> Result<(), GpuError> {
    if width == 0 || height == 0 || width > max || height > max {
        return Err(GpuError::BadSize { width, height, max });
    }
    Ok(())
}

/// Checks that `layers` depth maps fit a device whose `max_texture_array_layers` is `limit`.
///
/// # Errors
/// [`GpuError::TooManyLayers`] when `layers > limit`; [`GpuError::Invalid`] for 0 layers.
pub fn check_layers(layers: u32, limit: u32) -> Result<(), GpuError> {
    if layers == 0 {
        return Err(GpuError::Invalid("a depth-map set has no layers".into()));
    }
    if layers > limit {
        return Err(GpuError::TooManyLayers { layers, limit });
    }
    Ok(())
}

/// A sampled 2D (array) texture of `size` and `format`, filled with `bytes` (unpadded rows
/// of `bytes_per_row`, layer after layer): what both uploads do.
fn create_filled(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: wgpu::Extent3d,
    format: wgpu::TextureFormat,
    bytes: &[u8],
    bytes_per_row: u32,
) -> wgpu::Texture {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    // queue.write_texture takes unpadded rows.
    queue.write_texture(
        texture.as_image_copy(),
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(bytes_per_row),
            rows_per_image: Some(size.height),
        },
        size,
    );
    texture
}

/// A 1 × 1 single-level sampled texture of `format` (zero-initialised by wgpu) and its view: the
/// `dummy` of each binding, so the bind group layout is the same for every material.
pub(crate) fn one_texel(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    (texture, view)
}

/// The height field as a texture of depths (0 = the polygon, 1 = the bottom), read in the shader
/// with one `textureGather` per bilinear read (the interpolation is done by `sample_height` in
/// `common.wgsl`, exactly as the CPU reference does it; the sampler is
/// [`gather_sampler_descriptor`](crate::gather_sampler_descriptor)), in the smallest format that holds the field's values
/// exactly: `R8Unorm` when every depth is a multiple of 1/255 (8-bit sources), `R32Float`
/// otherwise (16-bit PNG, EXR, procedural fields). `R16Unorm` would need an optional device
/// feature, so 16-bit sources take `R32Float`.
#[derive(Debug, Clone)]
pub struct HeightTexture {
    /// The texture (`TEXTURE_BINDING | COPY_DST`).
    pub texture: wgpu::Texture,
    /// Its default 2D view.
    pub view: wgpu::TextureView,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The format chosen ([`HeightTexture::format_for`]).
    pub format: wgpu::TextureFormat,
}

impl HeightTexture {
    /// The format of the full-precision path.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

    /// The format `field` is uploaded in: `R8Unorm` if every depth is exactly `k / 255` (as
    /// `f32`), else `R32Float`.
    #[must_use]
    pub fn format_for(field: &HeightField) -> wgpu::TextureFormat {
        let eight_bit = field.depths().iter().all(|&d| {
            let k = (d * 255.0).round();
            k / 255.0 == d
        });
        if eight_bit {
            wgpu::TextureFormat::R8Unorm
        } else {
            Self::FORMAT
        }
    }

    /// Uploads `field`.
    ///
    /// # Errors
    /// [`GpuError::BadSize`] when a side exceeds the device's `max_texture_dimension_2d`;
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        field: &HeightField,
    ) -> Result<Self, GpuError> {
        let (width, height) = (field.width(), field.height());
        check_size(width, height, device.limits().max_texture_dimension_2d)?;
        let depths = field.depths();
        let expected = width as usize * height as usize;
        if depths.len() != expected {
            return Err(GpuError::Invalid(format!(
                "height field of {width}x{height} holds {} depths, not {expected}",
                depths.len()
            )));
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let format = Self::format_for(field);
        let codes: Vec<u8>;
        let (bytes, texel): (&[u8], u32) = if format == wgpu::TextureFormat::R8Unorm {
            codes = depths.iter().map(|&d| (d * 255.0).round() as u8).collect();
            (&codes, 1)
        } else {
            (bytemuck::cast_slice(depths), 4)
        };
        with_error_scopes(device, || {
            let texture = create_filled(
                device,
                queue,
                "depthrelief height",
                size,
                format,
                bytes,
                width * texel,
            );
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            Self {
                texture,
                view,
                width,
                height,
                format,
            }
        })
    }
}

/// A depth-map set as one `texture_2d_array<u32>` (`R8Uint` or `R16Uint` by the set's
/// [`BitDepth`]), one layer per direction in the set's layer order, read with `textureLoad`.
#[derive(Debug, Clone)]
pub struct DepthMapTexture {
    /// The texture (`TEXTURE_BINDING | COPY_DST`).
    pub texture: wgpu::Texture,
    /// Its `D2Array` view over every layer.
    pub view: wgpu::TextureView,
    /// Side of each map, texels.
    pub resolution: u32,
    /// Number of layers (directions).
    pub layers: u32,
    /// `R8Uint` or `R16Uint`.
    pub format: wgpu::TextureFormat,
}

impl DepthMapTexture {
    /// The texture format of a bit depth.
    #[must_use]
    pub fn format_of(bits: BitDepth) -> wgpu::TextureFormat {
        match bits {
            BitDepth::Eight => wgpu::TextureFormat::R8Uint,
            BitDepth::Sixteen => wgpu::TextureFormat::R16Uint,
        }
    }

    /// Uploads `set`.
    ///
    /// # Errors
    /// [`GpuError::TooManyLayers`] when the set has more layers than the device's
    /// `max_texture_array_layers`; [`GpuError::BadSize`] when the resolution exceeds
    /// `max_texture_dimension_2d`; [`GpuError::Invalid`] when the data does not hold
    /// `layers × resolution²` codes; [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        set: &DepthMapSet,
    ) -> Result<Self, GpuError> {
        let limits = device.limits();
        let layers = set.layers();
        check_layers(layers, limits.max_texture_array_layers)?;
        let r = set.resolution;
        check_size(r, r, limits.max_texture_dimension_2d)?;
        let expected = layers as usize * r as usize * r as usize;
        if set.data.len() != expected {
            return Err(GpuError::Invalid(format!(
                "depth-map set of {layers} layers of {r}x{r} holds {} codes, not {expected}",
                set.data.len()
            )));
        }
        let format = Self::format_of(set.bits);
        let bytes = set.data.to_le_bytes();
        let texel_bytes = set.bits.bits() / 8;
        Self::from_bytes(device, queue, &bytes, r, layers, format, texel_bytes)
    }

    /// A 1 × 1 × 1 `R8Uint` texture holding 0, bound when a pipeline needs no depth maps (the
    /// bind group layout is the same for every method).
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn dummy(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, GpuError> {
        Self::from_bytes(device, queue, &[0], 1, 1, wgpu::TextureFormat::R8Uint, 1)
    }

    fn from_bytes(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        bytes: &[u8],
        resolution: u32,
        layers: u32,
        format: wgpu::TextureFormat,
        texel_bytes: u32,
    ) -> Result<Self, GpuError> {
        let size = wgpu::Extent3d {
            width: resolution,
            height: resolution,
            depth_or_array_layers: layers,
        };
        with_error_scopes(device, || {
            // Layer-major, row-major: exactly the layout of `DepthData::to_le_bytes`.
            let texture = create_filled(
                device,
                queue,
                "depthrelief depth maps",
                size,
                format,
                bytes,
                resolution * texel_bytes,
            );
            // A single-layer texture's default view is 2D: ask for the array explicitly.
            let view = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("depthrelief depth maps"),
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            });
            Self {
                texture,
                view,
                resolution,
                layers,
                format,
            }
        })
    }
}

/// A baked ambient-occlusion texture ([`BakedAo`]): `R32Float`, one accessibility per height
/// texel, read in the shader with `textureGather` and interpolated by hand
/// (`ao_baked` in `ao.wgsl`, the height field's own sampling), bound at group 0, binding 3.
#[derive(Debug, Clone)]
pub struct AoTexture {
    /// The texture (`TEXTURE_BINDING | COPY_DST`).
    pub texture: wgpu::Texture,
    /// Its default 2D view.
    pub view: wgpu::TextureView,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
}

impl AoTexture {
    /// The format.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

    /// Uploads `ao`.
    ///
    /// # Errors
    /// [`GpuError::BadSize`] when a side exceeds the device's `max_texture_dimension_2d`;
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, ao: &BakedAo) -> Result<Self, GpuError> {
        let (width, height) = (ao.width(), ao.height());
        check_size(width, height, device.limits().max_texture_dimension_2d)?;
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        with_error_scopes(device, || {
            let texture = create_filled(
                device,
                queue,
                "depthrelief baked ao",
                size,
                Self::FORMAT,
                bytemuck::cast_slice(ao.values()),
                width * 4,
            );
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            Self {
                texture,
                view,
                width,
                height,
            }
        })
    }

    /// A 1 × 1 texture (zero-initialised by wgpu), bound when no AO texture is: the bind group
    /// layout is the same for every material. Reading it (`AoMode::Baked` without a baked
    /// texture) gives accessibility 0.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn dummy(device: &wgpu::Device) -> Result<Self, GpuError> {
        with_error_scopes(device, || {
            let (texture, view) = one_texel(device, "depthrelief no baked ao", Self::FORMAT);
            Self {
                texture,
                view,
                width: 1,
                height: 1,
            }
        })
    }
}

/// The min pyramid of the height field's cells ([`MinPyramid`]): one `R32Float` texture whose
/// mip level `k` is the pyramid's level `k` (`fetch_pyramid` in `maxmip.wgsl`, one
/// `textureLoad` per block), bound at group 0, binding 4.
#[derive(Debug, Clone)]
pub struct PyramidTexture {
    /// The texture (`TEXTURE_BINDING | COPY_DST`), every level.
    pub texture: wgpu::Texture,
    /// Its view over every mip level.
    pub view: wgpu::TextureView,
    /// Mip levels.
    pub levels: u32,
}

impl PyramidTexture {
    /// The format.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

    /// Uploads `pyramid`, level by level.
    ///
    /// # Errors
    /// [`GpuError::BadSize`] when level 0 exceeds the device's `max_texture_dimension_2d`;
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        pyramid: &MinPyramid,
    ) -> Result<Self, GpuError> {
        let levels = pyramid.levels();
        let (width, height) = (levels[0].width, levels[0].height);
        check_size(width, height, device.limits().max_texture_dimension_2d)?;
        with_error_scopes(device, || {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("depthrelief min pyramid"),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: levels.len() as u32,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: Self::FORMAT,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            for (k, level) in levels.iter().enumerate() {
                let size = wgpu::Extent3d {
                    width: level.width,
                    height: level.height,
                    depth_or_array_layers: 1,
                };
                queue.write_texture(
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: k as u32,
                        origin: wgpu::Origin3d::ZERO,
                        aspect: wgpu::TextureAspect::All,
                    },
                    bytemuck::cast_slice(&level.mins),
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(level.width * 4),
                        rows_per_image: Some(level.height),
                    },
                    size,
                );
            }
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            Self {
                texture,
                view,
                levels: levels.len() as u32,
            }
        })
    }

    /// A 1 × 1 single-level texture, bound when no pyramid is (the layout is the same for every
    /// material); `maxmip` over it treats the whole field as one block of depth 0.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn dummy(device: &wgpu::Device) -> Result<Self, GpuError> {
        with_error_scopes(device, || {
            let (texture, view) = one_texel(device, "depthrelief no min pyramid", Self::FORMAT);
            Self {
                texture,
                view,
                levels: 1,
            }
        })
    }
}

/// The cone texture of a [`ConeMap`]: `Rg32Float`, per height texel its depth and cone ratio
/// (`sample_cone` in `cone.wgsl`, read bilinearly by hand from two `textureGather`s, one per
/// channel: one fetch, an engine's one filtered read),
/// bound at group 0, binding 5.
#[derive(Debug, Clone)]
pub struct ConeTexture {
    /// The texture (`TEXTURE_BINDING | COPY_DST`).
    pub texture: wgpu::Texture,
    /// Its default view.
    pub view: wgpu::TextureView,
}

impl ConeTexture {
    /// The format.
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;

    /// Uploads `cones` with the depths of `field` (the field it was built from).
    ///
    /// # Errors
    /// [`GpuError::Invalid`] when `cones` was not built from `field`; [`GpuError::BadSize`] when
    /// a side exceeds the device's `max_texture_dimension_2d`; [`GpuError::Wgpu`] when wgpu
    /// refuses the texture.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        cones: &ConeMap,
        field: &HeightField,
    ) -> Result<Self, GpuError> {
        cones
            .check_compatible(field)
            .map_err(|e| GpuError::Invalid(e.to_string()))?;
        let (width, height) = (field.width(), field.height());
        check_size(width, height, device.limits().max_texture_dimension_2d)?;
        let texels = cones.gpu_texels(field);
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        with_error_scopes(device, || {
            let texture = create_filled(
                device,
                queue,
                "depthrelief cone texture",
                size,
                Self::FORMAT,
                bytemuck::cast_slice(&texels),
                width * 8,
            );
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            Self { texture, view }
        })
    }

    /// A 1 × 1 texture, bound when no cone map is (the layout is the same for every material).
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the texture.
    pub fn dummy(device: &wgpu::Device) -> Result<Self, GpuError> {
        with_error_scopes(device, || {
            let (texture, view) = one_texel(device, "depthrelief no cone texture", Self::FORMAT);
            Self { texture, view }
        })
    }
}
