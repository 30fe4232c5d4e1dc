//! `pcd_publisher`: publishes a PCD file as `sensor_msgs/PointCloud2` (like pcl_ros's
//! `pcd_to_pointcloud`), latched once or repeatedly at a rate.
//!
//! ```text
//! pcd_publisher --ros-args -p file:=cloud.pcd [-p topic:=cloud] [-p frame_id:=base_footprint] [-p rate:=0.0]
//! ```

use std::process::ExitCode;
use std::time::Duration;

use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_ros::cloud2::{encode, EncodeOptions};
use lfd_ros::pace::Pacer;
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, RosArgs, RuntimeError};

fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new(
            "file",
            ParamValue::String(String::new()),
            "PCD file to publish (required)",
        ),
        ParamSpec::new("topic", ParamValue::String("cloud".into()), "output topic"),
        ParamSpec::new(
            "frame_id",
            ParamValue::String("base_footprint".into()),
            "frame of the points (the cloud's header.frame_id)",
        ),
        ParamSpec::new(
            "rate",
            ParamValue::Double(0.0),
            "publications per second; 0 = once, latched (transient local)",
        )
        .range(0.0, 1000.0),
    ]
}

fn main() -> ExitCode {
    lfd_ros::run_node(
        "pcd_publisher",
        "publish a PCD file as sensor_msgs/PointCloud2",
        &specs(),
        run,
    )
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut node = NodeRuntime::start("pcd_publisher", &specs(), &args)?;
    let file = node.params.str("file")?;
    if file.is_empty() {
        return Err(RuntimeError::Parameter {
            message: "parameter 'file' is required (-p file:=cloud.pcd)".into(),
        });
    }
    let cloud = lfd_cloud::read_pcd(&file).map_err(|e| RuntimeError::Parameter {
        message: format!("parameter 'file': {e}"),
    })?;
    let header = Header {
        stamp: lfd_ros::node::to_time(node.node.time_now()),
        frame_id: node.params.str("frame_id")?,
    };
    let msg = encode(
        header,
        &cloud.points,
        cloud.rgb.as_deref(),
        EncodeOptions::default(),
    )?;
    let rate = node.params.f64("rate")?;
    let topic_name = node.params.str("topic")?;
    let profile = if rate > 0.0 {
        qos::sensor_data()
    } else {
        qos::latched()
    };
    let publisher = node.publisher::<PointCloud2>(&topic_name, &profile)?;
    log::info!(
        "publishing {} points of {file} on {topic_name:?}",
        cloud.points.len()
    );
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    if rate <= 0.0 {
        publisher
            .async_publish(msg)
            .await
            .map_err(|e| RuntimeError::Ros(format!("publish failed: {e:?}")))?;
        // Stay up so late subscribers get the latched sample.
        shutdown.await;
        return Ok(());
    }
    let mut pacer = Pacer::new(Duration::from_secs_f64(1.0 / rate));
    loop {
        tokio::select! {
            _ = &mut shutdown => return Ok(()),
            _ = pacer.wait() => {
                let mut m = msg.clone();
                m.header.stamp = lfd_ros::node::to_time(node.node.time_now());
                if let Err(e) = publisher.async_publish(m).await {
                    log::warn!("publish failed: {e:?}");
                }
            }
        }
    }
}
