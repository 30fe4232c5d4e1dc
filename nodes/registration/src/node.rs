//! The `registration` node's logic, without DDS: request → registration → response, and the
//! RViz/Foxglove picture of the last registration. `main.rs` wires it to ROS 2.
//!
//! Every failure becomes `success: false` with a message naming what was wrong; nothing here
//! panics on request contents.

use std::time::Instant;

use lfd_msgs::geometry_msgs::{Point, Pose, PoseArray, Vector3};
use lfd_msgs::lfd::{
    RegisterCloudsRequest, RegisterCloudsResponse, RegistrationCost as CostMsg, RegistrationParams,
    TpsTransform, TransferTrajectoryRequest, TransferTrajectoryResponse,
};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::{ColorRGBA, Header};
use lfd_msgs::visualization_msgs::{Marker, MarkerArray};
use nalgebra::Isometry3;

use crate::correspondence::CorrKernel;
use crate::rpm::{check_point_limit, register, Registration, RegistrationCost, RpmParams};
use crate::scaling::{Scaling, ScalingMode};
use crate::tps::Tps;
use crate::transfer::transfer_poses;

/// The setting "rope_transfer": "transfer", with the forward map fit along the rope when both
/// clouds lie as one open curve ([`crate::rope::register_rope_aware`]).
pub const ROPE_TRANSFER: &str = "rope_transfer";

/// The largest request the node serves; larger ones are refused at once, before any heavy
/// work (the node's `max_points` and `max_poses` parameters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Points per cloud, counted after the request's voxel grid (`params.voxel`).
    pub max_points: usize,
    /// Poses in one `TransferTrajectory` request, all trajectories together.
    pub max_poses: usize,
}

impl Default for Limits {
    /// 2,000 points (the transfer setting then takes about 10 s and 0.3 GB on a 2-core machine,
    /// `docs/results.md`)
    /// and 10,000 poses.
    fn default() -> Self {
        Self {
            max_points: 2000,
            max_poses: 10_000,
        }
    }
}

/// Turns the message's parameters into [`RpmParams`], validated.
///
/// With `setting` "transfer" or "cost", fields left at 0 / "" / all-zero take the preset's
/// value; with `setting` "" every field is used as given ("" scaling = none, "" kernel =
/// gaussian).
///
/// # Errors
/// An unknown setting, scaling or kernel name, or a value [`RpmParams::validate`] rejects.
pub fn params_from_msg(m: &RegistrationParams) -> Result<RpmParams, String> {
    let preset = match m.setting.as_str() {
        "transfer" | ROPE_TRANSFER => Some(RpmParams::transfer()),
        "cost" => Some(RpmParams::cost()),
        "" => None,
        other => {
            return Err(format!(
                "params.setting {other:?} is not one of \"transfer\", \"rope_transfer\", \"cost\", \"\""
            ))
        }
    };
    let base = preset.unwrap_or(RpmParams {
        n_iter: m.n_iter as usize,
        reg_init: m.reg_init,
        reg_final: m.reg_final,
        rad_init: m.rad_init,
        rad_final: m.rad_final,
        rot_reg: m.rot_reg,
        outlier_prior: m.outlier_prior,
        outlier_frac: m.outlier_frac,
        sinkhorn_iters: m.sinkhorn_iters as usize,
        exact_final_fit: m.exact_final_fit,
        voxel: m.voxel,
        ..RpmParams::rapprentice()
    });
    let pick_f = |v: f64, d: f64| if preset.is_some() && v == 0.0 { d } else { v };
    let pick_u = |v: u32, d: usize| {
        if preset.is_some() && v == 0 {
            d
        } else {
            v as usize
        }
    };
    let scaling = match (m.scaling.as_str(), preset.is_some()) {
        ("", true) => base.scaling,
        ("none" | "", _) => ScalingMode::None,
        ("unit_box", _) => ScalingMode::UnitBox,
        (other, _) => {
            return Err(format!(
                "params.scaling {other:?} is not \"none\" or \"unit_box\""
            ))
        }
    };
    let kernel = match (m.kernel.as_str(), preset.is_some()) {
        ("", true) => base.kernel,
        ("gaussian" | "", _) => CorrKernel::Gaussian,
        ("laplacian", _) => CorrKernel::Laplacian,
        (other, _) => {
            return Err(format!(
                "params.kernel {other:?} is not \"gaussian\" or \"laplacian\""
            ))
        }
    };
    let p = RpmParams {
        n_iter: pick_u(m.n_iter, base.n_iter),
        reg_init: pick_f(m.reg_init, base.reg_init),
        reg_final: pick_f(m.reg_final, base.reg_final),
        rad_init: pick_f(m.rad_init, base.rad_init),
        rad_final: pick_f(m.rad_final, base.rad_final),
        rot_reg: if preset.is_some() && m.rot_reg == [0.0; 3] {
            base.rot_reg
        } else {
            m.rot_reg
        },
        outlier_prior: pick_f(m.outlier_prior, base.outlier_prior),
        outlier_frac: pick_f(m.outlier_frac, base.outlier_frac),
        sinkhorn_iters: pick_u(m.sinkhorn_iters, base.sinkhorn_iters),
        scaling,
        kernel,
        exact_final_fit: if preset.is_some() {
            base.exact_final_fit || m.exact_final_fit
        } else {
            m.exact_final_fit
        },
        voxel: pick_f(m.voxel, base.voxel),
    };
    p.validate().map_err(|e| format!("params: {e}"))?;
    Ok(p)
}

