//! Progress bars on stderr for long work (sweeps, fits with many starts, long
//! simulations, `reproduce`), drawn by indicatif, the Rust ecosystem's usual progress
//! library. A bar says what it is doing, a count and an ETA.
//!
//! When a bar is shown:
//! - never with `--quiet`, nor with `LIMB_PROGRESS=0`;
//! - with `LIMB_PROGRESS=1` always, so that a test can see it: on a terminal as a bar,
//!   elsewhere as one plain line per redraw (a log or a pipe has no cursor to move);
//! - otherwise only when stderr is a terminal.
//!
//! Progress goes to stderr only: stdout's CSV or JSON is the same bytes with or
//! without it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle, TermLike};
use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// The environment variable that forces progress on (`1`) or off (`0`).
pub const FORCE_VARIABLE: &str = "LIMB_PROGRESS";

static QUIET: AtomicBool = AtomicBool::new(false);

/// Records `--quiet`: no progress at all.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// Not at all.
    Off,
    /// A bar redrawn in place on the terminal.
    Terminal,
    /// One line per redraw, for a stderr that is not a terminal.
    Lines,
}

/// The mode from `--quiet`, [`FORCE_VARIABLE`] and whether stderr is a terminal.
fn mode() -> Mode {
    let terminal = std::io::stderr().is_terminal();
    decide(
        QUIET.load(Ordering::Relaxed),
        std::env::var(FORCE_VARIABLE).ok().as_deref(),
        terminal,
    )
}

/// [`mode`]'s rule, apart from the process's state.
fn decide(quiet: bool, force: Option<&str>, terminal: bool) -> Mode {
    match (quiet, force.map(str::trim), terminal) {
        (true, _, _) | (_, Some("0"), _) => Mode::Off,
        (_, _, true) => Mode::Terminal,
        (_, Some("1"), false) => Mode::Lines,
        _ => Mode::Off,
    }
}

/// Whether progress is shown at all (for work that would cost something to report).
pub fn enabled() -> bool {
    mode() != Mode::Off
}

/// A progress bar, or nothing when progress is not shown. Cloning shares the bar (for
/// the callbacks of parallel sweeps).
#[derive(Clone)]
pub struct Bar(Option<ProgressBar>);

impl Bar {
    /// A bar of `total` items of `unit` (e.g. "angles"), for `what` (e.g. "chaos sweep").
    pub fn new(total: u64, what: &str, unit: &str) -> Bar {
        let template = format!(
            "limb: {{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{elapsed}} elapsed, ETA {{eta}}"
        );
        Bar::styled(total, what, &template)
    }

    /// No bar: every call on it does nothing.
    pub fn none() -> Bar {
        Bar(None)
    }

    /// A bar of a fraction, shown in per cent (for a simulation's time).
    pub fn fraction(what: &str) -> Bar {
        Bar::styled(
            1000,
            what,
            "limb: {msg} [{bar:30}] {percent} %, {elapsed} elapsed, ETA {eta}",
        )
    }

    fn styled(total: u64, what: &str, template: &str) -> Bar {
        let target = match mode() {
            Mode::Off => return Bar(None),
            Mode::Terminal => ProgressDrawTarget::stderr_with_hz(10),
            Mode::Lines => ProgressDrawTarget::term_like_with_hz(Box::new(StderrLines), 4),
        };
        let style = ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("#>.");
        let bar = ProgressBar::with_draw_target(Some(total), target)
            .with_style(style)
            .with_message(what.to_string());
        bar.tick();
        Bar(Some(bar))
    }

    /// Sets the count done.
    pub fn set(&self, done: u64) {
        if let Some(b) = &self.0 {
            b.set_position(done);
        }
    }

    /// Sets the fraction done, in [0, 1], of a [`Bar::fraction`] bar.
    pub fn set_fraction(&self, fraction: f64) {
        self.set((fraction.clamp(0.0, 1.0) * 1000.0).round() as u64);
    }

    /// Changes what the bar says it is doing.
    pub fn say(&self, what: &str) {
        if let Some(b) = &self.0 {
            b.set_message(what.to_string());
        }
    }

    /// Ends the bar, leaving its last state on screen.
    pub fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish();
        }
    }
}

/// A stderr without a cursor: every redraw is written as its own line.
#[derive(Debug)]
struct StderrLines;

impl TermLike for StderrLines {
    fn width(&self) -> u16 {
        120
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        if s.trim().is_empty() {
            return Ok(());
        }
        let mut err = std::io::stderr().lock();
        err.write_all(s.trim_end().as_bytes())?;
        err.write_all(b"\n")
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        std::io::stderr().flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quiet_and_zero_silence_one_forces_and_a_pipe_alone_is_silent() {
        assert_eq!(decide(true, Some("1"), true), Mode::Off);
        assert_eq!(decide(false, Some("0"), true), Mode::Off);
        assert_eq!(decide(false, Some("1"), false), Mode::Lines);
        assert_eq!(decide(false, Some("1"), true), Mode::Terminal);
        assert_eq!(decide(false, None, true), Mode::Terminal);
        assert_eq!(decide(false, None, false), Mode::Off);
        assert_eq!(decide(false, Some("yes"), false), Mode::Off);
    }
}
