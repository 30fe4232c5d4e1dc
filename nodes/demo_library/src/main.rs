//! The `demo_library` node: records demonstrations through `~/record`
//! (lfd_msgs/srv/RecordDemo: look / start / stop / cancel), stores them durably, and serves
//! `~/list`, `~/get`, `~/delete` and `~/find_nearest`.
//!
//! ```text
//! demo_library_node [--help-params] [--ros-args --params-file config/demo_library.yaml -p library:=FILE]
//! ```

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use futures::{FutureExt, StreamExt};
use lfd_demo_library::bag::BagMessage;
use lfd_demo_library::node::{
    handle_delete, handle_find, handle_get, handle_list, specs, MaybeLibrary,
};
use lfd_demo_library::store::now_ns;
use lfd_demo_library::{Library, LookCloud, NearestIndex, Recorder, RecorderConfig, Sample};
use lfd_msgs::lfd::{
    DeleteDemo, DeleteDemoResponse, FindNearestDemo, FindNearestDemoResponse, GetDemo,
    GetDemoResponse, GetRopeCloud, GetRopeCloudRequest, ListDemos, ListDemosResponse, RecordDemo,
    RecordDemoRequest, RecordDemoResponse,
};
use lfd_msgs::sensor_msgs::{JointState, PointCloud2};
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_registration::RpmParams;
use lfd_ros::call::call_resending;
use lfd_ros::tf_listener::TfListener;
use lfd_ros::workers::{guarded, panic_message, panicked};
use lfd_ros::{qos, ClientOf, NodeRuntime, RosArgs, RuntimeError};

fn main() -> ExitCode {
    lfd_ros::run_node(
        "demo_library_node",
        "records, stores and retrieves demonstrations; nearest demonstration by registration cost",
        &specs(),
        run,
    )
}

type RopeClient = Arc<ClientOf<GetRopeCloud>>;

/// The joint states from `stream`, those already received and then those that arrive, up to
/// and including the first published at or after `since_ns` (its source timestamp, wall clock
/// ns since the Unix epoch), or all that came within `timeout`. A reliable publisher's messages
/// arrive in order, so once that one is here every state published before `since_ns` is too.
/// A message without a source timestamp ends the wait.
async fn states_until_published_after<S, E>(
    stream: &mut S,
    since_ns: i64,
    timeout: Duration,
) -> Vec<JointState>
where
    S: futures::Stream<Item = Result<(JointState, lfd_ros::ros2_client::MessageInfo), E>> + Unpin,
{
    let mut out = Vec::new();
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let next = match stream.next().now_or_never() {
            Some(m) => m,
            None => match tokio::time::timeout_at(deadline, stream.next()).await {
                Ok(m) => m,
                Err(_) => return out,
            },
        };
        let (js, info) = match next {
            Some(Ok(m)) => m,
            // A message that could not be read: the next one will do.
            Some(Err(_)) => continue,
            None => return out,
        };
        // Without a source timestamp (not a ROS 2 publisher) there is no telling: stop here.
        let fresh = info
            .source_timestamp()
            .is_none_or(|t| t.to_nanos() >= since_ns);
        out.push(js);
        if fresh {
            return out;
        }
    }
}

async fn fetch_look(
    client: RopeClient,
    timeout: f64,
    raw: Option<PointCloud2>,
) -> Result<LookCloud, String> {
    let resp = call_resending(
        &client,
        GetRopeCloudRequest {
            timeout: timeout * 0.8,
        },
        Duration::from_secs_f64(timeout),
        Duration::from_secs_f64((timeout / 3.0).max(0.3)),
    )
    .await
    .map_err(|e| format!("no rope cloud from perception: {e}"))?;
    if !resp.success {
        return Err(format!("perception: {}", resp.message));
    }
    let pts = lfd_ros::cloud2::decode(&resp.cloud).map_err(|e| format!("rope cloud: {e}"))?;
    Ok(LookCloud {
        points: pts.points,
        stamp_ns: resp.cloud.header.stamp.as_nanos(),
        rope_cdr: lfd_msgs::cdr::try_to_cdr(&resp.cloud).ok(),
        raw_cdr: raw.and_then(|r| lfd_msgs::cdr::try_to_cdr(&r).ok()),
    })
}

