//! Kinesthetic recording (paper §5): the demonstrator says *look* (the scene cloud is
//! captured), *start* (the joint states and tool poses are recorded from now) and *stop*.
//!
//! A recording splits into segments at gripper events (rapprentice: a gripper joint crossing
//! 0.04 m): a segment ends when every gripper has opened again after a grasp, i.e. at the
//! release that completes a grasp. Each segment therefore starts with the grippers open and
//! the rope at rest, and keeps its own look cloud: the first the one captured at *look*, each
//! later one the rope cloud captured right after the release that began it. Motion after the
//! last release without a new grasp belongs to the last segment. The executor splits a
//! segment further at its grasp and release into mini-segments.

use crate::bag::BagMessage;
use crate::error::{DemoError, Result};
use crate::segment::{PoseXyzQuat, Segment, SegmentData, SegmentInfo, SegmentKey};
use crate::store::Recording;
use lfd_robot::pr2::{names, Arm, RIGHT_LEFT};

/// What the recorder records and how it segments.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderConfig {
    /// The gripper joints (PR2: `r_gripper_joint`, `l_gripper_joint`), one per arm.
    pub gripper_joints: Vec<String>,
    /// The tool frames whose poses are recorded, one per arm (same order).
    pub tool_frames: Vec<String>,
    /// The arms' names (same order): `right`, `left`.
    pub arms: Vec<String>,
    /// Prefix of each arm's joint names (same order): `r_`, `l_`.
    pub arm_prefixes: Vec<String>,
    /// A gripper is closed while its joint is below this, metres (rapprentice: 0.04).
    pub closed_below: f64,
    /// Samples closer in time than this are skipped, nanoseconds (0 = keep every message).
    pub min_interval_ns: i64,
    /// An arm "moved" if one of its joints travelled more than this, radians.
    pub moved_threshold: f64,
}

impl Default for RecorderConfig {
    fn default() -> Self {
        Self {
            gripper_joints: names(&RIGHT_LEFT, Arm::gripper_joint),
            tool_frames: names(&RIGHT_LEFT, Arm::tool_frame),
            arms: names(&RIGHT_LEFT, Arm::name),
            arm_prefixes: names(&RIGHT_LEFT, Arm::prefix),
            closed_below: 0.04,
            min_interval_ns: 0,
            moved_threshold: 0.02,
        }
    }
}

impl RecorderConfig {
    /// Checks that the per-arm lists have the same length and the numbers are sane.
    ///
    /// # Errors
    /// A message naming the bad setting.
    pub fn validate(&self) -> Result<()> {
        let n = self.arms.len();
        if n == 0
            || self.gripper_joints.len() != n
            || self.tool_frames.len() != n
            || self.arm_prefixes.len() != n
        {
            return Err(DemoError::Invalid(format!(
                "arms ({}), gripper_joints ({}), tool_frames ({}) and arm_prefixes ({}) must have the same non-zero length",
                n,
                self.gripper_joints.len(),
                self.tool_frames.len(),
                self.arm_prefixes.len()
            )));
        }
        if !(self.closed_below.is_finite()
            && self.moved_threshold.is_finite()
            && self.moved_threshold > 0.0)
            || self.min_interval_ns < 0
        {
            return Err(DemoError::Invalid("closed_below, moved_threshold and min_interval must be finite, moved_threshold > 0, min_interval >= 0".into()));
        }
        Ok(())
    }
}

/// A captured rope cloud.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LookCloud {
    /// Rope points, robot base frame.
    pub points: Vec<[f64; 3]>,
    /// When the camera frame was taken, nanoseconds.
    pub stamp_ns: i64,
    /// The rope cloud message (CDR), for the bag.
    pub rope_cdr: Option<Vec<u8>>,
    /// The raw camera cloud message (CDR), for the bag, if one was kept.
    pub raw_cdr: Option<Vec<u8>>,
}

/// One joint-state sample with the tool poses at its time.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, nanoseconds.
    pub stamp_ns: i64,
    /// Joint names of the message.
    pub names: Vec<String>,
    /// Positions (same order).
    pub positions: Vec<f64>,
    /// The pose of each configured tool frame, if TF had it.
    pub tool_poses: Vec<Option<PoseXyzQuat>>,
}

