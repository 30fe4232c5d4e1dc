//! A progress bar with an ETA on stderr: one line per finished trial (so a log file keeps
//! the history), `[#####.....] 12/100 tied 10, 4.1 s/trial, ETA 6 min`.

use std::time::Instant;

/// Progress of a run of `total` trials.
#[derive(Debug)]
pub struct Progress {
    total: usize,
    done: usize,
    tied: usize,
    start: Instant,
}

impl Progress {
    /// A run of `total` trials starting now.
    pub fn new(total: usize) -> Self {
        Self {
            total,
            done: 0,
            tied: 0,
            start: Instant::now(),
        }
    }

    /// Counts one finished trial and returns the line to show.
    pub fn tick(&mut self, tied: bool, what: &str) -> String {
        self.done += 1;
        self.tied += usize::from(tied);
        let elapsed = self.start.elapsed().as_secs_f64();
        line(self.done, self.total, self.tied, elapsed, what)
    }
}

/// The progress line after `done` of `total` trials in `elapsed` seconds.
///
/// # Example
/// ```
/// let l = lfd_trial::eval::progress::line(5, 20, 4, 20.0, "seed 5");
/// assert!(l.starts_with("[#####---------------] 5/20"), "{l}");
/// assert!(l.contains("tied 4") && l.contains("4.0 s/trial") && l.contains("ETA 60 s"), "{l}");
/// ```
pub fn line(done: usize, total: usize, tied: usize, elapsed: f64, what: &str) -> String {
    let width = 20;
    let filled = if total == 0 {
        width
    } else {
        (done * width).div_ceil(total).min(width)
    };
    let per = if done == 0 {
        0.0
    } else {
        elapsed / done as f64
    };
    let left = per * total.saturating_sub(done) as f64;
    let eta = if left >= 90.0 {
        format!("{:.0} min", left / 60.0)
    } else {
        format!("{left:.0} s")
    };
    format!(
        "[{}{}] {done}/{total} tied {tied}, {per:.1} s/trial, ETA {eta} | {what}",
        "#".repeat(filled),
        "-".repeat(width - filled)
    )
}