fn iso_to_xyzq(t: &nalgebra::Isometry3<f64>) -> [f64; 7] {
    let q = t.rotation.quaternion();
    [
        t.translation.x,
        t.translation.y,
        t.translation.z,
        q.i,
        q.j,
        q.k,
        q.w,
    ]
}

fn stamp_ns(t: &lfd_msgs::builtin_interfaces::Time) -> i64 {
    t.as_nanos()
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("demo_library", &specs(), &args)?;
    let p = &rt.params;
    let library_path = p.str("library")?;
    let base_frame = p.str("base_frame")?;
    let look_timeout = p.f64("look_timeout")?;
    let state_sync = Duration::from_secs_f64(p.f64("state_sync_timeout")?);
    let prefilter = usize::try_from(p.int("prefilter")?).unwrap_or(0);
    let camera_topic = p.str("camera_topic")?;
    let rope_service = p.str("rope_service")?;
    let config = RecorderConfig {
        gripper_joints: p.str_array("gripper_joints")?,
        tool_frames: p.str_array("tool_frames")?,
        arms: p.str_array("arms")?,
        arm_prefixes: p.str_array("arm_prefixes")?,
        closed_below: p.f64("gripper_closed_below")?,
        min_interval_ns: match p.f64("max_record_rate")? {
            hz if hz > 0.0 => (1e9 / hz) as i64,
            _ => 0,
        },
        ..RecorderConfig::default()
    };
    let mut recorder = Recorder::new(config.clone()).map_err(|e| RuntimeError::Parameter {
        message: e.to_string(),
    })?;
    let mut library: MaybeLibrary = Library::open(&library_path).map_err(|e| e.to_string());
    match &library {
        Ok(_) => log::info!("demo library {library_path}"),
        Err(e) => log::error!(
            "{e}; every request will fail until the file is fixed and the node restarted"
        ),
    }
    let mut index = NearestIndex::new(RpmParams::cost());
    // Poses are looked up again at STOP for samples whose TF came late: keep an hour.
    let tf = TfListener::start_with_cache(&mut rt.node, 3_600_000_000_000)?;

    let record_srv = rt.server::<RecordDemo>("~/record")?;
    let list_srv = rt.server::<ListDemos>("~/list")?;
    let get_srv = rt.server::<GetDemo>("~/get")?;
    let delete_srv = rt.server::<DeleteDemo>("~/delete")?;
    let find_srv = rt.server::<FindNearestDemo>("~/find_nearest")?;
    let rope_client: RopeClient = Arc::new(rt.client::<GetRopeCloud>(&rope_service)?);
    let js_sub =
        rt.subscription_as::<JointState>("/joint_states", &qos::reliable(), &qos::recording())?;
    let tf_sub = rt.subscription_as::<TFMessage>("/tf", &qos::tf(), &qos::recording())?;
    // The static transforms (latched), copied into every recording's bag so that its frame tree
    // is complete.
    let tf_static_sub = rt.subscription::<TFMessage>("/tf_static", &qos::tf_static())?;
    let camera_sub = if camera_topic.is_empty() {
        None
    } else {
        Some(rt.subscription::<PointCloud2>(&camera_topic, &qos::sensor_data())?)
    };
    log::info!("demo_library: serving ~/record, ~/list, ~/get, ~/delete, ~/find_nearest");

    let mut js_stream = Box::pin(js_sub.async_stream());
    let mut tf_stream = Box::pin(tf_sub.async_stream());
    let mut tf_static_stream = Box::pin(tf_static_sub.async_stream());
    let mut statics: Vec<TFMessage> = Vec::new();
    let mut cam_stream = camera_sub.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut record_reqs = record_srv.receive_request_stream();
    let mut list_reqs = list_srv.receive_request_stream();
    let mut get_reqs = get_srv.receive_request_stream();
    let mut delete_reqs = delete_srv.receive_request_stream();
    let mut find_reqs = find_srv.receive_request_stream();
    let (look_tx, mut look_rx) =
        tokio::sync::mpsc::unbounded_channel::<(u64, usize, Result<LookCloud, String>)>();
    let looks = LookFetcher {
        client: rope_client.clone(),
        tx: look_tx,
        timeout: look_timeout,
    };
    let mut latest_raw: Option<PointCloud2> = None;
    // The robot's state as last received: the first sample of a recording (see START below).
    let mut latest_js: Option<JointState> = None;
    let mut camera_waited = false;
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(msg) = js_stream.next() => {
                let Ok((js, _)) = msg else { continue };
                latest_js = Some(js.clone());
                on_joint_state(&mut recorder, &tf, &base_frame, js, &looks, &latest_raw);
            },
            Some(msg) = tf_stream.next() => {
                if let Ok((m, _)) = msg {
                    on_tf(&mut recorder, m);
                }
            },
            Some(msg) = tf_static_stream.next() => {
                if let Ok((m, _)) = msg {
                    statics.push(m);
                }
            },
            Some(msg) = async { match cam_stream.as_mut() { Some(s) => s.next().await, None => std::future::pending().await } } => {
                if let Ok((c, _)) = msg { latest_raw = Some(c); }
            },
            Some((take, number, r)) = look_rx.recv() => {
                match r {
                    Ok(look) => if let Err(e) = recorder.attach_look(take, number, look) { log::warn!("{e}"); },
                    Err(e) => looks.failed(&mut recorder, take, number, &e, &latest_raw),
                }
            },
            Some(req) = record_reqs.next() => {
                let Ok((id, req)) = req else { continue };
                if req.command == RecordDemoRequest::LOOK && latest_raw.is_none() && !camera_waited {
                    // The look's camera frame goes into the bag: right after start, wait for
                    // the first one (at most look_timeout, once) rather than store the look
                    // without.
                    camera_waited = true;
                    if let Some(s) = cam_stream.as_mut() {
                        match tokio::time::timeout(Duration::from_secs_f64(look_timeout), s.next()).await {
                            Ok(Some(Ok((c, _)))) => latest_raw = Some(c),
                            _ => log::warn!("LOOK: no frame on {camera_topic} within {look_timeout} s: the look is stored without its camera frame"),
                        }
                    }
                }
                if req.command == RecordDemoRequest::STOP && recorder.is_recording() {
                    // Everything the robot sent before STOP belongs to the segment: the joint
                    // states up to one published after the request arrived, then the
                    // transforms already received. (Without the wait, the robot's last state
                    // could still be on its way: a lockstep simulator publishes it with the
                    // trajectory's result, and whether it made the segment varied by run.)
                    for js in states_until_published_after(&mut js_stream, now_ns(), state_sync).await {
                        latest_js = Some(js.clone());
                        on_joint_state(&mut recorder, &tf, &base_frame, js, &looks, &latest_raw);
                    }
                    while let Some(Some(Ok((m, _)))) = tf_stream.next().now_or_never() {
                        on_tf(&mut recorder, m);
                    }
                }
                if req.command == RecordDemoRequest::START && !recorder.is_recording() {
                    // The joint states sent before START are not recorded, but the last of
                    // them is the robot's state as recording begins.
                    for js in states_until_published_after(&mut js_stream, now_ns(), state_sync).await {
                        latest_js = Some(js);
                    }
                }
                let served = std::panic::AssertUnwindSafe(handle_record(&mut recorder, &mut library, &mut index, &req, &looks, &tf, &base_frame, &latest_raw, &mut look_rx)).catch_unwind().await;
                let resp = served.unwrap_or_else(|p| {
                    // What the recorder held is not trusted after a bug: it starts over, and
                    // the library is what its last finished transaction left.
                    if let Ok(fresh) = Recorder::new(config.clone()) {
                        recorder = fresh;
                    }
                    index.invalidate();
                    RecordDemoResponse { success: false, message: panicked("record", &panic_message(&*p)), ..Default::default() }
                });
                if req.command == RecordDemoRequest::START && resp.success {
                    // The recording's first sample is the robot as it stands at START, so
                    // that the samples (every joint state, or one per `max_record_rate` period from
                    // the first) fall
                    // on the same simulated instants whether or not a joint state happened to
                    // arrive between START and the first motion.
                    if let Some(js) = latest_js.clone() {
                        on_joint_state(&mut recorder, &tf, &base_frame, js, &looks, &latest_raw);
                    }
                    for m in &statics {
                        let t = m.transforms.first().map(|x| stamp_ns(&x.header.stamp)).unwrap_or(0);
                        if let Ok(cdr) = lfd_msgs::cdr::try_to_cdr(m) {
                            recorder.record_raw(BagMessage { topic: "/tf_static".into(), type_name: "tf2_msgs/msg/TFMessage", log_time_ns: t.max(0) as u64, cdr });
                        }
                    }
                }
                if !resp.success { log::warn!("record: {}", resp.message); } else { log::info!("record: {}", resp.message); }
                if let Err(e) = record_srv.async_send_response(id, resp).await { log::error!("record: cannot reply: {e:?}"); }
            },
            Some(req) = list_reqs.next() => {
                let Ok((id, req)) = req else { continue };
                let resp = guarded(|| handle_list(&library, &req), |m| ListDemosResponse { success: false, message: panicked("list", &m), ..Default::default() });
                if let Err(e) = list_srv.async_send_response(id, resp).await { log::error!("list: cannot reply: {e:?}"); }
            },
            Some(req) = get_reqs.next() => {
                let Ok((id, req)) = req else { continue };
                let resp = guarded(|| handle_get(&library, &req, &base_frame), |m| GetDemoResponse { success: false, message: panicked("get", &m), ..Default::default() });
                if !resp.success { log::warn!("get: {}", resp.message); }
                if let Err(e) = get_srv.async_send_response(id, resp).await { log::error!("get: cannot reply: {e:?}"); }
            },
            Some(req) = delete_reqs.next() => {
                let Ok((id, req)) = req else { continue };
                let mut broke = false;
                let resp = guarded(|| handle_delete(&mut library, &mut index, &req), |m| { broke = true; DeleteDemoResponse { success: false, message: panicked("delete", &m), ..Default::default() } });
                if broke { index.invalidate(); }
                if !resp.success { log::warn!("delete: {}", resp.message); }
                if let Err(e) = delete_srv.async_send_response(id, resp).await { log::error!("delete: cannot reply: {e:?}"); }
            },
            Some(req) = find_reqs.next() => {
                let Ok((id, req)) = req else { continue };
                let mut broke = false;
                let resp = tokio::task::block_in_place(|| guarded(|| handle_find(&library, &mut index, &req, prefilter), |m| { broke = true; FindNearestDemoResponse { success: false, message: panicked("find_nearest", &m), ..Default::default() } }));
                if broke { index.invalidate(); }
                if !resp.success { log::warn!("find_nearest: {}", resp.message); }
                if let Err(e) = find_srv.async_send_response(id, resp).await { log::error!("find_nearest: cannot reply: {e:?}"); }
            },
        }
    }
    log::info!("demo_library node stopped");
    Ok(())
}

