//! The scene's meshes packed the way both backends draw them: every mesh in one vertex and one
//! index buffer, a mesh an index range and a vertex offset, and the index range of each draw's
//! geometry.

use crate::gpu_data::{MeshVertex, GROUND_INDICES};
use crate::teapot::Mesh;

use super::{Geometry, MeshInfo};

/// Where a mesh lies in the shared buffers: `index_count` indices from `first_index`, each
/// offset by `base_vertex`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IndexRange {
    pub first_index: u32,
    pub index_count: u32,
    pub base_vertex: i32,
}

/// The concatenated meshes, what the plan knows of each, and their ranges.
pub struct PackedMeshes {
    pub vertices: Vec<MeshVertex>,
    pub indices: Vec<u32>,
    pub ranges: Vec<IndexRange>,
    pub info: Vec<MeshInfo>,
}

impl PackedMeshes {
    pub fn new(meshes: &[Mesh]) -> PackedMeshes {
        let mut packed = PackedMeshes {
            vertices: Vec::new(),
            indices: Vec::new(),
            ranges: Vec::with_capacity(meshes.len()),
            info: Vec::with_capacity(meshes.len()),
        };
        for mesh in meshes {
            packed.ranges.push(IndexRange {
                first_index: packed.indices.len() as u32,
                index_count: mesh.indices.len() as u32,
                base_vertex: packed.vertices.len() as i32,
            });
            packed.info.push(MeshInfo::of(mesh));
            packed.vertices.extend_from_slice(&mesh.vertices);
            packed.indices.extend_from_slice(&mesh.indices);
        }
        packed
    }
}

/// The indices a draw of `geometry` reads: the ground's own buffer, or a mesh's range.
pub fn index_range(geometry: Geometry, ranges: &[IndexRange]) -> IndexRange {
    match geometry {
        Geometry::MirrorQuad => IndexRange {
            first_index: 0,
            index_count: GROUND_INDICES.len() as u32,
            base_vertex: 0,
        },
        Geometry::Mesh(m) => ranges[m as usize],
        // Three vertices from their index, no index buffer.
        Geometry::Screen => IndexRange {
            first_index: 0,
            index_count: 3,
            base_vertex: 0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_follow_one_another_in_the_shared_buffers() {
        let a = crate::teapot::tessellate(1);
        let b = crate::teapot::tessellate(2);
        let packed = PackedMeshes::new(&[a.clone(), b.clone()]);
        assert_eq!(packed.ranges[1].first_index as usize, a.indices.len());
        assert_eq!(packed.ranges[1].base_vertex as usize, a.vertices.len());
        assert_eq!(packed.indices.len(), a.indices.len() + b.indices.len());
        assert_eq!(
            index_range(Geometry::Mesh(1), &packed.ranges),
            packed.ranges[1]
        );
        assert_eq!(
            index_range(Geometry::MirrorQuad, &packed.ranges).index_count,
            6
        );
    }
}
