//! Headless Chromium driven over the DevTools protocol through a pipe (`--remote-debugging-pipe`:
//! the browser reads commands on fd 3 and writes replies and events on fd 4, each a JSON message
//! ended by a NUL), so no port and no websocket client are needed.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::os::fd::{FromRawFd, RawFd};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

pub struct Browser {
    child: Child,
    /// Its own profile: two browsers sharing one would be one browser.
    profile: std::path::PathBuf,
    to: File,
    from: BufReader<File>,
    next_id: u64,
    /// Every event received so far, in order.
    pub events: Vec<Value>,
}

/// A pipe's ends, both close-on-exec and numbered above 4, so that the child's `dup2` onto 3 and
/// 4 gives it exactly the two it needs.
fn pipe() -> (RawFd, RawFd) {
    let mut fds = [0; 2];
    // SAFETY: a two-element array for pipe2 to fill.
    assert_eq!(unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) }, 0);
    fds.map(|fd| {
        // SAFETY: duplicating a descriptor this process owns; the original is closed.
        let high = unsafe { libc::fcntl(fd, libc::F_DUPFD_CLOEXEC, 10) };
        assert!(high >= 10);
        unsafe { libc::close(fd) };
        high
    })
    .into()
}

impl Browser {
    /// Chromium (Debian's `chromium`, installed by `scripts/setup-debian.sh`) headless with
    /// WebGPU on. A missing browser fails the test with a line saying so.
    pub fn launch() -> Browser {
        let (command_read, command_write) = pipe();
        let (reply_read, reply_write) = pipe();
        static LAUNCHES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = LAUNCHES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let profile = std::env::temp_dir().join(format!(
            "planar-reflector-chromium-{}-{n}",
            std::process::id()
        ));
        let mut command = Command::new("chromium");
        command
            .args([
                "--headless=new",
                "--no-sandbox",
                "--enable-unsafe-webgpu",
                "--remote-debugging-pipe",
                "about:blank",
            ])
            .arg(format!("--user-data-dir={}", profile.display()))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            command.pre_exec(move || {
                if libc::dup2(command_read, 3) < 0 || libc::dup2(reply_write, 4) < 0 {
                    return Err(std::io::Error::last_os_error());
                }
                Ok(())
            });
        }
        let child = command.spawn().unwrap_or_else(|e| {
            panic!("cannot start chromium ({e}): run scripts/setup-debian.sh, which installs it")
        });
        // SAFETY: this process's own ends, each owned by one File from here on.
        let (to, from) = unsafe {
            libc::close(command_read);
            libc::close(reply_write);
            (
                File::from_raw_fd(command_write),
                File::from_raw_fd(reply_read),
            )
        };
        Browser {
            child,
            profile,
            to,
            from: BufReader::new(from),
            next_id: 0,
            events: Vec::new(),
        }
    }

    /// Sends `method` (to `session`'s page where given) and returns its result, keeping the
    /// events that arrive meanwhile. A protocol error fails the test.
    pub fn call(&mut self, method: &str, params: Value, session: Option<&str>) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut message = json!({ "id": id, "method": method, "params": params });
        if let Some(session) = session {
            message["sessionId"] = json!(session);
        }
        let mut bytes = serde_json::to_vec(&message).unwrap();
        bytes.push(0);
        self.to.write_all(&bytes).expect("chromium's command pipe");
        loop {
            let mut raw = Vec::new();
            let n = self
                .from
                .read_until(0, &mut raw)
                .expect("chromium's reply pipe");
            assert!(n > 0, "chromium closed its pipe while {method} was pending");
            raw.pop();
            let reply: Value = serde_json::from_slice(&raw).expect("a JSON message");
            if reply["id"] == json!(id) {
                if let Some(error) = reply.get("error") {
                    panic!("{method}: {error}");
                }
                return reply["result"].clone();
            }
            if reply.get("method").is_some() {
                self.events.push(reply);
            }
        }
    }

    /// A new page at `url` with its console and log reported as events.
    pub fn open(&mut self, url: &str) -> String {
        let target = self.call("Target.createTarget", json!({ "url": "about:blank" }), None);
        let attached = self.call(
            "Target.attachToTarget",
            json!({ "targetId": target["targetId"], "flatten": true }),
            None,
        );
        let session = attached["sessionId"].as_str().unwrap().to_string();
        self.call("Runtime.enable", json!({}), Some(&session));
        self.call("Log.enable", json!({}), Some(&session));
        self.call("Page.navigate", json!({ "url": url }), Some(&session));
        session
    }

    /// The value of the JavaScript `expression` in `session`'s page.
    pub fn evaluate(&mut self, session: &str, expression: &str) -> Value {
        let params = json!({ "expression": expression, "returnByValue": true });
        let result = self.call("Runtime.evaluate", params, Some(session));
        result["result"]["value"].clone()
    }

    /// Puts the files at `paths` into the page's file input `#id`, as a user picking them does
    /// (the page sees its `change` event).
    pub fn pick_files(&mut self, session: &str, id: &str, paths: &[&std::path::Path]) {
        let expression = format!("document.getElementById('{id}')");
        let params = json!({ "expression": expression, "returnByValue": false });
        let input = self.call("Runtime.evaluate", params, Some(session));
        let object = input["result"]["objectId"].clone();
        assert!(object.is_string(), "the page has no #{id}");
        let files: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        let params = json!({ "files": files, "objectId": object });
        self.call("DOM.setFileInputFiles", params, Some(session));
    }

    /// Polls `expression` until it is a non-empty string, for at most `limit`.
    pub fn wait_for(&mut self, session: &str, expression: &str, limit: Duration) -> Option<String> {
        let started = Instant::now();
        while started.elapsed() < limit {
            if let Some(text) = self.evaluate(session, expression).as_str() {
                if !text.is_empty() {
                    return Some(text.to_string());
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        None
    }

    /// The console's errors and the log's error entries so far, one line each.
    pub fn errors(&self) -> Vec<String> {
        self.events
            .iter()
            .filter_map(|e| match e["method"].as_str()? {
                "Runtime.consoleAPICalled" if e["params"]["type"] == "error" => {
                    Some(e["params"]["args"].to_string())
                }
                "Runtime.exceptionThrown" => Some(e["params"]["exceptionDetails"].to_string()),
                "Log.entryAdded" if e["params"]["entry"]["level"] == "error" => {
                    Some(e["params"]["entry"]["text"].to_string())
                }
                _ => None,
            })
            .collect()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.profile);
    }
}
