//! The knot judge: is an open rope centerline an unknot, a trefoil, a figure-eight or another
//! knot?
//!
//! The open curve is closed "far above the table" (a closing arc at height +∞ along `up`, which
//! projects to the straight segment between the two ends and passes over everything), the
//! closed curve is projected onto the plane normal to `up`, the crossings and which strand is
//! over are found, and the **knot determinant** is computed: |det| of a (c−1)×(c−1) minor of the
//! Fox colouring matrix of the diagram (one row per crossing: 2·over-arc − in-arc − out-arc).
//! It is an invariant — 1 for the unknot, 3 for the trefoil, 5 for the figure-eight — so it
//! needs no diagram simplification and does not care how many spurious crossings noise adds.
//! (Some knots of 8 or more crossings also have determinant 1, 3 or 5; they cannot be tied by an
//! overhand-knot task and are not distinguished here.)

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// The knot type, as far as the determinant tells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum KnotKind {
    /// Determinant 1: no knot.
    Unknot,
    /// Determinant 3: an overhand knot (trefoil, 3₁).
    Trefoil,
    /// Determinant 5: a figure-eight knot (4₁).
    FigureEight,
    /// Any other determinant.
    Other,
}

impl KnotKind {
    /// The lower-case name ("unknot", "trefoil", "figure_eight", "other").
    pub fn name(self) -> &'static str {
        match self {
            KnotKind::Unknot => "unknot",
            KnotKind::Trefoil => "trefoil",
            KnotKind::FigureEight => "figure_eight",
            KnotKind::Other => "other",
        }
    }
}

/// What the judge found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct KnotReport {
    /// The knot type.
    pub kind: KnotKind,
    /// Crossings in the projected diagram (including those with the closing arc).
    pub crossings: usize,
    /// The knot determinant |det| (1 when there are no crossings).
    pub determinant: u64,
}

/// One crossing of the projected diagram: curve parameters (segment index + fraction) of the
/// over and the under passage.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Crossing {
    over: f64,
    under: f64,
}

/// Judges an open centerline.
///
/// # Arguments
/// * `points` — the rope centerline, in order, at least 2 points.
/// * `up` — the direction "above the table" (need not be unit length), e.g. `[0, 0, 1]`.
///
/// # Returns
/// The [`KnotReport`].
///
/// # Errors
/// [`SimError::TooFewPoints`] for fewer than 2 points, [`SimError::NonFinite`] for a NaN or
/// infinite coordinate or a zero / non-finite `up`.
///
/// # Example
/// ```
/// use lfd_sim::judge::{judge_knot, KnotKind};
/// let line: Vec<[f64; 3]> = (0..20).map(|i| [i as f64 * 0.05, 0.0, 0.0]).collect();
/// let r = judge_knot(&line, [0.0, 0.0, 1.0]).unwrap();
/// assert_eq!(r.kind, KnotKind::Unknot);
/// assert_eq!(r.crossings, 0);
/// ```
pub fn judge_knot(points: &[[f64; 3]], up: [f64; 3]) -> Result<KnotReport, SimError> {
    if points.len() < 2 {
        return Err(SimError::TooFewPoints {
            what: "centerline",
            got: points.len(),
            need: 2,
        });
    }
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
    {
        return Err(SimError::NonFinite {
            what: "centerline point",
            index: i,
            value: *p,
        });
    }
    let up_v = Vector3::from(up);
    let norm = up_v.norm();
    if !norm.is_finite() || norm < 1e-12 {
        return Err(SimError::NonFinite {
            what: "up direction",
            index: 0,
            value: up,
        });
    }
    let n_v = up_v / norm;
    // An orthonormal basis (e1, e2) of the projection plane.
    let helper = if n_v.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = n_v.cross(&helper).normalize();
    let e2 = n_v.cross(&e1);
    let uvh: Vec<[f64; 3]> = points
        .iter()
        .map(|p| {
            let v = Vector3::from(*p);
            [v.dot(&e1), v.dot(&e2), v.dot(&n_v)]
        })
        .collect();
    let (closed, n_open) = close_at_infinity(&uvh);
    let crossings = find_crossings(&closed, n_open);
    let determinant = knot_determinant(&crossings);
    let kind = match determinant {
        1 => KnotKind::Unknot,
        3 => KnotKind::Trefoil,
        5 => KnotKind::FigureEight,
        _ => KnotKind::Other,
    };
    Ok(KnotReport {
        kind,
        crossings: crossings.len(),
        determinant,
    })
}

