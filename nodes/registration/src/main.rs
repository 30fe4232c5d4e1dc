//! The `registration` node: serves `~/register_clouds` (lfd_msgs/srv/RegisterClouds) and
//! `~/transfer_trajectory` (lfd_msgs/srv/TransferTrajectory), and publishes the picture of
//! the last registration on `~/markers` (visualization_msgs/MarkerArray, latched).
//!
//! ```text
//! registration_node [--help-params] [--ros-args --params-file config/registration.yaml -p name:=value]
//! ```

use std::process::ExitCode;
use std::time::Duration;

use futures::StreamExt;
use lfd_msgs::lfd::{
    RegisterClouds, RegisterCloudsRequest, RegisterCloudsResponse, TransferTrajectory,
    TransferTrajectoryRequest, TransferTrajectoryResponse,
};
use lfd_msgs::visualization_msgs::MarkerArray;
use lfd_registration::fit::MAX_DENSE_POINTS;
use lfd_registration::node::{
    handle_register, handle_transfer, markers, refuse_register, refuse_transfer, Limits,
    RegistrationRecord,
};
use lfd_ros::pace::Pacer;
use lfd_ros::ros2_client::RmwRequestId;
use lfd_ros::workers::{max_concurrent_spec, panicked, Workers};
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, RosArgs, RuntimeError};

fn specs() -> Vec<ParamSpec> {
    let d = Limits::default();
    vec![
        ParamSpec::new(
            "publish_markers",
            ParamValue::Bool(true),
            "publish the last registration as a MarkerArray on ~/markers",
        ),
        ParamSpec::new(
            "print_parameters",
            ParamValue::Bool(false),
            "print the resolved parameters as one JSON line on stdout at start",
        ),
        ParamSpec::new(
            "max_points",
            ParamValue::Integer(d.max_points as i64),
            "largest cloud a request may send, in points after its voxel grid (params.voxel); larger ones are refused at once (time grows as n^3, memory as n^2: 2,000 points take about 10 s and 0.3 GB)",
        )
        .range(5.0, MAX_DENSE_POINTS as f64),
        ParamSpec::new(
            "max_poses",
            ParamValue::Integer(d.max_poses as i64),
            "most poses one TransferTrajectory request may send, all trajectories together",
        )
        .range(1.0, 1e7),
        max_concurrent_spec(),
    ]
}

fn main() -> ExitCode {
    lfd_ros::run_node(
        "registration",
        "TPS-RPM registration and trajectory transfer services",
        &specs(),
        run,
    )
}

/// A request taken, waiting for a worker (boxed: the requests are large and unequal).
enum Job {
    Register(RmwRequestId, Box<RegisterCloudsRequest>),
    Transfer(RmwRequestId, Box<TransferTrajectoryRequest>),
}

/// A request served, its reply not yet sent (boxed, as [`Job`]).
enum Served {
    Register(
        RmwRequestId,
        Box<(RegisterCloudsResponse, Option<RegistrationRecord>)>,
    ),
    Transfer(
        RmwRequestId,
        Box<(TransferTrajectoryResponse, Option<RegistrationRecord>)>,
    ),
}

impl Job {
    /// Serves the request (on a blocking-pool thread: a registration takes up to seconds).
    fn serve(self, limits: &Limits) -> Served {
        match self {
            Job::Register(id, req) => Served::Register(id, Box::new(handle_register(&req, limits))),
            Job::Transfer(id, req) => Served::Transfer(id, Box::new(handle_transfer(&req, limits))),
        }
    }

    /// The reply should [`Job::serve`] panic: `success: false`, the panic named.
    fn on_panic(&self) -> impl FnOnce(String) -> Served + Send + 'static {
        let (id, register) = match self {
            Job::Register(id, _) => (*id, true),
            Job::Transfer(id, _) => (*id, false),
        };
        move |m| {
            if register {
                let message = panicked("register_clouds", &m);
                let resp = RegisterCloudsResponse {
                    success: false,
                    message,
                    ..Default::default()
                };
                Served::Register(id, Box::new((resp, None)))
            } else {
                let message = panicked("transfer_trajectory", &m);
                let resp = TransferTrajectoryResponse {
                    success: false,
                    message,
                    ..Default::default()
                };
                Served::Transfer(id, Box::new((resp, None)))
            }
        }
    }
}

