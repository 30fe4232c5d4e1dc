//! The corrective demonstrations of a session (`record_recovery`): straightenings of the
//! built-in failure state, of `recovery_states` and of each start layout, and the moves for an
//! end too short (`short_ends`).

use super::{record_demo, set_up, DemoOutcome, SessionConfig, Start};
use crate::backend::RobotBackend;
use crate::error::DemonstratorError;
use crate::node::{DdsBackend, Services};

/// The failure state the recovery demonstration starts from: the standard rope moved 5 cm to
/// the left, turned −0.12 rad and bunched by 8 cm drags (seed 2), as in the in-process test.
pub const RECOVERY_FAILURE: (crate::scenes::StartState, f64, i64) = (
    crate::scenes::StartState::Moved {
        dx: 0.0,
        dy: 0.05,
        angle: -0.12,
    },
    0.08,
    2,
);

/// The corrective demonstrations of `record_recovery`: the built-in failure state
/// ([`RECOVERY_FAILURE`], which must be laid straight), then each of `recovery_states` (one the
/// script cannot lay straight is left out, with its reason in the log), then the `short_ends`
/// moves for an end too short.
///
/// # Errors
/// A recording call failed, a state file cannot be read, or the built-in state was not laid
/// straight.
pub(super) fn record_recoveries(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemonstratorError> {
    let mut kept = Vec::new();
    // The built-in failure state first, then each of `recovery_states`.
    let (start, d, s) = RECOVERY_FAILURE;
    // (start, its extra perturbation, what it is, whether it must be laid back)
    let mut failures = vec![(
        Start::State(start),
        Some((d, s)),
        "the recovery".to_string(),
        true,
    )];
    for path in &cfg.recovery_states {
        let shape = lfd_sim::scenario::read_polyline(path).map_err(|e| {
            DemonstratorError::BadParameter {
                name: "recovery_states".into(),
                reason: e.to_string(),
            }
        })?;
        failures.push((
            Start::Shape(shape),
            None,
            format!("the recovery from {path}"),
            false,
        ));
    }
    let states = cfg.recovery_states.len();
    let mut skipped = 0;
    for (start, extra, what, required) in failures {
        set_up(
            hands,
            services,
            &start,
            extra,
            cfg.seed as i64,
            cfg.settle_time,
        )?;
        let out = record_straightening(hands, services, &cfg.task, 1)?;
        report(&out);
        if !out.kept {
            // Why: the note, or else the verdict ("not straight (a node … off the line)").
            let why = if out.note.is_empty() {
                &out.verdict
            } else {
                &out.note
            };
            if required {
                return Err(DemonstratorError::Script(format!(
                    "{what} did not lay the rope back: {why}"
                )));
            }
            // One failure state the script cannot lay straight does not spoil the others:
            // its take was cancelled, and the session goes on.
            log::warn!("{what} did not lay the rope back ({why}): not kept");
            skipped += 1;
            continue;
        }
        kept.push(out);
    }
    if states > 0 {
        log::info!(
            "{} of {states} failure states of recovery_states laid straight and recorded",
            states - skipped
        );
    }
    kept.extend(record_short_ends(hands, services, cfg, report)?);
    Ok(kept)
}

/// Where the loops of the short-end failure states lay the end, along the rope from the pin
/// (m; the knot script's is 0.10), in turn: they leave 8–9 nodes of tail past the crossing
/// where the standard loop leaves 14.
pub const SHORT_TAILS: [f64; 4] = [0.0, 0.02, -0.02, 0.04];

/// The `short_ends` corrective segments ([`crate::short_end`]): for k = 0, 1, ..., the rope is
/// moved as variation "moved" draws start k, the knot's loop is laid with its end at
/// [`SHORT_TAILS`]`[k % 4]` (not recorded: this sets the failure state up), and the end is drawn
/// out, recorded as one segment (`is_recovery`). Kept when the tail is then longer than
/// [`crate::short_end::SHORT_TAIL_NODES`] and the loop still crosses itself; a state that does
/// not come out too short, or a move not kept, is tried again from a new start
/// (`max_attempts`), then left out with its reason in the log.
///
/// # Errors
/// A recording call failed.
fn record_short_ends(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemonstratorError> {
    use crate::short_end::{tail_nodes, ShortEndScript, SHORT_TAIL_NODES};
    let mut kept = Vec::new();
    for k in 0..cfg.short_ends {
        let mut why = String::new();
        for attempt in 1..=cfg.max_attempts {
            let index = k + cfg.short_ends * (attempt - 1);
            let start = crate::scenes::StartState::series("moved", index, cfg.seed, 0.0).map_err(
                |reason| DemonstratorError::BadParameter {
                    name: "variation".into(),
                    reason,
                },
            )?;
            set_up(
                hands,
                services,
                &Start::State(start),
                None,
                cfg.seed as i64,
                cfg.settle_time,
            )?;
            let mut knot = crate::overhand::KnotParams::default();
            knot.tail[1] = SHORT_TAILS[index % SHORT_TAILS.len()];
            let mut first = crate::overhand::OverhandScript::new(knot).stopping_after(1);
            if let Err(e) = hands.run(&mut first).and_then(|_| hands.park()) {
                why = format!("the short loop failed: {e}");
                let _ = hands.park();
                continue;
            }
            let Some(frame) = first.frame() else {
                why = "the short loop found no rope frame".into();
                continue;
            };
            let rope = hands.backend.rope()?;
            match tail_nodes(&frame.ordered(&rope.nodes)) {
                Some(t) if t <= SHORT_TAIL_NODES => {}
                t => {
                    why = format!("the loop left a tail of {t:?} nodes: not too short");
                    continue;
                }
            }
            let mut script = ShortEndScript::new(
                frame,
                first.arms().1,
                crate::overhand::KnotParams::default(),
            );
            let mut decide =
                |b: &mut DdsBackend, run: &Result<crate::execute::RunReport, DemonstratorError>| {
                    if run.is_err() {
                        return Ok((false, "failed".to_string()));
                    }
                    let rope = b.rope()?;
                    Ok(match tail_nodes(&frame.ordered(&rope.nodes)) {
                        Some(t) if t > SHORT_TAIL_NODES => (true, "recovery".to_string()),
                        t => (false, format!("the tail is still short ({t:?} nodes)")),
                    })
                };
            let mut out = record_demo(
                hands,
                services,
                &cfg.task,
                &mut script,
                true,
                attempt,
                &mut decide,
            )?;
            out.note = if out.note.is_empty() {
                format!("short end {}", k + 1)
            } else {
                format!("short end {}: {}", k + 1, out.note)
            };
            report(&out);
            if out.kept {
                kept.push(out);
                why.clear();
                break;
            }
            why = out.verdict.clone();
        }
        if !why.is_empty() {
            log::warn!("short end {}: not recorded ({why})", k + 1);
        }
    }
    Ok(kept)
}

/// Records one corrective demonstration: the rope, as it lies, laid straight along the
/// standard start line ([`crate::recovery::RecoveryScript`]), one segment marked
/// `is_recovery`. Kept when every node ends within [`crate::recovery::STRAIGHT_WITHIN`] of the line.
///
/// # Errors
/// A recording call failed.
pub(super) fn record_straightening(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    task: &str,
    attempt: usize,
) -> Result<DemoOutcome, DemonstratorError> {
    let layout = crate::scenes::StartLayout::default();
    let mut script = crate::recovery::RecoveryScript::new(layout);
    let mut decide =
        |b: &mut DdsBackend, run: &Result<crate::execute::RunReport, DemonstratorError>| {
            if run.is_err() {
                return Ok((false, "failed".to_string()));
            }
            let rope = b.rope()?;
            let off = rope
                .nodes
                .iter()
                .map(|p| (p.x - layout.start[0]).abs())
                .fold(0.0, f64::max);
            Ok((
                off < crate::recovery::STRAIGHT_WITHIN,
                if off < crate::recovery::STRAIGHT_WITHIN {
                    "recovery".to_string()
                } else {
                    format!("not straight (a node {off:.3} m off the line)")
                },
            ))
        };
    record_demo(
        hands,
        services,
        task,
        &mut script,
        true,
        attempt,
        &mut decide,
    )
}
