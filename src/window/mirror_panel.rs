//! The panel's mirrors: which one the keys and sliders move, where it is and how it is turned,
//! its surface, the recursion's depth and what each level drew; and the selected mirror's
//! outline and normal drawn over the frame, so that its plane is seen where it is.

use glam::{DVec3, Vec3};

use crate::frame::{FrameState, MAX_DEPTH};
use crate::plan::PlanStats;

use super::controls::ViewState;

/// The mirror section of the panel.
pub fn mirrors(ui: &mut egui::Ui, state: &mut ViewState, plan: &PlanStats) {
    let count = state.scene.mirror_count();
    state.selected_mirror = state.selected_mirror.min(count - 1);
    ui.horizontal(|ui| {
        ui.label("mirror (Tab)");
        for i in 0..count {
            ui.radio_value(&mut state.selected_mirror, i, (i + 1).to_string());
        }
    });
    let mirror = *state.scene.mirror(state.selected_mirror);
    let plane = mirror.plane();
    ui.label(format!(
        "plane n·x + d = 0: n = ({:.3}, {:.3}, {:.3}), d = {:.3}",
        plane.x, plane.y, plane.z, plane.w
    ));
    let mut centre = mirror.centre();
    ui.horizontal(|ui| {
        ui.label("centre (arrows, PgUp/PgDn)");
        for axis in 0..3 {
            ui.add(egui::DragValue::new(&mut centre[axis]).speed(0.02));
        }
    });
    if centre != mirror.centre() {
        state.scene.mirror_mut(state.selected_mirror).origin += centre - mirror.centre();
    }
    ui.horizontal(|ui| {
        ui.label("turn");
        for (label, yaw, pitch) in [
            ("⟲ [", -5.0, 0.0),
            ("⟳ ]", 5.0, 0.0),
            ("tip ,", 0.0, -5.0),
            ("tip .", 0.0, 5.0),
        ] {
            if ui.button(label).clicked() {
                state.turn_mirror(yaw, pitch);
            }
        }
    });
    let selected = state.scene.mirror_mut(state.selected_mirror);
    ui.add(egui::Slider::new(&mut selected.alpha, 0.0..=1.0).text("mirror alpha"));
    ui.checkbox(
        &mut selected.fresnel,
        "Fresnel (Schlick, F0 = 1 − alpha: alpha straight on)",
    );
    ui.add(egui::Slider::new(&mut state.depth, 1..=MAX_DEPTH).text("depth (+ −)"));
    ui.label(format!("reflections: {}", plan.reflections_text()));
    if count > 1 {
        ui.label("stages 1–3 show each mirror's technique at depth 1");
    }
    if count > 1 || state.depth > 1 {
        ui.label("stage 4 is the stencil recursion, whatever the reflection method");
    }
}

/// The selected mirror's outline and its normal from the centre, over the frame (`size` in
/// points, `frame` the frame drawn).
pub fn outline(ctx: &egui::Context, state: &ViewState, frame: &FrameState, size: egui::Vec2) {
    let Some(mirror) = frame.mirrors.get(state.selected_mirror) else {
        return;
    };
    let project = |p: DVec3| {
        let clip = frame.clip_from_world * p.extend(1.0);
        (clip.w > 1e-6).then(|| {
            egui::pos2(
                ((clip.x / clip.w + 1.0) * 0.5) as f32 * size.x,
                ((clip.y / clip.w + 1.0) * 0.5) as f32 * size.y,
            )
        })
    };
    let Some(corners) = mirror
        .corners
        .iter()
        .map(|&c| project(c))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let painter = ctx.layer_painter(egui::LayerId::background());
    let stroke = egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 200, 40));
    painter.add(egui::Shape::closed_line(corners, stroke));
    let centre = mirror.corners.iter().sum::<DVec3>() / 4.0;
    let reach = (mirror.corners[1] - mirror.corners[0]).length() * 0.25;
    let normal: Vec3 = mirror.plane.truncate().as_vec3();
    if let (Some(a), Some(b)) = (project(centre), project(centre + normal.as_dvec3() * reach)) {
        painter.arrow(a, b - a, stroke);
    }
}
