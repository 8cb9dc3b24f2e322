//! The control panel: the seed's sliders with its ranges, the stage, MSAA, animation, and the
//! frame's timings (frames per second, CPU time per frame, GPU time of each part of the frame) and
//! what each part drew and skipped.

use std::collections::VecDeque;

use crate::capture::PassTimes;
use crate::plan::ReflectionMethod;
use crate::plan::{DrawCounts, PlanStats};
use crate::scene::Stage;
use crate::texture_filter::TextureFilter;

use super::controls::ViewState;

/// Rolling timings over the last second of frames.
#[derive(Default)]
pub struct HudStats {
    frames: VecDeque<(f32, f64, Option<PassTimes>)>,
    has_timestamps: bool,
    /// What the last frame's plan drew and skipped.
    pub plan: PlanStats,
}

impl HudStats {
    pub fn record(&mut self, dt: f32, cpu_ms: f64, gpu: Option<PassTimes>, has_timestamps: bool) {
        self.has_timestamps = has_timestamps;
        self.frames.push_back((dt, cpu_ms, gpu));
        let mut total: f32 = self.frames.iter().map(|f| f.0).sum();
        while total > 1.0 && self.frames.len() > 1 {
            total -= self.frames.pop_front().map_or(0.0, |f| f.0);
        }
    }

    fn fps(&self) -> f32 {
        let total: f32 = self.frames.iter().map(|f| f.0).sum();
        if total > 0.0 {
            self.frames.len() as f32 / total
        } else {
            0.0
        }
    }

    fn mean(&self, f: impl Fn(&(f32, f64, Option<PassTimes>)) -> Option<f64>) -> Option<f64> {
        let values: Vec<f64> = self.frames.iter().filter_map(f).collect();
        (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
    }
}

fn ms(value: Option<f64>) -> String {
    value.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3} ms"))
}

pub fn panel(
    ui: &mut egui::Ui,
    state: &mut ViewState,
    stats: &HudStats,
    (msaa_counts, anisotropy): (&[u32], bool),
    (backend, clip_method): (&str, &str),
    refusal: Option<&str>,
) {
    egui::Window::new("planar-reflector")
        .default_pos([10.0, 10.0])
        .resizable(false)
        .show(ui.ctx(), |ui| {
            ui.label(format!("backend: {backend}"));
            timings(ui, stats);
            ui.label(format!("reflection clipping: {clip_method}"));
            if let Some(refusal) = refusal {
                ui.colored_label(
                    egui::Color32::from_rgb(255, 170, 60),
                    format!("not drawn: {refusal}"),
                );
            }
            ui.separator();
            renderer_choices(ui, state, (msaa_counts, anisotropy));
            animation(ui, state);
            ui.separator();
            lighting(ui, &mut state.scene);
            ui.separator();
            super::mirror_panel::mirrors(ui, state, &stats.plan);
            ui.separator();
            ui.label("1–4 stage · Space jump · drag orbit · wheel zoom · R reset · F12 screenshot · H hide · Esc quit");
            ui.label("Tab mirror · arrows, PgUp/PgDn move it · [ ] , . turn it · + − depth");
        });
}

/// Frames per second, the CPU and GPU times, and what each part drew.
fn timings(ui: &mut egui::Ui, stats: &HudStats) {
    ui.label(format!("{:.1} fps", stats.fps()));
    ui.label(format!("CPU per frame: {}", ms(stats.mean(|f| Some(f.1)))));
    let gpu = |f: fn(&PassTimes) -> f64| {
        if stats.has_timestamps {
            stats.mean(|s| s.2.as_ref().map(f))
        } else {
            None
        }
    };
    if stats.plan.recursive {
        let total = gpu(|p| p.reflection_ms + p.blur_ms + p.main_ms);
        ui.label(format!(
            "GPU frame (the recursion's one pass): {}",
            ms(total)
        ));
    } else {
        ui.label(format!(
            "GPU mask + reflection: {}",
            ms(gpu(|p| p.reflection_ms))
        ));
        ui.label(format!(
            "GPU rough blur (pyramid): {}",
            ms(gpu(|p| p.blur_ms))
        ));
        ui.label(format!("GPU ground + objects: {}", ms(gpu(|p| p.main_ms))));
    }
    let counts = |c: &DrawCounts| {
        format!(
            "{} instances in {} draws, {} skipped, {} triangles",
            c.instances, c.draws, c.skipped, c.triangles
        )
    };
    ui.label(format!("reflection: {}", counts(&stats.plan.reflection)));
    ui.label(format!("main: {}", counts(&stats.plan.main)));
}

