//! Choosing the segment to execute from the ranking `FindNearestDemo` returns (paper §4: the
//! nearest segment by registration cost, eq. 12), with two guards: a segment marked "done" is
//! only taken while its cost is at most `done_max_cost` (and in sequence), and a standard
//! segment 0 costing more than `recovery_above_cost` gives way to the nearest corrective one
//! ([`choose`]).
//!
//! Why the guard: when the rope lies in a state that resembles no demonstrated one (an
//! execution that went wrong), every segment's cost is high and nearly the same, and the
//! nearest may be a "done" state: the policy would then report the task complete for a rope
//! that is not knotted. Measured with `offline_replay --costs` (camera clouds, the cost
//! setting): the knot's "done" state costs 6.1e-5 to 7.4e-5 against the tied knot perturbed by
//! 1 cm, 7.4e-5 to 1.01e-4 at 2 cm and 9.0e-5 to 1.21e-4 at 3 cm (3 seeds each), and 1.64e-4
//! to 2.45e-4 against the untied ropes of failed executions.

use lfd_msgs::lfd::FindNearestDemoResponse;

use crate::error::ExecutorError;

/// One ranked segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Demonstration id.
    pub demo_id: String,
    /// Segment index within the demonstration.
    pub segment_index: u32,
    /// Registration cost against the scene.
    pub cost: f64,
    /// Whether the task is complete after the segment.
    pub is_done: bool,
    /// Whether it is a corrective segment (recorded from a failure state, `is_recovery`).
    pub is_recovery: bool,
}

impl Candidate {
    /// The candidates of a `FindNearestDemo` response (parallel lists, best first); lists of
    /// unequal length are cut to the shortest of the first three, and a missing `is_done` or
    /// `is_recovery` counts as false (a library that does not send them).
    ///
    /// # Example
    /// ```
    /// use lfd_executor::select::Candidate;
    /// use lfd_msgs::lfd::FindNearestDemoResponse;
    /// let r = FindNearestDemoResponse {
    ///     success: true,
    ///     demo_ids: vec!["a".into(), "b".into()],
    ///     segment_indices: vec![3, 0],
    ///     costs: vec![1e-5, 2e-5],
    ///     is_done: vec![true],
    ///     ..Default::default()
    /// };
    /// let c = Candidate::from_response(&r);
    /// assert_eq!(c.len(), 2);
    /// assert!(c[0].is_done && !c[1].is_done && !c[1].is_recovery);
    /// ```
    pub fn from_response(r: &FindNearestDemoResponse) -> Vec<Self> {
        let flag = |v: &[bool], k: usize| v.get(k).copied().unwrap_or(false);
        r.demo_ids
            .iter()
            .zip(&r.segment_indices)
            .zip(&r.costs)
            .enumerate()
            .map(|(k, ((d, &s), &c))| Self {
                demo_id: d.clone(),
                segment_index: s,
                cost: c,
                is_done: flag(&r.is_done, k),
                is_recovery: flag(&r.is_recovery, k),
            })
            .collect()
    }
}

/// The segment chosen, and what was passed over on the way to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// The segment to execute (or, if it is a "done" state, to stop at).
    pub chosen: Candidate,
    /// Nearer "done" segments whose cost was above the limit.
    pub passed_over: Vec<Candidate>,
    /// The nearest standard segment, when it cost more than `recovery_above_cost` and a
    /// corrective segment was chosen instead.
    pub too_far: Option<Candidate>,
    /// The nearest corrective segment, when a knot under way resumed instead
    /// ([`Limits::resume_margin`]).
    pub resumed_over: Option<Candidate>,
}

