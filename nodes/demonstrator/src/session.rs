//! A recording session over DDS (feature `node`): [`run_session`] sets start states up
//! (`/sim/reset`, `/sim/perturb`), records through `/demo_library/record` (LOOK, START, the
//! script, then STOP or CANCEL) and asks the judge (`/sim/judge_knot`).

use std::time::Instant;

use lfd_msgs::lfd::{DeleteDemoRequest, ListDemosRequest, RecordDemoRequest, RecordDemoResponse};
use lfd_msgs::sim::{SimPerturbRequest, SimResetRequest};
use lfd_ros::{Params, RuntimeError};

use crate::backend::RobotBackend;
use crate::error::DemonstratorError;
use crate::node::{refused, ros, DdsBackend, Services, Timeouts};

mod corrective;
use corrective::{record_recoveries, record_straightening};
pub use corrective::{RECOVERY_FAILURE, SHORT_TAILS};

impl Services {
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        command: u8,
        task: &str,
        is_done: bool,
        is_recovery: bool,
        note: &str,
    ) -> Result<RecordDemoResponse, DemonstratorError> {
        let req = RecordDemoRequest {
            command,
            task: task.into(),
            is_done,
            is_recovery,
            note: note.into(),
        };
        let what = ["LOOK", "START", "STOP", "CANCEL"]
            .get(command as usize)
            .copied()
            .unwrap_or("?");
        // Not idempotent: sent once (first contact was made by a ListDemos query).
        let r = handle
            .block_on(lfd_ros::call::call(&self.record, req, t.service))
            .map_err(|e| DemonstratorError::Backend(format!("record {what}: {e}")))?;
        refused(&format!("record {what}"), r.success, &r.message)?;
        Ok(r)
    }

    /// Deletes a demonstration (the stored segments of a failed attempt).
    ///
    /// # Errors
    /// No reply, or the library refused.
    pub fn delete(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        demo_id: &str,
    ) -> Result<(), DemonstratorError> {
        let req = DeleteDemoRequest {
            demo_id: demo_id.into(),
        };
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.delete,
                req,
                t.service,
                t.resend,
            ))
            .map_err(|e| DemonstratorError::Backend(format!("delete {demo_id}: {e}")))?;
        refused(&format!("delete {demo_id}"), r.success, &r.message)?;
        Ok(())
    }

    /// Resets the scene with the rope along `shape` and `seed`.
    ///
    /// # Errors
    /// No reply, or the sim refused.
    pub fn reset(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        shape: &[[f64; 3]],
        seed: i64,
    ) -> Result<(), DemonstratorError> {
        let req = SimResetRequest::along(shape, seed);
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.reset,
                req,
                t.service,
                t.resend,
            ))
            .map_err(ros("reset"))?;
        refused("reset", r.success, &r.message)?;
        Ok(())
    }

    /// The paper's perturbation (sent once: it is not idempotent).
    ///
    /// # Errors
    /// No reply, or the sim refused.
    pub fn perturb(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        distance: f64,
        seed: i64,
    ) -> Result<(), DemonstratorError> {
        let req = SimPerturbRequest {
            distance,
            points: 5,
            seed,
            settle_time: 0.0,
        };
        let r = handle
            .block_on(lfd_ros::call::call(&self.perturb, req, t.service))
            .map_err(ros("perturb"))?;
        refused("perturb", r.success, &r.message)?;
        Ok(())
    }

    /// The segments the library holds of demonstration `id`.
    ///
    /// # Errors
    /// No reply.
    pub fn segments_of(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        id: &str,
    ) -> Result<Vec<lfd_msgs::lfd::DemoSegment>, DemonstratorError> {
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.list,
                ListDemosRequest::default(),
                t.service,
                t.resend,
            ))
            .map_err(ros("list"))?;
        Ok(r.segments.into_iter().filter(|s| s.id == id).collect())
    }
}

/// How often a failed LOOK is sent again.
pub const LOOK_TRIES: usize = 3;

/// One recorded (or dropped) demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOutcome {
    /// The library's id ("" if none was given).
    pub id: String,
    /// Segments stored.
    pub segments: u32,
    /// The judge's verdict, or "recovery".
    pub verdict: String,
    /// Whether it was kept.
    pub kept: bool,
    /// Attempt number (1-based).
    pub attempt: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Why it was dropped, if it was.
    pub note: String,
}

