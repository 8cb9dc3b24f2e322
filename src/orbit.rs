//! The mouse camera of the demo, native window and web page alike: an orbit around the scene
//! camera's look-at point, turned by dragging and zoomed by the wheel.

use glam::Vec3;

use crate::scene::Scene;

/// Orbit of the camera around its look-at point: yaw about +y, pitch above the horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
}

/// Radians per pixel of drag, and the zoom factor per wheel line.
const ORBIT_SPEED: f32 = 0.005;
const ZOOM_STEP: f32 = 0.9;
pub const PITCH_LIMIT: f32 = 1.5;
const DISTANCE_RANGE: (f32, f32) = (0.3, 40.0);

impl Orbit {
    /// The orbit that reproduces `scene`'s camera.
    pub fn of(scene: &Scene) -> Orbit {
        let offset = (scene.camera.eye - scene.camera.look_at).as_vec3();
        let distance = offset.length();
        Orbit {
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin(),
            distance,
        }
    }

    /// A drag of `dx`, `dy` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * ORBIT_SPEED;
        self.pitch = (self.pitch + dy * ORBIT_SPEED).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// `lines` of the wheel (positive: nearer).
    pub fn zoom(&mut self, lines: f32) {
        self.distance =
            (self.distance * ZOOM_STEP.powf(lines)).clamp(DISTANCE_RANGE.0, DISTANCE_RANGE.1);
    }

    /// `scene` with its camera on this orbit.
    pub fn apply(&self, scene: &mut Scene) {
        let offset = Vec3::new(
            self.distance * self.pitch.cos() * self.yaw.sin(),
            self.distance * self.pitch.sin(),
            self.distance * self.pitch.cos() * self.yaw.cos(),
        );
        scene.camera.eye = scene.camera.look_at + offset.as_dvec3();
    }
}
