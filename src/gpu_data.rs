//! Plain data shared with the shaders (`shaders/common.glsl`, `shaders/scene.wgsl`): the world
//! uniform blocks (std140) and the per-instance storage buffer (std430).

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, Mat4};

use crate::object::Material;

/// One world's `World` uniform block: how the real world, or the mirror world seen through the
/// reflector, is viewed and lit. A draw picks its block with a dynamic offset.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct WorldUniforms {
    /// Clip space from eye-relative world: `P·V`, or `P′·V` for the oblique reflection.
    pub clip_from_world: [f32; 16],
    /// Applied to every instance's world position before `clip_from_world`: the identity for the
    /// real world, the reflection `R` (about the eye-relative plane) for the mirror world.
    pub world_transform: [f32; 16],
    /// Eye-relative; the mirror world's is the light reflected through the plane (`R·light`).
    pub light_position: [f32; 4],
    /// The light's emitted intensity Le and the ambient La.
    pub light_emitted: f32,
    pub light_ambient: f32,
    /// The mirror's alpha: in a mirror's surface block that mirror's, elsewhere the first's.
    pub mirror_alpha: f32,
    /// 1: the mirror's alpha is weighted by Schlick's Fresnel term; 0: constant.
    pub fresnel: u32,
    /// Points with `clip_plane · (p, 1) < 0` are clipped by the clip-distance and discard
    /// methods; (0, 0, 0, 1) keeps everything. Eye-relative world.
    pub clip_plane: [f32; 4],
    /// The frame's target: width, height and their inverses, in pixels (the plan writes it;
    /// the texture method's ground turns `gl_FragCoord` into reflection-texture coordinates).
    pub target_size: [f32; 4],
    /// The rough reflection's lobe angle σθ in radians (`crate::gloss`; 0: a sharp mirror).
    pub lobe_angle: f32,
    /// The projection's `P₁₁`, for the blur's size in texels.
    pub projection_y: f32,
    /// 1 in a mirror world whose objects write their blur factor ρ into alpha (the texture
    /// method's; the plan sets it).
    pub writes_blur: u32,
    pub gloss_unused: f32,
    /// The clear colour: what the recursive frame paints inside a mirror before its reflection
    /// (nothing reflected shows the sky, as in the seed's reflection pass).
    pub background: [f32; 4],
    /// The plane a reflection texture's blur factors are measured from: the plane of the
    /// mirror whose texture the draw is in, eye-relative (the texture method's; the plan sets
    /// it with `writes_blur`).
    pub blur_plane: [f32; 4],
}

/// One drawn object, in the `Instances` storage buffer (std430): its eye-relative model matrix,
/// the normal matrix computed on the CPU, and its material.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct InstanceData {
    pub world_from_model: [f32; 16],
    /// Columns of the inverse transpose of the model's 3×3 part (w unused).
    pub normal_from_model: [[f32; 4]; 3],
    /// rgb, a unused.
    pub base_color: [f32; 4],
    /// kd, ks, shininess, and the sign of the model's determinant (−1 where the placement
    /// mirrors the mesh).
    pub material: [f32; 4],
}

impl InstanceData {
    /// From an eye-relative model matrix in f64; the normal matrix is inverted in f64 too.
    pub fn new(world_from_model: DMat4, material: &Material) -> InstanceData {
        let linear = DMat3::from_mat4(world_from_model);
        let normal = linear.inverse().transpose();
        let column = |c: glam::DVec3| [c.x as f32, c.y as f32, c.z as f32, 0.0];
        InstanceData {
            world_from_model: world_from_model.as_mat4().to_cols_array(),
            normal_from_model: [
                column(normal.x_axis),
                column(normal.y_axis),
                column(normal.z_axis),
            ],
            base_color: material.base_color.extend(1.0).to_array(),
            // The shaders' two-sided rule needs to know a mirroring placement.
            material: [
                material.kd,
                material.ks,
                material.shininess,
                if linear.determinant() < 0.0 {
                    -1.0
                } else {
                    1.0
                },
            ],
        }
    }

