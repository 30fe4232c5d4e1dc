//! The `perception` node: extracts the rope from every camera frame (paper §5), publishes it
//! on `~/rope_cloud` (sensor_msgs/PointCloud2 XYZ in the base frame, reliable) and serves
//! `~/get_rope_cloud` (lfd_msgs/srv/GetRopeCloud), which answers with the rope of the first
//! frame that arrives after the request.
//!
//! ```text
//! perception_node [--help-params] [--ros-args --params-file config/perception.yaml -p name:=value]
//! ```

use std::process::ExitCode;
use std::time::{Duration, Instant};

use futures::{FutureExt, StreamExt};
use lfd_msgs::lfd::{GetRopeCloud, GetRopeCloudResponse};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_perception::node::{params_from, process_frame, specs, FrameResult};
use lfd_ros::ros2_client::RmwRequestId;
use lfd_ros::tf::TfError;
use lfd_ros::tf_listener::TfListener;
use lfd_ros::{qos, NodeRuntime, RosArgs, RuntimeError};

fn main() -> ExitCode {
    lfd_ros::run_node(
        "perception_node",
        "rope clouds from RGB-D camera frames by colour filtering",
        &specs(),
        run,
    )
}

struct Waiter {
    id: RmwRequestId,
    deadline: Instant,
    timeout: f64,
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("perception", &specs(), &args)?;
    let filters = params_from(&rt.params)?;
    let base_frame = rt.params.str("base_frame")?;
    let input = rt.params.str("input_topic")?;
    let default_wait = rt.params.f64("wait_timeout")?;
    let input_name = rt.name(&input)?;
    let out_name = rt.private_name("rope_cloud")?;
    let srv_name = rt.private_name("get_rope_cloud")?;
    let tf = TfListener::start(&mut rt.node)?;
    let frames = rt.subscription::<PointCloud2>(&input, &qos::sensor_data())?;
    let rope_pub = rt.publisher::<PointCloud2>("~/rope_cloud", &qos::reliable())?;
    let server = rt.server::<GetRopeCloud>("~/get_rope_cloud")?;
    log::info!(
        "perception: {} -> {out_name:?} in '{base_frame}', serving {srv_name:?}",
        input_name
    );

    let mut frame_stream = Box::pin(frames.async_stream());
    let mut requests = server.receive_request_stream();
    let mut waiters: Vec<Waiter> = Vec::new();
    let mut frames_seen = 0u64;
    // Why the last frame could not be used, while the TF tree lacks the base frame.
    let mut no_tf_yet: Option<String> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            frame = frame_stream.next() => match frame {
                Some(Ok((cloud, _))) => {
                    frames_seen += 1;
                    let at = cloud.header.stamp.as_nanos();
                    let source = cloud.header.frame_id.clone();
                    let t = match tf.lookup(&base_frame, &source, (at > 0).then_some(at)) {
                        Ok(t) => Ok(t),
                        // A camera frame newer than the last transform: the latest one.
                        Err(_) => tf.lookup(&base_frame, &source, None),
                    };
                    // At start-up the camera can be heard before any transform: the base frame
                    // is not in the TF tree yet. Requests then wait for a later frame (until
                    // their deadline) instead of failing on this one.
                    if let Err(RuntimeError::Tf(TfError::UnknownFrame(f))) = &t {
                        if *f == base_frame {
                            no_tf_yet = Some(format!("no transform from '{source}' to '{base_frame}': the TF tree has no frame \"{base_frame}\" yet"));
                            log::debug!("frame {frames_seen}: no TF yet");
                            continue;
                        }
                    }
                    no_tf_yet = None;
                    let t = t.map_err(|e| e.to_string());
                    let result = tokio::task::block_in_place(|| process_frame(&cloud, t, &base_frame, &filters));
                    match &result {
                        FrameResult::Rope(msg, _) => {
                            if let Err(e) = rope_pub.async_publish(msg.clone()).await {
                                log::warn!("cannot publish the rope cloud: {e:?}");
                            }
                        }
                        FrameResult::Failed(m) => log::debug!("frame {frames_seen}: {m}"),
                    }
                    let resp = result.response();
                    for w in waiters.drain(..) {
                        if let Err(e) = server.async_send_response(w.id, resp.clone()).await {
                            log::error!("get_rope_cloud: cannot send the response: {e:?}");
                        }
                    }
                }
                Some(Err(e)) => log::warn!("unreadable camera frame: {e:?}"),
                None => break,
            },
            req = requests.next() => match req {
                Some(Ok((id, req))) => {
                    // Frames already waiting in the reader's queue were taken before the
                    // request: skip them, so the answer shows the scene as it is now (the
                    // last moving frames of a trajectory that has just ended can still be
                    // queued behind one being processed).
                    let mut skipped = 0;
                    while let Some(Some(_)) = frame_stream.next().now_or_never() {
                        skipped += 1;
                    }
                    if skipped > 0 {
                        log::debug!("get_rope_cloud: skipped {skipped} frame(s) queued before the request");
                    }
                    let timeout = if req.timeout > 0.0 && req.timeout.is_finite() { req.timeout.min(600.0) } else { default_wait };
                    waiters.push(Waiter { id, deadline: Instant::now() + Duration::from_secs_f64(timeout), timeout });
                }
                Some(Err(e)) => log::warn!("get_rope_cloud: unreadable request: {e:?}"),
                None => break,
            },
            _ = tick.tick() => {
                let now = Instant::now();
                let (late, wait): (Vec<Waiter>, Vec<Waiter>) = waiters.drain(..).partition(|w| w.deadline <= now);
                waiters = wait;
                for w in late {
                    let resp = GetRopeCloudResponse {
                        success: false,
                        message: match &no_tf_yet {
                            Some(why) => format!("{why} (waited {:.2} s)", w.timeout),
                            None => format!(
                                "no camera frame on {input_name} within {:.2} s ({frames_seen} frames received since start)",
                                w.timeout
                            ),
                        },
                        ..Default::default()
                    };
                    log::warn!("get_rope_cloud: {}", resp.message);
                    if let Err(e) = server.async_send_response(w.id, resp).await {
                        log::error!("get_rope_cloud: cannot send the response: {e:?}");
                    }
                }
            }
        }
    }
    log::info!("perception node stopped");
    Ok(())
}
