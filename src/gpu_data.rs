//! Plain data shared with the shaders (`shaders/common.glsl`), laid out as std140 / push constants.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::scene::{DrawTransform, Scene};

/// One world's `Shading` uniform block.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ShadingUniforms {
    pub light_position: [f32; 4],
    pub eye_position: [f32; 4],
    pub base_color: [f32; 4],
    /// Le, La, kd, ks.
    pub light_terms: [f32; 4],
    /// Shininess, ground alpha.
    pub surface_terms: [f32; 4],
    /// Points with `clip_plane · (p, 1) < 0` are clipped by the clip-distance and discard
    /// methods; (0, 0, 0, 1) keeps everything.
    pub clip_plane: [f32; 4],
}

impl ShadingUniforms {
    pub fn new(scene: &Scene, light_position: Vec3) -> Self {
        let m = &scene.material;
        ShadingUniforms {
            light_position: light_position.extend(1.0).to_array(),
            eye_position: scene.camera.eye.extend(1.0).to_array(),
            base_color: m.base_color.extend(1.0).to_array(),
            light_terms: [scene.light.emitted, scene.light.ambient, m.kd, m.ks],
            surface_terms: [m.shininess, scene.reflector.alpha, 0.0, 0.0],
            clip_plane: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// The `Draw` push-constant block: 128 bytes, the size every Vulkan device guarantees.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct DrawConstants {
    pub clip_from_model: [f32; 16],
    pub world_from_model: [f32; 16],
}

impl From<DrawTransform> for DrawConstants {
    fn from(draw: DrawTransform) -> Self {
        DrawConstants {
            clip_from_model: draw.clip_from_model.to_cols_array(),
            world_from_model: draw.world_from_model.to_cols_array(),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GroundVertex {
    pub position: [f32; 3],
    pub uv: [f32; 2],
}

/// The ground quad in its own frame: (u, 0, v) with uv = (u, v). Its model matrix maps it onto the
/// reflector (`Reflector::model`).
pub const GROUND_QUAD: [GroundVertex; 4] = [
    GroundVertex {
        position: [0.0, 0.0, 0.0],
        uv: [0.0, 0.0],
    },
    GroundVertex {
        position: [1.0, 0.0, 0.0],
        uv: [1.0, 0.0],
    },
    GroundVertex {
        position: [1.0, 0.0, 1.0],
        uv: [1.0, 1.0],
    },
    GroundVertex {
        position: [0.0, 0.0, 1.0],
        uv: [0.0, 1.0],
    },
];
pub const GROUND_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

const _: () = assert!(std::mem::size_of::<DrawConstants>() == 128);
const _: () = assert!(std::mem::size_of::<ShadingUniforms>() == 96);
