//! Helpers for tests that drive nodes over real DDS: the ROS arguments of a loopback-only node
//! on a test domain, a test process's own node, node processes, clients and publishers by
//! full name. (Tests run inside a private network namespace; see the README.)

use std::path::Path;

use ros2_client::{
    Client, Message, MessageTypeName, Name, Node, Publisher, QosProfile, ServiceMapping,
    ServiceTypeName,
};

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
    let args = RosArgs::parse(ros_args(domain))?;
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

fn split(full: &str) -> Result<Name, RuntimeError> {
    let (ns, base) = full.rsplit_once('/').unwrap_or(("", full));
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| RuntimeError::Ros(format!("invalid name {full:?}: {e:?}")))
}

/// A client of the service `full_name` (e.g. `/demo_library/record`) of type
/// `package/srv/ty`, enhanced mapping, ROS 2 service QoS.
///
/// # Errors
/// An invalid name or the client cannot be created.
pub fn client<Q, R>(
    node: &mut Node,
    full_name: &str,
    package: &str,
    ty: &str,
) -> Result<Client<Q, R>, RuntimeError>
where
    Q: Message + Clone + 'static,
    R: Message + 'static,
{
    node.create_client::<Q, R>(
        ServiceMapping::Enhanced,
        &split(full_name)?,
        &ServiceTypeName::new(package, ty),
        crate::qos::services(),
        crate::qos::services(),
    )
    .map_err(ros_err("cannot create the client"))
}

/// A publisher on the topic `full_name` of type `package/msg/ty` with `qos`.
///
/// # Errors
/// An invalid name or the topic or publisher cannot be created.
pub fn publisher<M: Message>(
    node: &mut Node,
    full_name: &str,
    package: &str,
    ty: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, RuntimeError> {
    let topic = node
        .create_topic(&split(full_name)?, MessageTypeName::new(package, ty), qos)
        .map_err(ros_err("cannot create the topic"))?;
    node.create_publisher::<M>(&topic, Some(qos.clone()))
        .map_err(ros_err("cannot create the publisher"))
}

/// A publisher that can wait until every matched reliable subscriber has acknowledged what it
/// wrote (a ROS 2 publisher does not expose this). Tests use it to know that a burst of
/// messages has reached the node's reader before they send the request that consumes them,
/// rather than waiting some time and hoping.
pub struct AckedPublisher<M: serde::Serialize + std::fmt::Debug> {
    writer: rustdds::no_key::DataWriterCdr<M>,
}

impl<M: serde::Serialize + std::fmt::Debug> AckedPublisher<M> {
    /// A reliable publisher on the topic `full_name` of type `package/msg/ty` with `qos`, in
    /// the participant of `context`.
    ///
    /// # Errors
    /// An invalid name, or the topic, DDS publisher or writer cannot be created.
    pub fn new(
        context: &ros2_client::Context,
        node: &Node,
        full_name: &str,
        package: &str,
        ty: &str,
        qos: &QosProfile,
    ) -> Result<Self, RuntimeError> {
        let topic = node
            .create_topic(&split(full_name)?, MessageTypeName::new(package, ty), qos)
            .map_err(ros_err("cannot create the topic"))?;
        let dds_qos = rustdds::QosPolicies::from(qos.clone());
        let writer = context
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