/// The limits [`choose`] applies to the nearest-segment rule (the executor's parameters of the
/// same names).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Limits {
    /// The highest cost at which a "done" segment counts (≥ 0; 0 = any).
    pub done_max_cost: f64,
    /// Above this cost a nearest standard segment 0 gives way to the nearest corrective one,
    /// if the ranking holds one (≥ 0; 0 = never).
    pub recovery_above_cost: f64,
    /// Whether a standard segment may come more than one index after the segment executed
    /// last ([`follows_in_sequence`]).
    pub skip_ahead: bool,
    /// A "done" segment counts only after a segment chosen at a cost of at most this (≥ 0;
    /// 0 = any).
    pub done_after_max_cost: f64,
    /// With a knot under way (the last segment executed was a standard one past the first),
    /// a nearest corrective segment gives way to a standard segment that retries or follows
    /// the last one, if that costs at most this fraction more (≥ 0; 0 = never).
    pub resume_margin: f64,
}

/// The segment a goal executed last (its own history: what the robot did, not what the rope
/// is).
#[derive(Debug, Clone, PartialEq)]
pub struct Executed {
    /// Demonstration id.
    pub demo_id: String,
    /// Segment index within the demonstration.
    pub segment_index: u32,
    /// Whether it ran to its end (not: a grasp missed and the step stopped).
    pub complete: bool,
    /// Its registration cost when it was chosen (unitless).
    pub cost: f64,
}

/// Whether "done" segment `c` may end a goal whose last executed segment was `last`: nothing
/// executed yet (the rope may lie in a finished state already), or the last executed segment
/// ran to its end and is the step a demonstration does just before reaching such a state: a
/// segment of the index before `c`'s. With several demonstrations of the same sequence the
/// goal may take each step from a different one (segment 2 of one, then the "done" state 3 of
/// another, whose rope looks most like the knot just tied).
///
/// Why: a rope whose last move failed (a grasp that closed on nothing, a tail that slid out)
/// can look like the finished knot to the registration cost. Measured with `knot_eval
/// --mode in-process` (tuning seeds 1–10, d_pert 3 cm): 2 of 10 goals chose the knot's "done"
/// state right after the loop's segment, under `done_max_cost`, on an untied rope.
///
/// # Example
/// ```
/// use lfd_executor::select::{done_in_sequence, Candidate, Executed};
/// let done = Candidate {
///     demo_id: "d".into(), segment_index: 3, cost: 1e-4, is_done: true, is_recovery: false,
/// };
/// let after = |s| Executed { demo_id: "d".into(), segment_index: s, complete: true, cost: 1e-4 };
/// assert!(done_in_sequence(&done, None));
/// assert!(done_in_sequence(&done, Some(&after(2))));
/// assert!(!done_in_sequence(&done, Some(&after(1))));
/// // Another demonstration's step 2 leads there too.
/// let other = Executed { demo_id: "e".into(), ..after(2) };
/// assert!(done_in_sequence(&done, Some(&other)));
/// // The segment before it stopped at a missed grasp.
/// let missed = Executed { complete: false, ..after(2) };
/// assert!(!done_in_sequence(&done, Some(&missed)));
/// ```
pub fn done_in_sequence(c: &Candidate, last: Option<&Executed>) -> bool {
    match last {
        None => true,
        Some(e) => e.complete && e.segment_index + 1 == c.segment_index,
    }
}

/// Whether standard segment `c` may follow the segment executed last, `last`: its index is
/// at most one past `last`'s (a retry, the next step, or a step back), or nothing has been
/// executed yet. "Done" states have their own rule ([`done_in_sequence`]), and corrective
/// segments may come at any time (after one, as after any segment 0, the next is at most a
/// segment 1).
///
/// Why: the rope after segment k lacks what segment k + 1 does, however near it looks to the
/// start of segment k + 2. Measured with `knot_eval --mode in-process` (one knot and one
/// straightening, tuning seeds 41–100): 3 of the 7 failures at d_pert 3 cm went from the
/// loop (segment 0) straight to the thread (segment 2), the drape skipped; with the rule
/// 54/60 tied at 3 cm (53/60 without) and 53/60 at 10 cm (52/60).
///
/// # Example
/// ```
/// use lfd_executor::select::{follows_in_sequence, Candidate, Executed};
/// let seg = |s| Candidate {
///     demo_id: "d".into(), segment_index: s, cost: 1e-4, is_done: false, is_recovery: false,
/// };
/// let after = |s| Executed { demo_id: "d".into(), segment_index: s, complete: true, cost: 1e-4 };
/// assert!(follows_in_sequence(&seg(2), None));
/// assert!(follows_in_sequence(&seg(1), Some(&after(0))));
/// assert!(!follows_in_sequence(&seg(2), Some(&after(0))));
/// // A step back, or the same step again.
/// assert!(follows_in_sequence(&seg(1), Some(&after(2))));
/// assert!(follows_in_sequence(&seg(2), Some(&after(2))));
/// ```
pub fn follows_in_sequence(c: &Candidate, last: Option<&Executed>) -> bool {
    match last {
        Some(e) if !c.is_done && !c.is_recovery => c.segment_index <= e.segment_index + 1,
        _ => true,
    }
}

