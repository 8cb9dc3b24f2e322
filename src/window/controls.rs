//! The demo's state and what input does to it, apart from any window: keys, mouse orbit and zoom,
//! and the panel's sliders all change a [`ViewState`], which yields the [`Scene`] to draw. Tests
//! drive it with synthetic [`Input`]s.

use glam::Vec3;

use crate::plan::ReflectionMethod;
use crate::scene::{ClipChoice, Scene, Stage};
use crate::texture_filter::TextureFilter;

/// What the user can do, in the window's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// Keys 1–4.
    SelectStage(Stage),
    /// Space: jumps on or off (off freezes each object at its lowest, the seed's teapot at y = −1.8).
    ToggleJump,
    /// Mouse drag by this many pixels: orbit around the look-at point.
    Drag { dx: f32, dy: f32 },
    /// Wheel lines: positive zooms in.
    Wheel(f32),
    /// R: the seed's camera.
    ResetCamera,
    /// H: show or hide the panel.
    TogglePanel,
    /// F12.
    Screenshot,
    /// Esc.
    Quit,
}

/// The demo's keys: 1–4 stage, Space jump, R reset, H panel, F12 screenshot, Esc quit.
pub fn input_for_key(key: &winit::keyboard::Key) -> Option<Input> {
    use winit::keyboard::{Key, NamedKey};
    Some(match key {
        Key::Character(c) => match c.as_str() {
            "1" => Input::SelectStage(Stage::Mirror),
            "2" => Input::SelectStage(Stage::Blend),
            "3" => Input::SelectStage(Stage::Stencil),
            "4" => Input::SelectStage(Stage::Oblique),
            "r" | "R" => Input::ResetCamera,
            "h" | "H" => Input::TogglePanel,
            _ => return None,
        },
        Key::Named(NamedKey::Space) => Input::ToggleJump,
        Key::Named(NamedKey::F12) => Input::Screenshot,
        Key::Named(NamedKey::Escape) => Input::Quit,
        _ => return None,
    })
}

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
const PITCH_LIMIT: f32 = 1.5;
const DISTANCE_RANGE: (f32, f32) = (0.3, 40.0);

#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// The scene the sliders edit (light, material, alpha); its camera is the orbit's base.
    pub scene: Scene,
    pub stage: Stage,
    pub clip: ClipChoice,
    pub time: f32,
    /// Whether time advances.
    pub animate: bool,
    pub orbit: Orbit,
    pub msaa: u32,
    /// The ground's texture filter; the window sets it to what its renderer resolved.
    pub texture_filter: TextureFilter,
    /// How stage 4 composes the reflection, and the texture method's reflection scale.
    pub method: ReflectionMethod,
    pub reflection_scale: f32,
    pub panel_visible: bool,
    pub screenshot_requested: bool,
    pub quit: bool,
}

impl ViewState {
    pub fn new(scene: Scene, stage: Stage, time: f32, msaa: u32) -> ViewState {
        ViewState {
            orbit: Self::orbit_of(&scene),
            scene,
            stage,
            clip: ClipChoice::Auto,
            time,
            animate: true,
            msaa,
            texture_filter: TextureFilter::Anisotropic,
            method: ReflectionMethod::Stencil,
            reflection_scale: 1.0,
            panel_visible: true,
            screenshot_requested: false,
            quit: false,
        }
    }

    /// The orbit that reproduces the scene's camera.
    fn orbit_of(scene: &Scene) -> Orbit {
        let offset = scene.camera.eye - scene.camera.look_at;
        let distance = offset.length();
        Orbit {
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin(),
            distance,
        }
    }

    pub fn apply(&mut self, input: Input) {
        match input {
            Input::SelectStage(stage) => self.stage = stage,
            Input::ToggleJump => {
                let jumping = self.jumping();
                self.scene.set_jumps(!jumping);
            }
            Input::Drag { dx, dy } => {
                self.orbit.yaw -= dx * ORBIT_SPEED;
                self.orbit.pitch =
                    (self.orbit.pitch + dy * ORBIT_SPEED).clamp(-PITCH_LIMIT, PITCH_LIMIT);
            }
            Input::Wheel(lines) => {
                self.orbit.distance = (self.orbit.distance * ZOOM_STEP.powf(lines))
                    .clamp(DISTANCE_RANGE.0, DISTANCE_RANGE.1);
            }
            Input::ResetCamera => {
                self.scene.camera = Scene::default().camera;
                self.orbit = Self::orbit_of(&self.scene);
            }
            Input::TogglePanel => self.panel_visible = !self.panel_visible,
            Input::Screenshot => self.screenshot_requested = true,
            Input::Quit => self.quit = true,
        }
    }