/// Decides, from the script's result (and the backend, e.g. the judge), whether to keep a
/// demonstration, and its verdict.
pub type Decide<'a> = dyn FnMut(
        &mut DdsBackend,
        &Result<crate::execute::RunReport, DemonstratorError>,
    ) -> Result<(bool, String), DemonstratorError>
    + 'a;

/// Records one demonstration: LOOK, START, `script` through `hands`, then `decide` (on the
/// script's result) says whether to STOP (with is_done, is_recovery) or CANCEL.
///
/// # Errors
/// Recording calls that fail (a failed script is a CANCEL, not an error).
#[allow(clippy::too_many_arguments)]
pub fn record_demo(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    task: &str,
    script: &mut dyn crate::execute::Script,
    recovery: bool,
    attempt: usize,
    decide: &mut Decide<'_>,
) -> Result<DemoOutcome, DemonstratorError> {
    let t0 = Instant::now();
    let handle = hands.backend.handle.clone();
    let t = hands.backend.timeouts;
    // A LOOK that failed (no camera frame yet, perception busy) stored nothing: try again.
    let mut look = services.record(&handle, &t, RecordDemoRequest::LOOK, task, false, false, "");
    for _ in 1..LOOK_TRIES {
        if look.is_ok() {
            break;
        }
        look = services.record(&handle, &t, RecordDemoRequest::LOOK, task, false, false, "");
    }
    let look = look?;
    services.record(&handle, &t, RecordDemoRequest::START, "", false, false, "")?;
    // A new recorded segment wherever both hands are empty between phases, as a person would
    // do it: arms out of the camera's view, STOP, LOOK (the rope as it lies now), START. (A
    // look taken by the library right after a release would see the arms over the rope.)
    let mut rounds = 0u32;
    let mut new_round = |h: &mut crate::execute::Demonstrator<DdsBackend>,
                         _phase: usize,
                         rope: &crate::backend::RopeState|
     -> Result<(), DemonstratorError> {
        // (A recovery is one corrective motion: one segment.)
        if recovery || !(rope.held[0].is_empty() && rope.held[1].is_empty()) {
            return Ok(());
        }
        h.park()?;
        if let (Some(a), Some(b)) = (rope.nodes.first(), rope.nodes.last()) {
            log::info!(
                "segment {rounds} ends; rope ends at ({:.3}, {:.3}, {:.3}) and ({:.3}, {:.3}, {:.3})",
                a.x, a.y, a.z, b.x, b.y, b.z
            );
        }
        services.record(
            &handle,
            &t,
            RecordDemoRequest::STOP,
            "",
            false,
            recovery,
            "",
        )?;
        rounds += 1;
        let mut look = services.record(&handle, &t, RecordDemoRequest::LOOK, "", false, false, "");
        for _ in 1..LOOK_TRIES {
            if look.is_ok() {
                break;
            }
            look = services.record(&handle, &t, RecordDemoRequest::LOOK, "", false, false, "");
        }
        look?;
        services.record(&handle, &t, RecordDemoRequest::START, "", false, false, "")?;
        Ok(())
    };
    let run = hands.run_with(script, &mut new_round);
    let (keep, verdict) = decide(&mut hands.backend, &run)?;
    if keep {
        let note = if recovery {
            "simulated demonstrator: recovery"
        } else {
            "simulated demonstrator: overhand knot"
        };
        let r = services.record(
            &handle,
            &t,
            RecordDemoRequest::STOP,
            "",
            !recovery,
            recovery,
            note,
        )?;
        Ok(DemoOutcome {
            id: r.demo_id,
            segments: r.segments_recorded,
            verdict,
            kept: true,
            attempt,
            seconds: t0.elapsed().as_secs_f64(),
            note: String::new(),
        })
    } else {
        // Best effort: a round may have failed between its STOP and START (nothing to cancel).
        if let Err(e) =
            services.record(&handle, &t, RecordDemoRequest::CANCEL, "", false, false, "")
        {
            log::warn!("{e}");
        }
        if rounds > 0 {
            // Segments of this attempt already stored: a failed demonstration is not kept.
            services.delete(&handle, &t, &look.demo_id)?;
        }
        // The arms may have stopped anywhere: back home for the next attempt.
        let note = match &run {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        let _ = hands.park();
        Ok(DemoOutcome {
            id: look.demo_id,
            segments: 0,
            verdict,
            kept: false,
            attempt,
            seconds: t0.elapsed().as_secs_f64(),
            note,
        })
    }
}

/// What a session records.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    /// Knot demonstrations to record.
    pub demos: usize,
    /// Seed of the start states.
    pub seed: u64,
    /// "none", "moved", "perturbed" or "layouts".
    pub variation: String,
    /// d_pert of "perturbed" (m).
    pub perturb_distance: f64,
    /// Also record one recovery demonstration.
    pub record_recovery: bool,
    /// With `record_recovery`, also one straightening from each of these failure states
    /// (polyline files, as `/sim/reset` reads them).
    pub recovery_states: Vec<String>,
    /// With `record_recovery`, also this many corrective segments for an end too short
    /// ([`crate::short_end`]).
    pub short_ends: usize,
    /// Attempts per demonstration.
    pub max_attempts: usize,
    /// Task name.
    pub task: String,
    /// Simulated seconds of settling after a reset or perturbation.
    pub settle_time: f64,
}