/// Whether the segment executed last, `last`, was chosen at a cost above
/// `limits.done_after_max_cost` (when that is set): then no "done" state counts.
///
/// Why: a step executed on a rope far from the state its demonstration started from can
/// leave a rope with the knot's look and no knot. Measured with `knot_eval --mode in-process`
/// (one knot and one straightening, tuning seeds 41–140 at 3 and 10 cm): the thread before a
/// tied knot's "done" state cost at most 1.22e-4 (171 goals), the one before the false success
/// (seed 121) 1.25e-4. Over DDS on the spent report seeds 4001–4050 and 5001–5050, the two
/// false successes came after threads at 1.33e-4 and 1.51e-4, the 171 tied knots after at
/// most 1.04e-4.
///
/// ```
/// use lfd_executor::select::{after_a_distant_step, Executed, Limits};
/// let limits = Limits {
///     done_max_cost: 1.1e-4, recovery_above_cost: 0.0, skip_ahead: false, done_after_max_cost: 1.2e-4,
///     resume_margin: 0.0,
/// };
/// let thread = |cost| Executed { demo_id: "d".into(), segment_index: 2, complete: true, cost };
/// assert!(after_a_distant_step(Some(&thread(1.5e-4)), &limits));
/// assert!(!after_a_distant_step(Some(&thread(0.9e-4)), &limits));
/// assert!(!after_a_distant_step(None, &limits));
/// ```
pub fn after_a_distant_step(last: Option<&Executed>, limits: &Limits) -> bool {
    limits.done_after_max_cost > 0.0 && last.is_some_and(|e| e.cost > limits.done_after_max_cost)
}

/// Why [`choose`] passed over `c` (one of [`Choice::passed_over`]), for the log.
///
/// ```
/// use lfd_executor::select::{passed_over_because, Candidate, Executed, Limits};
/// let limits = Limits { done_max_cost: 1.1e-4, recovery_above_cost: 0.0, skip_ahead: false, done_after_max_cost: 0.0, resume_margin: 0.0 };
/// let c = |s, is_done| Candidate {
///     demo_id: "d".into(), segment_index: s, cost: 1.2e-4, is_done, is_recovery: false,
/// };
/// let after = Executed { demo_id: "d".into(), segment_index: 0, complete: true, cost: 1e-4 };
/// assert_eq!(
///     passed_over_because(&c(2, false), Some(&after), &limits),
///     "out of sequence: the last step executed d segment 0 (skip_ahead is off)"
/// );
/// assert_eq!(
///     passed_over_because(&c(1, true), Some(&after), &limits),
///     "a \"done\" state above done_max_cost 1.100e-4: the rope does not match it"
/// );
/// ```
pub fn passed_over_because(c: &Candidate, last: Option<&Executed>, limits: &Limits) -> String {
    let after = match last {
        Some(e) => format!(
            "out of sequence: the last step executed {} segment {}",
            e.demo_id, e.segment_index
        ),
        None => "out of sequence".into(),
    };
    if !c.is_done {
        format!("{after} (skip_ahead is off)")
    } else if let Some(e) = last.filter(|_| after_a_distant_step(last, limits)) {
        format!(
            "a \"done\" state after {} segment {}, chosen at cost {:.3e}, above done_after_max_cost {:.3e}: the rope may have the knot's look and no knot",
            e.demo_id, e.segment_index, e.cost, limits.done_after_max_cost
        )
    } else if done_in_sequence(c, last) {
        format!(
            "a \"done\" state above done_max_cost {:.3e}: the rope does not match it",
            limits.done_max_cost
        )
    } else {
        format!("a \"done\" state {after}: the rope does not match it")
    }
}