    pub fn model(&self) -> Mat4 {
        Mat4::from_cols_array(&self.world_from_model)
    }
}

/// One object as the scene keeps it on the GPU (std430), uploaded when the scene changes:
/// what does not depend on the time or the eye. `shaders/animate.comp` (and
/// [`ObjectData::instance`], the same arithmetic on the CPU) turns it into the frame's
/// [`InstanceData`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ObjectData {
    /// Columns of the placement's linear part `R·S` (w unused).
    pub linear: [[f32; 4]; 3],
    /// Columns of its inverse transpose (w unused).
    pub normal: [[f32; 4]; 3],
    /// The position in two floats (`animation::Split`), w unused.
    pub position_hi: [f32; 4],
    pub position_lo: [f32; 4],
    /// The jump: base height, amplitude (0 for a fixed object), phase; w unused.
    pub jump: [f32; 4],
    pub base_color: [f32; 4],
    /// As [`InstanceData::material`].
    pub material: [f32; 4],
}

impl ObjectData {
    pub fn new(object: &crate::object::Object) -> ObjectData {
        // The placement without its translation: the instance's 3×3 part, computed in f64.
        let linear = object.model_f64(0.0);
        let at_origin = InstanceData::new(
            glam::DMat4::from_mat3(DMat3::from_mat4(linear)),
            &object.material,
        );
        let m = &at_origin.world_from_model;
        let column = |c: usize| [m[4 * c], m[4 * c + 1], m[4 * c + 2], 0.0];
        let split = crate::animation::Split::new(object.position);
        let jump = match object.jump {
            Some(j) if j.enabled => [j.base_y, j.amplitude, j.phase, 0.0],
            Some(j) => [j.base_y, 0.0, 0.0, 0.0],
            None => [0.0; 4],
        };
        ObjectData {
            linear: [column(0), column(1), column(2)],
            normal: at_origin.normal_from_model,
            position_hi: split.hi.extend(0.0).to_array(),
            position_lo: split.lo.extend(0.0).to_array(),
            jump,
            base_color: at_origin.base_color,
            material: at_origin.material,
        }
    }

    /// The object's instance at `time` for a camera at `eye`, as the GPU's animation pass
    /// computes it: its placement's translation eye-relative, lifted by the jump.
    pub fn instance(&self, eye: crate::animation::Split, time: f32) -> InstanceData {
        let position = crate::animation::Split {
            hi: glam::Vec3::from_slice(&self.position_hi[..3]),
            lo: glam::Vec3::from_slice(&self.position_lo[..3]),
        };
        let mut t = position.relative_to(eye);
        t.y += crate::animation::height(self.jump, time);
        let l = &self.linear;
        InstanceData {
            world_from_model: [
                l[0][0], l[0][1], l[0][2], 0.0, l[1][0], l[1][1], l[1][2], 0.0, l[2][0], l[2][1],
                l[2][2], 0.0, t.x, t.y, t.z, 1.0,
            ],
            normal_from_model: self.normal,
            base_color: self.base_color,
            material: self.material,
        }
    }
}

/// The animation pass's constants (`shaders/animate.comp`'s push constants, `animate.wgsl`'s
/// uniform block): the eye in two floats, the time, and where the objects' instances start.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AnimateConstants {
    pub eye_hi: [f32; 4],
    pub eye_lo: [f32; 4],
    pub time: f32,
    pub first: u32,
    pub count: u32,
    pub unused: u32,
}

/// The animation pass's workgroup size (`local_size_x`, `@workgroup_size`).
pub const ANIMATE_GROUP: u32 = 128;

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

/// The most planes a view's culling test holds: a frustum's six and a portal's four.
pub const CULL_PLANES: usize = 10;