impl SessionConfig {
    /// From the parameters.
    ///
    /// # Errors
    /// A missing parameter.
    pub fn from_params(p: &Params) -> Result<Self, RuntimeError> {
        Ok(Self {
            demos: p.int("demos")?.max(0) as usize,
            seed: p.int("seed")? as u64,
            variation: p.str("variation")?,
            perturb_distance: p.f64("perturb_distance")?,
            record_recovery: p.bool("record_recovery")?,
            recovery_states: p.str_array("recovery_states")?,
            short_ends: p.int("short_ends")?.max(0) as usize,
            max_attempts: p.int("max_attempts")?.max(1) as usize,
            task: p.str("task")?,
            settle_time: p.f64("settle_time")?,
        })
    }
}

/// Where a demonstration starts.
enum Start {
    /// A start state of the standard layout.
    State(crate::scenes::StartState),
    /// Start layout `seed` ([`lfd_sim::layout`]).
    Layout(u64),
    /// The rope laid along this polyline (a failure state).
    Shape(Vec<[f64; 3]>),
}

fn set_up(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    start: &Start,
    extra_perturbation: Option<(f64, i64)>,
    seed: i64,
    settle: f64,
) -> Result<(), DemonstratorError> {
    let handle = hands.backend.handle.clone();
    let t = hands.backend.timeouts;
    let rope = hands.backend.rope_now()?;
    let length: f64 = rope
        .nodes
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
        })
        .sum();
    let shape = match start {
        Start::State(s) => s.shape(&crate::scenes::StartLayout::default(), length, rope.radius),
        Start::Layout(l) => {
            let params = lfd_sim::rope::RopeParams {
                segments: rope.nodes.len().saturating_sub(1).max(1),
                length,
                radius: rope.radius,
                ..Default::default()
            };
            lfd_sim::layout::layout(
                *l,
                &params,
                &lfd_sim::world::TableParams::default(),
                &lfd_sim::scenario::Workspace::reach(),
            )
            .map_err(|e| DemonstratorError::Script(format!("start layout {l}: {e}")))?
            .shape
        }
        Start::Shape(shape) => shape.clone(),
    };
    services.reset(&handle, &t, &shape, seed)?;
    hands.backend.forget();
    if let Some((p, s)) = match start {
        Start::State(s) => s.perturbation(),
        Start::Layout(_) | Start::Shape(_) => None,
    } {
        services.perturb(&handle, &t, p.distance, s as i64)?;
    }
    if let Some((d, s)) = extra_perturbation {
        services.perturb(&handle, &t, d, s)?;
    }
    hands.backend.wait(settle)
}

