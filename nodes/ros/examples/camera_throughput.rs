//! How many Kinect-size clouds (640 × 480 XYZRGB, 9.8 MB each) get through DDS on loopback:
//! a talker and a listener, two DDS participants in one process, the camera topic at 10 Hz for
//! 10 s, best effort (`sensor_data`, what a camera driver offers) and then reliable. Prints
//! the delivered fraction, the throughput and the latency of each.
//!
//! ```text
//! unshare -rn bash -c 'bash scripts/lo-up && cargo run -p lfd_ros --example camera_throughput [-- SECONDS RATE_HZ]'
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

use futures::StreamExt;
use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_ros::cloud2::{encode, EncodeOptions};
use lfd_ros::qos;
use lfd_ros::ros2_client::QosProfile;
use lfd_ros::testing::{domain_id, runtime, test_node, AckedPublisher};

/// A 640 × 480 XYZRGB cloud (point step 32, as PCL and openni2_camera lay it out).
fn camera_cloud() -> PointCloud2 {
    let (w, h) = (640usize, 480usize);
    let points: Vec<[f64; 3]> = (0..w * h)
        .map(|k| {
            let (u, v) = ((k % w) as f64, (k / w) as f64);
            [(u - 320.0) * 1e-3, (v - 240.0) * 1e-3, 1.0 + 1e-4 * u]
        })
        .collect();
    let rgb: Vec<[u8; 3]> = (0..w * h).map(|k| [(k % 251) as u8, 128, 64]).collect();
    let header = Header {
        stamp: Time::default(),
        frame_id: "head_mount_kinect_rgb_optical_frame".into(),
    };
    let mut c = encode(header, &points, Some(&rgb), EncodeOptions::default()).unwrap();
    c.height = h as u32;
    c.width = w as u32;
    c.row_step = c.point_step * w as u32;
    c
}

fn now() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time::from_nanos(d.as_nanos() as i64)
}

fn run(name: &str, profile: &QosProfile, seconds: f64, rate: f64) {
    let domain = domain_id().unwrap();
    let mut listener_rt = test_node("camera_listener", domain).unwrap();
    let sub = listener_rt
        .subscription::<PointCloud2>("/camera/points", profile)
        .unwrap();
    let mut talker_rt = test_node("camera_talker", domain).unwrap();
    let publisher =
        AckedPublisher::<PointCloud2>::new(&mut talker_rt, "/camera/points", profile).unwrap();
    let rt = runtime().unwrap();
    let template = camera_cloud();
    let bytes = template.data.len();
    let n = (seconds * rate).round() as usize;
    let listen = rt.spawn(async move {
        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        let mut latencies_ms = Vec::new();
        let mut first_last: Option<(Instant, Instant)> = None;
        while let Ok(Some(next)) = tokio::time::timeout(Duration::from_secs(3), stream.next()).await
        {
            if let Ok((m, _)) = next {
                let sent = m.header.stamp.as_nanos();
                latencies_ms.push((now().as_nanos() - sent) as f64 * 1e-6);
                let t = Instant::now();
                first_last = Some(first_last.map_or((t, t), |(a, _)| (a, t)));
            }
        }
        (latencies_ms, first_last)
    });
    rt.block_on(async {
        // Discovery: the listener has matched before the first frame.
        publisher.wait_for_subscriptions(1).await;
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate));
        for _ in 0..n {
            tick.tick().await;
            let mut m = template.clone();
            m.header.stamp = now();
            let _ = publisher.publish(m).await;
        }
    });
    let (mut latencies_ms, first_last) = rt.block_on(listen).unwrap();
    let got = latencies_ms.len();
    latencies_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        latencies_ms
            .get(((got as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let span = first_last.map_or(0.0, |(a, b)| (b - a).as_secs_f64());
    let mb_s = if span > 0.0 {
        (got.saturating_sub(1) * bytes) as f64 / span / 1e6
    } else {
        f64::NAN
    };
    println!(
        "{name}: {got} of {n} clouds of {bytes} bytes delivered ({:.1} %), {mb_s:.0} MB/s, latency median {:.0} ms, 95th percentile {:.0} ms",
        100.0 * got as f64 / n as f64,
        pct(0.5),
        pct(0.95),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let rate: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    println!("{rate} Hz for {seconds} s, on loopback");
    run(
        "best effort (sensor_data)",
        &qos::sensor_data(),
        seconds,
        rate,
    );
    run("reliable (keep last 10)", &qos::reliable(), seconds, rate);
}
