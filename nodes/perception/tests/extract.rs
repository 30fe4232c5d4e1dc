//! The rope extraction on synthetic RGB-D frames: a red (or white) rope on a green table with
//! distractors, NaN pixels and points off the table.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_perception::synth::{look_at, render_frame, SceneSpec};
use lfd_perception::{extract_rope, PerceptionError, PerceptionParams};
use nalgebra::Isometry3;

fn dist_to_polyline(p: &[f64; 3], lines: &[Vec<[f64; 3]>]) -> f64 {
    lines
        .iter()
        .flat_map(|l| l.windows(2))
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let e = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let l2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
            let s = if l2 > 0.0 {
                (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1] + (p[2] - a[2]) * e[2]) / l2)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + s * e[0], a[1] + s * e[1], a[2] + s * e[2]];
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Every output point lies on the rope (within `tol` of its axis) and the rope is covered
/// (every centreline point has an output point within 2 cm).
fn assert_rope(points: &[[f64; 3]], centreline: &[Vec<[f64; 3]>], tol: f64) {
    let worst = points
        .iter()
        .map(|p| dist_to_polyline(p, centreline))
        .fold(0.0, f64::max);
    assert!(worst < tol, "a point is {worst:.4} m from the rope axis");
    for c in centreline.iter().flatten().step_by(4) {
        let near = points
            .iter()
            .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 0.02,
            "centreline point {c:?} has no rope point within 2 cm ({near:.3})"
        );
    }
}

#[test]
fn red_rope_on_green_table_and_nothing_else() {
    let spec = SceneSpec::default();
    let f = render_frame(&spec);
    let nan = f
        .cloud
        .data
        .chunks(32)
        .filter(|p| f32::from_le_bytes(p[0..4].try_into().unwrap()).is_nan())
        .count();
    assert!(nan > 1000, "the frame should contain NaN pixels ({nan})");
    let rope = extract_rope(&f.cloud, &f.base_from_camera, &PerceptionParams::red_rope()).unwrap();
    let s = rope.stats;
    assert_eq!(s.input, 640 * 480);
    assert!(
        s.finite < s.input && s.in_workspace < s.finite && s.colour < s.in_workspace,
        "{s}"
    );
    // The red ball above the box, the red box on the floor and the specks were all rope
    // coloured; none of them may come out.
    assert_rope(&rope.points, &f.centrelines, spec.rope_radius + 0.006);
    // 1.1 m of rope at one to two 15 mm voxels across.
    assert!(
        (100..=300).contains(&rope.points.len()),
        "{} points",
        rope.points.len()
    );
}

#[test]
fn specks_are_removed_as_isolated_points() {
    let spec = SceneSpec::default();
    let f = render_frame(&spec);
    let mut p = PerceptionParams::red_rope();
    p.outlier_radius = 0.0;
    p.min_cluster_points = 1;
    let raw = extract_rope(&f.cloud, &f.base_from_camera, &p).unwrap();
    let far = raw
        .points
        .iter()
        .filter(|q| dist_to_polyline(q, &f.centrelines) > 0.05)
        .count();
    assert!(
        far >= 2,
        "without the filters the specks must show up ({far})"
    );
    let clean = extract_rope(&f.cloud, &f.base_from_camera, &PerceptionParams::red_rope()).unwrap();
    assert!(clean
        .points
        .iter()
        .all(|q| dist_to_polyline(q, &f.centrelines) < 0.05));
}

#[test]
fn white_rope_needs_the_white_preset() {
    let spec = SceneSpec {
        rope_rgb: [235, 235, 228],
        ..SceneSpec::default()
    };
    let f = render_frame(&spec);
    let rope = extract_rope(
        &f.cloud,
        &f.base_from_camera,
        &PerceptionParams::white_rope(),
    )
    .unwrap();
    assert_rope(&rope.points, &f.centrelines, spec.rope_radius + 0.006);
    match extract_rope(&f.cloud, &f.base_from_camera, &PerceptionParams::red_rope()) {
        Err(PerceptionError::NoRope(s)) => {
            assert!(s.colour <= 10, "only the red specks are red: {s}");
            assert_eq!(s.output, 0, "{s}");
            assert!(s.in_workspace > 10_000, "{s}");
        }
        other => panic!("expected NoRope, got {other:?}"),
    }
}