    /// Whether any object jumps (Space turns all of them on or off).
    pub fn jumping(&self) -> bool {
        self.scene
            .objects
            .iter()
            .any(|o| o.jump.is_some_and(|j| j.enabled))
    }

    /// Advances the animation by `dt` seconds when it runs.
    pub fn advance(&mut self, dt: f32) {
        if self.animate {
            self.time += dt;
        }
    }

    /// The scene with the orbiting camera.
    pub fn current_scene(&self) -> Scene {
        let mut scene = self.scene.clone();
        let Orbit {
            yaw,
            pitch,
            distance,
        } = self.orbit;
        let offset = Vec3::new(
            distance * pitch.cos() * yaw.sin(),
            distance * pitch.sin(),
            distance * pitch.cos() * yaw.cos(),
        );
        scene.camera.eye = scene.camera.look_at + offset;
        scene
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> ViewState {
        ViewState::new(Scene::default(), Stage::Oblique, 0.5, 4)
    }

    #[test]
    fn the_seed_camera_is_the_initial_orbit() {
        let s = state();
        let eye = s.current_scene().camera.eye;
        assert!(eye.abs_diff_eq(Scene::default().camera.eye, 1e-5), "{eye}");
    }

    #[test]
    fn keys_switch_stage_jump_and_panel() {
        use winit::keyboard::{Key, NamedKey};
        let mut s = state();
        let key = |k: Key| input_for_key(&k).expect("a demo key");
        s.apply(key(Key::Character("2".into())));
        assert_eq!(s.stage, Stage::Blend);
        s.apply(key(Key::Named(NamedKey::F12)));
        assert!(s.screenshot_requested);
        assert_eq!(input_for_key(&Key::Character("x".into())), None);
        s.apply(key(Key::Named(NamedKey::Escape)));
        assert!(s.quit);
        s.apply(Input::SelectStage(Stage::Blend));
        assert_eq!(s.stage, Stage::Blend);
        s.apply(key(Key::Named(NamedKey::Space)));
        assert!(!s.jumping());
        assert_eq!(s.current_scene().objects[0].model(1.3).w_axis.y, -1.8);
        s.apply(key(Key::Character("h".into())));
        assert!(!s.panel_visible);
    }

    #[test]
    fn drag_orbits_and_wheel_zooms_and_reset_restores() {
        let mut s = state();
        let look_at = s.scene.camera.look_at;
        s.apply(Input::Drag {
            dx: -200.0,
            dy: 100.0,
        });
        let eye = s.current_scene().camera.eye;
        assert!(eye.x > 0.5 && eye.y > 0.5, "{eye}");
        assert!(((eye - look_at).length() - 4.0).abs() < 1e-4);
        s.apply(Input::Wheel(3.0));
        let zoomed = (s.current_scene().camera.eye - look_at).length();
        assert!((zoomed - 4.0 * 0.9f32.powi(3)).abs() < 1e-4);
        s.apply(Input::Drag { dx: 0.0, dy: 1e6 });
        assert_eq!(s.orbit.pitch, PITCH_LIMIT);
        s.apply(Input::ResetCamera);
        assert!(s
            .current_scene()
            .camera
            .eye
            .abs_diff_eq(Scene::default().camera.eye, 1e-5));
    }

    #[test]
    fn sliders_edit_the_scene_drawn() {
        let mut s = state();
        s.scene.reflector.alpha = 0.8;
        s.scene.light.emitted = 3.0;
        let scene = s.current_scene();
        assert_eq!((scene.reflector.alpha, scene.light.emitted), (0.8, 3.0));
        s.animate = false;
        s.advance(1.0);
        assert_eq!(s.time, 0.5);
        s.animate = true;
        s.advance(1.0);
        assert_eq!(s.time, 1.5);
    }
}