/// Closes the open curve (u, v, height) by an arc at height +∞: from the last point radially
/// out (away from the centroid) to a circle enclosing the whole projection, along that circle,
/// and radially back in to the first point. Any such arc above everything gives the same
/// closed curve up to isotopy; this one crosses the rope's projection as rarely as possible.
///
/// Returns the closed polygon (the closing vertices have height +∞) and the number of rope
/// points, so segments `k ≥ n_open − 1` belong to the closure.
fn close_at_infinity(p: &[[f64; 3]]) -> (Vec<[f64; 3]>, usize) {
    let n = p.len();
    let (mut cu, mut cv) = (0.0, 0.0);
    for q in p {
        cu += q[0];
        cv += q[1];
    }
    cu /= n as f64;
    cv /= n as f64;
    let rmax = p
        .iter()
        .map(|q| ((q[0] - cu).powi(2) + (q[1] - cv).powi(2)).sqrt())
        .fold(0.0f64, f64::max);
    let radius = 2.0 * rmax + 1.0;
    let angle_of = |q: [f64; 3]| {
        let (du, dv) = (q[0] - cu, q[1] - cv);
        if du.hypot(dv) < 1e-12 * (1.0 + rmax) {
            0.0
        } else {
            dv.atan2(du)
        }
    };
    let (a_end, a_start) = (angle_of(p[n - 1]), angle_of(p[0]));
    let mut delta = a_start - a_end;
    while delta > std::f64::consts::PI {
        delta -= 2.0 * std::f64::consts::PI;
    }
    while delta < -std::f64::consts::PI {
        delta += 2.0 * std::f64::consts::PI;
    }
    let mut out = p.to_vec();
    let steps = 32;
    for i in 0..=steps {
        let a = a_end + delta * i as f64 / steps as f64;
        out.push([cu + radius * a.cos(), cv + radius * a.sin(), f64::INFINITY]);
    }
    (out, n)
}

/// The crossings met walking along the rope from its first point (closing arc excluded):
/// (curve parameter = segment index + fraction, crossing number, whether this passage is the
/// over-strand) — the Gauss code of the diagram, for diagnostics and pictures.
///
/// # Errors
/// As [`judge_knot`].
pub fn gauss_code(points: &[[f64; 3]], up: [f64; 3]) -> Result<Vec<(f64, usize, bool)>, SimError> {
    judge_knot(points, up)?;
    let n_v = Vector3::from(up).normalize();
    let helper = if n_v.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = n_v.cross(&helper).normalize();
    let e2 = n_v.cross(&e1);
    let uvh: Vec<[f64; 3]> = points
        .iter()
        .map(|p| {
            let v = Vector3::from(*p);
            [v.dot(&e1), v.dot(&e2), v.dot(&n_v)]
        })
        .collect();
    let (closed, n_open) = close_at_infinity(&uvh);
    let limit = (n_open - 1) as f64;
    let mut code = Vec::new();
    for (k, c) in find_crossings(&closed, n_open).iter().enumerate() {
        if c.over < limit {
            code.push((c.over, k, true));
        }
        if c.under < limit {
            code.push((c.under, k, false));
        }
    }
    code.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(code)
}