/// The standard segment a knot under way resumes with instead of `nearest`, a corrective
/// segment: the first in `ranked` that retries or follows the last one executed (an index at
/// least `last`'s, at most one past it), not a "done" state, costing at most
/// `limits.resume_margin` more than `nearest`. `None` unless `nearest` is corrective and the
/// last segment executed is a standard segment past the first (index ≥ 1).
///
/// Why: a thread that did not tie the knot (the end slid out of the loop) leaves the rope
/// with its loop and drape still laid, often as near to a thread's start as to any failure
/// state a corrective segment was recorded from; a corrective segment then takes the rope by
/// its ends and pulls the loop into a tangle no demonstration starts from. Measured with
/// `knot_eval --mode in-process` (layouts 12001–12050, d_pert 0, tuning): 7 of 48 threads did
/// not tie the knot, and 4 of those goals ran to the step limit. After layout 12012's, a
/// corrective segment was nearest at 1.255e-4 and a thread at 1.267e-4: the corrective
/// segment pulled the loop into a tangle and the goal ran to the step limit. With the rule
/// the thread ran again (and did not tie either), two corrective segments then laid the rope
/// out, and the knot was tied at the tenth step: 42/50 (41/50 without). On layouts 501–530
/// the rates were unchanged (25/30 at 0 and at 10 cm). It never applies before the knot is
/// under way.
///
/// A known flaw: over DDS on layouts 17001–17050 it fired in 4 goals, all of which failed. It
/// resumes after a missed grasp too, and a resumed segment passed over for reach gives way to
/// the next segment of its step, never to the corrective one: on layout 17025 that made eight
/// misses in eight steps (docs/results.md).
///
/// # Example
/// ```
/// use lfd_executor::select::{resumes, Candidate, Executed, Limits};
/// let seg = |s, cost, is_recovery| Candidate {
///     demo_id: "d".into(), segment_index: s, cost, is_done: false, is_recovery,
/// };
/// let limits = Limits { resume_margin: 0.1, ..Limits::default() };
/// let ranked = [seg(0, 1.26e-4, true), seg(2, 1.27e-4, false)];
/// let after = |s| Executed { demo_id: "d".into(), segment_index: s, complete: true, cost: 6e-5 };
/// assert_eq!(resumes(&ranked, &ranked[0], Some(&after(2)), &limits), Some(&ranked[1]));
/// // Before the knot is under way, or too far from the thread, the corrective segment runs.
/// assert_eq!(resumes(&ranked, &ranked[0], Some(&after(0)), &limits), None);
/// let far = [seg(0, 1.0e-4, true), seg(2, 1.27e-4, false)];
/// assert_eq!(resumes(&far, &far[0], Some(&after(2)), &limits), None);
/// ```
pub fn resumes<'a>(
    ranked: &'a [Candidate],
    nearest: &Candidate,
    last: Option<&Executed>,
    limits: &Limits,
) -> Option<&'a Candidate> {
    let e = last?;
    if limits.resume_margin <= 0.0 || !nearest.is_recovery || e.segment_index == 0 {
        return None;
    }
    let max_cost = nearest.cost * (1.0 + limits.resume_margin);
    ranked.iter().take_while(|c| c.cost <= max_cost).find(|c| {
        !c.is_done
            && !c.is_recovery
            && c.segment_index >= e.segment_index
            && c.segment_index <= e.segment_index + 1
    })
}