fn on_tf(recorder: &mut Recorder, m: TFMessage) {
    if recorder.is_recording() {
        let t = m
            .transforms
            .first()
            .map(|x| stamp_ns(&x.header.stamp))
            .unwrap_or(0);
        if let Ok(cdr) = lfd_msgs::cdr::try_to_cdr(&m) {
            recorder.record_raw(BagMessage {
                topic: "/tf".into(),
                type_name: "tf2_msgs/msg/TFMessage",
                log_time_ns: t.max(0) as u64,
                cdr,
            });
        }
    }
}

type LookSender = tokio::sync::mpsc::UnboundedSender<(u64, usize, Result<LookCloud, String>)>;

/// Takes the looks after releases off the receive loop: each result comes back on the
/// node's look channel as `(take, boundary number, look)`.
struct LookFetcher {
    client: RopeClient,
    tx: LookSender,
    timeout: f64,
}

impl LookFetcher {
    fn spawn(&self, take: u64, number: usize, raw: &Option<PointCloud2>) {
        let (client, tx, raw, timeout) = (
            self.client.clone(),
            self.tx.clone(),
            raw.clone(),
            self.timeout,
        );
        tokio::spawn(async move {
            let r = fetch_look(client, timeout, raw).await;
            let _ = tx.send((take, number, r));
        });
    }

