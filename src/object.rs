//! A scene's objects: where each is placed, its material and its jump.

use glam::{DMat4, DVec3, Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub base_color: Vec3,
    pub kd: f32,
    pub ks: f32,
    pub shininess: f32,
}

impl Material {
    /// The seed's teapot: light grey, kd 1, ks 0.5, shininess 80.
    pub const SEED: Material = Material {
        base_color: Vec3::splat(0.9),
        kd: 1.0,
        ks: 0.5,
        shininess: 80.0,
    };
}

/// An object's vertical jump: `y(t) = base_y + amplitude·|sin(t + phase)|`, frozen at `base_y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jump {
    pub base_y: f32,
    pub amplitude: f32,
    /// Seconds added to the time, so that many objects need not jump in step.
    pub phase: f32,
    pub enabled: bool,
}

impl Jump {
    /// The seed's: from y = −1.8 (the teapot fully under the floor) up to 0.
    pub const SEED: Jump = Jump {
        base_y: -1.8,
        amplitude: 1.8,
        phase: 0.0,
        enabled: true,
    };

    pub fn height(&self, time: f32) -> f32 {
        if self.enabled {
            // The GPU's sine (`crate::animation`), so that both evaluate the same height.
            self.base_y + self.amplitude * crate::animation::abs_sin(time + self.phase)
        } else {
            self.base_y
        }
    }
}

/// One drawn object: a mesh of the scene's list, placed by translation, rotation and scale,
/// with its own material and, optionally, the seed's jump.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Where the mesh's origin sits; the jump's height is added to y.
    pub position: DVec3,
    /// Rotation in degrees about x, then y, then z (`R = Rz·Ry·Rx`).
    pub rotation_degrees: Vec3,
    pub scale: Vec3,
    pub material: Material,
    pub jump: Option<Jump>,
}

impl Object {
    /// The seed's teapot: at (0, 0, −3), scale 0.25, jumping.
    pub fn seed_teapot() -> Object {
        Object {
            mesh: 0,
            position: DVec3::new(0.0, 0.0, -3.0),
            rotation_degrees: Vec3::ZERO,
            scale: Vec3::splat(0.25),
            material: Material::SEED,
            jump: Some(Jump::SEED),
        }
    }

    /// `M = T(x, y + y(t), z) · Rz·Ry·Rx · S`.
    pub fn model(&self, time: f32) -> Mat4 {
        self.model_f64(time).as_mat4()
    }

    /// The model matrix in f64: the jump is added to the position without f32 rounding, which
    /// matters far from the origin.
    pub fn model_f64(&self, time: f32) -> DMat4 {
        let lift = self.jump.map_or(0.0, |jump| jump.height(time) as f64);
        let translation = self.position + DVec3::new(0.0, lift, 0.0);
        let rotation = rotation_of(self.rotation_degrees.as_dvec3());
        DMat4::from_translation(translation) * rotation * DMat4::from_scale(self.scale.as_dvec3())
    }
}

/// The rotation of objects and mirrors: about x, then y, then z (`R = Rz·Ry·Rx`), in degrees.
pub(crate) fn rotation_of(degrees: DVec3) -> DMat4 {
    let r = degrees * (std::f64::consts::PI / 180.0);
    DMat4::from_rotation_z(r.z) * DMat4::from_rotation_y(r.y) * DMat4::from_rotation_x(r.x)
}