/// The message form of a map.
pub fn tps_to_msg(f: &Tps, frame_id: &str) -> TpsTransform {
    let v3 = |a: &[f64; 3]| Vector3 {
        x: a[0],
        y: a[1],
        z: a[2],
    };
    let l = &f.linear;
    TpsTransform {
        centres: f
            .centres
            .iter()
            .map(|c| Point {
                x: c[0],
                y: c[1],
                z: c[2],
            })
            .collect(),
        weights: f.weights.iter().map(v3).collect(),
        linear: [
            l[0][0], l[0][1], l[0][2], l[1][0], l[1][1], l[1][2], l[2][0], l[2][1], l[2][2],
        ],
        translation: v3(&f.translation),
        input_offset: v3(&f.scaling.input_offset),
        input_scale: f.scaling.input_scale,
        output_offset: v3(&f.scaling.output_offset),
        output_scale: f.scaling.output_scale,
        frame_id: frame_id.to_string(),
    }
}

/// The map of a message, validated.
///
/// # Errors
/// Mismatched lengths, non-finite numbers or non-positive scales.
pub fn tps_from_msg(m: &TpsTransform) -> Result<Tps, String> {
    let a3 = |v: &Vector3| [v.x, v.y, v.z];
    let b = &m.linear;
    let f = Tps {
        centres: m.centres.iter().map(|p| [p.x, p.y, p.z]).collect(),
        weights: m.weights.iter().map(a3).collect(),
        linear: [[b[0], b[1], b[2]], [b[3], b[4], b[5]], [b[6], b[7], b[8]]],
        translation: a3(&m.translation),
        scaling: Scaling {
            input_offset: a3(&m.input_offset),
            input_scale: m.input_scale,
            output_offset: a3(&m.output_offset),
            output_scale: m.output_scale,
        },
    };
    f.validate().map_err(|e| format!("transform: {e}"))?;
    Ok(f)
}

fn cost_msg(c: &RegistrationCost) -> CostMsg {
    CostMsg {
        total: c.total,
        forward_residual: c.forward_residual,
        inverse_residual: c.inverse_residual,
        forward_bending: c.forward_bending,
        inverse_bending: c.inverse_bending,
        source_unmatched: c.source_unmatched,
        target_unmatched: c.target_unmatched,
    }
}