    /// A look that failed: tried again while the rope is still as the release left it
    /// ([`Recorder::look_failed`]).
    fn failed(
        &self,
        recorder: &mut Recorder,
        take: u64,
        number: usize,
        why: &str,
        raw: &Option<PointCloud2>,
    ) {
        if recorder.look_failed(take, number, why) {
            log::warn!("the look after release {number} failed ({why}); trying again");
            self.spawn(take, number, raw);
        } else {
            log::warn!("the look after release {number} failed: {why}");
        }
    }
}

/// A `/joint_states` message: a sample with the tool poses from TF at its stamp (or the
/// latest), and at a release that ends a segment, a look for the next one.
#[allow(clippy::too_many_arguments)]
fn on_joint_state(
    recorder: &mut Recorder,
    tf: &TfListener,
    base_frame: &str,
    js: JointState,
    looks: &LookFetcher,
    latest_raw: &Option<PointCloud2>,
) {
    if !recorder.is_recording() {
        return;
    }
    let t = stamp_ns(&js.header.stamp);
    let tool_poses = recorder
        .config()
        .tool_frames
        .iter()
        .map(|f| {
            // Exact (interpolated) poses only; a transform that arrives after its joint
            // state is looked up again at STOP.
            tf.lookup(base_frame, f, Some(t))
                .ok()
                .map(|p| iso_to_xyzq(&p))
        })
        .collect();
    if let Ok(cdr) = lfd_msgs::cdr::try_to_cdr(&js) {
        recorder.record_raw(BagMessage {
            topic: "/joint_states".into(),
            type_name: "sensor_msgs/msg/JointState",
            log_time_ns: t.max(0) as u64,
            cdr,
        });
    }
    let boundary = recorder.on_sample(Sample {
        stamp_ns: t,
        names: js.name,
        positions: js.position,
        tool_poses,
    });
    if let Some(b) = boundary {
        log::info!(
            "release at {:.3} s: segment boundary {}; fetching the rope cloud",
            b.stamp_ns as f64 * 1e-9,
            b.number
        );
        looks.spawn(b.take, b.number, latest_raw);
    }
}