/// A release that completed a grasp while recording: a new segment begins after it and needs
/// a fresh look cloud ([`Recorder::attach_look`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SegmentBoundary {
    /// Which take (START … STOP/CANCEL) it belongs to: a look that arrives after its take
    /// ended is refused by [`Recorder::attach_look`].
    pub take: u64,
    /// Which boundary of the take (0 = the first release).
    pub number: usize,
    /// The stamp of the release sample, nanoseconds.
    pub stamp_ns: i64,
}

#[derive(Debug, Clone)]
struct Demo {
    id: String,
    task: String,
    next_index: u32,
}

#[derive(Debug, Clone)]
struct Take {
    look: LookCloud,
    samples: Vec<Sample>,
    names: Vec<String>,
    bag: Vec<BagMessage>,
    /// Each release that completes a grasp, and the look taken after it.
    boundaries: Vec<Boundary>,
    grasped: bool,
    skipped: usize,
    /// A STOP whose commit failed holds the take as it stood ([`Recorder::hold`]).
    held: bool,
}

/// A release that ends a segment, and where the next segment's look stands.
#[derive(Debug, Clone)]
struct Boundary {
    /// Sample index of the release.
    end: usize,
    look: BoundaryLook,
}

/// The look after a release.
#[derive(Debug, Clone)]
enum BoundaryLook {
    /// A try is on its way; `Some` says why the one before it failed.
    Pending(Option<String>),
    /// It failed, and cannot be tried again.
    Failed(String),
    Taken(LookCloud),
}

#[derive(Debug, Clone)]
enum State {
    Idle,
    Looked(LookCloud),
    Recording(Box<Take>),
}

/// The recording state machine (no I/O: the node feeds it and commits what it returns).
#[derive(Debug, Clone)]
pub struct Recorder {
    config: RecorderConfig,
    demo: Option<Demo>,
    state: State,
    take: u64,
}

fn string_cdr(s: &str) -> Vec<u8> {
    #[derive(serde::Serialize)]
    struct Str<'a> {
        data: &'a str,
    }
    lfd_msgs::cdr::try_to_cdr(&Str { data: s }).unwrap_or_default()
}

