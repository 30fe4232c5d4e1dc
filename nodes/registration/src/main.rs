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
use lfd_msgs::lfd::{RegisterClouds, TransferTrajectory};
use lfd_msgs::visualization_msgs::MarkerArray;
use lfd_registration::node::{handle_register, handle_transfer, markers, RegistrationRecord};
use lfd_ros::pace::Pacer;
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, RosArgs, RuntimeError};

fn specs() -> Vec<ParamSpec> {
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

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("registration", &specs(), &args)?;
    if rt.params.bool("print_parameters")? {
        let json =
            serde_json::to_string(&rt.params).map_err(|e| RuntimeError::Ros(e.to_string()))?;
        println!("parameters: {json}");
    }
    let mapping = rt.config.service_mapping;
    let register_name = rt.private_name("register_clouds")?;
    let transfer_name = rt.private_name("transfer_trajectory")?;
    let register = rt.server::<RegisterClouds>("~/register_clouds")?;
    let transfer = rt.server::<TransferTrajectory>("~/transfer_trajectory")?;
    let marker_pub = rt.publisher::<MarkerArray>("~/markers", &qos::latched())?;
    let mut pacer = Pacer::new(Duration::from_millis(20));
    log::info!("serving {register_name:?} and {transfer_name:?} ({mapping:?} service mapping)");

    let mut register_requests = register.receive_request_stream();
    let mut transfer_requests = transfer.receive_request_stream();
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    loop {
        let record: Option<RegistrationRecord> = tokio::select! {
            _ = &mut shutdown => break,
            req = register_requests.next() => match req {
                Some(Ok((id, req))) => {
                    let (resp, record) = tokio::task::block_in_place(|| handle_register(&req));
                    if !resp.success {
                        log::warn!("register_clouds: {}", resp.message);
                    }
                    if let Err(e) = register.async_send_response(id, resp).await {
                        log::error!("register_clouds: cannot send the response: {e:?}");
                    }
                    record
                }
                Some(Err(e)) => {
                    log::warn!("register_clouds: unreadable request: {e:?}");
                    None
                }
                None => break,
            },
            req = transfer_requests.next() => match req {
                Some(Ok((id, req))) => {
                    let (resp, record) = tokio::task::block_in_place(|| handle_transfer(&req));
                    if !resp.success {
                        log::warn!("transfer_trajectory: {}", resp.message);
                    }
                    if let Err(e) = transfer.async_send_response(id, resp).await {
                        log::error!("transfer_trajectory: cannot send the response: {e:?}");
                    }
                    record
                }
                Some(Err(e)) => {
                    log::warn!("transfer_trajectory: unreadable request: {e:?}");
                    None
                }
                None => break,
            },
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
