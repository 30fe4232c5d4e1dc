//! A trial's steps as one picture (`knot_eval --step-pictures`): one top-view panel per step,
//! then the rope as the goal left it.
//!
//! In each step's panel:
//! - the scene cloud the step saw (dark grey), over the simulator's rope (faint red: for the
//!   reader only, the policy never sees it);
//! - the chosen segment's look (light blue), with its demonstrated tool paths (blue lines);
//! - the transferred tool paths (green for the first tool frame, orange for the second);
//! - crosses where each gripper closes: light blue as demonstrated, green/orange as transferred;
//! - a caption: step, segment (`corrective` for one recorded as `is_recovery`), and the phase
//!   it ended in (`missed` in red).
//!
//! A grasp whose transferred cross lies off the grey rope is a registration miss; one on the
//! rope that still missed is the gripper's or the planner's.

use lfd_cli::plot::Canvas;

use crate::in_process::ShownStep;
use crate::StepReport;

const PANEL: u32 = 400;
const COLUMNS: usize = 3;
const CAPTION: f64 = 34.0;
const SCENE: [u8; 3] = [70, 70, 70];
const LOOK: [u8; 3] = [150, 190, 235];
const DEMO_PATH: [u8; 3] = [60, 110, 200];
const TOOLS: [[u8; 3]; 2] = [[30, 150, 40], [235, 120, 10]];
const INK: [u8; 3] = [30, 30, 30];
const MISSED: [u8; 3] = [214, 39, 40];
const ROPE: [u8; 3] = [200, 60, 40];
const ROPE_FAINT: [u8; 3] = [245, 200, 190];

/// The top-view window (centre x, centre y, half extent): the middle 96 % of the clouds' and
/// the final rope's points, each way, with a margin (a few stray points and tool paths reaching
/// beyond are cut at the panel's edge).
fn window(shown: &[ShownStep], rope: &[[f64; 3]]) -> (f64, f64, f64) {
    let points: Vec<&[f64; 3]> = shown
        .iter()
        .flat_map(|s| s.scene_n.iter().chain(&s.look_m))
        .chain(rope)
        .collect();
    if points.is_empty() {
        return (0.6, 0.0, 0.4);
    }
    let range = |k: usize| {
        let mut v: Vec<f64> = points.iter().map(|p| p[k]).collect();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        (at(0.02), at(0.98))
    };
    let ((x0, x1), (y0, y1)) = (range(0), range(1));
    let half = ((x1 - x0).max(y1 - y0) / 2.0 + 0.04).max(0.1);
    ((x0 + x1) / 2.0, (y0 + y1) / 2.0, half)
}

