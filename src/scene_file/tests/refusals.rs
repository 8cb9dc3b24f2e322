//! What a scene file may not say, and where the error points.

use std::path::Path;

use super::{asset, refusal, temp_folder};
use crate::scene::MAX_TEAPOTS;
use crate::scene_file::write::string;
use crate::scene_file::{load, parse};
use crate::Error;

#[test]
fn an_unknown_field_is_refused_at_its_line_and_column() {
    let text = "[camera]\nnear = 0.1\n\n[[object]]\nmaterial = { colour = [1.0, 0.0, 0.0] }\n";
    let err = parse(text, Path::new("scenes/x.toml")).unwrap_err();
    assert!(
        matches!(
            err,
            Error::SceneFile {
                line: 5,
                column: 14,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().starts_with(
        "scenes/x.toml:5:14: unknown field `colour`, expected one of `base_color`, `kd`"
    ));
    let top = refusal("[[objects]]\nmesh = \"teapot\"\n");
    assert!(
        top.starts_with("scenes/x.toml:1:3: unknown field `objects`"),
        "{top}"
    );
    // Columns count characters, not bytes.
    let wide = refusal("[meshes]\n\"é\" = { path = \"ü.obj\", fiit = true }\n");
    assert!(
        wide.starts_with("scenes/x.toml:2:25: unknown field `fiit`"),
        "{wide}"
    );
}

#[test]
fn an_undefined_mesh_is_refused_naming_it_and_the_defined_ones() {
    let cube = asset("scenes/cube.obj");
    let text = format!(
        "[meshes]\nbox = {}\n\n[[object]]\nmesh = \"boxx\"\n",
        string(&cube.to_string_lossy())
    );
    let message = refusal(&text);
    assert_eq!(
        message,
        "scenes/x.toml:5:8: object 1: mesh `boxx` is not defined; defined meshes: `box`, \
         `teapot`"
    );
}

#[test]
fn each_camera_check_refuses_naming_its_field() {
    refuses_each(&[
        ("[camera]\nnear = 0.0\n", 2, "camera.near must be > 0"),
        (
            "[camera]\nnear = 60.0\n",
            2,
            "camera.far (50) must be greater than camera.near (60)",
        ),
        (
            "[camera]\nnear = 1.0\nfar = 1.0\n",
            3,
            "camera.far (1) must be",
        ),
        (
            "[camera]\nfov_y_degrees = 180\n",
            2,
            "camera.fov_y_degrees must be in (0, 180)",
        ),
        (
            "[camera]\nfov_y_degrees = 0\n",
            2,
            "camera.fov_y_degrees must be in (0, 180)",
        ),
        (
            "[camera]\neye = [0.0, 0.0, -3.0]\n",
            2,
            "camera.look_at must differ from camera.eye",
        ),
        (
            "[camera]\nup = [0.0, 0.0, 2.0]\n",
            2,
            "camera.up is parallel to the view direction",
        ),
        (
            "[camera]\nup = [0.0, 0.0, 0.0]\n",
            2,
            "camera.up must be non-zero",
        ),
        (
            "[camera]\neye = [0.0, nan, 0.0]\n",
            2,
            "camera.eye must be finite",
        ),
        (
            "[camera]\neye = [-1e308, 0.0, 0.0]\nlook_at = [1e308, 0.0, 0.0]\n",
            2,
            "camera.eye must lie within 1e9 of the origin",
        ),
    ]);
}

#[test]
fn a_light_or_clear_colour_that_is_not_finite_is_refused_naming_its_field() {
    refuses_each(&[
        (
            "[light]\nemitted = inf\n",
            2,
            "light.emitted must be finite",
        ),
        (
            "[light]\nambient = 1e39\n",
            2,
            "light.ambient must be finite",
        ),
        (
            "clear_color = [0.0, 0.0, 0.0, -inf]\n",
            1,
            "clear_color must be finite",
        ),
    ]);
}

#[test]
fn each_reflector_check_refuses_naming_its_field() {
    refuses_each(&[
        (
            "[reflector]\nu_edge = [0.0, 0.0, 0.0]\n",
            2,
            "reflector.u_edge must be non-zero",
        ),
        (
            "[reflector]\nv_edge = [8.0, 0.0, 0.0]\n",
            2,
            "reflector.v_edge is parallel to reflector.u_edge",
        ),
        (
            "[reflector]\nalpha = 1.5\n",
            2,
            "reflector.alpha must be in [0, 1]",
        ),
        (
            "[reflector]\nalpha = -0.1\n",
            2,
            "reflector.alpha must be in [0, 1]",
        ),
        (
            "[reflector]\ntexture = \"missing.png\"\n",
            2,
            "reflector.texture: no such texture file scenes/missing.png",
        ),
    ]);
}

#[test]
fn each_mirror_check_refuses_naming_its_field() {
    refuses_each(&[
        (
            "[[mirror]]\nsize = [1.0, 0.0]\n",
            2,
            "mirror 1: size must be two lengths > 0",
        ),
        (
            "[[mirror]]\n\n[[mirror]]\nalpha = 2.0\n",
            4,
            "mirror 2: alpha must be in [0, 1]",
        ),
        (
            "[[mirror]]\ncentre = [0.0, 0.0, inf]\n",
            2,
            "mirror 1: centre must be finite",
        ),
        (
            "[[mirror]]\ncentre = [0.0, 0.0, -5.0]\norigin = [0.0, 0.0, 0.0]\n",
            1,
            "mirror 1: give either centre, rotation_degrees and size, or all of origin",
        ),
        (
            "[[mirror]]\norigin = [0.0, 0.0, 0.0]\nu_edge = [1.0, 0.0, 0.0]\n",
            1,
            "mirror 1: give either centre, rotation_degrees and size, or all of origin",
        ),
        (
            "[[mirror]]\norigin = [0.0, 0.0, 0.0]\nu_edge = [1.0, 0.0, 0.0]\nv_edge = [2.0, 0.0, 0.0]\n",
            4,
            "mirror 1: v_edge is parallel to mirror 1: u_edge",
        ),
    ]);
}

#[test]
fn each_object_check_refuses_naming_its_field() {
    refuses_each(&[
        (
            "[[object]]\nposition = [0.0, 2e9, 0.0]\n",
            2,
            "object 1: position must lie within 1e9 of the origin",
        ),
        (
            "[[object]]\nscale = 0\n",
            2,
            "object 1: scale must have no zero component",
        ),
        (
            "[[object]]\nscale = [1.0, 0.0, 1.0]\n",
            2,
            "object 1: scale must have no zero component",
        ),
        ("[[object]]\nscale = [1.0, 2.0]\n", 2, "invalid length 2"),
        (
            "[[object]]\nposition = [0.0, 0.0, nan]\n",
            2,
            "object 1: position must be finite",
        ),
        (
            "[[object]]\n[[object]]\nrotation_degrees = [inf, 0.0, 0.0]\n",
            3,
            "object 2: rotation_degrees must be finite",
        ),
        (
            "[[object]]\nmaterial = { kd = -1.0 }\n",
            2,
            "object 1: material.kd must be ≥ 0",
        ),
        (
            "[[object]]\nmaterial = { ks = -0.5 }\n",
            2,
            "object 1: material.ks must be ≥ 0",
        ),
        (
            "[[object]]\nmaterial = { base_color = [1.0, -0.5, 1.0] }\n",
            2,
            "object 1: material.base_color must be ≥ 0",
        ),
        (
            "[[object]]\nmaterial = { shininess = 0.5 }\n",
            2,
            "object 1: material.shininess must be ≥ 1",
        ),
        (
            "[[object]]\njump = { amplitude = nan }\n",
            2,
            "object 1: jump.amplitude must be finite",
        ),
    ]);
}

#[test]
fn a_missing_mesh_file_is_refused_naming_it() {
    refuses_each(&[(
        "[meshes]\nbox = \"missing.obj\"\n",
        2,
        "meshes.box: no such mesh file scenes/missing.obj",
    )]);
}

/// Asserts that each `(text, line, expected)` is refused with an error at `line` of the file
/// whose message contains `expected`: each check names its field and points at its value.
fn refuses_each(cases: &[(&str, usize, &str)]) {
    for &(text, line, expected) in cases {
        let message = refusal(text);
        let at = format!("scenes/x.toml:{line}:");
        assert!(
            message.starts_with(&at) && message.contains(expected),
            "{text:?} gave {message:?}, not {at} … {expected}"
        );
    }
}

#[test]
fn more_objects_than_the_limit_are_refused() {
    let message = refusal(&"[[object]]\n".repeat(MAX_TEAPOTS + 1));
    let expected = format!(
        "scenes/x.toml:{}:1: {} objects; a scene holds at most {MAX_TEAPOTS}",
        MAX_TEAPOTS + 1,
        MAX_TEAPOTS + 1
    );
    assert_eq!(message, expected);
}

#[test]
fn a_missing_scene_file_is_named() {
    let path = temp_folder("missing").join("nothing.toml");
    let message = load(&path).unwrap_err().to_string();
    assert!(
        message.starts_with(&path.display().to_string()),
        "{message}"
    );
}

#[test]
fn a_scene_of_too_many_mirrors_is_refused() {
    let text = "[[mirror]]\n".repeat(crate::scene::MAX_MIRRORS + 1);
    let message = refusal(&text);
    assert!(
        message.contains(&format!(
            "{} mirrors; a scene holds at most {}",
            crate::scene::MAX_MIRRORS + 1,
            crate::scene::MAX_MIRRORS
        )),
        "{message}"
    );
}

#[test]
fn an_empty_list_of_mirrors_is_refused() {
    let message = refusal("mirror = []\n");
    assert!(
        message.contains("`mirror = []` gives no mirror"),
        "{message}"
    );
}