/// One view's culling test, as `shaders/cull.comp` reads it (std430): the f32 image of a
/// `plan::ViewTest`, and the view's `--lod auto` rule where the GPU picks its levels.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CullTest {
    pub transform: [f32; 16],
    /// Unused planes are (0, 0, 0, 1), which keep everything.
    pub planes: [[f32; 4]; CULL_PLANES],
    pub clip_plane: [f32; 4],
    /// x: the transform's stretch; y: 1 where `clip_plane` applies; z: the CPU's slack
    /// (`culling::SLACK`), which the GPU adds where the CPU's test does; w unused.
    pub params: [f32; 4],
    /// The camera's clip-space w row (eye-relative world): a point's depth in the view.
    pub lod_row_w: [f32; 4],
    /// x: the projection's pixels per unit at depth 1 (`view_lod`'s `row_y`); y: the length of
    /// `lod_row_w`'s xyz; z: the budget in pixels over the view's weight (infinite: the
    /// coarsest level); w unused.
    pub lod: [f32; 4],
}

/// One object draw's candidates as `shaders/cull.comp` reads them (std430): the test, where the
/// candidates are, and the outputs (levels) it sorts its survivors into.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CullGroupData {
    /// Model space, of the mesh the objects name: what `--lod auto`'s rule measures.
    pub sphere: [f32; 4],
    pub test: u32,
    pub count: u32,
    /// Where the candidates start: in the frame's list of instance indices where `scene_base`
    /// is [`NOT_SCENE`], else in the scene's order of objects, whose instances start at
    /// `scene_base` (after the quads).
    pub candidates: u32,
    pub scene_base: u32,
    /// Its outputs, [`CullOutputData`] `first_output..first_output + outputs`, coarsest level
    /// first; more than one only where the GPU picks the levels.
    pub first_output: u32,
    pub outputs: u32,
    pub unused: [u32; 2],
}

/// The most outputs (levels) a culling group sorts its survivors into (`shaders/cull.comp`
/// scans them eight to a `uvec4`, 16 bits each).
pub const MAX_CULL_OUTPUTS: usize = 16;

/// One indirect draw the culling pass writes (std430): its mesh's bounds and index range, the
/// level's geometric error, and where its group's instance range starts (the group's outputs
/// share it, each output's survivors after the earlier outputs'). Its command is the one at the
/// same index.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CullOutputData {
    /// Model space: centre and radius.
    pub sphere: [f32; 4],
    pub box_lo: [f32; 4],
    pub box_hi: [f32; 4],
    /// The level's geometric error in model units (0 for a mesh without levels).
    pub error: f32,
    pub index_count: u32,
    pub first_index: u32,
    pub vertex_offset: i32,
    pub first: u32,
    pub unused: [u32; 3],
}

/// [`CullGroupData::scene_base`] of candidates from the frame's list.
pub const NOT_SCENE: u32 = u32::MAX;

/// `VkDrawIndexedIndirectCommand`, as the culling pass writes it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct DrawCommand {
    pub index_count: u32,
    pub instance_count: u32,
    pub first_index: u32,
    pub vertex_offset: i32,
    pub first_instance: u32,
}

const _: () = assert!(std::mem::size_of::<WorldUniforms>() == 240);
const _: () = assert!(std::mem::size_of::<CullTest>() == 288);
const _: () = assert!(std::mem::size_of::<CullGroupData>() == 48);
const _: () = assert!(std::mem::size_of::<CullOutputData>() == 80);
const _: () = assert!(std::mem::size_of::<DrawCommand>() == 20);
const _: () = assert!(std::mem::size_of::<InstanceData>() == 144);
const _: () = assert!(std::mem::size_of::<ObjectData>() == 176);

/// [`WorldUniforms::target_size`] of a `width × height` target.
pub fn target_size(width: u32, height: u32) -> [f32; 4] {
    let (w, h) = (width as f32, height as f32);
    [w, h, 1.0 / w, 1.0 / h]
}