#[test]
fn the_frame_comes_from_the_transform() {
    // The same rope seen from two camera poses comes out at the same place in the base frame,
    // and a wrong transform does not find it there.
    let a = SceneSpec::default();
    let b = SceneSpec {
        camera: [0.2, 0.5, 1.5],
        look_at: [0.65, -0.05, 0.75],
        seed: 11,
        ..SceneSpec::default()
    };
    let (fa, fb) = (render_frame(&a), render_frame(&b));
    assert_ne!(fa.base_from_camera, fb.base_from_camera);
    let p = PerceptionParams::red_rope();
    let ra = extract_rope(&fa.cloud, &fa.base_from_camera, &p).unwrap();
    let rb = extract_rope(&fb.cloud, &fb.base_from_camera, &p).unwrap();
    assert_rope(&ra.points, &fa.centrelines, 0.012);
    assert_rope(&rb.points, &fb.centrelines, 0.012);
    // Camera b's cloud read with camera a's pose: the points land elsewhere (or nowhere).
    if let Ok(wrong) = extract_rope(&fb.cloud, &fa.base_from_camera, &p) {
        let off = wrong
            .points
            .iter()
            .filter(|q| dist_to_polyline(q, &fb.centrelines) > 0.05)
            .count();
        assert!(
            off * 2 > wrong.points.len(),
            "a wrong transform must move the rope"
        );
    }
    assert_eq!(look_at(a.camera, a.look_at), fa.base_from_camera);
}

#[test]
fn unorganized_input_gives_the_same_rope() {
    let f = render_frame(&SceneSpec::default());
    let mut flat = f.cloud.clone();
    flat.width *= flat.height;
    flat.height = 1;
    flat.row_step = flat.point_step * flat.width;
    let p = PerceptionParams::red_rope();
    let a = extract_rope(&f.cloud, &f.base_from_camera, &p).unwrap();
    let b = extract_rope(&flat, &f.base_from_camera, &p).unwrap();
    assert_eq!(a, b);
}

#[test]
fn largest_clusters_only() {
    // Two rope pieces: a long one and a short one 20 cm away.
    let mut spec = SceneSpec::default();
    let long: Vec<[f64; 2]> = (0..=100).map(|i| [0.6, -0.4 + 0.006 * i as f64]).collect();
    let short: Vec<[f64; 2]> = (0..=20).map(|i| [0.9, -0.3 + 0.006 * i as f64]).collect();
    spec.ropes = vec![long];
    let f_long = render_frame(&spec);
    spec.ropes.push(short);
    let f = render_frame(&spec);
    let mut p = PerceptionParams::red_rope();
    let both = extract_rope(&f.cloud, &f.base_from_camera, &p).unwrap();
    assert_eq!(both.stats.clusters_kept, 2, "{}", both.stats);
    p.max_clusters = 1;
    let one = extract_rope(&f.cloud, &f.base_from_camera, &p).unwrap();
    assert_eq!(one.stats.clusters_kept, 1);
    assert!(
        one.points.iter().all(|q| q[0] < 0.75),
        "only the long piece is kept"
    );
    assert_rope(&one.points, &f_long.centrelines, 0.012);
}

#[test]
fn no_rope_in_view_is_an_error_that_says_so() {
    let spec = SceneSpec {
        ropes: vec![],
        ..SceneSpec::default()
    };
    let f = render_frame(&spec);
    let e = extract_rope(&f.cloud, &f.base_from_camera, &PerceptionParams::red_rope()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("no rope in view: of 307200 points"),
        "{msg}"
    );
    assert!(matches!(e, PerceptionError::NoRope(s) if s.output == 0 && s.in_workspace > 0));
}

#[test]
fn bad_clouds_and_parameters_are_named() {
    let f = render_frame(&SceneSpec {
        width: 64,
        height: 48,
        focal: 52.5,
        ..SceneSpec::default()
    });
    let p = PerceptionParams::red_rope();
    let mut no_rgb = f.cloud.clone();
    no_rgb.fields.truncate(3);
    let e = extract_rope(&no_rgb, &f.base_from_camera, &p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no 'rgb' or 'rgba' field (fields: x, y, z)"),
        "{e}"
    );
    let mut short = f.cloud.clone();
    short.data.truncate(100);
    let e = extract_rope(&short, &f.base_from_camera, &p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("data has 100 bytes"), "{e}");
    let mut empty = f.cloud.clone();
    empty.width = 0;
    empty.height = 0;
    empty.row_step = 0;
    empty.data.clear();
    let e = extract_rope(&empty, &f.base_from_camera, &p)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("no rope in view: of 0 points"), "{e}");
    let mut bad = p.clone();
    bad.workspace_max[2] = 0.1;
    let e = extract_rope(&f.cloud, &Isometry3::identity(), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("workspace_min/workspace_max"), "{e}");
    let mut bad = p.clone();
    bad.colours[0].sat_min = 2.0;
    let e = extract_rope(&f.cloud, &Isometry3::identity(), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("saturation and value bounds"), "{e}");
    let mut bad = p;
    bad.voxel = f64::NAN;
    let e = extract_rope(&f.cloud, &Isometry3::identity(), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("invalid parameter voxel = NaN"), "{e}");
    assert!(PerceptionParams::preset("green").is_err());
}