/// Records the session: `demos` knot demonstrations (each from the next start state of the
/// series, or with variation "layouts" from its own start layout; a knot the judge does not
/// call a trefoil is cancelled and tried again from a new start, up to `max_attempts`), then
/// with `record_recovery` the corrective demonstrations. `report` is called after every
/// attempt.
///
/// # Errors
/// A recording call failed, or a demonstration had no success in `max_attempts` (with
/// "layouts": none had).
pub fn run_session(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemonstratorError> {
    let mut kept = if cfg.variation == "layouts" {
        record_from_layouts(hands, services, cfg, report)?
    } else {
        record_from_states(hands, services, cfg, report)?
    };
    if cfg.record_recovery {
        kept.extend(record_recoveries(hands, services, cfg, report)?);
    }
    Ok(kept)
}

/// The knot demonstrations from the start states of variation `cfg.variation`: demonstration
/// k from start k of the series (attempt a from start `k + demos·(a − 1)`).
///
/// # Errors
/// A recording call failed, or a demonstration had no success in `max_attempts`.
fn record_from_states(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemonstratorError> {
    let mut kept = Vec::new();
    for k in 0..cfg.demos {
        let mut done = false;
        for attempt in 1..=cfg.max_attempts {
            let index = k + cfg.demos * (attempt - 1);
            let start = crate::scenes::StartState::series(
                &cfg.variation,
                index,
                cfg.seed,
                cfg.perturb_distance,
            )
            .map_err(|reason| DemonstratorError::BadParameter {
                name: "variation".into(),
                reason,
            })?;
            set_up(
                hands,
                services,
                &Start::State(start),
                None,
                cfg.seed as i64,
                cfg.settle_time,
            )?;
            let out = record_knot(hands, services, &cfg.task, attempt)?;
            report(&out);
            if out.kept {
                kept.push(out);
                done = true;
                break;
            }
        }
        if !done {
            return Err(not_tied(k, cfg.max_attempts));
        }
    }
    Ok(kept)
}

/// Variation "layouts": demonstration k starts from start layout `seed + k` (attempt a from
/// `seed + k + demos·(a − 1)`, so every attempt sees a layout of its own). As a person would,
/// the demonstrator first lays the rope straight along the standard line, recorded as a
/// corrective demonstration (one segment, `is_recovery`), then ties the knot from there,
/// recorded as a standard demonstration. A straightening that leaves the rope off the line is
/// cancelled and the attempt ends; a kept straightening stays even when the knot after it
/// fails. A demonstration not tied in `max_attempts` is left out (a warning) and the session
/// goes on; it fails only when none was tied.
fn record_from_layouts(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemonstratorError> {
    let mut kept = Vec::new();
    let mut missed = 0;
    for k in 0..cfg.demos {
        let mut done = false;
        for attempt in 1..=cfg.max_attempts {
            let layout = cfg.seed + (k + cfg.demos * (attempt - 1)) as u64;
            log::info!("demonstration {}: start layout {layout}", k + 1);
            set_up(
                hands,
                services,
                &Start::Layout(layout),
                None,
                cfg.seed as i64,
                cfg.settle_time,
            )?;
            let mut straight = record_straightening(hands, services, &cfg.task, attempt)?;
            straight.note = if straight.note.is_empty() {
                format!("start layout {layout}")
            } else {
                format!("start layout {layout}: {}", straight.note)
            };
            report(&straight);
            if !straight.kept {
                continue;
            }
            kept.push(straight);
            let out = record_knot(hands, services, &cfg.task, attempt)?;
            report(&out);
            if out.kept {
                kept.push(out);
                done = true;
                break;
            }
        }
        if !done {
            // One layout series that defeats the script does not spoil a long session: the
            // demonstrations recorded so far stay, and the next one starts.
            log::warn!(
                "{}; the session goes on with the next",
                not_tied(k, cfg.max_attempts)
            );
            missed += 1;
        }
    }
    if missed == cfg.demos && cfg.demos > 0 {
        return Err(DemonstratorError::Script(format!(
            "none of the {} demonstrations was tied",
            cfg.demos
        )));
    }
    if missed > 0 {
        log::warn!(
            "{} of {} demonstrations tied ({missed} not tied in {} attempts each)",
            cfg.demos - missed,
            cfg.demos,
            cfg.max_attempts
        );
    }
    Ok(kept)
}

/// Records one knot demonstration from the rope as it lies: the overhand script, kept when the
/// judge calls it a trefoil as left and after the tightening test.
///
/// # Errors
/// A recording call failed.
fn record_knot(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    task: &str,
    attempt: usize,
) -> Result<DemoOutcome, DemonstratorError> {
    let mut script = crate::overhand::OverhandScript::new(Default::default());
    let mut decide =
        |b: &mut DdsBackend, run: &Result<crate::execute::RunReport, DemonstratorError>| {
            if run.is_err() {
                return Ok((false, "failed".to_string()));
            }
            let v = b.judge()?;
            Ok((v.is_trefoil(), v.kind))
        };
    record_demo(
        hands,
        services,
        task,
        &mut script,
        false,
        attempt,
        &mut decide,
    )
}

/// Demonstration `k` (0-based) was not tied in `attempts` attempts.
fn not_tied(k: usize, attempts: usize) -> DemonstratorError {
    DemonstratorError::Script(format!(
        "demonstration {} was not tied in {attempts} attempt(s)",
        k + 1
    ))
}