impl Recorder {
    /// A recorder with nothing recorded.
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn new(config: RecorderConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            demo: None,
            state: State::Idle,
            take: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &RecorderConfig {
        &self.config
    }

    /// The demonstration being recorded, if any.
    pub fn demo_id(&self) -> Option<&str> {
        self.demo.as_ref().map(|d| d.id.as_str())
    }

    /// Segments of the current demonstration stored so far.
    pub fn segments_recorded(&self) -> u32 {
        self.demo.as_ref().map_or(0, |d| d.next_index)
    }

    /// The take being recorded (counts STARTs), if recording.
    pub fn current_take(&self) -> Option<u64> {
        self.is_recording().then_some(self.take)
    }

    /// True between *start* and *stop*.
    pub fn is_recording(&self) -> bool {
        matches!(self.state, State::Recording(_))
    }

    /// *look*: the scene is captured.
    ///
    /// # Arguments
    /// * `task` — non-empty: begin a new demonstration of this task with id `new_id`; empty:
    ///   the next segment of the current demonstration.
    /// * `new_id` — the id for a new demonstration.
    /// * `cloud` — the rope cloud (must have points).
    ///
    /// # Errors
    /// While recording, an empty cloud, or an empty task with no demonstration under way.
    pub fn look(&mut self, task: &str, new_id: String, cloud: LookCloud) -> Result<&str> {
        if self.is_recording() {
            return Err(DemoError::Recording(
                "LOOK while recording: STOP or CANCEL the segment first".into(),
            ));
        }
        if cloud.points.is_empty() {
            return Err(DemoError::Recording(
                "LOOK: the rope cloud has no points".into(),
            ));
        }
        if !task.is_empty() {
            self.demo = Some(Demo {
                id: new_id,
                task: task.to_string(),
                next_index: 0,
            });
        } else if self.demo.is_none() {
            return Err(DemoError::Recording(
                "LOOK needs a task name to begin a new demonstration".into(),
            ));
        }
        self.state = State::Looked(cloud);
        Ok(self.demo_id().unwrap_or_default())
    }

    /// *start*: recording begins.
    ///
    /// # Errors
    /// Without a *look* before it, or while already recording.
    pub fn start(&mut self, stamp_ns: i64) -> Result<()> {
        match std::mem::replace(&mut self.state, State::Idle) {
            State::Idle => Err(DemoError::Recording(
                "START without LOOK: capture the scene first".into(),
            )),
            State::Recording(t) => {
                self.state = State::Recording(t);
                Err(DemoError::Recording(
                    "START while already recording (START twice?)".into(),
                ))
            }
            State::Looked(look) => {
                let mut bag = Vec::new();
                let t0 = look.stamp_ns.max(0) as u64;
                if let Some(c) = &look.rope_cdr {
                    bag.push(BagMessage {
                        topic: "/lfd/look/rope_cloud".into(),
                        type_name: "sensor_msgs/msg/PointCloud2",
                        log_time_ns: t0,
                        cdr: c.clone(),
                    });
                }
                if let Some(c) = &look.raw_cdr {
                    bag.push(BagMessage {
                        topic: "/lfd/look/camera_points".into(),
                        type_name: "sensor_msgs/msg/PointCloud2",
                        log_time_ns: t0,
                        cdr: c.clone(),
                    });
                }
                bag.push(Self::event(stamp_ns, "start"));
                self.take += 1;
                self.state = State::Recording(Box::new(Take {
                    look,
                    samples: Vec::new(),
                    names: Vec::new(),
                    bag,
                    boundaries: Vec::new(),
                    grasped: false,
                    skipped: 0,
                    held: false,
                }));
                Ok(())
            }
        }
    }

    fn event(stamp_ns: i64, text: &str) -> BagMessage {
        BagMessage {
            topic: "/lfd/events".into(),
            type_name: "std_msgs/msg/String",
            log_time_ns: stamp_ns.max(0) as u64,
            cdr: string_cdr(text),
        }
    }

    /// Adds a raw message to the recording's bag (only while recording, not held).
    pub fn record_raw(&mut self, msg: BagMessage) {
        if let State::Recording(t) = &mut self.state {
            if !t.held {
                t.bag.push(msg);
            }
        }
    }

    /// The take stops where it stands: a STOP whose recording could not be stored (a full
    /// disk) holds it, so that the person's STOP again stores what the first STOP would have,
    /// not the joint states that arrived in between. No sample, bag message or look is added
    /// after it; CANCEL drops it.
    ///
    /// # Example
    /// ```
    /// use lfd_demo_library::record::{LookCloud, Recorder, RecorderConfig, Sample};
    /// let mut r = Recorder::new(RecorderConfig::default()).unwrap();
    /// let look = LookCloud { points: vec![[0.6, 0.0, 0.76]], ..Default::default() };
    /// r.look("overhand_knot", "demo-000001".into(), look).unwrap();
    /// r.start(0).unwrap();
    /// let sample = |k: i64| Sample {
    ///     stamp_ns: k * 100_000_000,
    ///     names: vec!["r_gripper_joint".into()],
    ///     positions: vec![0.08],
    ///     tool_poses: vec![],
    /// };
    /// for k in 1..=3 {
    ///     r.on_sample(sample(k));
    /// }
    /// r.hold();
    /// r.on_sample(sample(4));
    /// assert_eq!(r.last_sample_stamp(), Some(300_000_000));
    /// assert!(r.is_recording()); // STOP again or CANCEL
    /// ```
    pub fn hold(&mut self) {
        if let State::Recording(t) = &mut self.state {
            t.held = true;
        }
    }

    /// A joint-state sample (ignored unless recording, and once held: [`Recorder::hold`]).
    ///
    /// # Returns
    /// A segment boundary when this sample is the release that completes a grasp.
    pub fn on_sample(&mut self, s: Sample) -> Option<SegmentBoundary> {
        let cfg = &self.config;
        let take = self.take;
        let State::Recording(t) = &mut self.state else {
            return None;
        };
        if t.held {
            return None;
        }
        if let Some(last) = t.samples.last() {
            if s.stamp_ns < last.stamp_ns || s.stamp_ns - last.stamp_ns < cfg.min_interval_ns {
                return None;
            }
        }
        if t.names.is_empty() {
            t.names = s.names.clone();
        }
        // Reorder to the first message's joint order; a sample lacking a joint is skipped.
        let positions: Option<Vec<f64>> = if s.names == t.names {
            Some(s.positions.clone())
        } else {
            t.names
                .iter()
                .map(|n| {
                    s.names
                        .iter()
                        .position(|m| m == n)
                        .and_then(|i| s.positions.get(i).copied())
                })
                .collect()
        };
        let Some(positions) =
            positions.filter(|p| p.len() == t.names.len() && p.iter().all(|v| v.is_finite()))
        else {
            t.skipped += 1;
            return None;
        };
        let grip: Vec<Option<f64>> = cfg
            .gripper_joints
            .iter()
            .map(|g| t.names.iter().position(|n| n == g).map(|i| positions[i]))
            .collect();
        let any_closed = grip.iter().any(|g| g.is_some_and(|v| v < cfg.closed_below));
        t.samples.push(Sample {
            positions,
            names: Vec::new(),
            ..s
        });
        let idx = t.samples.len() - 1;
        if any_closed {
            t.grasped = true;
            None
        } else if t.grasped {
            t.grasped = false;
            let number = t.boundaries.len();
            t.boundaries.push(Boundary {
                end: idx,
                look: BoundaryLook::Pending(None),
            });
            let stamp_ns = t.samples[idx].stamp_ns;
            t.bag.push(Self::event(
                stamp_ns,
                &format!("release {number}: segment boundary"),
            ));
            Some(SegmentBoundary {
                take,
                number,
                stamp_ns,
            })
        } else {
            None
        }
    }

    /// Gives the segment that begins at boundary `number` of take `take` its look cloud.
    ///
    /// # Errors
    /// Not recording, a look of an earlier take (cancelled or stopped since), or no such
    /// boundary.
    pub fn attach_look(&mut self, take: u64, number: usize, cloud: LookCloud) -> Result<()> {
        let current = self.take;
        let State::Recording(t) = &mut self.state else {
            return Err(DemoError::Recording("attach_look: not recording".into()));
        };
        if take != current {
            return Err(DemoError::Recording(format!(
                "a look of take {take} arrived during take {current}; dropped"
            )));
        }
        if t.held {
            return Err(DemoError::Recording(
                "a look arrived after STOP; dropped (STOP again or CANCEL)".into(),
            ));
        }
        let n = t.boundaries.len();
        let slot = t.boundaries.get_mut(number).ok_or_else(|| {
            DemoError::Recording(format!("no segment boundary {number} (there are {n})"))
        })?;
        if let Some(c) = &cloud.rope_cdr {
            t.bag.push(BagMessage {
                topic: "/lfd/look/rope_cloud".into(),
                type_name: "sensor_msgs/msg/PointCloud2",
                log_time_ns: cloud.stamp_ns.max(0) as u64,
                cdr: c.clone(),
            });
        }
        slot.look = BoundaryLook::Taken(cloud);
        Ok(())
    }

    /// The look after boundary `number` of take `take` failed (`why`).
    ///
    /// # Returns
    /// Whether to try again: only for the take being recorded, while the look is still missing
    /// and no gripper has closed since that release, so that a later frame still shows the
    /// rope as the release left it. If not, the failure is kept and [`Recorder::finish`]
    /// names it.
    pub fn look_failed(&mut self, take: u64, number: usize, why: &str) -> bool {
        let current = self.take;
        let State::Recording(t) = &mut self.state else {
            return false;
        };
        let last = t.boundaries.len().checked_sub(1);
        let untouched = !t.grasped && last == Some(number);
        let Some(slot) = t.boundaries.get_mut(number).filter(|_| take == current) else {
            return false;
        };
        if matches!(slot.look, BoundaryLook::Taken(_)) {
            return false;
        }
        slot.look = if untouched {
            BoundaryLook::Pending(Some(why.to_string()))
        } else {
            BoundaryLook::Failed(why.to_string())
        };
        untouched
    }

    /// Fills the tool poses that were not available when their sample came in (TF arriving
    /// after the joint state): `lookup(frame_index, stamp_ns)`.
    ///
    /// # Returns
    /// How many poses are still missing.
    pub fn fill_missing_poses(
        &mut self,
        lookup: impl Fn(usize, i64) -> Option<PoseXyzQuat>,
    ) -> usize {
        let State::Recording(t) = &mut self.state else {
            return 0;
        };
        let mut missing = 0;
        for s in &mut t.samples {
            for (j, p) in s.tool_poses.iter_mut().enumerate() {
                if p.is_none() {
                    *p = lookup(j, s.stamp_ns);
                    missing += usize::from(p.is_none());
                }
            }
        }
        missing
    }

    /// Segment boundaries whose look cloud is still on its way (not those whose look failed
    /// for good: [`Recorder::look_failed`]).
    pub fn missing_looks(&self) -> Vec<usize> {
        match &self.state {
            State::Recording(t) => t
                .boundaries
                .iter()
                .enumerate()
                .filter(|(_, b)| matches!(b.look, BoundaryLook::Pending(_)))
                .map(|(i, _)| i)
                .collect(),
            _ => Vec::new(),
        }
    }

    /// *stop*: builds the recording's segments (the state is kept until [`Recorder::committed`],
    /// so a failed commit can be retried or cancelled).
    ///
    /// # Errors
    /// Not recording (*stop* without *start*), nothing recorded, a segment whose look cloud
    /// is missing, or samples without tool poses.
    pub fn finish(
        &self,
        is_done: bool,
        is_recovery: bool,
        note: &str,
        now_ns: i64,
    ) -> Result<Recording> {
        let (State::Recording(t), Some(demo)) = (&self.state, &self.demo) else {
            return Err(DemoError::Recording(
                "STOP without START: nothing is being recorded".into(),
            ));
        };
        if t.samples.len() < 2 {
            return Err(DemoError::Recording(format!(
                "STOP: {} joint-state samples recorded since START (is /joint_states being published?)",
                t.samples.len()
            )));
        }
        let cfg = &self.config;
        // Segment ranges: up to each completing release; a tail without a grasp joins the last.
        // Each range's look: the take's own, then the one after each release (`Err` with why
        // it is missing; checked below, once we know whether the tail is a segment).
        type Look<'a> = std::result::Result<&'a LookCloud, Option<&'a str>>;
        let mut ranges: Vec<(usize, usize, Look)> = Vec::new();
        let mut begin = 0usize;
        let mut look: Look = Ok(&t.look);
        for b in &t.boundaries {
            ranges.push((begin, b.end, look));
            begin = b.end + 1;
            look = match &b.look {
                BoundaryLook::Taken(c) => Ok(c),
                BoundaryLook::Pending(why) => Err(why.as_deref()),
                BoundaryLook::Failed(why) => Err(Some(why.as_str())),
            };
        }
        let n = t.samples.len();
        if begin < n {
            let closed = |s: &Sample| {
                cfg.gripper_joints.iter().any(|g| {
                    t.names
                        .iter()
                        .position(|x| x == g)
                        .is_some_and(|i| s.positions[i] < cfg.closed_below)
                })
            };
            let tail_grasps = t.samples[begin..].iter().any(closed);
            match ranges.last_mut() {
                Some(last) if !tail_grasps => last.1 = n - 1,
                _ => ranges.push((begin, n - 1, look)),
            }
        }
        let mut segments = Vec::new();
        for (k, (a, b, look)) in ranges.iter().enumerate() {
            let index = demo.next_index + k as u32;
            let look = look.map_err(|why| {
                // The release is the last sample of the segment before.
                let at = t.samples[a.saturating_sub(1)].stamp_ns as f64 * 1e-9;
                DemoError::Recording(match why {
                    Some(why) => format!(
                        "STOP: segment {index} has no look cloud (the look after the release at {at:.3} s failed: {why})"
                    ),
                    None => format!(
                        "STOP: segment {index} has no look cloud (the rope cloud after the release at {at:.3} s did not arrive; is perception running?)"
                    ),
                })
            })?;
            let rows = &t.samples[*a..=*b];
            let mut tool_poses = vec![Vec::with_capacity(rows.len()); cfg.tool_frames.len()];
            for (i, s) in rows.iter().enumerate() {
                for (j, p) in s.tool_poses.iter().enumerate().take(cfg.tool_frames.len()) {
                    let p = p.ok_or_else(|| {
                        DemoError::Recording(format!(
                            "STOP: no pose of {} (TF) at sample {} of segment {index}",
                            cfg.tool_frames[j], i
                        ))
                    })?;
                    tool_poses[j].push(p);
                }
                if s.tool_poses.len() < cfg.tool_frames.len() {
                    return Err(DemoError::Recording(format!(
                        "STOP: sample {i} of segment {index} lacks tool poses"
                    )));
                }
            }
            let gidx: Vec<Option<usize>> = cfg
                .gripper_joints
                .iter()
                .map(|g| t.names.iter().position(|x| x == g))
                .collect();
            let gripper_values: Vec<Vec<f64>> = rows
                .iter()
                .map(|s| {
                    gidx.iter()
                        .map(|i| i.map_or(f64::NAN, |i| s.positions[i]))
                        .collect()
                })
                .collect();
            if gidx.iter().any(|i| i.is_none()) {
                return Err(DemoError::Recording(format!(
                    "STOP: /joint_states has no gripper joint among {:?}",
                    cfg.gripper_joints
                )));
            }
            let mut arms_used = Vec::new();
            for (j, arm) in cfg.arms.iter().enumerate() {
                let grasped = gripper_values.iter().any(|r| r[j] < cfg.closed_below);
                let moved = t.names.iter().enumerate().any(|(ji, name)| {
                    name.starts_with(&cfg.arm_prefixes[j]) && *name != cfg.gripper_joints[j] && {
                        let (lo, hi) = rows
                            .iter()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                                (lo.min(s.positions[ji]), hi.max(s.positions[ji]))
                            });
                        hi - lo > cfg.moved_threshold
                    }
                });
                if grasped || moved {
                    arms_used.push(arm.clone());
                }
            }
            let data = SegmentData {
                look_cloud: look.points.clone(),
                joint_names: t.names.clone(),
                stamps_ns: rows.iter().map(|s| s.stamp_ns).collect(),
                positions: rows.iter().map(|s| s.positions.clone()).collect(),
                tool_frames: cfg.tool_frames.clone(),
                tool_poses,
                gripper_joints: cfg.gripper_joints.clone(),
                gripper_values,
            };
            segments.push(Segment {
                info: SegmentInfo {
                    key: SegmentKey {
                        demo_id: demo.id.clone(),
                        index,
                    },
                    task: demo.task.clone(),
                    arms_used,
                    is_done: is_done && k + 1 == ranges.len(),
                    is_recovery,
                    note: note.to_string(),
                    created_ns: now_ns,
                    num_points: look.points.len() as u32,
                    duration: data.duration(),
                },
                data,
            });
        }
        let mut bag = t.bag.clone();
        // START was stamped by the recorder's clock; put it at the first sample (robot time).
        let first = t.samples[0].stamp_ns.max(0) as u64;
        for m in bag.iter_mut().filter(|m| m.topic == "/lfd/events") {
            if m.cdr == string_cdr("start") {
                m.log_time_ns = first;
            }
        }
        bag.push(Self::event(t.samples[n - 1].stamp_ns, "stop"));
        bag.sort_by_key(|m| m.log_time_ns);
        Ok(Recording {
            demo_id: demo.id.clone(),
            task: demo.task.clone(),
            segments,
            bag,
        })
    }

    /// The recording returned by [`Recorder::finish`] was stored: back to idle. After a done
    /// segment the demonstration is complete; otherwise the next *look* (with an empty task)
    /// continues it.
    pub fn committed(&mut self, rec: &Recording) {
        if let Some(d) = &mut self.demo {
            d.next_index += rec.segments.len() as u32;
            if rec.segments.last().is_some_and(|s| s.info.is_done) {
                self.demo = None;
            }
        }
        self.state = State::Idle;
    }

    /// *cancel*: drops the segment being looked at or recorded.
    ///
    /// # Errors
    /// Nothing to cancel.
    pub fn cancel(&mut self) -> Result<()> {
        match self.state {
            State::Idle => Err(DemoError::Recording(
                "CANCEL: nothing is being recorded".into(),
            )),
            _ => {
                self.state = State::Idle;
                Ok(())
            }
        }
    }

    /// The stamp of the last sample of the take, if any.
    pub fn last_sample_stamp(&self) -> Option<i64> {
        match &self.state {
            State::Recording(t) => t.samples.last().map(|s| s.stamp_ns),
            _ => None,
        }
    }

    /// Samples skipped because they lacked a joint of the first message or had NaN values.
    pub fn skipped(&self) -> usize {
        match &self.state {
            State::Recording(t) => t.skipped,
            _ => 0,
        }
    }
}