fn points_of(what: &str, c: &PointCloud2) -> Result<Vec<[f64; 3]>, String> {
    lfd_ros::cloud2::decode(c)
        .map(|d| d.points)
        .map_err(|e| format!("{what}: {e}"))
}

fn frames_agree(source: &PointCloud2, target: &PointCloud2) -> Result<String, String> {
    let (a, b) = (&source.header.frame_id, &target.header.frame_id);
    if !a.is_empty() && !b.is_empty() && a != b {
        return Err(format!(
            "source is in frame {a:?} but target in {b:?}; transform both clouds into one frame first"
        ));
    }
    Ok(if a.is_empty() { b.clone() } else { a.clone() })
}

/// A successful registration with the clouds it used (for markers).
#[derive(Debug, Clone)]
pub struct RegistrationRecord {
    /// The result.
    pub registration: Registration,
    /// Source points.
    pub source: Vec<[f64; 3]>,
    /// Target points.
    pub target: Vec<[f64; 3]>,
    /// Frame of both.
    pub frame_id: String,
}

/// What a registration request checks before any heavy work: its frames and parameters,
/// its clouds decoded, and their sizes within `limits`.
struct CheckedClouds {
    frame_id: String,
    params: RpmParams,
    source: Vec<[f64; 3]>,
    target: Vec<[f64; 3]>,
}

fn check_clouds(
    source: &PointCloud2,
    target: &PointCloud2,
    params: &RegistrationParams,
    limits: &Limits,
) -> Result<CheckedClouds, String> {
    let frame_id = frames_agree(source, target)?;
    let p = params_from_msg(params)?;
    let src = points_of("source", source)?;
    let tgt = points_of("target", target)?;
    const LIMIT: &str = "the registration node's max_points parameter";
    for (what, points) in [("source cloud", &src), ("target cloud", &tgt)] {
        check_point_limit(what, points, &p, limits.max_points, LIMIT).map_err(|e| e.to_string())?;
    }
    Ok(CheckedClouds {
        frame_id,
        params: p,
        source: src,
        target: tgt,
    })
}

/// The refusal of a `RegisterClouds` request, from the checks that cost little next to a
/// registration (decoding, parameters, `limits`): the node runs them where it takes requests,
/// so that an oversized request is refused at once rather than after the queue.
pub fn refuse_register(req: &RegisterCloudsRequest, limits: &Limits) -> Option<String> {
    check_clouds(&req.source, &req.target, &req.params, limits).err()
}

/// As [`refuse_register`], for `TransferTrajectory`.
pub fn refuse_transfer(req: &TransferTrajectoryRequest, limits: &Limits) -> Option<String> {
    if let Err(m) = transfer_limits(req, limits) {
        return Some(m);
    }
    if req.use_transform {
        return None;
    }
    check_clouds(&req.source, &req.target, &req.params, limits).err()
}

/// The pose and centre counts of a `TransferTrajectory` request within `limits`.
fn transfer_limits(req: &TransferTrajectoryRequest, limits: &Limits) -> Result<(), String> {
    let poses: usize = req.trajectories.iter().map(|t| t.poses.len()).sum();
    if poses > limits.max_poses {
        return Err(format!(
            "{poses} poses in {} trajectories, more than the {} allowed; send them in parts or raise the registration node's max_poses parameter",
            req.trajectories.len(),
            limits.max_poses
        ));
    }
    if req.use_transform && req.transform.centres.len() > limits.max_points {
        return Err(format!(
            "transform has {} centres, more than the {} allowed by the registration node's max_points parameter",
            req.transform.centres.len(),
            limits.max_points
        ));
    }
    Ok(())
}

