//! The demo's state and what input does to it, apart from any window: keys, mouse orbit and zoom,
//! and the panel's sliders all change a [`ViewState`], which yields the [`Scene`] to draw. Tests
//! drive it with synthetic [`Input`]s.

use glam::Vec3;

pub use crate::orbit::Orbit;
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
    /// Tab: the next mirror is the one the keys and the panel move.
    SelectNextMirror,
    /// Arrows (x, z) and Page Up / Page Down (y): move the selected mirror by this much.
    MoveMirror(Vec3),
    /// `[` / `]` turn the selected mirror about the vertical through its centre, `,` / `.` tip it
    /// about its horizontal edge: degrees.
    TurnMirror { yaw: f32, pitch: f32 },
    /// `+` / `-`: one more or one fewer level of reflection.
    ChangeDepth(i32),
    /// F12.
    Screenshot,
    /// Esc.
    Quit,
}

/// How far a key moves a mirror, and turns it (degrees).
const MIRROR_STEP: f32 = 0.1;
const MIRROR_TURN: f32 = 5.0;

/// The demo's keys: 1–4 stage, Space jump, R reset, H panel, F12 screenshot, Esc quit; Tab,
/// arrows, Page Up/Down, `[ ] , .` select, move and turn a mirror; `+ -` the depth.
pub fn input_for_key(key: &winit::keyboard::Key) -> Option<Input> {
    use winit::keyboard::{Key, NamedKey};
    let step = MIRROR_STEP;
    Some(match key {
        Key::Character(c) => match c.as_str() {
            "1" => Input::SelectStage(Stage::Mirror),
            "2" => Input::SelectStage(Stage::Blend),
            "3" => Input::SelectStage(Stage::Stencil),
            "4" => Input::SelectStage(Stage::Oblique),
            "r" | "R" => Input::ResetCamera,
            "h" | "H" => Input::TogglePanel,
            "[" => Input::TurnMirror {
                yaw: -MIRROR_TURN,
                pitch: 0.0,
            },
            "]" => Input::TurnMirror {
                yaw: MIRROR_TURN,
                pitch: 0.0,
            },
            "," => Input::TurnMirror {
                yaw: 0.0,
                pitch: -MIRROR_TURN,
            },
            "." => Input::TurnMirror {
                yaw: 0.0,
                pitch: MIRROR_TURN,
            },
            "+" | "=" => Input::ChangeDepth(1),
            "-" => Input::ChangeDepth(-1),
            _ => return None,
        },
        Key::Named(NamedKey::Tab) => Input::SelectNextMirror,
        Key::Named(NamedKey::ArrowLeft) => Input::MoveMirror(Vec3::new(-step, 0.0, 0.0)),
        Key::Named(NamedKey::ArrowRight) => Input::MoveMirror(Vec3::new(step, 0.0, 0.0)),
        Key::Named(NamedKey::ArrowUp) => Input::MoveMirror(Vec3::new(0.0, 0.0, -step)),
        Key::Named(NamedKey::ArrowDown) => Input::MoveMirror(Vec3::new(0.0, 0.0, step)),
        Key::Named(NamedKey::PageUp) => Input::MoveMirror(Vec3::new(0.0, step, 0.0)),
        Key::Named(NamedKey::PageDown) => Input::MoveMirror(Vec3::new(0.0, -step, 0.0)),
        Key::Named(NamedKey::Space) => Input::ToggleJump,
        Key::Named(NamedKey::F12) => Input::Screenshot,
        Key::Named(NamedKey::Escape) => Input::Quit,
        _ => return None,
    })
}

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
    /// Levels of reflection (`--depth`).
    pub depth: u32,
    /// The mirror the keys and the panel move (an index of `Scene::mirror`).
    pub selected_mirror: usize,
    pub panel_visible: bool,
    pub screenshot_requested: bool,
    pub quit: bool,
}

impl ViewState {
    pub fn new(scene: Scene, stage: Stage, time: f32, msaa: u32) -> ViewState {
        ViewState {
            orbit: Orbit::of(&scene),
            scene,
            stage,
            clip: ClipChoice::Auto,
            time,
            animate: true,
            msaa,
            texture_filter: TextureFilter::Anisotropic,
            method: ReflectionMethod::Stencil,
            reflection_scale: 1.0,
            depth: 1,
            selected_mirror: 0,
            panel_visible: true,
            screenshot_requested: false,
            quit: false,
        }
    }

