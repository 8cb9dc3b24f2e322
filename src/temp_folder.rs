//! Unit tests' scratch folders: each under the system's temporary folder, unique to its process
//! and call, and removed with everything in it when dropped, so that a test run leaves nothing
//! behind.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

pub struct TempFolder(PathBuf);

impl TempFolder {
    /// A fresh folder whose name starts `reflector-{name}`.
    pub fn new(name: &str) -> TempFolder {
        static CALLS: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "reflector-{name}-{}-{}",
            std::process::id(),
            CALLS.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        TempFolder(dir)
    }
}

impl Deref for TempFolder {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempFolder {
    fn drop(&mut self) {
        // A test that failed to remove its folder has nothing left to report.
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_removed_with_its_contents() {
        let folder = TempFolder::new("temp-folder");
        let path = folder.to_path_buf();
        std::fs::write(folder.join("a.txt"), "a").unwrap();
        assert!(path.join("a.txt").exists());
        drop(folder);
        assert!(!path.exists());
    }
}
