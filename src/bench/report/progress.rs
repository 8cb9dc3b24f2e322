//! The progress bar of a benchmark sweep: how many settings are done, how long it has run, how
//! long it will still take, and which setting is measured now.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `{prefix}` is what is counted, `{msg}` the setting being measured (set it with
/// `ProgressBar::set_message`).
const TEMPLATE: &str =
    "{prefix} [{wide_bar}] {pos}/{len} {elapsed_precise} elapsed, ETA {eta} {msg}";

/// A bar for `len` steps of `what` (e.g. "settings").
///
/// It draws on stderr, and only when stderr is a terminal (and `TERM` is not unset or `dumb`):
/// indicatif's `ProgressDrawTarget::stderr()` is hidden otherwise, so CI logs and redirected
/// output stay free of escape codes.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    // The template is a constant that the tests parse; the plain bar is only a fallback.
    let style = ProgressStyle::with_template(TEMPLATE)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
        .with_style(style)
        .with_prefix(what.to_owned())
}

#[cfg(test)]
mod tests {
    use std::io::IsTerminal;

    use super::*;

    #[test]
    fn the_template_parses() {
        assert!(ProgressStyle::with_template(TEMPLATE).is_ok());
    }

    #[test]
    fn counts_its_steps_and_hides_without_a_terminal() {
        let bar = progress_bar(12, "settings");
        bar.set_message("msaa 4");
        bar.inc(3);
        assert_eq!(bar.length(), Some(12));
        assert_eq!(bar.position(), 3);
        assert_eq!(bar.prefix(), "settings");
        assert_eq!(bar.message(), "msaa 4");
        if !std::io::stderr().is_terminal() {
            assert!(bar.is_hidden());
        }
        bar.finish_and_clear();
    }
}