fn run_registration(
    source: &PointCloud2,
    target: &PointCloud2,
    params: &RegistrationParams,
    limits: &Limits,
) -> Result<(RegistrationRecord, f64), String> {
    let CheckedClouds {
        frame_id,
        params: p,
        source: src,
        target: tgt,
    } = check_clouds(source, target, params, limits)?;
    let t = Instant::now();
    let registration = if params.setting == ROPE_TRANSFER {
        crate::rope::register_rope_aware(&src, &tgt, &p, &crate::rope::RopeTraceParams::default())
            .map(|(r, along)| {
                log::debug!(
                    "{ROPE_TRANSFER}: {}",
                    if along {
                        "both clouds one open curve, the map fitted along the rope"
                    } else {
                        "a cloud is not one open curve, TPS-RPM's map"
                    }
                );
                r
            })
    } else {
        register(&src, &tgt, &p)
    }
    .map_err(|e| e.to_string())?;
    let ms = t.elapsed().as_secs_f64() * 1e3;
    Ok((
        RegistrationRecord {
            registration,
            source: src,
            target: tgt,
            frame_id,
        },
        ms,
    ))
}

/// Serves `RegisterClouds`; a cloud over `limits` is refused before any heavy work.
///
/// # Returns
/// The response, and the record of a successful registration.
pub fn handle_register(
    req: &RegisterCloudsRequest,
    limits: &Limits,
) -> (RegisterCloudsResponse, Option<RegistrationRecord>) {
    match run_registration(&req.source, &req.target, &req.params, limits) {
        Ok((rec, ms)) => {
            let r = &rec.registration;
            let resp = RegisterCloudsResponse {
                success: true,
                message: format!(
                    "registered {} onto {} points in {ms:.1} ms",
                    rec.source.len(),
                    rec.target.len()
                ),
                forward: tps_to_msg(&r.forward, &rec.frame_id),
                inverse: tps_to_msg(&r.inverse, &rec.frame_id),
                cost: cost_msg(&r.cost),
                elapsed_ms: ms,
            };
            (resp, Some(rec))
        }
        Err(message) => (
            RegisterCloudsResponse {
                success: false,
                message,
                ..Default::default()
            },
            None,
        ),
    }
}

fn pose_to_iso(p: &Pose, arm: usize, index: usize) -> Result<Isometry3<f64>, String> {
    lfd_ros::convert::pose_to_iso(p).map_err(|e| format!("trajectory {arm} pose {index}: {e}"))
}

/// Serves `TransferTrajectory`: registers (or uses the given map) and warps every pose
/// trajectory (paper eq. 3–4). A request over `limits` is refused before any heavy work.
pub fn handle_transfer(
    req: &TransferTrajectoryRequest,
    limits: &Limits,
) -> (TransferTrajectoryResponse, Option<RegistrationRecord>) {
    let fail = |message: String| {
        (
            TransferTrajectoryResponse {
                success: false,
                message,
                ..Default::default()
            },
            None,
        )
    };
    if !req.arm_names.is_empty() && req.arm_names.len() != req.trajectories.len() {
        return fail(format!(
            "{} arm_names for {} trajectories",
            req.arm_names.len(),
            req.trajectories.len()
        ));
    }
    if let Err(m) = transfer_limits(req, limits) {
        return fail(m);
    }
    let (f, frame_id, cost, record) = if req.use_transform {
        match tps_from_msg(&req.transform) {
            Ok(f) => (f, req.transform.frame_id.clone(), CostMsg::default(), None),
            Err(m) => return fail(m),
        }
    } else {
        match run_registration(&req.source, &req.target, &req.params, limits) {
            Ok((rec, _)) => (
                rec.registration.forward.clone(),
                rec.frame_id.clone(),
                cost_msg(&rec.registration.cost),
                Some(rec),
            ),
            Err(m) => return fail(m),
        }
    };
    let mut out = Vec::with_capacity(req.trajectories.len());
    for (arm, traj) in req.trajectories.iter().enumerate() {
        if !frame_id.is_empty()
            && !traj.header.frame_id.is_empty()
            && traj.header.frame_id != frame_id
        {
            return fail(format!(
                "trajectory {arm} is in frame {:?} but the clouds are in {frame_id:?}",
                traj.header.frame_id
            ));
        }
        let poses = match traj
            .poses
            .iter()
            .enumerate()
            .map(|(i, p)| pose_to_iso(p, arm, i))
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(p) => p,
            Err(m) => return fail(m),
        };
        match transfer_poses(&f, &poses) {
            Ok(moved) => out.push(PoseArray {
                header: traj.header.clone(),
                poses: moved.iter().map(lfd_ros::convert::iso_to_pose).collect(),
            }),
            Err(e) => return fail(format!("trajectory {arm}: {e}")),
        }
    }
    let n: usize = out.iter().map(|t| t.poses.len()).sum();
    (
        TransferTrajectoryResponse {
            success: true,
            message: format!("transferred {n} poses in {} trajectories", out.len()),
            trajectories: out,
            transform: tps_to_msg(&f, &frame_id),
            cost,
        },
        record,
    )
}