/// Chooses from `ranked` (best first): the first candidate that is not a "done" segment
/// costing more than `limits.done_max_cost` (0 = no limit) or out of sequence
/// ([`done_in_sequence`]), nor (unless `limits.skip_ahead`) a standard segment that skips
/// ahead of the last one ([`follows_in_sequence`]). When that is a standard segment that
/// begins its demonstration (index 0, neither "done" nor corrective) and costs more than
/// `limits.recovery_above_cost`, the nearest corrective segment is chosen instead, if there
/// is one.
///
/// Why the corrective rule: a rope far from where every demonstration begins is best laid
/// out before the knot is begun (paper §5: failure states need corrective moves). Transferred
/// onto such a rope, the knot's first segment misses its grasps and lays the loop askew,
/// while a corrective segment takes the rope by its ends and lays it where the demonstrations
/// begin. The ranking alone seldom says so: a rope perturbed by 10 cm is nearer, by
/// registration cost, to the straight rope the knot starts from than to another perturbed
/// rope a correction was recorded from. Measured with `knot_eval --mode in-process` on a
/// library of one knot and one straightening (`record.sh --recovery`; tuning seeds 1–40,
/// d_pert 10 cm): by plain nearest-segment choice 19/40 tied, and the 10 trials whose nearest
/// segment was the straightening tied 9; with the rule at 1.2e-4, 32/40. Only segment 0 gives
/// way: when later segments did too, 7 of the 8 failures at d_pert 3 cm were goals that
/// straightened a rope with the loop begun on it (a drape or a thread nearest, at 1.3–2e-4);
/// 6 of them then ran to the step limit.
///
/// # Arguments
/// * `ranked` — the ranking, best first.
/// * `limits` — the cost limits.
/// * `last` — the segment the goal executed last (`None`: none yet).
/// * `task` — the goal's task, for the error message.
///
/// # Returns
/// The choice.
///
/// # Errors
/// [`ExecutorError::NoDemo`] when `ranked` is empty or every segment in it is passed over.
///
/// # Example
/// ```
/// use lfd_executor::select::{choose, Candidate, Limits};
/// let c = |s, cost, is_done| Candidate {
///     demo_id: "d".into(), segment_index: s, cost, is_done, is_recovery: false,
/// };
/// let limits = Limits { done_max_cost: 1.5e-4, recovery_above_cost: 0.0, skip_ahead: false, done_after_max_cost: 0.0, resume_margin: 0.0 };
/// // The nearest is the "done" state, but at 2e-4 it is no match for it.
/// let ranked = [c(3, 2.0e-4, true), c(1, 2.1e-4, false)];
/// let choice = choose(&ranked, &limits, None, "overhand_knot").unwrap();
/// assert_eq!(choice.chosen.segment_index, 1);
/// assert_eq!(choice.passed_over.len(), 1);
/// // Close enough, it ends the task.
/// let ranked = [c(3, 0.8e-4, true), c(1, 2.1e-4, false)];
/// assert!(choose(&ranked, &limits, None, "overhand_knot").unwrap().chosen.is_done);
/// // Too far from segment 0: the corrective segment lays the rope out first.
/// let fix = Candidate { demo_id: "r".into(), is_recovery: true, ..c(0, 3.0e-4, false) };
/// let ranked = [c(0, 2.1e-4, false), fix.clone()];
/// let limits = Limits { recovery_above_cost: 1.2e-4, ..limits };
/// let choice = choose(&ranked, &limits, None, "overhand_knot").unwrap();
/// assert_eq!(choice.chosen, fix);
/// assert_eq!(choice.too_far.map(|s| s.segment_index), Some(0));
/// // A later segment never gives way: the knot is under way.
/// let ranked = [c(2, 2.1e-4, false), fix];
/// assert_eq!(choose(&ranked, &limits, None, "overhand_knot").unwrap().chosen.segment_index, 2);
/// ```
pub fn choose(
    ranked: &[Candidate],
    limits: &Limits,
    last: Option<&Executed>,
    task: &str,
) -> Result<Choice, ExecutorError> {
    let done_max_cost = limits.done_max_cost;
    if ranked.is_empty() {
        return Err(ExecutorError::NoDemo(if task.is_empty() {
            "the demonstration library is empty".into()
        } else {
            format!("the library has no segment of task {task:?}")
        }));
    }
    let out_of_reach = |c: &Candidate| {
        (c.is_done
            && ((done_max_cost > 0.0 && c.cost > done_max_cost)
                || !done_in_sequence(c, last)
                || after_a_distant_step(last, limits)))
            || (!limits.skip_ahead && !follows_in_sequence(c, last))
    };
    let passed_over: Vec<Candidate> = ranked
        .iter()
        .take_while(|c| out_of_reach(c))
        .cloned()
        .collect();
    match ranked.get(passed_over.len()) {
        Some(nearest) => {
            let far = limits.recovery_above_cost > 0.0
                && nearest.segment_index == 0
                && !nearest.is_done
                && !nearest.is_recovery
                && nearest.cost > limits.recovery_above_cost;
            let corrective = far.then(|| ranked.iter().find(|c| c.is_recovery)).flatten();
            let resumed = resumes(ranked, nearest, last, limits);
            Ok(Choice {
                chosen: resumed.or(corrective).unwrap_or(nearest).clone(),
                passed_over,
                too_far: corrective.map(|_| nearest.clone()),
                resumed_over: resumed.map(|_| nearest.clone()),
            })
        }
        None => Err(ExecutorError::NoDemo(format!(
            "all {} segments are passed over, the nearest at cost {:.3e}: \"done\" states \
             above done_max_cost {done_max_cost:.3e} or out of sequence, or segments that \
             skip ahead of the last one: the scene matches no demonstrated state",
            ranked.len(),
            ranked[0].cost
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limit(done_max_cost: f64) -> Limits {
        Limits {
            done_max_cost,
            recovery_above_cost: 0.0,
            skip_ahead: false,
            done_after_max_cost: 0.0,
            resume_margin: 0.0,
        }
    }

    fn c(s: u32, cost: f64, is_done: bool) -> Candidate {
        Candidate {
            demo_id: format!("demo-{s}"),
            segment_index: s,
            cost,
            is_done,
            is_recovery: false,
        }
    }

    #[test]
    fn a_segment_that_skips_ahead_of_the_last_is_passed_over_unless_allowed() {
        let after = |s| Executed {
            demo_id: "demo-0".into(),
            segment_index: s,
            complete: true,
            cost: 1e-4,
        };
        let ranked = [c(2, 1.0e-4, false), c(1, 1.2e-4, false)];
        let got = choose(&ranked, &limit(1.5e-4), Some(&after(0)), "").unwrap();
        assert_eq!(got.chosen, ranked[1]);
        assert_eq!(got.passed_over, vec![ranked[0].clone()]);
        let allowed = Limits {
            skip_ahead: true,
            ..limit(1.5e-4)
        };
        let got = choose(&ranked, &allowed, Some(&after(0)), "").unwrap();
        assert_eq!(got.chosen, ranked[0]);
        // Nothing left: the error says so.
        let err = choose(&ranked[..1], &limit(1.5e-4), Some(&after(0)), "").unwrap_err();
        assert!(err.to_string().contains("skip ahead"), "{err}");
    }

    #[test]
    fn the_nearest_is_taken_when_it_is_not_a_distant_done_state() {
        let ranked = [c(0, 3e-4, false), c(3, 1e-5, true)];
        let got = choose(&ranked, &limit(1.5e-4), None, "").unwrap();
        assert_eq!(got.chosen, ranked[0]);
        assert!(got.passed_over.is_empty());
        let ranked = [c(3, 1.5e-4, true), c(0, 3e-4, false)];
        assert_eq!(
            choose(&ranked, &limit(1.5e-4), None, "").unwrap().chosen,
            ranked[0]
        );
    }

    #[test]
    fn distant_done_states_are_passed_over_in_order() {
        let ranked = [c(3, 1.6e-4, true), c(7, 1.7e-4, true), c(2, 1.8e-4, false)];
        let got = choose(&ranked, &limit(1.5e-4), None, "").unwrap();
        assert_eq!(got.chosen, ranked[2]);
        assert_eq!(got.passed_over, ranked[..2].to_vec());
        // No limit: the nearest, done or not.
        assert_eq!(
            choose(&ranked, &limit(0.0), None, "").unwrap().chosen,
            ranked[0]
        );
    }

    #[test]
    fn a_done_state_after_a_step_counts_only_after_its_predecessor() {
        let after = |demo: &str, s| Executed {
            demo_id: demo.into(),
            segment_index: s,
            complete: true,
            cost: 1e-4,
        };
        // demo-3 segment 3 is "done"; its predecessor is demo-3 segment 2.
        let done = Candidate {
            demo_id: "demo-3".into(),
            ..c(3, 1e-4, true)
        };
        let next = c(2, 2e-4, false);
        let ranked = [done.clone(), next.clone()];
        let got = choose(&ranked, &limit(1.5e-4), Some(&after("demo-3", 1)), "").unwrap();
        assert_eq!(got.chosen, next);
        assert_eq!(got.passed_over, vec![done.clone()]);
        // Another demonstration's segment 1 is not its predecessor; its segment 2 is.
        let got = choose(&ranked, &limit(1.5e-4), Some(&after("demo-9", 1)), "").unwrap();
        assert_eq!(got.chosen, next);
        let got = choose(&ranked, &limit(1.5e-4), Some(&after("demo-9", 2)), "").unwrap();
        assert_eq!(got.chosen, done);
        let got = choose(&ranked, &limit(1.5e-4), Some(&after("demo-3", 2)), "").unwrap();
        assert_eq!(got.chosen, done);
        assert!(got.passed_over.is_empty());
    }

    #[test]
    fn only_distant_done_states_or_nothing_is_an_error_naming_why() {
        let e = choose(&[c(3, 2e-4, true)], &limit(1.5e-4), None, "knot").unwrap_err();
        assert_eq!(e.code(), ExecutorError::NoDemo(String::new()).code());
        let msg = e.to_string();
        assert!(
            msg.contains("2.000e-4") && msg.contains("done_max_cost"),
            "{msg}"
        );
        let e = choose(&[], &limit(1.5e-4), None, "knot")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no segment of task \"knot\""), "{e}");
    }

    #[test]
    fn a_distant_standard_segment_gives_way_to_the_nearest_corrective_one() {
        let fix = |cost| Candidate {
            demo_id: "fix".into(),
            is_recovery: true,
            ..c(0, cost, false)
        };
        let limits = Limits {
            done_max_cost: 1.5e-4,
            recovery_above_cost: 1.2e-4,
            skip_ahead: false,
            done_after_max_cost: 0.0,
            resume_margin: 0.0,
        };
        // Above the limit: the corrective segment, however far down the ranking.
        let ranked = [c(0, 1.3e-4, false), c(2, 1.4e-4, false), fix(5e-4)];
        let got = choose(&ranked, &limits, None, "").unwrap();
        assert_eq!(got.chosen, ranked[2]);
        assert_eq!(got.too_far, Some(ranked[0].clone()));
        // Only a segment 0 gives way.
        let ranked = [c(1, 3e-4, false), fix(5e-4)];
        assert_eq!(
            choose(&ranked, &limits, None, "").unwrap().chosen,
            ranked[0]
        );
        // At or below it, the nearest.
        let ranked = [c(0, 1.2e-4, false), fix(5e-4)];
        let got = choose(&ranked, &limits, None, "").unwrap();
        assert_eq!((got.chosen, got.too_far), (ranked[0].clone(), None));
        // No corrective segment in the library, or the rule off: the nearest.
        let ranked = [c(0, 3e-4, false), c(2, 4e-4, false)];
        assert_eq!(
            choose(&ranked, &limits, None, "").unwrap().chosen,
            ranked[0]
        );
        let ranked = [c(0, 3e-4, false), fix(5e-4)];
        let off = limit(1.5e-4);
        assert_eq!(choose(&ranked, &off, None, "").unwrap().chosen, ranked[0]);
        // A "done" state that counts still ends the task.
        let after2 = Executed {
            demo_id: "demo-3".into(),
            segment_index: 2,
            complete: true,
            cost: 1e-4,
        };
        let ranked = [c(3, 1.4e-4, true), fix(5e-4)];
        let got = choose(&ranked, &limits, Some(&after2), "").unwrap();
        assert!(got.chosen.is_done && got.too_far.is_none());
    }
}
