//! Writing a benchmark's results: a [`Table`] as CSV (for scripts) and Markdown (for the README),
//! a [`Plot`] as PNG, and a [`progress_bar`] while the measurements run.
//!
//! Every file goes through [`output::write_atomically`], so a failed or interrupted write leaves
//! the previous file (or none), never half a file.

mod plot;
mod progress;
mod table;

use std::path::Path;

pub use plot::{render_plot, write_plot_png, Plot, Series};
pub use progress::progress_bar;
pub use table::{Cell, Table};

use crate::{output, Result};

/// Writes `table` as CSV ([`Table::to_csv`]) to `path`.
pub fn write_csv(path: &Path, table: &Table) -> Result<()> {
    output::write_atomically(path, table.to_csv().as_bytes())
}

/// Writes Markdown `text` (e.g. [`Table::to_markdown`] with a heading) to `path`.
pub fn write_markdown(path: &Path, text: &str) -> Result<()> {
    output::write_atomically(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        let mut table = Table::new(&["setting", "ms"]);
        table.push(vec![
            Cell::Text("a".into()),
            Cell::Float {
                value: 1.5,
                digits: 1,
            },
        ]);
        table
    }

    #[test]
    fn writes_csv_and_markdown_files() {
        let dir = std::env::temp_dir().join(format!("reflector-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("results.csv");
        let markdown = dir.join("results.md");
        write_csv(&csv, &table()).unwrap();
        write_markdown(&markdown, &table().to_markdown()).unwrap();
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), table().to_csv());
        assert_eq!(
            std::fs::read_to_string(&markdown).unwrap(),
            table().to_markdown()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writing_into_a_missing_folder_fails_and_leaves_no_file() {
        let dir = std::env::temp_dir()
            .join(format!("reflector-report-missing-{}", std::process::id()))
            .join("not-created");
        let csv = dir.join("results.csv");
        let markdown = dir.join("results.md");
        let err = write_csv(&csv, &table()).unwrap_err().to_string();
        assert!(err.contains("does not exist"), "{err}");
        assert!(write_markdown(&markdown, "# results\n").is_err());
        assert!(!dir.exists());
    }
}