fn int_param(rt: &NodeRuntime, name: &str) -> Result<usize, RuntimeError> {
    let v = rt.params.int(name)?;
    usize::try_from(v)
        .map_err(|_| RuntimeError::Ros(format!("parameter {name} = {v} must be >= 0")))
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("registration", &specs(), &args)?;
    if rt.params.bool("print_parameters")? {
        let json =
            serde_json::to_string(&rt.params).map_err(|e| RuntimeError::Ros(e.to_string()))?;
        println!("parameters: {json}");
    }
    let limits = Limits {
        max_points: int_param(&rt, "max_points")?,
        max_poses: int_param(&rt, "max_poses")?,
    };
    // Requests are taken as they come and served on the blocking pool, `max_concurrent` at a
    // time: a long registration never keeps the node from taking (and queueing) the next one.
    let mut workers: Workers<Served> = Workers::from_params(&rt.params)?;
    let mapping = rt.config.service_mapping;
    let register_name = rt.private_name("register_clouds")?;
    let transfer_name = rt.private_name("transfer_trajectory")?;
    let register = rt.server::<RegisterClouds>("~/register_clouds")?;
    let transfer = rt.server::<TransferTrajectory>("~/transfer_trajectory")?;
    let marker_pub = rt.publisher::<MarkerArray>("~/markers", &qos::latched())?;
    let mut pacer = Pacer::new(Duration::from_millis(20));
    log::info!(
        "serving {register_name:?} and {transfer_name:?} ({mapping:?} service mapping; up to {} points per cloud, {} poses per request, {} at once)",
        limits.max_points,
        limits.max_poses,
        workers.limit()
    );

    let mut register_requests = register.receive_request_stream();
    let mut transfer_requests = transfer.receive_request_stream();
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    loop {
        let served: Served = tokio::select! {
            _ = &mut shutdown => break,
            req = register_requests.next() => match req {
                // Refused at once when over a limit or when the queue is full; else queued.
                Some(Ok((id, req))) => match refuse_register(&req, &limits).or_else(|| workers.busy()) {
                    Some(message) => {
                        let resp = RegisterCloudsResponse { success: false, message, ..Default::default() };
                        Served::Register(id, Box::new((resp, None)))
                    }
                    None => {
                        let job = Job::Register(id, Box::new(req));
                        let on_panic = job.on_panic();
                        workers.push(move || job.serve(&limits), on_panic);
                        continue;
                    }
                },
                Some(Err(e)) => {
                    log::warn!("register_clouds: unreadable request: {e:?}");
                    continue;
                }
                None => break,
            },
            req = transfer_requests.next() => match req {
                Some(Ok((id, req))) => match refuse_transfer(&req, &limits).or_else(|| workers.busy()) {
                    Some(message) => {
                        let resp = TransferTrajectoryResponse { success: false, message, ..Default::default() };
                        Served::Transfer(id, Box::new((resp, None)))
                    }
                    None => {
                        let job = Job::Transfer(id, Box::new(req));
                        let on_panic = job.on_panic();
                        workers.push(move || job.serve(&limits), on_panic);
                        continue;
                    }
                },
                Some(Err(e)) => {
                    log::warn!("transfer_trajectory: unreadable request: {e:?}");
                    continue;
                }
                None => break,
            },
            done = workers.next() => match done {
                Ok(served) => served,
                // Only when the runtime cancels a job (a handler's panic is its reply).
                Err(e) => {
                    log::error!("a request's worker failed: {e}");
                    continue;
                }
            },
        };
        let record = match served {
            Served::Register(id, served) => {
                let (resp, record) = *served;
                if !resp.success {
                    log::warn!("register_clouds: {}", resp.message);
                }
                if let Err(e) = register.async_send_response(id, resp).await {
                    log::error!("register_clouds: cannot send the response: {e:?}");
                }
                record
            }
            Served::Transfer(id, served) => {
                let (resp, record) = *served;
                if !resp.success {
                    log::warn!("transfer_trajectory: {}", resp.message);
                }
                if let Err(e) = transfer.async_send_response(id, resp).await {
                    log::error!("transfer_trajectory: cannot send the response: {e:?}");
                }
                record
            }
        };
        let publish = matches!(rt.param("publish_markers"), Some(ParamValue::Bool(true)));
        if let (Some(rec), true) = (record, publish) {
            let stamp = rt.node.time_now();
            let msg = markers(&rec, lfd_ros::node::to_time(stamp));
            pacer.wait().await;
            if let Err(e) = marker_pub.async_publish(msg).await {
                log::warn!("cannot publish markers: {e:?}");
            }
        }
    }
    log::info!("registration node stopped");
    Ok(())
}
