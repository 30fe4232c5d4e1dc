//! The contacts of a step or a segment: candidate pairs, closest points and the gradient of
//! their signed distance.

#[allow(unused_imports)]
use super::*;

impl Ctx<'_> {
    /// Every link–obstacle pair closer than `max_dist` and every self-collision pair closer
    /// than `self_max_dist` at the link poses `poses`.
    pub(super) fn raw_contacts(
        &self,
        poses: &lfd_robot::LinkPoses,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<RawContact>, TrajoptError> {
        let mut out = Vec::new();
        let shapes = self.model.collision_shapes();
        for &si in &self.shapes {
            let s = &shapes[si];
            let Some(pose) = poses.get(s.link) else {
                continue;
            };
            let (cs, rs) = s.bounding_sphere(pose);
            for (oi, o) in self.problem.obstacles.iter().enumerate() {
                let (co, ro) = o.bounding_sphere();
                if (cs - co).norm() - rs - ro > max_dist {
                    continue;
                }
                if let Some(c) = collision::signed_distance(s, pose, o, max_dist)? {
                    out.push(RawContact {
                        is_self: false,
                        shape: si,
                        other: oi,
                        c,
                    });
                }
            }
        }
        for &(ia, ib) in &self.self_pairs {
            let (a, b) = (&shapes[ia], &shapes[ib]);
            let (Some(pa), Some(pb)) = (poses.get(a.link), poses.get(b.link)) else {
                continue;
            };
            let (ca, ra) = a.bounding_sphere(pa);
            let (cb, rb) = b.bounding_sphere(pb);
            if (ca - cb).norm() - ra - rb > self_max_dist {
                continue;
            }
            if let Some(c) = collision::shape_distance(a, pa, b, pb, self_max_dist)? {
                out.push(RawContact {
                    is_self: true,
                    shape: ia,
                    other: ib,
                    c,
                });
            }
        }
        Ok(out)
    }

    /// The contacts of the given pairs only (`(is_self, shape, other)` as in
    /// [`RawContact`]) closer than their cutoff.
    pub(super) fn pair_contacts(
        &self,
        poses: &lfd_robot::LinkPoses,
        pairs: &[PairKey],
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<RawContact>, TrajoptError> {
        let shapes = self.model.collision_shapes();
        let mut out = Vec::new();
        for &(is_self, si, oi) in pairs {
            let a = &shapes[si];
            let Some(pa) = poses.get(a.link) else {
                continue;
            };
            let c = if is_self {
                let b = &shapes[oi];
                let Some(pb) = poses.get(b.link) else {
                    continue;
                };
                collision::shape_distance(a, pa, b, pb, self_max_dist)?
            } else {
                let Some(o) = self.problem.obstacles.get(oi) else {
                    continue;
                };
                collision::signed_distance(a, pa, o, max_dist)?
            };
            if let Some(c) = c {
                out.push(RawContact {
                    is_self,
                    shape: si,
                    other: oi,
                    c,
                });
            }
        }
        Ok(out)
    }

    /// The gradient of a contact's signed distance over the optimized variables:
    /// `−nᵀ J_p` against an obstacle, `nᵀ(J_p,b − J_p,a)` between two links (`n` from a
    /// toward b).
    pub(super) fn gradient(
        &self,
        poses: &lfd_robot::LinkPoses,
        rc: &RawContact,
    ) -> Result<Vec<f64>, TrajoptError> {
        let shapes = self.model.collision_shapes();
        let c = &rc.c;
        let ja = self
            .model
            .point_jacobian(poses, shapes[rc.shape].link, &c.point_on_link)?;
        if !rc.is_self {
            return Ok(self
                .vars
                .iter()
                .map(|&v| -c.normal.dot(&ja.column(v)))
                .collect());
        }
        let jb = self
            .model
            .point_jacobian(poses, shapes[rc.other].link, &c.point_on_obstacle)?;
        Ok(self
            .vars
            .iter()
            .map(|&v| c.normal.dot(&(jb.column(v) - ja.column(v))))
            .collect())
    }

    /// The contacts on the straight joint-space segment from step `t` (values `xa`) to step
    /// `t + 1` (`xb`), at `substeps` evenly spaced interior points: per pair the sub-step
    /// where it comes closest (linearized there when asked).
    ///
    /// With `pairs`, only those pairs are checked (during the SCO: the candidates of
    /// [`Ctx::candidate_pairs`]); without, every pair (the final report).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn eval_segment(
        &self,
        t: usize,
        xa: &[f64],
        xb: &[f64],
        pairs: Option<&[PairKey]>,
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<SegDist>, TrajoptError> {
        let n = if pairs.is_some_and(<[PairKey]>::is_empty) {
            0
        } else {
            self.substeps_of(xa, xb)
        };
        let (ba, bb) = (&self.problem.base[t], &self.problem.base[t + 1]);
        // (sub-step, contact) with the smallest distance per pair.
        let mut best: Vec<(usize, RawContact)> = Vec::new();
        let mut all_poses = Vec::with_capacity(n);
        for i in 0..n {
            let s = (i + 1) as f64 / (n + 1) as f64;
            let mut q: Vec<f64> = ba
                .iter()
                .zip(bb)
                .map(|(a, b)| (1.0 - s) * a + s * b)
                .collect();
            for (j, &v) in self.vars.iter().enumerate() {
                q[v] = (1.0 - s) * xa[j] + s * xb[j];
            }
            let poses = self.model.forward_kinematics(&q)?;
            let found = match pairs {
                Some(p) => self.pair_contacts(&poses, p, max_dist, self_max_dist)?,
                None => self.raw_contacts(&poses, max_dist, self_max_dist)?,
            };
            for rc in found {
                let same = |b: &(usize, RawContact)| {
                    b.1.is_self == rc.is_self && b.1.shape == rc.shape && b.1.other == rc.other
                };
                match best.iter_mut().find(|b| same(b)) {
                    Some(b) if b.1.c.distance <= rc.c.distance => {}
                    Some(b) => *b = (i, rc),
                    None => best.push((i, rc)),
                }
            }
            all_poses.push(poses);
        }
        best.into_iter()
            .map(|(i, rc)| {
                let grad = if linearize {
                    self.gradient(&all_poses[i], &rc)?
                } else {
                    Vec::new()
                };
                Ok(SegDist {
                    d: DistLin {
                        sd: rc.c.distance,
                        is_self: rc.is_self,
                        shape: rc.shape,
                        other: rc.other,
                        grad,
                    },
                    frac: (i + 1) as f64 / (n + 1) as f64,
                })
            })
            .collect()
    }

    /// The pairs to check on the segment `t → t + 1`: those within range at either end,
    /// and those whose bounding spheres may come within `d_safe` at a sub-step. The latter
    /// test is conservative: along the straight joint-space path a point of a link deviates
    /// from the straight line between its end positions by at most
    /// `s(1 − s)/2 · max‖p''‖ ≤ 1.5 s(1 − s) L² R` (`L = Σ_j |Δθ_j|`, `R` the shape's reach:
    /// `‖p''‖ ≤ 3 L² R` for a serial chain of revolute joints). `None` (check every pair)
    /// when joints other than the variables change along the segment.
    pub(super) fn candidate_pairs(
        &self,
        t: usize,
        a: &StepEval,
        b: &StepEval,
        xa: &[f64],
        xb: &[f64],
    ) -> Option<Vec<PairKey>> {
        let (ba, bb) = (&self.problem.base[t], &self.problem.base[t + 1]);
        if (0..ba.len()).any(|i| !self.is_var[i] && ba[i] != bb[i]) {
            return None;
        }
        let mut keys = end_pairs(a, b);
        let l: f64 = xa.iter().zip(xb).map(|(p, q)| (q - p).abs()).sum();
        let d_safe = self.options.collision_margin;
        let n = self.substeps_of(xa, xb);
        let ends = |si: usize| Some((a.spheres.get(si).copied()??, b.spheres.get(si).copied()??));
        // Centre on the chord, radius grown by the deviation bound, at sub-step s.
        let swept = |si: usize, s: f64| {
            let ((ca, r), (cb, _)) = ends(si)?;
            let c = ca + (cb - ca) * s;
            let e = 1.5 * s * (1.0 - s) * l * l * self.reach[si];
            Some((c, r + e))
        };
        let mut extra = Vec::new();
        for &si in &self.shapes {
            for (oi, o) in self.problem.obstacles.iter().enumerate() {
                let near = (1..=n).any(|i| {
                    let s = i as f64 / (n + 1) as f64;
                    swept(si, s).is_none_or(|(c, r)| point_obstacle_distance(&c, o) - r <= d_safe)
                });
                if near {
                    extra.push((false, si, oi));
                }
            }
        }
        // Two moving spheres: the smallest distance between their chord points over the
        // whole segment, less the largest deviation (at s = 1/2).
        for &(ia, ib) in &self.self_pairs {
            let near = match (ends(ia), ends(ib)) {
                (Some(((a0, ra), (a1, _))), Some(((b0, rb), (b1, _)))) => {
                    let d0 = b0 - a0;
                    let dd = (b1 - a1) - d0;
                    let den = dd.norm_squared();
                    let s = if den > 0.0 {
                        (-d0.dot(&dd) / den).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let e = 0.375 * l * l * (self.reach[ia] + self.reach[ib]);
                    (d0 + dd * s).norm() - ra - rb - e <= d_safe
                }
                _ => true,
            };
            if near {
                extra.push((true, ia, ib));
            }
        }
        if !extra.is_empty() {
            keys.extend(extra);
            keys.sort_unstable();
            keys.dedup();
        }
        Some(keys)
    }

    /// The interior points of the segment `xa → xb`: `collision_substeps`, more where the
    /// largest joint change exceeds `(n + 1) · collision_substep_size` (at most 100).
    pub(super) fn substeps_of(&self, xa: &[f64], xb: &[f64]) -> usize {
        if self.substeps == 0 {
            return 0;
        }
        let h = self.options.collision_substep_size;
        let dmax = xa
            .iter()
            .zip(xb)
            .map(|(p, q)| (q - p).abs())
            .fold(0.0, f64::max);
        let by_size = if h > 0.0 {
            ((dmax / h).ceil() as usize).saturating_sub(1)
        } else {
            0
        };
        self.substeps.max(by_size.min(100))
    }
}
