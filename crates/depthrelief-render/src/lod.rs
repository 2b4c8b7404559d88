//! Footprint-aware tracing on the GPU: the textures of group 1 (`lod.wgsl`, `main.wgsl`), read
//! by pipelines whose key has [`ReliefPipelineKey::lod`](crate::ReliefPipelineKey::lod).
//!
//! | binding | texture | from |
//! | --- | --- | --- |
//! | 0 | the mean mip chain's atlas, `R32Float`, gathered | [`MipAtlas`] of [`MeanMips`](depthrelief_bake::baked::MeanMips) |
//! | 1 | the mean normals, `Rgba16Float`, one mip level per level | [`MeanNormals`] |
//! | 2 | the visible means, `Rgba16Float` array, a layer per direction, a mip level per level | [`VisibleMeans`] |
//! | 3 | a linear sampler (uv and mip levels) addressed as the height field | |
//!
//! The atlas is read through the gather sampler of group 0, so the traced surface is the CPU's
//! bit for bit; the normals and the visible means only shade, through the linear filter.

use crate::context::{with_error_scopes, GpuError};
use depthrelief_bake::baked::{MeanNormals, VisibleMeans};
use depthrelief_bake::horizon::LodData;
use depthrelief_bake::Addressing;
use depthrelief_shaders::MipAtlas;
use half::f16;

/// The textures and sampler of group 1 for one height field.
#[derive(Debug)]
pub struct LodTextures {
    /// Binding 0.
    pub atlas: wgpu::TextureView,
    /// Binding 1.
    pub normals: wgpu::TextureView,
    /// Binding 2.
    pub visible: wgpu::TextureView,
    /// Binding 3.
    pub sampler: wgpu::Sampler,
}

fn half_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values
        .into_iter()
        .flat_map(|v| f16::from_f32(v).to_le_bytes())
        .collect()
}

/// A texture of `format` with `levels[k] = (width, height, bytes of every layer)` as mip
/// level `k`.
fn create_levels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    format: wgpu::TextureFormat,
    layers: u32,
    texel_bytes: u32,
    levels: &[(u32, u32, Vec<u8>)],
) -> wgpu::Texture {
    let (w0, h0, _) = &levels[0];
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: *w0,
            height: *h0,
            depth_or_array_layers: layers,
        },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (k, (w, h, bytes)) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: k as u32,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(w * texel_bytes),
                rows_per_image: Some(*h),
            },
            wgpu::Extent3d {
                width: *w,
                height: *h,
                depth_or_array_layers: layers,
            },
        );
    }
    texture
}

fn normals_levels(normals: &MeanNormals) -> Vec<(u32, u32, Vec<u8>)> {
    (0..=normals.top())
        .map(|l| {
            let (w, h, v) = normals.level(l);
            (
                w,
                h,
                half_bytes(v.iter().flat_map(|n| [n[0], n[1], n[2], 0.0])),
            )
        })
        .collect()
}

fn visible_levels(visible: &VisibleMeans) -> Vec<(u32, u32, Vec<u8>)> {
    let layers = visible.directions().count();
    (visible.base_level()..=visible.top())
        .map(|l| {
            let (w, h, _) = visible.level(0, l);
            let bytes = half_bytes((0..layers).flat_map(|layer| {
                let (_, _, texels) = visible.level(layer, l);
                texels.iter().flat_map(|t| *t).collect::<Vec<f32>>()
            }));
            (w, h, bytes)
        })
        .collect()
}

/// The linear sampler of binding 3: linear in uv and between mip levels, repeat or clamp as the
/// height field is addressed.
#[must_use]
pub fn filter_sampler_descriptor(addressing: Addressing) -> wgpu::SamplerDescriptor<'static> {
    let mode = match addressing {
        Addressing::Wrap => wgpu::AddressMode::Repeat,
        Addressing::Clamp => wgpu::AddressMode::ClampToEdge,
    };
    wgpu::SamplerDescriptor {
        label: Some("depthrelief lod filter"),
        address_mode_u: mode,
        address_mode_v: mode,
        address_mode_w: mode,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        ..wgpu::SamplerDescriptor::default()
    }
}