/// The picture of a trial (see the module doc): `shown` the steps that moved (in order),
/// `steps` every step's report (a "done" step moves nothing and has no panel of its own),
/// `rope` the rope's nodes at the end and `verdict` the judge's word on it, as PNG bytes.
///
/// # Errors
/// The PNG encoder's.
pub fn steps_png(
    shown: &[ShownStep],
    steps: &[StepReport],
    rope: &[[f64; 3]],
    verdict: &str,
) -> Result<Vec<u8>, png::EncodingError> {
    let panels = shown.len() + 1;
    let (columns, rows) = (panels.min(COLUMNS), panels.div_ceil(COLUMNS));
    let size = f64::from(PANEL);
    let mut c = Canvas::new(PANEL * columns as u32, PANEL * rows as u32, [255, 255, 255]);
    let origin = |panel: usize| -> [f64; 2] {
        [
            (panel % COLUMNS) as f64 * size,
            (panel / COLUMNS) as f64 * size,
        ]
    };
    let (cx, cy, half) = window(shown, rope);
    let scale = (size - CAPTION - 8.0) / (2.0 * half);
    // Top view, the robot below: +x (away from the robot) up, +y (its left) to the left.
    let at = |panel: usize, p: &[f64; 3]| -> [f64; 2] {
        let [x0, y0] = origin(panel);
        [
            x0 + size / 2.0 - (p[1] - cy) * scale,
            y0 + CAPTION + (size - CAPTION) / 2.0 - (p[0] - cx) * scale,
        ]
    };
    let inside = |panel: usize, q: &[f64; 2]| {
        let [x0, y0] = origin(panel);
        (x0..x0 + size).contains(&q[0]) && (y0 + CAPTION..y0 + size).contains(&q[1])
    };
    // A path as the runs of its points inside the panel.
    let runs = |panel: usize, path: &[[f64; 3]]| -> Vec<Vec<[f64; 2]>> {
        let mut out: Vec<Vec<[f64; 2]>> = vec![Vec::new()];
        for p in path {
            let q = at(panel, p);
            if inside(panel, &q) {
                if let Some(r) = out.last_mut() {
                    r.push(q);
                }
            } else if out.last().is_some_and(|r| !r.is_empty()) {
                out.push(Vec::new());
            }
        }
        out
    };
    let frame = |c: &mut Canvas, panel: usize| {
        let [x0, y0] = origin(panel);
        let grey = [200, 200, 200];
        c.segment([x0 + size, y0], [x0 + size, y0 + size], 0.5, grey);
        c.segment([x0, y0 + size], [x0 + size, y0 + size], 0.5, grey);
    };
    let moving: Vec<&StepReport> = steps.iter().filter(|s| s.phase != "done").collect();
    for (k, s) in shown.iter().enumerate() {
        frame(&mut c, k);
        for p in &s.look_m {
            let q = at(k, p);
            if inside(k, &q) {
                c.disc(q, 2.2, LOOK);
            }
        }
        for line in runs(k, &s.rope_n) {
            c.polyline(&line, 3.0, ROPE_FAINT);
        }
        for p in &s.scene_n {
            let q = at(k, p);
            if inside(k, &q) {
                c.disc(q, 1.4, SCENE);
            }
        }
        for (f, path) in s.demo_ft.iter().enumerate() {
            for line in runs(k, path) {
                c.polyline(&line, 0.6, DEMO_PATH);
            }
            for &t in s.closes_f.get(f).into_iter().flatten() {
                if let Some(p) = path.get(t) {
                    c.cross(at(k, p), 6.0, 1.2, DEMO_PATH);
                }
            }
        }
        for (f, path) in s.transferred_ft.iter().enumerate() {
            let colour = TOOLS[f % TOOLS.len()];
            for line in runs(k, path) {
                c.polyline(&line, 0.9, colour);
            }
            for &t in s.closes_f.get(f).into_iter().flatten() {
                if let Some(p) = path.get(t) {
                    c.cross(at(k, p), 7.0, 1.6, colour);
                }
            }
        }
        let report = moving.get(k);
        let caption = match report {
            Some(r) => format!("{}: {}", r.step, s.segment),
            None => s.segment.clone(),
        };
        let [x, y] = origin(k);
        let x = x + 6.0;
        c.text(x, y + 6.0, &caption, 2.0, INK);
        if let Some(r) = report {
            let missed = r.phase == "missed";
            c.text(
                x,
                y + 20.0,
                &format!("cost {:.1e} {}", r.cost, r.phase),
                1.5,
                if missed { MISSED } else { INK },
            );
        }
    }
    let k = shown.len();
    frame(&mut c, k);
    for line in runs(k, rope) {
        c.polyline(&line, 2.5, ROPE);
    }
    let [x, y] = origin(k);
    c.text(x + 6.0, y + 6.0, "end", 2.0, INK);
    c.text(x + 6.0, y + 20.0, verdict, 1.5, INK);
    c.encode_png()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_panel_per_moving_step_and_one_for_the_end() {
        let step = ShownStep {
            segment: "d/0".into(),
            scene_n: vec![[0.6, 0.0, 0.7], [0.7, 0.1, 0.7]],
            look_m: vec![[0.6, 0.05, 0.7]],
            rope_n: vec![[0.6, 0.0, 0.7], [0.7, 0.1, 0.7]],
            demo_ft: vec![vec![[0.6, 0.0, 0.8], [0.65, 0.0, 0.72]]],
            transferred_ft: vec![vec![[0.6, 0.0, 0.8], [0.66, 0.01, 0.72]]],
            closes_f: vec![vec![1]],
        };
        let report = StepReport {
            step: 0,
            demo_id: "d".into(),
            segment_index: 0,
            cost: 1e-4,
            mini_segments: 2,
            phase: "missed".into(),
            times: [0.0; 5],
        };
        let size = |moved: usize| {
            let png = steps_png(
                &vec![step.clone(); moved],
                &vec![report.clone(); moved],
                &[[0.6, 0.0, 0.7], [0.7, 0.0, 0.7]],
                "unknot",
            )
            .unwrap();
            let reader = png::Decoder::new(std::io::Cursor::new(png))
                .read_info()
                .unwrap();
            (reader.info().width, reader.info().height)
        };
        assert_eq!(size(2), (3 * PANEL, PANEL));
        // A fourth panel starts a second row.
        assert_eq!(size(3), (3 * PANEL, 2 * PANEL));
    }
}
