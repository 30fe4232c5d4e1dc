//! One trial's outcome, as a row of `trials.csv`.

use std::io::Write;

use crate::StepReport;

/// Which trial: the knot, the perturbation and the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    /// The knot (`overhand`).
    pub knot: String,
    /// d_pert (m).
    pub d_pert: f64,
    /// Seed of the perturbation's directions (and of the camera noise).
    pub seed: u64,
    /// The start: start layout `Some(seed)` ([`lfd_sim::layout`]), or the standard straight
    /// rope (`None`); d_pert then perturbs it.
    pub layout: Option<u64>,
}

/// How one trial ended.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// The trial.
    pub spec: TrialSpec,
    /// The steps, as the feedback reported them: the segment chosen at each, with its cost.
    pub steps: Vec<StepReport>,
    /// The goal's status (`Succeeded`, `Aborted`, ...).
    pub status: String,
    /// The result's error code (0 = successful).
    pub error_code: i32,
    /// The result's message.
    pub message: String,
    /// Whether the executor claimed success.
    pub claimed_success: bool,
    /// The judge's verdict on the rope as it was left.
    pub as_left: String,
    /// The judge's verdict after the tightening test: the one that counts.
    pub tightened: String,
    /// Wall-clock seconds of the trial (reset to verdict).
    pub wall_time: f64,
    /// Seconds per phase, summed over the steps: perception, lookup, transfer, planning,
    /// execution.
    pub phase_times: [f64; 5],
    /// The start layout's kind (`straight` for the standard rope).
    pub layout_kind: String,
    /// Steps that chose a corrective segment (`is_recovery`).
    pub corrective_steps: usize,
}

/// The judge's name for the knot a task ties (`overhand` → `trefoil`).
///
/// # Example
/// ```
/// assert_eq!(lfd_trial::eval::knot_verdict("overhand"), Some("trefoil"));
/// assert_eq!(lfd_trial::eval::knot_verdict("bowline"), None);
/// ```
pub fn knot_verdict(knot: &str) -> Option<&'static str> {
    match knot {
        "overhand" => Some("trefoil"),
        _ => None,
    }
}

/// The demo library's task name of a knot (`overhand` → `overhand_knot`).
pub fn knot_task(knot: &str) -> String {
    format!("{knot}_knot")
}

impl TrialRecord {
    /// Tied: the judge saw the knot as the rope was left and again after the tightening test.
    pub fn tied(&self) -> bool {
        let want = knot_verdict(&self.spec.knot);
        want == Some(self.as_left.as_str()) && want == Some(self.tightened.as_str())
    }

    /// A false success: the executor claimed success and the knot is not tied.
    pub fn false_success(&self) -> bool {
        self.claimed_success && !self.tied()
    }

    /// Steps that chose the same segment as the step before.
    pub fn repeats(&self) -> usize {
        self.steps
            .windows(2)
            .filter(|w| w[0].demo_id == w[1].demo_id && w[0].segment_index == w[1].segment_index)
            .count()
    }

    /// Steps that stopped at a missed grasp (a gripper that closed on nothing, as its joint
    /// reads).
    pub fn misses(&self) -> usize {
        self.steps.iter().filter(|s| s.phase == "missed").count()
    }

    /// The CSV header of [`TrialRecord::csv_row`].
    pub const CSV_HEADER: &'static str = "knot,d_pert,seed,layout,layout_kind,steps,segments,costs,repeats,misses,corrective_steps,status,error_code,claimed_success,as_left,tightened,tied,false_success,wall_s,perception_s,lookup_s,transfer_s,planning_s,execution_s,message";

    /// One CSV row (segments and costs `;`-separated, the message quoted).
    pub fn csv_row(&self) -> String {
        let segments: Vec<String> = self
            .steps
            .iter()
            .map(|s| format!("{}/{}", s.demo_id, s.segment_index))
            .collect();
        let costs: Vec<String> = self
            .steps
            .iter()
            .map(|s| format!("{:.3e}", s.cost))
            .collect();
        let t = &self.phase_times;
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{}",
            self.spec.knot,
            self.spec.d_pert,
            self.spec.seed,
            self.spec.layout.map(|l| l.to_string()).unwrap_or_default(),
            self.layout_kind,
            self.steps.len(),
            segments.join(";"),
            costs.join(";"),
            self.repeats(),
            self.misses(),
            self.corrective_steps,
            self.status,
            self.error_code,
            self.claimed_success,
            self.as_left,
            self.tightened,
            self.tied(),
            self.false_success(),
            self.wall_time,
            t[0],
            t[1],
            t[2],
            t[3],
            t[4],
            quote(&self.message)
        )
    }
}

/// A CSV field in double quotes (inner quotes doubled, line breaks as spaces).
fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
}

/// Writes `trials.csv`: the header and one row per record.
///
/// # Errors
/// The file cannot be written.
pub fn write_csv(path: &std::path::Path, records: &[TrialRecord]) -> std::io::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        writeln!(f, "{}", TrialRecord::CSV_HEADER)?;
        for r in records {
            writeln!(f, "{}", r.csv_row())?;
        }
        f.flush()?;
    }
    std::fs::rename(&tmp, path)
}