impl LodTextures {
    /// Uploads `data` (built for a field addressed as `addressing`).
    ///
    /// # Errors
    /// [`GpuError::Invalid`] for visible means with more directions than the device's array
    /// layers; [`GpuError::Wgpu`] when wgpu refuses a texture.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &LodData<'_>,
        addressing: Addressing,
    ) -> Result<Self, GpuError> {
        let layers = data.visible.directions().count();
        let limit = device.limits().max_texture_array_layers;
        if layers > limit {
            return Err(GpuError::Invalid(format!(
                "visible means of {layers} directions: the device holds at most {limit} array layers"
            )));
        }
        let atlas = MipAtlas::new(data.mips);
        with_error_scopes(device, || {
            let atlas_bytes: Vec<u8> = atlas.texels.iter().flat_map(|v| v.to_le_bytes()).collect();
            let atlas = create_levels(
                device,
                queue,
                "depthrelief mip atlas",
                wgpu::TextureFormat::R32Float,
                1,
                4,
                &[(atlas.width, atlas.height, atlas_bytes)],
            );
            let normals = create_levels(
                device,
                queue,
                "depthrelief mean normals",
                wgpu::TextureFormat::Rgba16Float,
                1,
                8,
                &normals_levels(data.normals),
            );
            let visible = create_levels(
                device,
                queue,
                "depthrelief visible means",
                wgpu::TextureFormat::Rgba16Float,
                layers,
                8,
                &visible_levels(data.visible),
            );
            Self::from_textures(device, &atlas, &normals, &visible, addressing)
        })
    }

    /// One-texel stand-ins, zero-initialised by wgpu (no upload): the renderer's own.
    pub(crate) fn dummy_without_queue(device: &wgpu::Device) -> Result<Self, GpuError> {
        with_error_scopes(device, || {
            let one = |label, format| crate::upload::one_texel(device, label, format).0;
            Self::from_textures(
                device,
                &one(
                    "depthrelief mip atlas (none)",
                    wgpu::TextureFormat::R32Float,
                ),
                &one(
                    "depthrelief mean normals (none)",
                    wgpu::TextureFormat::Rgba16Float,
                ),
                &one(
                    "depthrelief visible means (none)",
                    wgpu::TextureFormat::Rgba16Float,
                ),
                Addressing::Wrap,
            )
        })
    }

    /// The views of the three textures (the visible means as an array) and the filter sampler.
    fn from_textures(
        device: &wgpu::Device,
        atlas: &wgpu::Texture,
        normals: &wgpu::Texture,
        visible: &wgpu::Texture,
        addressing: Addressing,
    ) -> Self {
        Self {
            atlas: atlas.create_view(&wgpu::TextureViewDescriptor::default()),
            normals: normals.create_view(&wgpu::TextureViewDescriptor::default()),
            visible: visible.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..wgpu::TextureViewDescriptor::default()
            }),
            sampler: device.create_sampler(&filter_sampler_descriptor(addressing)),
        }
    }

    /// The layout of group 1.
    #[must_use]
    pub fn layout_descriptor() -> wgpu::BindGroupLayoutDescriptor<'static> {
        const fn texture(
            binding: u32,
            filterable: bool,
            view_dimension: wgpu::TextureViewDimension,
        ) -> wgpu::BindGroupLayoutEntry {
            wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable },
                    view_dimension,
                    multisampled: false,
                },
                count: None,
            }
        }
        const ENTRIES: [wgpu::BindGroupLayoutEntry; 4] = [
            texture(0, false, wgpu::TextureViewDimension::D2),
            texture(1, true, wgpu::TextureViewDimension::D2),
            texture(2, true, wgpu::TextureViewDimension::D2Array),
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ];
        wgpu::BindGroupLayoutDescriptor {
            label: Some("depthrelief group 1 (lod)"),
            entries: &ENTRIES,
        }
    }

    /// The bind group of these textures under `layout` ([`LodTextures::layout_descriptor`]).
    #[must_use]
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depthrelief group 1 (lod)"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&self.atlas),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&self.normals),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&self.visible),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        })
    }
}
