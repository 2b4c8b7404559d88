//! depthrelief's built-in meshes as Bevy meshes.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, Mesh, PrimitiveTopology};
use depthrelief_bake::teapot::teapot;

/// The Utah teapot of `depthrelief-bake` (`segments` per patch side) as a Bevy mesh, with
/// normals, uvs and tangents. `depthrelief-bake`'s tangent sign `w` puts `w · N × T` along
/// `+v`; Bevy's (glTF's) along `-v`, so `w` is negated here, and the material reads the frame
/// the mesh's uvs span.
#[must_use]
pub fn teapot_mesh(segments: u32) -> Mesh {
    let t = teapot(segments);
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    );
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_POSITION,
        t.vertices.iter().map(|v| v.position).collect::<Vec<_>>(),
    );
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_NORMAL,
        t.vertices.iter().map(|v| v.normal).collect::<Vec<_>>(),
    );
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_UV_0,
        t.vertices.iter().map(|v| v.uv).collect::<Vec<_>>(),
    );
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_TANGENT,
        t.vertices
            .iter()
            .map(|v| [v.tangent[0], v.tangent[1], v.tangent[2], -v.tangent[3]])
            .collect::<Vec<_>>(),
    );
    mesh.insert_indices(Indices::U32(t.indices));
    mesh
}
