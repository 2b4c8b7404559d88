//! The vertex layout of every relief mesh.

use bytemuck::{Pod, Zeroable};

/// One vertex: world position, unit normal, texture coordinates, tangent and curvature. WGSL
/// twin: `struct VertexIn` in `shaders/main.wgsl` (locations 0 to 4).
///
/// `tangent.xyz` is the unit tangent along `+u`; `tangent.w` is the sign such that the
/// bitangent `B = w · cross(N, T)` points along `+v` (the sign the `mikktspace` crate
/// returns; glTF's and Bevy's `w` is the opposite, and the glTF loader negates it).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// World-space position.
    pub position: [f32; 3],
    /// Unit normal, pointing out of the surface.
    pub normal: [f32; 3],
    /// Texture coordinates (not wrapped; tiling is the sampler's business).
    pub uv: [f32; 2],
    /// Unit tangent along `+u` and the bitangent sign.
    pub tangent: [f32; 4],
    /// The surface's normal curvatures along the tangent and the bitangent in uv units
    /// (`κ · W`: `κ` in 1 / world length, positive convex, `W` the world length of one uv
    /// unit), read by the curved ray of silhouettes (`shell_curvature` in `curved.wgsl`); 0 is
    /// flat, and a mesh without curvature keeps today's behaviour.
    pub curvature: [f32; 2],
}

impl Vertex {
    /// The vertex buffer layout (locations 0: position, 1: normal, 2: uv, 3: tangent, 4:
    /// curvature).
    pub const ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
        0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4, 4 => Float32x2
    ];

    /// The `wgpu` vertex buffer layout of [`Vertex`].
    #[must_use]
    pub fn layout() -> wgpu::VertexBufferLayout<'static> {
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as wgpu::BufferAddress,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &Self::ATTRIBUTES,
        }
    }
}
