//! Recording: segmentation at gripper releases, look clouds per segment, state errors.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::temp_dir;
use lfd_demo_library::synth::scripted_samples;
use lfd_demo_library::{Library, LookCloud, Recorder, RecorderConfig, Sample};

fn look(n: usize, x: f64) -> LookCloud {
    LookCloud {
        points: (0..n).map(|i| [x, i as f64 * 0.01, 0.76]).collect(),
        stamp_ns: 5,
        rope_cdr: None,
        raw_cdr: None,
    }
}

#[test]
fn two_grasps_make_two_segments_with_their_own_looks() {
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    r.look("overhand_knot", "demo-000001".into(), look(50, 0.6))
        .unwrap();
    r.start(0).unwrap();
    // 300 samples, period 150: closed on [50, 100) and [200, 250).
    let samples = scripted_samples(300, 2, 1_000_000_000);
    let mut boundaries = Vec::new();
    for s in samples.clone() {
        if let Some(b) = r.on_sample(s) {
            boundaries.push(b);
        }
    }
    assert_eq!(boundaries.len(), 2);
    assert_eq!(
        boundaries[0].stamp_ns, samples[100].stamp_ns,
        "the first open sample after the grasp"
    );
    assert_eq!(boundaries[1].stamp_ns, samples[250].stamp_ns);
    // The look for the second segment; the third (after the last release) is never needed.
    // A look of another take is refused.
    assert!(r
        .attach_look(boundaries[0].take + 1, 0, look(5, 0.1))
        .is_err());
    r.attach_look(boundaries[0].take, 0, look(40, 0.7)).unwrap();
    let rec = r.finish(true, false, "note", 42).unwrap();
    assert_eq!(
        rec.segments.len(),
        2,
        "the tail after the last release has no grasp"
    );
    let (a, b) = (&rec.segments[0], &rec.segments[1]);
    assert_eq!(a.data.len(), 101, "samples 0..=100");
    assert_eq!(b.data.len(), 199, "samples 101..=299");
    assert_eq!(a.data.look_cloud.len(), 50);
    assert_eq!(b.data.look_cloud.len(), 40);
    assert_eq!(b.data.look_cloud[0][0], 0.7);
    assert_eq!(a.info.key.index, 0);
    assert_eq!(b.info.key.index, 1);
    assert!(
        !a.info.is_done && b.info.is_done,
        "only the last segment is the done state"
    );
    assert_eq!(a.info.arms_used, vec!["right".to_string()]);
    // Gripper values and poses are the samples'.
    assert_eq!(a.data.gripper_values[50], vec![0.01, 0.08]);
    assert_eq!(a.data.gripper_values[49], vec![0.08, 0.08]);
    assert_eq!(b.data.tool_poses[0][0], samples[101].tool_poses[0].unwrap());
    assert_eq!(
        b.data.tool_poses[1][198],
        samples[299].tool_poses[1].unwrap()
    );
    assert_eq!(b.data.stamps_ns[0], samples[101].stamp_ns);

    // Stored and read back.
    let dir = temp_dir("record");
    let mut lib = Library::open(dir.join("d.db")).unwrap();
    lib.commit(&rec).unwrap();
    r.committed(&rec);
    assert!(
        r.demo_id().is_none(),
        "a done segment ends the demonstration"
    );
    assert_eq!(lib.get("demo-000001", 1).unwrap(), rec.segments[1]);
}

#[test]
fn a_failed_look_is_tried_again_only_while_the_rope_is_untouched_and_stop_names_why() {
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    r.look("overhand_knot", "demo-000001".into(), look(50, 0.6))
        .unwrap();
    r.start(0).unwrap();
    // Closed on [50, 100) and [200, 250): the release at 100 begins segment 1.
    let samples = scripted_samples(300, 2, 1_000_000_000);
    let mut it = samples.into_iter();
    let mut boundary = None;
    for s in it.by_ref().take(120) {
        boundary = boundary.or(r.on_sample(s));
    }
    let b = boundary.unwrap();
    assert!(
        !r.look_failed(b.take + 1, b.number, "stale"),
        "a look of another take is not tried again"
    );
    assert!(
        r.look_failed(b.take, b.number, "no camera frame within 4.00 s"),
        "no gripper has closed since the release: a later frame still shows that rope"
    );
    assert_eq!(r.missing_looks(), vec![0], "the retry is on its way");
    // The next grasp begins (sample 200): a look now would show the rope being moved.
    for s in it.by_ref().take(90) {
        assert_eq!(r.on_sample(s), None);
    }
    assert!(!r.look_failed(b.take, b.number, "perception: no rope in view"));
    assert_eq!(r.missing_looks(), Vec::<usize>::new(), "failed for good");
    for s in it {
        r.on_sample(s);
    }
    let e = r.finish(true, false, "", 0).unwrap_err().to_string();
    assert_eq!(
        e,
        "STOP: segment 1 has no look cloud (the look after the release at 3.000 s failed: \
         perception: no rope in view)"
    );
    // A look that came in is never replaced by a failure.
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    r.look("overhand_knot", "demo-000002".into(), look(50, 0.6))
        .unwrap();
    r.start(0).unwrap();
    let mut boundary = None;
    for s in scripted_samples(120, 2, 0) {
        boundary = boundary.or(r.on_sample(s));
    }
    let b = boundary.unwrap();
    r.attach_look(b.take, b.number, look(40, 0.7)).unwrap();
    assert!(!r.look_failed(b.take, b.number, "late"));
    assert_eq!(r.finish(true, false, "", 0).unwrap().segments.len(), 2);
}

