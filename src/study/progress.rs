//! The progress bar on stderr: trials done, elapsed time and an estimate of what is left.
//! It draws only when stderr is a terminal, so logs and pipes stay clean.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Told about progress by the study runner (from any thread).
pub trait Progress: Sync {
    /// A phase starts with `total` steps (`label`: e.g. "scenes", "trials").
    fn start(&self, label: &str, total: usize);
    /// One more step of the current phase is done.
    fn step(&self);
    /// The study is done.
    fn finish(&self);
}

/// No progress report.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _label: &str, _total: usize) {}
    fn step(&self) {}
    fn finish(&self) {}
}

struct BarState {
    label: String,
    total: usize,
    done: usize,
    started: Instant,
    drawn: Option<Instant>,
}

/// A one-line bar on stderr, redrawn at most ten times a second.
pub struct StderrBar {
    state: Mutex<BarState>,
    enabled: bool,
}

impl StderrBar {
    /// A bar that draws when stderr is a terminal.
    pub fn new() -> Self {
        Self::with_enabled(std::io::stderr().is_terminal())
    }

    /// A bar that draws when `enabled`.
    pub fn with_enabled(enabled: bool) -> Self {
        StderrBar {
            state: Mutex::new(BarState {
                label: String::new(),
                total: 0,
                done: 0,
                started: Instant::now(),
                drawn: None,
            }),
            enabled,
        }
    }

    fn draw(&self, state: &mut BarState, force: bool) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if !force
            && state
                .drawn
                .is_some_and(|t| now - t < Duration::from_millis(100))
        {
            return;
        }
        state.drawn = Some(now);
        let line = bar_line(&state.label, state.done, state.total, now - state.started);
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\r{line}\x1b[K");
        let _ = err.flush();
    }
}

impl Default for StderrBar {
    fn default() -> Self {
        Self::new()
    }
}

/// The text of the bar: `[#####.....] 12/150 trials  0:42 elapsed, ETA 8:03`.
pub fn bar_line(label: &str, done: usize, total: usize, elapsed: Duration) -> String {
    const WIDTH: usize = 30;
    let filled = (WIDTH * done)
        .checked_div(total)
        .unwrap_or(WIDTH)
        .min(WIDTH);
    let eta = if done == 0 || done >= total {
        String::new()
    } else {
        let left = elapsed.as_secs_f64() / done as f64 * (total - done) as f64;
        format!(", ETA {}", clock(left))
    };
    format!(
        "[{}{}] {done}/{total} {label}  {} elapsed{eta}",
        "#".repeat(filled),
        ".".repeat(WIDTH - filled),
        clock(elapsed.as_secs_f64())
    )
}

/// `m:ss` (or `h:mm:ss`).
fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

impl Progress for StderrBar {
    fn start(&self, label: &str, total: usize) {
        let Ok(mut s) = self.state.lock() else { return };
        s.label = label.to_string();
        s.total = total;
        s.done = 0;
        s.started = Instant::now();
        self.draw(&mut s, true);
    }

    fn step(&self) {
        let Ok(mut s) = self.state.lock() else { return };
        s.done += 1;
        let force = s.done == s.total;
        self.draw(&mut s, force);
    }

    fn finish(&self) {
        if self.enabled {
            let _ = writeln!(std::io::stderr());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_shows_counts_and_an_estimate() {
        let line = bar_line("trials", 15, 150, Duration::from_secs(30));
        assert!(line.starts_with("[###..."), "{line}");
        assert!(line.contains("15/150 trials"), "{line}");
        assert!(line.contains("0:30 elapsed, ETA 4:30"), "{line}");
        let done = bar_line("trials", 3, 3, Duration::from_secs(3700));
        assert!(
            done.contains("1:01:40 elapsed") && !done.contains("ETA"),
            "{done}"
        );
        assert!(bar_line("scenes", 0, 0, Duration::ZERO).contains("0/0"));
    }
}