#[allow(clippy::too_many_arguments)]
async fn handle_record(
    recorder: &mut Recorder,
    library: &mut MaybeLibrary,
    index: &mut NearestIndex,
    req: &RecordDemoRequest,
    looks: &LookFetcher,
    tf: &TfListener,
    base_frame: &str,
    raw: &Option<PointCloud2>,
    look_rx: &mut tokio::sync::mpsc::UnboundedReceiver<(u64, usize, Result<LookCloud, String>)>,
) -> RecordDemoResponse {
    let lib = match library {
        Ok(l) => l,
        Err(e) => {
            return RecordDemoResponse {
                success: false,
                message: e.clone(),
                ..Default::default()
            }
        }
    };
    let reply = |recorder: &Recorder, ok: bool, message: String| RecordDemoResponse {
        success: ok,
        message,
        demo_id: recorder.demo_id().unwrap_or_default().to_string(),
        segments_recorded: recorder.segments_recorded(),
    };
    match req.command {
        RecordDemoRequest::LOOK => {
            if recorder.is_recording() {
                return reply(
                    recorder,
                    false,
                    "LOOK while recording: STOP or CANCEL the segment first".into(),
                );
            }
            let look = match fetch_look(looks.client.clone(), looks.timeout, raw.clone()).await {
                Ok(l) => l,
                Err(e) => return reply(recorder, false, format!("LOOK: {e}")),
            };
            let new_id = if req.task.is_empty() {
                Ok(String::new())
            } else {
                lib.reserve_demo_id()
            };
            let new_id = match new_id {
                Ok(id) => id,
                Err(e) => return reply(recorder, false, e.to_string()),
            };
            let n = look.points.len();
            match recorder.look(&req.task, new_id, look) {
                Ok(id) => {
                    let id = id.to_string();
                    reply(recorder, true, format!("looked: {n} rope points for {id}"))
                }
                Err(e) => reply(recorder, false, e.to_string()),
            }
        }
        RecordDemoRequest::START => match recorder.start(now_ns()) {
            Ok(()) => reply(recorder, true, "recording".into()),
            Err(e) => reply(recorder, false, e.to_string()),
        },
        RecordDemoRequest::STOP => {
            if !recorder.is_recording() {
                return reply(
                    recorder,
                    false,
                    "STOP without START: nothing is being recorded".into(),
                );
            }
            // Looks after releases still on their way (a failed one only matters if its
            // segment exists: `finish` says so, with why it failed).
            let deadline = tokio::time::Instant::now() + Duration::from_secs_f64(looks.timeout);
            while !recorder.missing_looks().is_empty() {
                match tokio::time::timeout_at(deadline, look_rx.recv()).await {
                    Ok(Some((take, number, Ok(look)))) => {
                        let _ = recorder.attach_look(take, number, look);
                    }
                    Ok(Some((take, number, Err(e)))) => {
                        looks.failed(recorder, take, number, &e, raw)
                    }
                    _ => break,
                }
            }
            let frames = recorder.config().tool_frames.clone();
            // Poses whose transforms came after their joint state: the TF listener may still be
            // taking them in, so retry exact lookups for up to a second.
            let exact = |j: usize, t: i64| {
                tf.lookup(base_frame, &frames[j], Some(t))
                    .ok()
                    .map(|p| iso_to_xyzq(&p))
            };
            for _ in 0..50 {
                if recorder.fill_missing_poses(exact) == 0 {
                    break;
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            // The newest transform stands in only for the last 100 ms of the take; elsewhere a
            // missing pose is an error.
            let tail_from = recorder.last_sample_stamp().unwrap_or(0) - 100_000_000;
            recorder.fill_missing_poses(|j, t| {
                if t < tail_from {
                    return None;
                }
                tf.lookup(base_frame, &frames[j], None)
                    .ok()
                    .map(|p| iso_to_xyzq(&p))
            });
            let rec = match recorder.finish(req.is_done, req.is_recovery, &req.note, now_ns()) {
                Ok(r) => r,
                Err(e) => return reply(recorder, false, e.to_string()),
            };
            match lib.commit(&rec) {
                Ok(stored) => {
                    index.invalidate();
                    recorder.committed(&rec);
                    let lens: Vec<String> = rec
                        .segments
                        .iter()
                        .map(|s| s.data.len().to_string())
                        .collect();
                    RecordDemoResponse {
                        success: true,
                        message: format!(
                            "stored {} segment(s) of {} ({} samples)",
                            stored.len(),
                            rec.demo_id,
                            lens.join(" + ")
                        ),
                        demo_id: rec.demo_id.clone(),
                        segments_recorded: stored.last().map_or(0, |s| s.key.index + 1),
                    }
                }
                Err(e) => {
                    // STOP again stores this take as it stands, not what arrives meanwhile.
                    recorder.hold();
                    reply(recorder, false, format!("STOP: the recording could not be stored ({e}); nothing was written; the take is held as it stood: STOP again or CANCEL"))
                }
            }
        }
        RecordDemoRequest::CANCEL => match recorder.cancel() {
            Ok(()) => reply(recorder, true, "cancelled; nothing was stored".into()),
            Err(e) => reply(recorder, false, e.to_string()),
        },
        other => reply(
            recorder,
            false,
            format!("unknown command {other} (LOOK=0, START=1, STOP=2, CANCEL=3)"),
        ),
    }
}