#[test]
fn a_grasp_held_at_stop_is_its_own_segment_and_rounds_continue_the_demo() {
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    r.look("t", "demo-000007".into(), look(10, 0.6)).unwrap();
    r.start(0).unwrap();
    // 1 grasp over 150 samples, then 60 more with the gripper closed from sample 180.
    let mut s = scripted_samples(210, 1, 0);
    for x in s.iter_mut().skip(180) {
        x.positions[4] = 0.0;
    }
    s.truncate(210);
    let mut n = 0;
    for x in s {
        if r.on_sample(x).is_some() {
            n += 1;
        }
    }
    // Closed on [70, 140) → release at 140; closed again from 180.
    assert_eq!(n, 1);
    r.attach_look(r.current_take().unwrap(), 0, look(12, 0.8))
        .unwrap();
    let rec = r.finish(false, true, "", 0).unwrap();
    assert_eq!(rec.segments.len(), 2);
    assert_eq!(rec.segments[1].data.len(), 210 - 141);
    assert!(rec.segments.iter().all(|s| s.info.is_recovery));
    r.committed(&rec);
    assert_eq!(r.segments_recorded(), 2);
    // The next round continues the demonstration (empty task).
    r.look("", "unused".into(), look(10, 0.5)).unwrap();
    assert_eq!(r.demo_id(), Some("demo-000007"));
    r.start(0).unwrap();
    for x in scripted_samples(20, 0, 0) {
        r.on_sample(x);
    }
    let rec2 = r.finish(false, false, "", 0).unwrap();
    assert_eq!(rec2.segments[0].info.key.index, 2);
}

#[test]
fn commands_in_the_wrong_state_are_refused() {
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    let e = r.finish(false, false, "", 0).unwrap_err().to_string();
    assert_eq!(e, "STOP without START: nothing is being recorded");
    assert_eq!(
        r.start(0).unwrap_err().to_string(),
        "START without LOOK: capture the scene first"
    );
    assert_eq!(
        r.cancel().unwrap_err().to_string(),
        "CANCEL: nothing is being recorded"
    );
    let e = r
        .look("", "x".into(), look(3, 0.0))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "LOOK needs a task name to begin a new demonstration");
    let e = r
        .look("t", "x".into(), look(0, 0.0))
        .unwrap_err()
        .to_string();
    assert_eq!(e, "LOOK: the rope cloud has no points");
    r.look("t", "demo-000001".into(), look(3, 0.0)).unwrap();
    r.start(0).unwrap();
    assert_eq!(
        r.start(0).unwrap_err().to_string(),
        "START while already recording (START twice?)"
    );
    let e = r
        .look("t", "x".into(), look(3, 0.0))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("LOOK while recording"), "{e}");
    let e = r.finish(false, false, "", 0).unwrap_err().to_string();
    assert!(e.contains("0 joint-state samples recorded"), "{e}");
    // A release whose look never came.
    for x in scripted_samples(150, 1, 0) {
        r.on_sample(x);
    }
    assert_eq!(r.missing_looks(), vec![0]);
    let e = r.finish(false, false, "", 0);
    assert!(
        e.is_ok(),
        "the tail has no grasp: one segment, no look needed"
    );
    for x in scripted_samples(150, 1, 10_000_000_000) {
        r.on_sample(x);
    }
    let e = r.finish(false, false, "", 0).unwrap_err().to_string();
    assert!(e.contains("segment 1 has no look cloud"), "{e}");
    r.cancel().unwrap();
    assert!(!r.is_recording());
    // A sample without a tool pose.
    r.look("t", "demo-000002".into(), look(3, 0.0)).unwrap();
    r.start(0).unwrap();
    let mut s = scripted_samples(10, 0, 0);
    s[4].tool_poses[1] = None;
    for x in s {
        r.on_sample(x);
    }
    let e = r.finish(false, false, "", 0).unwrap_err().to_string();
    assert!(
        e.contains("no pose of l_gripper_tool_frame (TF) at sample 4 of segment 0"),
        "{e}"
    );
}

/// A STOP whose commit failed (a full disk) holds the take: the joint states that arrive before
/// the person's STOP again are not recorded, so the retry stores what the first STOP would have.
#[test]
fn a_held_take_stores_on_retry_what_the_failed_stop_would_have() {
    let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    r.look("overhand_knot", "demo-000001".into(), look(50, 0.6))
        .unwrap();
    r.start(0).unwrap();
    // 300 samples with one grasp, on [100, 200): two segments, the second with its own look.
    let samples = scripted_samples(300, 1, 1_000_000_000);
    let mut boundaries = Vec::new();
    for s in samples.iter().cloned() {
        boundaries.extend(r.on_sample(s));
    }
    assert_eq!(boundaries.len(), 1);
    let take = boundaries[0].take;
    r.attach_look(take, 0, look(40, 0.7)).unwrap();
    let first = r.finish(true, false, "", 0).unwrap();
    r.hold();
    // The robot goes on publishing: the same motion again, 10 s later.
    for s in &samples {
        let later = Sample {
            stamp_ns: s.stamp_ns + 10_000_000_000,
            ..s.clone()
        };
        assert_eq!(r.on_sample(later), None);
    }
    assert!(r.attach_look(take, 0, look(5, 0.1)).is_err());
    assert_eq!(r.last_sample_stamp(), Some(samples[299].stamp_ns));
    let retried = r.finish(true, false, "", 0).unwrap();
    assert_eq!(retried, first);
    // CANCEL drops the held take.
    r.cancel().unwrap();
    assert!(!r.is_recording());
}
