//! The windowed demo under a real X server (Xvfb, started per test by `xvfb-run` on a display of
//! its own), with validation on: frames of every stage through many resizes, the screenshot
//! against the offscreen render, the refusal without a display, the view state's inputs changing
//! what is drawn, and real X input (xdotool) through winit changing exactly what each input
//! means.

use std::path::Path;
use std::process::Command;

use crate::common::xvfb::*;
use crate::common::*;
use planar_reflector::backend::vulkan::offscreen::OffscreenSettings;
use planar_reflector::image_compare::compare;
use planar_reflector::scene::{Scene, Stage};
use planar_reflector::window::controls::{Input, ViewState};

#[test]
fn every_stage_through_resizes_down_to_one_pixel() {
    every_stage_through_resizes("vulkan");
}

#[test]
fn every_stage_through_resizes_down_to_one_pixel_on_wgpu() {
    every_stage_through_resizes("wgpu");
}

fn every_stage_through_resizes(backend: &str) {
    let sizes = "640x400,1x1,300x200,1000x700,1x1,860x540,200x600,600x200,1x1,860x540";
    let output = under_xvfb(&[
        "--backend",
        backend,
        "--frames",
        "48",
        "--cycle-stages",
        "--resize-sequence",
        sizes,
        "--validation",
        "--report-view",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    assert_eq!(number_before(&stdout, "frames"), 48);
    // Ten sizes asked for; the X server reports each as a resize, and each recreates the swapchain.
    assert!(number_before(&stdout, "resize events") >= 8, "{stdout}");
    assert!(
        number_before(&stdout, "swapchain recreations") >= 8,
        "{stdout}"
    );
    // The last size asked for is the swapchain's, drawn by the backend asked for.
    assert!(stdout.contains("swapchain 860x540, "), "{stdout}");
    let name = if backend == "wgpu" { "wgpu" } else { "Vulkan" };
    assert!(stdout.contains(&format!("backend {name}\n")), "{stdout}");
}

/// The window's screenshot is the scene before the panel is drawn: the same frame as
/// `reflector render`. Threshold: mean FLIP 0.001; on lavapipe the two are bit-identical, since
/// the same renderer records both and only the output format differs (B8G8R8A8 against R8G8B8A8,
/// swizzled back on read).
#[test]
fn the_screenshot_matches_the_offscreen_render() {
    let window = screenshot("shot.png", &["--time", "1.4", "--stage", "3"]);
    assert_eq!(window.dimensions(), (860, 540));
    let offscreen = with_validated_context(|ctx| {
        let mut r = offscreen(ctx, OffscreenSettings::default(), &seed_texture());
        r.render(&Scene::default(), Stage::Stencil, 1.4)
            .unwrap()
            .color
    });
    let c = compare(&offscreen, &window);
    assert!(c.mean_flip <= 0.001, "mean FLIP {}", c.mean_flip);
}

/// The wgpu window's screenshot is `render --backend wgpu`'s frame: the same renderer draws
/// both, into the surface's Bgra8Unorm texture and an Rgba8Unorm one, so on lavapipe every
/// pixel is equal (the stencil method and the texture method, rough). Against the Vulkan
/// window, the backends' own threshold (`tests/backends.rs`): mean FLIP 0.001.
#[test]
fn the_wgpu_window_matches_the_wgpu_offscreen_render() {
    use planar_reflector::frame::FrameState;
    use planar_reflector::plan::ReflectionMethod;
    use planar_reflector::render_options::RenderOptions;
    let stencil = ["--time", "1.4", "--stage", "3"];
    let window = screenshot(
        "wgpu-shot.png",
        &[&["--backend", "wgpu"], &stencil[..]].concat(),
    );
    let rough = ["--time", "1.4", "--method", "texture", "--roughness", "0.4"];
    let rough_window = screenshot(
        "wgpu-rough.png",
        &[&["--backend", "wgpu"], &rough[..]].concat(),
    );
    let vulkan_window = screenshot("vulkan-shot.png", &stencil);
    assert_eq!(window.dimensions(), (860, 540));
    let mut scene = Scene::default();
    let assets = seed_assets(&seed_texture());
    let offscreen = |scene: &Scene, stage, render| {
        let mut w = wgpu_msaa4(860, 540, render, &assets);
        let frame = FrameState::new(scene, stage, 1.4, 860.0 / 540.0);
        let image = w.render_frame(&frame).unwrap().color;
        w.finish().unwrap();
        image
    };
    let stencil_offscreen = offscreen(&scene, Stage::Stencil, RenderOptions::default());
    scene.reflector.roughness = 0.4;
    let texture = RenderOptions {
        method: ReflectionMethod::Texture,
        ..RenderOptions::default()
    };
    let rough_offscreen = offscreen(&scene, Stage::Oblique, texture);
    assert_eq!(off_by_more_than(&stencil_offscreen, &window, 0), 0);
    assert_eq!(off_by_more_than(&rough_offscreen, &rough_window, 0), 0);
    let across = compare(&vulkan_window, &window);
    assert!(across.mean_flip <= 0.001, "mean FLIP {}", across.mean_flip);
}

/// The Vulkan window's options refused on wgpu, in one line each, before a window opens.
#[test]
fn the_wgpu_window_refuses_the_vulkan_only_flags_in_one_line() {
    for flags in [
        &["--depth-format", "d24s8"][..],
        &["--inject-device-lost", "3"][..],
    ] {
        let output = under_xvfb(&[&["--backend", "wgpu", "--frames", "2"], flags].concat());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{flags:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{flags:?}: {stderr}");
        assert!(stderr.contains("the Vulkan backend's only"), "{stderr}");
    }
}

#[test]
fn without_a_display_it_says_so_and_names_render() {
    let output = Command::new(reflector())
        .arg("window")
        .env(VALIDATION_ON.0, VALIDATION_ON.1)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("reflector render"), "{stderr}");
}

/// `reflector` alone, the README's first command, still does the main job without a display: one
/// line says so, and the default frame is rendered offscreen into `frame.png` in the working
/// directory, equal to `reflector render` with no flags.
#[test]
fn without_a_display_the_default_command_renders_the_default_frame() {
    let dir = scratch("headless");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let output = Command::new(reflector())
        .current_dir(&dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("RUST_LOG", "error")
        .env(VALIDATION_ON.0, VALIDATION_ON.1)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].contains("no display") && lines[0].contains("frame.png"));
    let frame = image::open(dir.join("frame.png")).unwrap().to_rgba8();
    assert_eq!(frame.dimensions(), (860, 540));
    let offscreen = with_validated_context(|ctx| {
        let mut r = offscreen(ctx, OffscreenSettings::default(), &seed_texture());
        r.render(&Scene::default(), Stage::Oblique, 0.5)
            .unwrap()
            .color
    });
    let c = compare(&offscreen, &frame);
    assert!(c.mean_flip <= 0.001, "mean FLIP {}", c.mean_flip);
}

/// Synthetic input drives the demo's state, and the frames drawn from it change as they should.
#[test]
fn view_state_inputs_change_what_is_drawn() {
    with_validated_context(|ctx| {
        let mut r = offscreen(ctx, OffscreenSettings::default(), &seed_texture());
        let mut state = ViewState::new(Scene::default(), Stage::Oblique, 1.4, 4);
        let mut draw = |s: &ViewState| r.render(&s.current_scene(), s.stage, s.time).unwrap().color;
        let start = draw(&state);

        state.apply(Input::SelectStage(Stage::Mirror));
        let mirror = draw(&state);
        // Stage 1 has no ground: the quad's near corner is clear colour again.
        let clear = clear_255();
        assert!(max_abs_difference(mirror.get_pixel(150, 470), clear) <= 1.0);
        assert!(max_abs_difference(start.get_pixel(150, 470), clear) > 10.0);

        state.apply(Input::SelectStage(Stage::Oblique));
        state.apply(Input::Drag {
            dx: 150.0,
            dy: 60.0,
        });
        let orbited = draw(&state);
        assert!(compare(&start, &orbited).fraction_over_2 > 0.05);

        state.apply(Input::ResetCamera);
        state.scene.reflector.alpha = 1.0; // the panel's slider
        let opaque = draw(&state);
        // With alpha 1 the ground hides the reflection entirely.
        let reflection_gone = compare(&start, &opaque);
        assert!(reflection_gone.max_channel_difference > 20);

        state.apply(Input::ToggleJump); // frozen at y = −1.8: fully under the floor
        let frozen = draw(&state);
        assert!(compare(&opaque, &frozen).fraction_over_2 > 0.005);
    });
}

/// A hundred swapchain recreations, alternating out-of-date at acquire (reported before
/// acquiring) and after a present: each recreates, frames go on being presented, validation
/// stays quiet and the run ends cleanly.
#[test]
fn a_hundred_out_of_date_swapchains_are_survived() {
    out_of_date_swapchains_are_survived("vulkan");
}

#[test]
fn a_hundred_out_of_date_surfaces_are_survived_on_wgpu() {
    out_of_date_swapchains_are_survived("wgpu");
}

fn out_of_date_swapchains_are_survived(backend: &str) {
    let output = under_xvfb(&[
        "--backend",
        backend,
        "--frames",
        "80",
        "--inject-out-of-date",
        "100",
        "--validation",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    assert_eq!(number_before(&stdout, "frames"), 80);
    assert!(
        number_before(&stdout, "swapchain recreations") >= 100,
        "{stdout}"
    );
}

/// The panel's textures go through the renderer's own upload path (staging copies recorded in the
/// frame, no queue wait): its text is drawn from the font atlas uploaded that way, and a new
/// panel texture every third frame passes synchronization validation.
#[test]
fn the_panel_draws_its_text_from_textures_uploaded_in_the_frame() {
    the_panel_draws_its_text("vulkan");
}

/// The same on wgpu, whose panel egui-wgpu draws, its textures written by the queue.
#[test]
fn the_wgpu_panel_draws_its_text_from_textures_uploaded_in_the_frame() {
    the_panel_draws_its_text("wgpu");
}

fn the_panel_draws_its_text(backend: &str) {
    let shot = scratch(&format!("with-panel-{backend}.png"));
    let output = under_xvfb(&[
        "--backend",
        backend,
        "--frames",
        "30",
        "--paused",
        "--size",
        "860x540",
        "--upload-probe-every",
        "3",
        "--with-panel",
        "--screenshot",
        shot.to_str().unwrap(),
        "--validation",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    let uploads = stdout
        .split("the upload step itself")
        .nth(1)
        .unwrap_or_else(|| panic!("the probe's line in {stdout}"));
    assert!(number_before(uploads, "frames") >= 10, "{stdout}");

    // The panel's first lines of text (fps, timings) lie in its top-left corner: light glyphs
    // on the panel's dark fill, where the scene behind is the blue clear colour.
    let image = image::open(&shot).unwrap().to_rgba8();
    let (mut light, mut dark) = (0, 0);
    for y in 50..190 {
        for x in 15..300 {
            let [r, g, b, _] = image.get_pixel(x, y).0;
            if r > 110 && g > 110 && b > 110 {
                light += 1;
            }
            if r < 60 && g < 60 && b < 60 {
                dark += 1;
            }
        }
    }
    assert!(
        light > 400,
        "{light} light text pixels in the panel ({dark} dark)"
    );
    assert!(dark > 20_000, "{dark} dark panel pixels");
}

/// A hall of mirrors in the window: the screenshot at --depth 4 is the offscreen render's, to
/// the pixel on the small deep images too (their few hundred pixels would not move the mean).
#[test]
fn the_facing_mirrors_in_the_window_match_the_offscreen_render() {
    let facing = scene_path("facing-mirrors.toml");
    let scene_arg = facing.to_str().unwrap();
    let window = screenshot(
        "facing.png",
        &["--time", "1.2", "--scene", scene_arg, "--depth", "4"],
    );
    let scene = planar_reflector::scene_file::load(&facing).unwrap();
    let offscreen = with_validated_context(|ctx| {
        let assets = assets_of(&scene);
        let mut r = planar_reflector::backend::vulkan::offscreen::OffscreenRenderer::new(
            ctx.clone(),
            OffscreenSettings::default(),
            &assets,
        )
        .unwrap();
        let frame =
            planar_reflector::frame::FrameState::new(&scene, Stage::Oblique, 1.2, 860.0 / 540.0)
                .with_depth(4);
        r.render_frame(&frame).unwrap().color
    });
    let c = compare(&offscreen, &window);
    println!(
        "mean FLIP {}, {} pixels over 0.1",
        c.mean_flip,
        c.count_over(0.1)
    );
    assert!(c.mean_flip <= 0.001, "mean FLIP {}", c.mean_flip);
    assert_eq!(c.count_over(0.1), 0, "pixels over FLIP 0.1");
}

/// Real input through winit: keys, a drag, the wheel and a resize sent by xdotool to the demo's
/// window in Xvfb (`tests/scripts/drive-window.sh`), each checked for exactly what it must change.
#[test]
fn real_x_input_changes_exactly_what_each_input_means() {
    real_x_input("vulkan");
}

#[test]
fn real_x_input_changes_exactly_what_each_input_means_on_wgpu() {
    real_x_input("wgpu");
}

fn real_x_input(backend: &str) {
    require_xvfb_programs();
    let out = scratch(&format!("driven-{backend}.out"));
    let err = scratch(&format!("driven-{backend}.err"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/drive-window.sh");
    let code = scratch(&format!("driven-{backend}.code"));
    let status = xvfb_run()
        .arg(&script)
        .args([reflector(), out.to_str().unwrap(), err.to_str().unwrap()])
        .arg(&code)
        .args(["--backend", backend])
        .env("RUST_LOG", "error")
        .stderr(std::process::Stdio::null())
        .status()
        .expect("xvfb-run");
    let stdout = std::fs::read_to_string(&out).unwrap_or_default();
    let stderr = std::fs::read_to_string(&err).unwrap_or_default();
    // The script's own record of the demo's exit code: xvfb-run may replace its status.
    let code = std::fs::read_to_string(&code)
        .unwrap_or_else(|_| panic!("no exit code (xvfb-run: {status})\n{stdout}\n{stderr}"));
    assert_eq!(code.trim(), "0", "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    let view = stdout
        .lines()
        .find(|l| l.starts_with("view: "))
        .unwrap_or_else(|| panic!("the view line in {stdout}"));
    let field = |name: &str| -> &str {
        view.split(", ")
            .find_map(|part| part.trim_start_matches("view: ").strip_prefix(name))
            .unwrap_or_else(|| panic!("{name} in {view}"))
            .trim()
    };
    let number = |name: &str| -> f32 { field(name).parse().unwrap() };
    let start = ViewState::new(Scene::default(), Stage::Oblique, 0.5, 4).orbit;

    // Key 2: stage 2; H: the panel hidden; Space: the jump off.
    assert_eq!(field("stage"), "2", "{view}");
    assert_eq!(field("panel"), "hidden", "{view}");
    assert_eq!(field("jump"), "off", "{view}");
    // The drag: +100 px to the right turns the yaw by -100 x 0.005 rad; no vertical motion.
    assert!((number("yaw") - (start.yaw - 0.5)).abs() < 1e-4, "{view}");
    assert!((number("pitch") - start.pitch).abs() < 1e-5, "{view}");
    // The wheel: each line up zooms by 0.9. winit 0.30's X11 backend reports a wheel button on
    // its press and again on its release when the server does not mark it as emulated (XTEST's
    // are not), so each of xdotool's two clicks is two lines.
    let zoomed = start.distance * 0.9f32.powi(4);
    assert!((number("distance") - zoomed).abs() < 1e-4, "{view}");
    // The resize: the swapchain follows the window.
    assert_eq!(field("swapchain"), "500x300", "{view}");
    // Up twice: the selected mirror (the floor, the only one) 0.2 further away; plus: depth 2.
    assert_eq!(field("mirror"), "1", "{view}");
    assert_eq!(field("centre"), "0.0000 -1.0000 -3.2000", "{view}");
    assert_eq!(field("depth"), "2", "{view}");
    // Stage 2 at depth 2 is refused, as `render --stage 2 --depth 2` is: the frame is only
    // cleared and the panel names the rule.
    assert_eq!(field("refused"), "yes", "{view}");
    assert!(number_before(&stdout, "resize events") >= 1, "{stdout}");
    let name = if backend == "wgpu" { "wgpu" } else { "Vulkan" };
    assert_eq!(field("backend"), name, "{view}");
}

/// An out-of-memory injected at each device allocation the window makes in turn (its renderer,
/// attachments and the texture method's reflection target, screenshot buffer, the panel's
/// textures and their staging), counted until a run
/// makes no allocation that fails: each ends in exit code 1 and one line naming the allocation,
/// within 60 s, with no validation message (an object left at device destruction is one).
#[test]
fn every_allocation_failure_in_the_window_is_named_and_leaks_nothing() {
    let limit = std::time::Duration::from_secs(60);
    let mut failed = 0;
    for k in 1..=80u64 {
        let n = k.to_string();
        // The texture method: its reflection target's allocations come on top of the frame's.
        let args = [
            "--frames",
            "5",
            "--method",
            "texture",
            "--validation",
            "--inject-allocation-failure",
            &n,
        ];
        let (code, stderr) = under_xvfb_within(&args, limit, &format!("alloc-{k}"));
        if code == 0 {
            assert!(stderr.trim().is_empty(), "{stderr}");
            break;
        }
        failed += 1;
        assert_eq!(code, 1, "allocation {k}: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "allocation {k}: {stderr}");
        assert!(
            lines[0].starts_with("reflector: allocating device memory failed for ")
                && lines[0].contains("ERROR_OUT_OF_DEVICE_MEMORY"),
            "allocation {k}: {stderr}"
        );
    }
    assert!(
        (15..80).contains(&failed),
        "{failed} allocations failed before a run went through"
    );
}

/// A device lost at a window run's first submission (an upload), its first frame's (the sixth:
/// five uploads come first) and a later frame's: exit code 1 and one line naming vkQueueSubmit,
/// what it submitted and the result, no hang, no validation message.
#[test]
fn a_lost_device_ends_the_window_with_one_line_and_no_hang() {
    for (n, what) in [
        ("1", "an upload"),
        ("6", "a frame's commands"),
        ("15", "a frame's commands"),
    ] {
        let args = ["--frames", "30", "--validation", "--inject-device-lost", n];
        let (code, stderr) = under_xvfb_within(
            &args,
            std::time::Duration::from_secs(60),
            &format!("lost-{n}"),
        );
        assert_eq!(code, 1, "submission {n}: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "submission {n}: {stderr}");
        let expected = format!("reflector: vkQueueSubmit failed for {what}: ERROR_DEVICE_LOST");
        assert!(lines[0].starts_with(&expected), "submission {n}: {stderr}");
    }
}

/// Frames the plan refuses are planned and checked before an image is acquired, then cleared
/// and presented: stages 1-3 at depth 2 by the rough texture method, nine frames in a row under
/// `--cycle-stages` (more than the swapchain has images), then three of stage 4, then nine more
/// refused. An image acquired for a refused frame and never presented would leave its
/// semaphore signalled (a validation error at its next acquire) and, past the swapchain's
/// images, hang the acquire: every frame presents, with validation on, within 60 s.
#[test]
fn refused_frames_are_presented_cleared_and_leave_no_image_acquired() {
    refused_frames_are_presented("vulkan");
}

#[test]
fn refused_frames_are_presented_cleared_and_leave_no_image_acquired_on_wgpu() {
    refused_frames_are_presented("wgpu");
}

fn refused_frames_are_presented(backend: &str) {
    let args = [
        "--backend",
        backend,
        "--frames",
        "21",
        "--method",
        "texture",
        "--roughness",
        "0.5",
        "--depth",
        "2",
        "--cycle-stages",
        "--report-view",
        "--validation",
    ];
    let name = format!("refused-{backend}");
    let (code, stderr) = under_xvfb_within(&args, std::time::Duration::from_secs(60), &name);
    // Its stdout, in the file `under_xvfb_within` wrote (`scratch` would remove it).
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("window/{name}.out"));
    let stdout = std::fs::read_to_string(out).unwrap_or_default();
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    assert_eq!(number_before(&stdout, "frames"), 21, "{stdout}");
    // The last frame, the ninth of the second run of stages 1-3, was refused.
    assert!(stdout.contains("refused yes"), "{stdout}");
}

/// The texture method in the window, its mirror rough: the reflection target and its pyramid's
/// levels are made with each swapchain's attachments, through resizes (one to 1×1, where the
/// pyramid is its one level) and every stage, with validation on.
#[test]
fn the_texture_method_survives_resizes_and_stages() {
    the_texture_method_survives("vulkan");
}

#[test]
fn the_texture_method_survives_resizes_and_stages_on_wgpu() {
    the_texture_method_survives("wgpu");
}

fn the_texture_method_survives(backend: &str) {
    let output = under_xvfb(&[
        "--backend",
        backend,
        "--frames",
        "40",
        "--method",
        "texture",
        "--reflection-scale",
        "0.5",
        "--roughness",
        "0.5",
        "--cycle-stages",
        "--resize-sequence",
        "300x200,1x1,640x400,501x333",
        "--validation",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stdout}\n{stderr}");
    assert!(!stderr.contains("rror"), "{stderr}");
    assert_eq!(number_before(&stdout, "frames"), 40);
    assert!(
        number_before(&stdout, "swapchain recreations") >= 4,
        "{stdout}"
    );
}
