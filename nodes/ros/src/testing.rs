//! Helpers for tests that drive nodes over real DDS: the ROS arguments of a loopback-only node
//! on a test domain, a test process's own node, node processes, and a publisher that waits
//! for its subscribers' acknowledgments. (Tests run inside a private network namespace; see the README.)

use std::path::Path;

use ros2_client::QosProfile;

use crate::error::{ros_err, RuntimeError};
use crate::node::NodeRuntime;
use crate::params::RosArgs;
use crate::process::NodeProcess;

/// `--ros-args -p loopback_only:=true -p domain_id:=DOMAIN -p log_level:=warn`.
pub fn ros_args(domain: u32) -> Vec<String> {
    [
        "--ros-args".to_string(),
        "-p".into(),
        "loopback_only:=true".into(),
        "-p".into(),
        format!("domain_id:={domain}"),
        "-p".into(),
        "log_level:=warn".into(),
    ]
    .to_vec()
}

/// The test process's own node `name` on `domain`, loopback only.
///
/// # Errors
/// The node cannot be created.
pub fn test_node(name: &str, domain: u32) -> Result<NodeRuntime, RuntimeError> {
    test_node_with(name, domain, &[])
}

/// As [`test_node`], with `extra` ROS arguments after [`ros_args`] (e.g. `-p`,
/// `service_mapping:=cyclone`).
///
/// # Errors
/// The node cannot be created.
pub fn test_node_with(
    name: &str,
    domain: u32,
    extra: &[&str],
) -> Result<NodeRuntime, RuntimeError> {
    let mut a = ros_args(domain);
    a.extend(extra.iter().map(|s| s.to_string()));
    let args = RosArgs::parse(a)?;
    NodeRuntime::start(name, &[], &args)
}

/// The tokio runtime a test's client side runs on (two worker threads, timers and I/O).
///
/// # Errors
/// The runtime cannot be built.
pub fn runtime() -> std::io::Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
}

/// Starts the node binary `bin` on `domain` (loopback only) with `extra` ROS arguments
/// (`-p name:=value`, `-r __node:=NAME`, ...) after [`ros_args`].
///
/// # Errors
/// The binary cannot be started.
pub fn spawn_node(bin: &Path, domain: u32, extra: &[String]) -> std::io::Result<NodeProcess> {
    let mut a = ros_args(domain);
    a.extend(extra.iter().cloned());
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    NodeProcess::spawn(bin, &refs, &[])
}

/// A publisher that can wait until every matched reliable subscriber has acknowledged what it
/// wrote (a ROS 2 publisher does not expose this). Tests use it to know that a burst of
/// messages has reached the node's reader before they send the request that consumes them,
/// rather than waiting some time and hoping.
pub struct AckedPublisher<M: serde::Serialize + std::fmt::Debug> {
    writer: rustdds::no_key::DataWriterCdr<M>,
}

impl<M: serde::Serialize + std::fmt::Debug> AckedPublisher<M> {
    /// A reliable publisher on the topic `name` with `qos`, in the participant of `rt`.
    ///
    /// # Errors
    /// An invalid name, or the topic, DDS publisher or writer cannot be created.
    pub fn new(rt: &mut NodeRuntime, name: &str, qos: &QosProfile) -> Result<Self, RuntimeError>
    where
        M: crate::Msg,
    {
        let topic = rt.topic::<M>(name, qos)?;
        let dds_qos = rustdds::QosPolicies::from(qos.clone());
        let writer = rt
            .context
            .domain_participant()
            .create_publisher(&dds_qos)
            .map_err(ros_err("cannot create the DDS publisher"))?
            .create_datawriter_no_key_cdr::<M>(&topic, Some(dds_qos))
            .map_err(ros_err("cannot create the writer"))?;
        Ok(Self { writer })
    }

    /// Waits until `count` subscribers have matched (volatile topics drop what is sent
    /// before; with several nodes on a topic, the first match says nothing about the others).
    ///
    /// # Arguments
    /// * `count` - how many matched readers to wait for.
    pub async fn wait_for_subscriptions(&self, count: usize) {
        use futures::StreamExt;
        use rustdds::StatusEvented;
        // The writer's status events are queued from its creation: a match that happened
        // before this call is still read here.
        let mut status = self.writer.as_async_status_stream();
        while let Some(e) = status.next().await {
            if let rustdds::DataWriterStatus::PublicationMatched { current, .. } = e {
                if current.count() >= count as i32 {
                    return;
                }
            }
        }
    }

    /// Publishes `message`, with the source timestamp a ROS 2 publisher gives it (now).
    ///
    /// # Errors
    /// The writer failed.
    pub async fn publish(&self, message: M) -> Result<(), RuntimeError> {
        self.writer
            .async_write(message, Some(rustdds::Timestamp::now()))
            .await
            .map_err(|e| RuntimeError::Ros(format!("publish: {e:?}")))
    }

    /// Waits until every matched reliable subscriber has acknowledged everything written so
    /// far (then it is in the subscriber's reader, ready to be taken).
    ///
    /// # Errors
    /// The writer failed.
    pub async fn wait_for_acknowledgments(&self) -> Result<(), RuntimeError> {
        self.writer
            .async_wait_for_acknowledgments()
            .await
            .map(|_| ())
            .map_err(|e| RuntimeError::Ros(format!("wait for acknowledgments: {e:?}")))
    }
}

/// A DDS domain id for one test's nodes that no other running test process holds and that
/// this process has not handed out before, so that test binaries run side by side (a parallel
/// runner, two checkouts) never hear each other's nodes.
///
/// Each id is leased by an exclusive lock (`flock`) on a file in `$TMPDIR/lfd-test-domains/`,
/// held open until this process exits; the kernel lets the lock go with the process, so a lease
/// never outlives its holder and two tests can never take the same id, not even two threads of
/// one process racing for the same free id. Ids are 100 to 232.
///
/// # Errors
/// The lease folder cannot be written, or every id is leased.
pub fn domain_id() -> std::io::Result<u32> {
    use std::sync::Mutex;
    /// The lease files this process holds: their locks last as long as they stay open.
    static HELD: Mutex<Vec<std::fs::File>> = Mutex::new(Vec::new());
    let dir = std::env::temp_dir().join("lfd-test-domains");
    std::fs::create_dir_all(&dir)?;
    for id in 100..=232u32 {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(dir.join(id.to_string()))?;
        match file.try_lock() {
            Ok(()) => {
                HELD.lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .push(file);
                return Ok(id);
            }
            Err(std::fs::TryLockError::WouldBlock) => continue,
            Err(std::fs::TryLockError::Error(e)) => return Err(e),
        }
    }
    Err(std::io::Error::other(
        "every test DDS domain id (100 to 232) is leased by a running process",
    ))
}
