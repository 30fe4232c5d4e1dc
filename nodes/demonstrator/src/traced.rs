//! A knot demonstration tied in-process with a trace of the robot's state at the control rate,
//! cut into segments where the DDS demonstrator records them (both hands empty, arms parked):
//! the ground truth for replaying demonstrations offline (`examples/replay.rs`, the executor's
//! `offline_replay` example).

use nalgebra::Vector3;

use crate::backend::{RobotBackend, SimBackend, TraceSample, Verdict};
use crate::error::DemonstratorError;
use crate::execute::{Demonstrator, Grasp, Script};

/// A traced demonstration.
#[derive(Debug, Clone)]
pub struct TracedDemo {
    /// The robot's state after every control period.
    pub trace: Vec<TraceSample>,
    /// Segment `s` is `trace[bounds[s]..bounds[s + 1]]`.
    pub bounds: Vec<usize>,
    /// The rope's nodes at every bound (`ropes[s]`: where segment `s` starts; the last: the
    /// end).
    pub ropes: Vec<Vec<Vector3<f64>>>,
    /// The judge's verdict at the end.
    pub verdict: Verdict,
    /// Every close, in order.
    pub grasps: Vec<Grasp>,
}

impl TracedDemo {
    /// The segments (at least one sample long).
    pub fn segments(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The largest distance between `nodes` and the demonstrated rope at bound `b` (m).
    pub fn deviation(&self, b: usize, nodes: &[Vector3<f64>]) -> f64 {
        nodes
            .iter()
            .zip(&self.ropes[b])
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max)
    }

    /// Trace indices of segment `s` sampled at `rate` Hz as a recorder would keep them: the
    /// first sample, every sample at least 1/`rate` s after the last kept one, and the last.
    ///
    /// # Example
    /// See `examples/replay.rs`.
    pub fn sampled(&self, s: usize, rate: f64) -> Vec<usize> {
        let (a, z) = (self.bounds[s], self.bounds[s + 1]);
        if z <= a {
            return Vec::new();
        }
        let mut ks = vec![a];
        for k in a + 1..z {
            if self.trace[k].time - self.trace[ks[ks.len() - 1]].time >= 1.0 / rate - 1e-9 {
                ks.push(k);
            }
        }
        if ks[ks.len() - 1] != z - 1 {
            ks.push(z - 1);
        }
        ks
    }
}

/// Runs `script` on `hands` with a trace, parking the arms and starting a new segment wherever
/// both hands are empty between phases (as the recording demonstrator does).
///
/// # Errors
/// The script or the backend failed.
pub fn tie_traced(
    hands: &mut Demonstrator<SimBackend>,
    script: &mut dyn Script,
) -> Result<TracedDemo, DemonstratorError> {
    hands.backend.trace = Some(Vec::new());
    let mut bounds = vec![0];
    let mut ropes = vec![hands.backend.rope()?.nodes];
    let report = hands.run_with(script, &mut |h, _phase, rope| {
        if rope.held.iter().all(|held| held.is_empty()) {
            h.park()?;
            ropes.push(h.backend.rope()?.nodes);
            bounds.push(h.backend.trace.as_ref().map_or(0, Vec::len));
        }
        Ok(())
    })?;
    let trace = hands.backend.trace.take().unwrap_or_default();
    bounds.push(trace.len());
    ropes.push(hands.backend.rope()?.nodes);
    Ok(TracedDemo {
        trace,
        bounds,
        ropes,
        verdict: hands.backend.judge()?,
        grasps: report.grasps,
    })
}
