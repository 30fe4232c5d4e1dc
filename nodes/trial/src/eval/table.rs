//! Table 1 from the trials: the success rate per knot and d_pert with its 95 % Wilson
//! interval, the false successes, and the paper's figures beside ours.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::record::TrialRecord;

/// The 95 % Wilson score interval of `k` successes in `n` trials, as fractions `(lo, hi)`;
/// `(0, 1)` for no trials.
///
/// # Example
/// ```
/// let (lo, hi) = lfd_trial::eval::wilson(4, 5);
/// assert!((lo - 0.376).abs() < 1e-3 && (hi - 0.964).abs() < 1e-3);
/// let (lo, hi) = lfd_trial::eval::wilson(50, 50);
/// assert!((lo - 0.929).abs() < 1e-3 && (hi - 1.0).abs() < 1e-9);
/// ```
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The paper's Table 1 (successes of 5 trials) for `knot` at `d_pert` (m), where it has one.
pub fn paper(knot: &str, d_pert: f64) -> Option<(usize, usize)> {
    let at = |cm: f64| (d_pert - cm * 0.01).abs() < 1e-6;
    let row = match knot {
        "overhand" => [5, 4],
        "figure_eight" => [5, 1],
        "double_overhand" => [3, 3],
        "square" => [5, 3],
        "clove_hitch" => [1, 0],
        _ => return None,
    };
    if at(3.0) {
        Some((row[0], 5))
    } else if at(10.0) {
        Some((row[1], 5))
    } else {
        None
    }
}

/// One cell of the table: the trials of one knot at one d_pert.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The knot.
    pub knot: String,
    /// d_pert (m).
    pub d_pert: f64,
    /// Trials.
    pub trials: usize,
    /// Tied after the tightening test.
    pub tied: usize,
    /// The executor claimed success.
    pub claimed: usize,
    /// Claimed success on a rope that is not tied.
    pub false_successes: usize,
    /// Ended at the step limit.
    pub step_limits: usize,
    /// Trials in which a corrective segment was chosen at least once.
    pub corrected: usize,
    /// ... and that ended tied.
    pub corrected_tied: usize,
}

impl Cell {
    /// The success rate (0 for no trials).
    pub fn rate(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.tied as f64 / self.trials as f64
        }
    }

    /// Its 95 % Wilson interval.
    pub fn interval(&self) -> (f64, f64) {
        wilson(self.tied, self.trials)
    }
}

/// The cells of `records`, by knot then d_pert.
pub fn cells(records: &[TrialRecord]) -> Vec<Cell> {
    let mut by: BTreeMap<(String, i64), Cell> = BTreeMap::new();
    for r in records {
        let key = (r.spec.knot.clone(), (r.spec.d_pert * 1e6).round() as i64);
        let c = by.entry(key).or_insert_with(|| Cell {
            knot: r.spec.knot.clone(),
            d_pert: r.spec.d_pert,
            trials: 0,
            tied: 0,
            claimed: 0,
            false_successes: 0,
            step_limits: 0,
            corrected: 0,
            corrected_tied: 0,
        });
        c.trials += 1;
        c.tied += usize::from(r.tied());
        c.claimed += usize::from(r.claimed_success);
        c.false_successes += usize::from(r.false_success());
        c.step_limits += usize::from(r.message.contains("step limit"));
        if r.corrective_steps > 0 {
            c.corrected += 1;
            c.corrected_tied += usize::from(r.tied());
        }
    }
    by.into_values().collect()
}

fn pct(x: f64) -> String {
    format!("{:.0} %", 100.0 * x)
}

/// `table.md`: Table 1's layout, with `title` as its heading and `command` (how it was made)
/// under it.
pub fn table_markdown(records: &[TrialRecord], title: &str, command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    if !command.is_empty() {
        let _ = writeln!(s, "`{command}`\n");
    }
    let _ = writeln!(
        s,
        "Tied = the judge's knot on the rope as left **and** after the tightening test (both ends pulled apart). A false success is a claimed success on a rope that is not tied; it counts as a failure. Intervals: 95 % Wilson.\n"
    );
    let _ = writeln!(
        s,
        "| knot | d_pert | tied | rate (95 % interval) | false successes | claimed success | step limit | corrective chosen (then tied) | paper (PR2) |"
    );
    let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for c in cells(records) {
        let (lo, hi) = c.interval();
        let paper = match paper(&c.knot, c.d_pert) {
            Some((k, n)) => format!("{k}/{n}"),
            None => "—".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {:.0} cm | {}/{} | {} ({}–{}) | {} | {} | {} | {} ({}) | {} |",
            c.knot,
            c.d_pert * 100.0,
            c.tied,
            c.trials,
            pct(c.rate()),
            pct(lo),
            pct(hi),
            c.false_successes,
            c.claimed,
            c.step_limits,
            c.corrected,
            c.corrected_tied,
            paper
        );
    }
    let total = records.len();
    let fs = records.iter().filter(|r| r.false_success()).count();
    let _ = writeln!(s, "\n{total} trials, {fs} false successes.");
    s
}
