//! `success.png`: the success rate against d_pert, one line per knot, each point with its
//! 95 % Wilson interval as an error bar, the paper's figures (of 5 trials) as hollow squares,
//! and the false successes as red marks along the bottom.

use lfd_cli::plot::Canvas;

use super::table::{cells, paper, Cell};
use super::TrialRecord;

const W: u32 = 900;
const H: u32 = 600;
const LEFT: f64 = 90.0;
const RIGHT: f64 = 70.0;
const TOP: f64 = 60.0;
const BOTTOM: f64 = 90.0;
const INK: [u8; 3] = [40, 40, 40];
const GRID: [u8; 3] = [225, 225, 225];
const PAPER: [u8; 3] = [120, 120, 120];
const FALSE: [u8; 3] = [214, 39, 40];
const LINES: [[u8; 3]; 5] = [
    [31, 119, 180],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
    [140, 86, 75],
];

/// The plot of `records` (see the module doc) over d_pert from 0 to `max_cm` (at least the
/// largest d_pert tried), as PNG bytes.
///
/// # Errors
/// The PNG encoder's.
pub fn success_png(records: &[TrialRecord], max_cm: f64) -> Result<Vec<u8>, png::EncodingError> {
    let all = cells(records);
    let max_cm = all
        .iter()
        .map(|c| c.d_pert * 100.0)
        .fold(max_cm, f64::max)
        .max(1.0);
    let mut c = Canvas::new(W, H, [255, 255, 255]);
    let (pw, ph) = (f64::from(W) - LEFT - RIGHT, f64::from(H) - TOP - BOTTOM);
    let x_of = |cm: f64| LEFT + pw * cm / max_cm;
    let y_of = |rate: f64| TOP + ph * (1.0 - rate);
    // Grid and axes.
    for k in 0..=10 {
        let y = y_of(k as f64 / 10.0);
        c.segment([LEFT, y], [LEFT + pw, y], 0.5, GRID);
        if k % 2 == 0 {
            let label = format!("{}", k * 10);
            c.text(
                LEFT - 12.0 - 12.0 * label.len() as f64,
                y - 7.0,
                &label,
                2.0,
                INK,
            );
        }
    }
    let step = if max_cm > 10.0 { 5.0 } else { 1.0 };
    let mut cm = 0.0;
    while cm <= max_cm + 1e-9 {
        let x = x_of(cm);
        c.segment([x, TOP], [x, TOP + ph], 0.5, GRID);
        let label = format!("{cm:.0}");
        c.text(
            x - 6.0 * label.len() as f64,
            TOP + ph + 10.0,
            &label,
            2.0,
            INK,
        );
        cm += step;
    }
    c.segment([LEFT, TOP], [LEFT, TOP + ph], 1.0, INK);
    c.segment([LEFT, TOP + ph], [LEFT + pw, TOP + ph], 1.0, INK);
    c.text(
        LEFT + pw / 2.0 - 100.0,
        TOP + ph + 40.0,
        "d_pert (cm)",
        3.0,
        INK,
    );
    c.text(10.0, 14.0, "tied after tightening (%)", 3.0, INK);

    let knots: Vec<String> = {
        let mut k: Vec<String> = all.iter().map(|c| c.knot.clone()).collect();
        k.dedup();
        k
    };
    for (ki, knot) in knots.iter().enumerate() {
        let colour = LINES[ki % LINES.len()];
        let mine: Vec<&Cell> = all.iter().filter(|c| &c.knot == knot).collect();
        let pts: Vec<[f64; 2]> = mine
            .iter()
            .map(|c| [x_of(c.d_pert * 100.0), y_of(c.rate())])
            .collect();
        c.polyline(&pts, 1.5, colour);
        for (cell, p) in mine.iter().zip(&pts) {
            let (lo, hi) = cell.interval();
            let (ylo, yhi) = (y_of(lo), y_of(hi));
            c.segment([p[0], ylo], [p[0], yhi], 1.2, colour);
            c.segment([p[0] - 7.0, ylo], [p[0] + 7.0, ylo], 1.2, colour);
            c.segment([p[0] - 7.0, yhi], [p[0] + 7.0, yhi], 1.2, colour);
            c.disc(*p, 5.0, colour);
            let label = format!("{}/{}", cell.tied, cell.trials);
            c.text(p[0] + 9.0, p[1] + 6.0, &label, 1.5, colour);
            if let Some((k, n)) = paper(&cell.knot, cell.d_pert) {
                let q = [p[0], y_of(k as f64 / n as f64)];
                for (a, b) in [
                    ([-6.0, -6.0], [6.0, -6.0]),
                    ([6.0, -6.0], [6.0, 6.0]),
                    ([6.0, 6.0], [-6.0, 6.0]),
                    ([-6.0, 6.0], [-6.0, -6.0]),
                ] {
                    c.segment(
                        [q[0] + a[0], q[1] + a[1]],
                        [q[0] + b[0], q[1] + b[1]],
                        1.0,
                        PAPER,
                    );
                }
            }
            if cell.false_successes > 0 {
                let label = format!("{} false", cell.false_successes);
                c.text(p[0] - 20.0, TOP + ph - 18.0, &label, 1.5, FALSE);
            }
        }
        // Legend.
        let ly = 40.0;
        let lx = LEFT + pw - 330.0 + 170.0 * ki as f64;
        c.segment([lx, ly], [lx + 30.0, ly], 2.0, colour);
        c.disc([lx + 15.0, ly], 5.0, colour);
        c.text(lx + 38.0, ly - 7.0, knot, 2.0, INK);
    }
    let lx = LEFT + pw - 130.0;
    let ly = 18.0;
    for (a, b) in [
        ([-6.0, -6.0], [6.0, -6.0]),
        ([6.0, -6.0], [6.0, 6.0]),
        ([6.0, 6.0], [-6.0, 6.0]),
        ([-6.0, 6.0], [-6.0, -6.0]),
    ] {
        c.segment([lx + a[0], ly + a[1]], [lx + b[0], ly + b[1]], 1.0, PAPER);
    }
    c.text(lx + 14.0, ly - 7.0, "paper", 2.0, INK);
    c.encode_png()
}
