//! Progress on stderr: a bar on a terminal, plain lines (one every
//! [`LINE_EVERY`]) when stderr is a file or a pipe (CI logs, `nohup`), and
//! nothing when not asked for, so JSON output stays clean.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle, TermLike};
use std::io::{self, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Time between two progress lines when stderr is not a terminal.
pub const LINE_EVERY: Duration = Duration::from_secs(10);

/// What a bar counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Training episodes, with the rate.
    Episodes,
    /// Sweep points of a report section, with the elapsed time.
    Sweep,
}

/// A bar for `total` units: drawn on a terminal, as lines elsewhere, hidden unless `visible`.
pub fn bar(total: u64, style: Style, visible: bool) -> ProgressBar {
    use std::io::IsTerminal;
    if !visible {
        return ProgressBar::hidden();
    }
    let terminal = std::io::stderr().is_terminal();
    let template = match (style, terminal) {
        (Style::Episodes, true) => "{msg} [{bar:40}] {pos}/{len} episodes, {per_sec}, eta {eta}",
        (Style::Sweep, true) => "{msg:28} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
        (Style::Episodes, false) => "{msg}: {pos}/{len} episodes, {per_sec}, eta {eta}",
        (Style::Sweep, false) => "{msg}: {pos}/{len}, {elapsed_precise}, eta {eta}",
    };
    let bar = if terminal {
        ProgressBar::new(total)
    } else {
        ProgressBar::with_draw_target(
            Some(total),
            ProgressDrawTarget::term_like_with_hz(Box::new(Lines::default()), 1),
        )
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// A "terminal" that writes the bar's line to stderr at most every
/// [`LINE_EVERY`] and ignores cursor moves.
#[derive(Debug, Default)]
struct Lines {
    last: Mutex<Option<Instant>>,
}

impl TermLike for Lines {
    fn width(&self) -> u16 {
        100
    }
    fn move_cursor_up(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> io::Result<()> {
        Ok(())
    }
    fn write_line(&self, line: &str) -> io::Result<()> {
        self.write_str(line)
    }
    fn write_str(&self, line: &str) -> io::Result<()> {
        let line = line.trim();
        if line.is_empty() {
            return Ok(());
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if last.is_some_and(|t| t.elapsed() < LINE_EVERY) {
            return Ok(());
        }
        *last = Some(Instant::now());
        writeln!(io::stderr(), "{line}")
    }
    fn clear_line(&self) -> io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> io::Result<()> {
        io::stderr().flush()
    }
}