fn color(r: f32, g: f32, b: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a: 1.0 }
}

fn point(p: &[f64; 3]) -> Point {
    Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// The picture of a registration (paper Fig. 1): source (blue), target (red), warped source
/// (green) as sphere lists, and the warped grid (gray line list) over the source's bounding
/// box at its mean height. Markers replace the previous ones (same namespace and ids).
pub fn markers(rec: &RegistrationRecord, stamp: lfd_msgs::builtin_interfaces::Time) -> MarkerArray {
    let header = Header {
        stamp,
        frame_id: rec.frame_id.clone(),
    };
    let base = |id: i32, ns: &str, kind: i32, scale: f64, c: ColorRGBA, pts: Vec<Point>| {
        Marker::of_points(header.clone(), ns, id, kind, scale, c, pts)
    };
    let f = &rec.registration.forward;
    let warped = f.apply_all(&rec.source);
    let mut grid = Vec::new();
    if let (Some(lo), Some(hi)) = (
        rec.source
            .iter()
            .copied()
            .reduce(|a, b| [a[0].min(b[0]), a[1].min(b[1]), a[2].min(b[2])]),
        rec.source
            .iter()
            .copied()
            .reduce(|a, b| [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])]),
    ) {
        let z = rec.source.iter().map(|p| p[2]).sum::<f64>() / rec.source.len() as f64;
        let pad = 0.1 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let (x0, x1, y0, y1) = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad);
        let lines = 10;
        let samples = 40;
        for l in 0..=lines {
            let s = l as f64 / lines as f64;
            for horizontal in [true, false] {
                let mut prev: Option<[f64; 3]> = None;
                for k in 0..=samples {
                    let t = k as f64 / samples as f64;
                    let p = if horizontal {
                        [x0 + t * (x1 - x0), y0 + s * (y1 - y0), z]
                    } else {
                        [x0 + s * (x1 - x0), y0 + t * (y1 - y0), z]
                    };
                    let q = f.apply(&p);
                    if let Some(a) = prev {
                        grid.push(point(&a));
                        grid.push(point(&q));
                    }
                    prev = Some(q);
                }
            }
        }
    }
    MarkerArray {
        markers: vec![
            base(
                0,
                "source",
                Marker::SPHERE_LIST,
                0.008,
                color(0.1, 0.3, 1.0),
                rec.source.iter().map(point).collect(),
            ),
            base(
                1,
                "target",
                Marker::SPHERE_LIST,
                0.008,
                color(1.0, 0.1, 0.1),
                rec.target.iter().map(point).collect(),
            ),
            base(
                2,
                "warped_source",
                Marker::SPHERE_LIST,
                0.006,
                color(0.1, 0.8, 0.2),
                warped.iter().map(point).collect(),
            ),
            base(
                3,
                "warped_grid",
                Marker::LINE_LIST,
                0.002,
                color(0.6, 0.6, 0.6),
                grid,
            ),
        ],
    }
}
