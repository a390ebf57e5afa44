//! Progress bars on stderr: shown only when asked for and stderr is a terminal,
//! so piped and JSON output stay clean.

use indicatif::{ProgressBar, ProgressStyle};

/// What a bar counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Training episodes, with the rate.
    Episodes,
    /// Sweep points of a report section, with the elapsed time.
    Sweep,
}

/// A bar for `total` units; hidden unless `visible` and stderr is a terminal.
pub fn bar(total: u64, style: Style, visible: bool) -> ProgressBar {
    use std::io::IsTerminal;
    if !visible || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let template = match style {
        Style::Episodes => "{msg} [{bar:40}] {pos}/{len} episodes, {per_sec}, eta {eta}",
        Style::Sweep => "{msg:28} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
    };
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