/// The stage, the sample count, the texture filter and the reflection method with its scale
/// and roughness: a change of the last three rebuilds the renderer.
fn renderer_choices(
    ui: &mut egui::Ui,
    state: &mut ViewState,
    (msaa_counts, anisotropy): (&[u32], bool),
) {
    ui.horizontal(|ui| {
        ui.label("stage");
        for stage in Stage::ALL {
            ui.radio_value(&mut state.stage, stage, stage.number().to_string());
        }
    });
    ui.horizontal(|ui| {
        ui.label("MSAA");
        for &n in msaa_counts {
            ui.radio_value(&mut state.msaa, n, n.to_string());
        }
    });
    ui.horizontal(|ui| {
        ui.label("texture");
        for filter in TextureFilter::ALL {
            if filter != TextureFilter::Anisotropic || anisotropy {
                ui.radio_value(&mut state.texture_filter, filter, filter.name());
            }
        }
    });
    ui.horizontal(|ui| {
        ui.label("reflection");
        ui.radio_value(&mut state.method, ReflectionMethod::Stencil, "stencil");
        ui.radio_value(&mut state.method, ReflectionMethod::Texture, "texture");
    });
    if state.method == ReflectionMethod::Texture {
        let range = crate::plan::REFLECTION_SCALES;
        // In steps of 0.05: each change rebuilds the renderer and its targets.
        ui.add(
            egui::Slider::new(&mut state.reflection_scale, *range.start()..=*range.end())
                .step_by(0.05)
                .text("reflection scale"),
        );
        // Per frame: the pyramid is built only while it is above 0.
        ui.add(
            egui::Slider::new(&mut state.scene.reflector.roughness, 0.0..=1.0).text("roughness"),
        );
    }
}

/// The animation, the jump and the time.
fn animation(ui: &mut egui::Ui, state: &mut ViewState) {
    ui.checkbox(&mut state.animate, "animate");
    let mut jumping = state.jumping();
    if ui.checkbox(&mut jumping, "jump (Space)").changed() {
        state.scene.set_jumps(jumping);
    }
    // The jump's period is π; time runs on past the slider's end, so no clamping.
    ui.add(
        egui::Slider::new(&mut state.time, 0.0..=std::f32::consts::TAU)
            .clamping(egui::SliderClamping::Never)
            .text("time (s)"),
    );
}

/// The seed's light and material sliders: the material shows the first object's and sets
/// every object's.
fn lighting(ui: &mut egui::Ui, s: &mut crate::scene::Scene) {
    ui.add(egui::Slider::new(&mut s.light.emitted, 0.0..=5.0).text("Le"));
    ui.add(egui::Slider::new(&mut s.light.ambient, 0.0..=1.0).text("La"));
    if let Some(first) = s.objects.first() {
        let mut m = first.material;
        ui.add(egui::Slider::new(&mut m.kd, 0.0..=2.0).text("kd"));
        ui.add(egui::Slider::new(&mut m.ks, 0.0..=2.0).text("ks"));
        ui.add(egui::Slider::new(&mut m.shininess, 1.0..=200.0).text("shininess"));
        if m != first.material {
            for object in &mut s.objects {
                object.material = m;
            }
        }
    }
}