/// Crossings of the closed polygon `p[0] … p[len−1] → p[0]`; segments from index
/// `n_open − 1` on (the closing arc) are at height +∞. Coordinates are (u, v, height).
fn find_crossings(p: &[[f64; 3]], n_open: usize) -> Vec<Crossing> {
    let n = p.len();
    let is_closure = |k: usize| k + 1 >= n_open;
    let seg = |k: usize| (p[k], p[(k + 1) % n]);
    // Bounding boxes for a cheap rejection.
    let bbox: Vec<[f64; 4]> = (0..n)
        .map(|k| {
            let (a, b) = seg(k);
            [
                a[0].min(b[0]),
                a[0].max(b[0]),
                a[1].min(b[1]),
                a[1].max(b[1]),
            ]
        })
        .collect();
    let mut out = Vec::new();
    for k in 0..n {
        for m in (k + 2)..n {
            if (k == 0 && m == n - 1) || (is_closure(k) && is_closure(m)) {
                continue; // adjacent through the closure, or both on the closing arc
            }
            let (bk, bm) = (bbox[k], bbox[m]);
            if bk[1] < bm[0] || bm[1] < bk[0] || bk[3] < bm[2] || bm[3] < bk[2] {
                continue;
            }
            let (a, b) = seg(k);
            let (c, d) = seg(m);
            let r = [b[0] - a[0], b[1] - a[1]];
            let s = [d[0] - c[0], d[1] - c[1]];
            let denom = r[0] * s[1] - r[1] * s[0];
            if denom.abs() < 1e-300 {
                continue; // parallel: not a transversal crossing
            }
            let q = [c[0] - a[0], c[1] - a[1]];
            let t = (q[0] * s[1] - q[1] * s[0]) / denom;
            let u = (q[0] * r[1] - q[1] * r[0]) / denom;
            if !(0.0..1.0).contains(&t) || !(0.0..1.0).contains(&u) {
                continue;
            }
            let height = |k: usize, a: [f64; 3], b: [f64; 3], t: f64| {
                if is_closure(k) {
                    f64::INFINITY
                } else {
                    a[2] + t * (b[2] - a[2])
                }
            };
            let hk = height(k, a, b, t);
            let hm = height(m, c, d, u);
            let (pk, pm) = (k as f64 + t, m as f64 + u);
            out.push(if hk > hm {
                Crossing {
                    over: pk,
                    under: pm,
                }
            } else {
                Crossing {
                    over: pm,
                    under: pk,
                }
            });
        }
    }
    out
}

/// |det| of the colouring matrix minor of the diagram given by its crossings.
fn knot_determinant(crossings: &[Crossing]) -> u64 {
    let c = crossings.len();
    if c == 0 {
        return 1;
    }
    let mut unders: Vec<f64> = crossings.iter().map(|x| x.under).collect();
    unders.sort_by(f64::total_cmp);
    // Arc j runs from unders[j] to unders[j+1] (cyclically).
    let arc_of = |p: f64| -> usize {
        let j = unders.partition_point(|&u| u < p);
        if j == 0 {
            c - 1
        } else {
            j - 1
        }
    };
    let mut m = vec![vec![0i64; c]; c];
    for (row, x) in crossings.iter().enumerate() {
        let out_arc = unders.partition_point(|&u| u < x.under).min(c - 1);
        let in_arc = if out_arc == 0 { c - 1 } else { out_arc - 1 };
        let over_arc = arc_of(x.over);
        m[row][over_arc] += 2;
        m[row][in_arc] -= 1;
        m[row][out_arc] -= 1;
    }
    if c == 1 {
        return 1;
    }
    det_abs_minor(&m, c - 1)
}

const P: u64 = (1u64 << 61) - 1;

fn mul_mod(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128) % P as u128) as u64
}

fn pow_mod(mut a: u64, mut e: u64) -> u64 {
    let mut r = 1u64;
    while e > 0 {
        if e & 1 == 1 {
            r = mul_mod(r, a);
        }
        a = mul_mod(a, a);
        e >>= 1;
    }
    r
}

/// |det| of the leading `k`×`k` block of `m`, computed exactly modulo the Mersenne prime
/// 2⁶¹−1 and read back as the signed residue nearest 0 (exact for |det| < 2⁶⁰).
fn det_abs_minor(m: &[Vec<i64>], k: usize) -> u64 {
    let mut a: Vec<Vec<u64>> = (0..k)
        .map(|r| {
            (0..k)
                .map(|c| m[r][c].rem_euclid(P as i64) as u64)
                .collect()
        })
        .collect();
    let mut det = 1u64;
    for col in 0..k {
        let Some(piv) = (col..k).find(|&r| a[r][col] != 0) else {
            return 0;
        };
        if piv != col {
            a.swap(piv, col);
            det = (P - det) % P;
        }
        det = mul_mod(det, a[col][col]);
        let inv = pow_mod(a[col][col], P - 2);
        for r in (col + 1)..k {
            if a[r][col] == 0 {
                continue;
            }
            let f = mul_mod(a[r][col], inv);
            let (top, bottom) = a.split_at_mut(r);
            let pivot_row = &top[col];
            for (x, &y) in bottom[0].iter_mut().zip(pivot_row.iter()).skip(col) {
                *x = (*x + P - mul_mod(f, y)) % P;
            }
        }
    }
    if det > P / 2 {
        P - det
    } else {
        det
    }
}