    pub fn apply(&mut self, input: Input) {
        match input {
            Input::SelectStage(stage) => self.stage = stage,
            Input::ToggleJump => {
                let jumping = self.jumping();
                self.scene.set_jumps(!jumping);
            }
            Input::Drag { dx, dy } => self.orbit.drag(dx, dy),
            Input::Wheel(lines) => self.orbit.zoom(lines),
            Input::ResetCamera => {
                self.scene.camera = Scene::default().camera;
                self.orbit = Orbit::of(&self.scene);
            }
            Input::SelectNextMirror => {
                self.selected_mirror = (self.selected_mirror + 1) % self.scene.mirror_count();
            }
            Input::MoveMirror(offset) => {
                self.scene.mirror_mut(self.selected_mirror).origin += offset.as_dvec3();
            }
            Input::TurnMirror { yaw, pitch } => self.turn_mirror(yaw, pitch),
            Input::ChangeDepth(change) => {
                self.depth = self
                    .depth
                    .saturating_add_signed(change)
                    .clamp(1, crate::frame::MAX_DEPTH);
            }
            Input::TogglePanel => self.panel_visible = !self.panel_visible,
            Input::Screenshot => self.screenshot_requested = true,
            Input::Quit => self.quit = true,
        }
    }

    /// Turns the selected mirror about its centre: `yaw` degrees about the vertical, then
    /// `pitch` about its own u edge (for a wall mirror, tipping it back or forward).
    pub fn turn_mirror(&mut self, yaw: f32, pitch: f32) {
        let mirror = self.scene.mirror_mut(self.selected_mirror);
        let centre = mirror.centre();
        let tip = glam::Quat::from_axis_angle(mirror.u_edge.normalize(), pitch.to_radians());
        let turn = glam::Quat::from_rotation_y(yaw.to_radians()) * tip;
        mirror.u_edge = turn * mirror.u_edge;
        mirror.v_edge = turn * mirror.v_edge;
        mirror.origin = centre - 0.5 * (mirror.u_edge + mirror.v_edge).as_dvec3();
    }

    /// Whether any object jumps (Space turns all of them on or off).
    pub fn jumping(&self) -> bool {
        self.scene.jumping()
    }

    /// Advances the animation by `dt` seconds when it runs.
    pub fn advance(&mut self, dt: f32) {
        if self.animate {
            self.time += dt;
        }
    }

    /// The frame's choices the view holds (stage, clip, depth).
    pub fn choices(&self) -> crate::frame_spec::FrameChoices {
        crate::frame_spec::FrameChoices {
            stage: self.stage,
            clip: self.clip,
            depth: self.depth,
        }
    }

    /// The scene with the orbiting camera.
    pub fn current_scene(&self) -> Scene {
        let mut scene = self.scene.clone();
        self.orbit.apply(&mut scene);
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
        assert!((zoomed - 4.0 * 0.9f64.powi(3)).abs() < 1e-4);
        s.apply(Input::Drag { dx: 0.0, dy: 1e6 });
        assert_eq!(s.orbit.pitch, crate::orbit::PITCH_LIMIT);
        s.apply(Input::ResetCamera);
        assert!(s
            .current_scene()
            .camera
            .eye
            .abs_diff_eq(Scene::default().camera.eye, 1e-5));
    }

    #[test]
    fn keys_select_move_and_turn_a_mirror_and_set_the_depth() {
        use winit::keyboard::{Key, NamedKey};
        let mut s = state();
        s.scene.more_mirrors.push(crate::scene::Mirror {
            reflector: crate::scene::Reflector::placed(
                glam::DVec3::new(0.0, 0.5, -5.0),
                Vec3::ZERO,
                [4.0, 3.0],
            ),
            texture: None,
        });
        let key = |k: Key| input_for_key(&k).expect("a demo key");
        s.apply(key(Key::Named(NamedKey::Tab)));
        assert_eq!(s.selected_mirror, 1);
        s.apply(key(Key::Named(NamedKey::ArrowUp)));
        s.apply(key(Key::Named(NamedKey::PageUp)));
        let wall = *s.scene.mirror(1);
        assert!(
            wall.centre()
                .abs_diff_eq(glam::DVec3::new(0.0, 0.6, -5.1), 1e-5),
            "{}",
            wall.centre()
        );
        assert_eq!(s.scene.reflector, Scene::default().reflector);
        // Turned a quarter about the vertical, it faces +x, about the same centre.
        for _ in 0..18 {
            s.apply(key(Key::Character("]".into())));
        }
        let turned = *s.scene.mirror(1);
        let normal = turned.plane().truncate();
        assert!(normal.abs_diff_eq(glam::DVec3::X, 1e-5), "{normal}");
        assert!(turned.centre().abs_diff_eq(wall.centre(), 1e-5));
        // Tipped about its own horizontal edge, its u edge stays put.
        s.apply(key(Key::Character(".".into())));
        assert!(s.scene.mirror(1).u_edge.abs_diff_eq(turned.u_edge, 1e-5));
        assert!(s.scene.mirror(1).plane().y.abs() > 0.05);
        s.apply(key(Key::Named(NamedKey::Tab)));
        assert_eq!(s.selected_mirror, 0);
        for _ in 0..20 {
            s.apply(key(Key::Character("+".into())));
        }
        assert_eq!(s.depth, crate::frame::MAX_DEPTH);
        for _ in 0..20 {
            s.apply(key(Key::Character("-".into())));
        }
        assert_eq!(s.depth, 1);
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
