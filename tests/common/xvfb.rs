//! Running `reflector window` under its own Xvfb for the window tests: the programs it needs,
//! a display number no other run takes, the demo's stdout, stderr and exit code through files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `reflector` binary this test build made.
pub fn reflector() -> &'static str {
    env!("CARGO_BIN_EXE_reflector")
}

/// A file `name` in the window tests' scratch folder, removed if a run left it.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("window");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// The programs `xvfb-run` needs, with the Debian package of each; `scripts/setup-debian.sh`
/// installs them all.
const XVFB_PROGRAMS: [(&str, &str); 4] = [
    ("xvfb-run", "xvfb"),
    ("Xvfb", "xvfb"),
    ("xauth", "xauth"),
    ("xdotool", "xdotool"),
];

/// Fails with the name of any program the window tests need that is missing.
pub fn require_xvfb_programs() {
    let path = std::env::var_os("PATH").unwrap_or_default();
    let missing: Vec<String> = XVFB_PROGRAMS
        .iter()
        .filter(|(program, _)| !std::env::split_paths(&path).any(|dir| dir.join(program).is_file()))
        .map(|(program, package)| format!("{program} (Debian package {package})"))
        .collect();
    assert!(
        missing.is_empty(),
        "the window tests need {}: run scripts/setup-debian.sh",
        missing.join(", ")
    );
}

/// Runs the demo in its own Xvfb.
pub fn under_xvfb(args: &[&str]) -> Output {
    require_xvfb_programs();
    static RUNS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let run = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    // Named by process too: two test processes (two `cargo test`s) may share the folder.
    let pid = std::process::id();
    let file = |what: &str| scratch(&format!("run-{pid}-{run}.{what}"));
    let (out, err, code) = (file("out"), file("err"), file("code"));
    let status = xvfb_run()
        .args(inside_xvfb(&[&out, &err, &code]))
        .args([reflector(), "window"])
        .args(args)
        .env("RUST_LOG", "error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .expect("xvfb-run (Debian: apt-get install xvfb)");
    use std::os::unix::process::ExitStatusExt;
    let code: i32 = std::fs::read_to_string(&code)
        .ok()
        .and_then(|c| c.trim().parse().ok())
        .unwrap_or_else(|| panic!("no exit code from the demo (xvfb-run: {status})"));
    Output {
        status: std::process::ExitStatus::from_raw(code << 8),
        stdout: std::fs::read(&out).unwrap_or_default(),
        stderr: std::fs::read(&err).unwrap_or_default(),
    }
}

/// `xvfb-run` on a display of its own. `-a` picks the first free display number, and two tests
/// starting at once can pick the same one, the second's server then failing to start (the demo
/// never runs); each run here takes a number no other run of this process takes, in a range of
/// this process's own. The server runs with `-noreset`: by default Xvfb resets whenever its last
/// client leaves, and the driven test's `xdotool search`, polling for the window, leaves every
/// 0.1 s, so a demo that connected during such a reset was refused ("cannot open the display").
pub fn xvfb_run() -> Command {
    use std::sync::atomic::{AtomicU32, Ordering};
    static NEXT: AtomicU32 = AtomicU32::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let display = 100 + (std::process::id() % 400) * 100 + n % 100;
    let mut command = Command::new("xvfb-run");
    command
        .arg(format!("--server-num={display}"))
        .args(["-s", "-screen 0 1280x1024x24 -noreset"]);
    command
}

/// The shell xvfb-run runs the demo in: it writes the demo's stdout, stderr and exit code to
/// `files`, since xvfb-run replaces the exit code, and adds to stderr, when its own cleanup races
/// another xvfb-run's (tests run in parallel).
pub fn inside_xvfb(files: &[&PathBuf; 3]) -> Vec<String> {
    let mut args = vec![
        "sh".to_string(),
        "-c".to_string(),
        r#"out=$1; err=$2; code=$3; shift 3; "$@" >"$out" 2>"$err"; echo $? >"$code""#.to_string(),
        "sh".to_string(),
    ];
    args.extend(files.iter().map(|f| f.to_str().unwrap().to_string()));
    args
}

pub fn number_before(text: &str, what: &str) -> u64 {
    let end = text
        .find(what)
        .unwrap_or_else(|| panic!("{what:?} in {text:?}"));
    text[..end]
        .split_whitespace()
        .last()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("a number before {what:?} in {text:?}"))
}

/// Runs the demo in its own Xvfb, failing the test if it has not exited within `limit`.
/// Returns the demo's exit code and stderr (through files: [`inside_xvfb`]).
pub fn under_xvfb_within(args: &[&str], limit: std::time::Duration, name: &str) -> (i32, String) {
    require_xvfb_programs();
    let out_path = scratch(&format!("{name}.out"));
    let err_path = scratch(&format!("{name}.err"));
    let code_path = scratch(&format!("{name}.code"));
    let mut child = xvfb_run()
        .args(inside_xvfb(&[&out_path, &err_path, &code_path]))
        .args([reflector(), "window"])
        .args(args)
        .env("RUST_LOG", "error")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("xvfb-run");
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!(
                "`reflector window {}` hung: still running after {limit:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
    let code = std::fs::read_to_string(&code_path)
        .ok()
        .and_then(|c| c.trim().parse().ok())
        .unwrap_or_else(|| panic!("no exit code from the demo (xvfb-run: {status})"));
    (code, stderr)
}

/// The screenshot of four paused frames of the window with `args`, validated.
pub fn screenshot(name: &str, args: &[&str]) -> image::RgbaImage {
    let shot = scratch(name);
    let mut all = vec!["--frames", "4", "--paused", "--validation", "--screenshot"];
    all.push(shot.to_str().unwrap());
    all.extend_from_slice(args);
    let output = under_xvfb(&all);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    image::open(&shot).unwrap().to_rgba8()
}
