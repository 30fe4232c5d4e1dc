//! Typed creation of a node's ROS 2 entities: servers, clients, action servers and clients,
//! publishers and subscriptions, keyed on the `lfd_msgs` type traits.
//!
//! The type name on the wire comes from the message type ([`RosService::TYPE`],
//! [`RosAction::TYPE`], [`RosMessage::TYPE`]), never from a string written at the call site,
//! and the request/reply mapping of services and actions is the node's `service_mapping`
//! parameter. Names are written as users write them (see [`NodeRuntime::name`]): absolute
//! (`/joint_states`), relative to the namespace, or private (`~/register_clouds`).
//!
//! ```no_run
//! # fn f(rt: &mut lfd_ros::NodeRuntime) -> Result<(), lfd_ros::RuntimeError> {
//! use lfd_msgs::lfd::{ExecuteTask, GetRopeCloud, RegisterClouds};
//! let server = rt.server::<RegisterClouds>("~/register_clouds")?;
//! let client = rt.client::<GetRopeCloud>("/perception/get_rope_cloud")?;
//! let actions = rt.action_server::<ExecuteTask>("~/execute_task")?;
//! # Ok(()) }
//! ```

use lfd_msgs::{RosAction, RosMessage, RosService};
use ros2_client::action::{ActionClient, AsyncActionServer};
use ros2_client::{
    ActionTypeName, Client, Message, MessageTypeName, Publisher, QosProfile, Server,
    ServiceTypeName, Subscription,
};

use crate::error::RuntimeError;
use crate::node::NodeRuntime;
use crate::qos;

/// A message type that can be sent over ROS 2: an `lfd_msgs` type that ros2-client can
/// serialize (every `lfd_msgs` type, with its default `ros2` feature).
pub trait Msg: RosMessage + Message + 'static {}
impl<T: RosMessage + Message + 'static> Msg for T {}

/// The server of service `S`.
pub type ServerOf<S> = Server<<S as RosService>::Request, <S as RosService>::Response>;
/// A client of service `S`.
pub type ClientOf<S> = Client<<S as RosService>::Request, <S as RosService>::Response>;
/// The server of action `A` (the asynchronous interface).
pub type ActionServerOf<A> =
    AsyncActionServer<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;
/// A client of action `A`.
pub type ActionClientOf<A> =
    ActionClient<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;

/// The ROS 2 type name of message `M`, e.g. `sensor_msgs/msg/PointCloud2`.
///
/// # Example
/// ```
/// let t = lfd_ros::entities::message_type::<lfd_msgs::sensor_msgs::PointCloud2>();
/// assert_eq!(t.dds_msg_type(), "sensor_msgs::msg::dds_::PointCloud2_");
/// ```
pub fn message_type<M: RosMessage>() -> MessageTypeName {
    let (package, _, ty) = M::TYPE;
    MessageTypeName::new(package, ty)
}

/// The ROS 2 type name of service `S`.
pub fn service_type<S: RosService>() -> ServiceTypeName {
    let (package, _, ty) = S::TYPE;
    ServiceTypeName::new(package, ty)
}

/// The ROS 2 type name of action `A`.
pub fn action_type<A: RosAction>() -> ActionTypeName {
    let (package, _, ty) = A::TYPE;
    ActionTypeName::new(package, ty)
}

fn creating<'a, E: std::fmt::Debug>(
    what: &'static str,
    name: &'a str,
    ty: &'static str,
) -> impl FnOnce(E) -> RuntimeError + 'a {
    move |e| RuntimeError::Ros(format!("cannot create the {what} {name} ({ty}): {e:?}"))
}

impl NodeRuntime {
    /// A server of service `S` at `name`, with ROS 2's service QoS.
    ///
    /// # Errors
    /// An invalid name, or the DDS entities cannot be created.
    pub fn server<S>(&mut self, name: &str) -> Result<ServerOf<S>, RuntimeError>
    where
        S: RosService,
        S::Request: Msg,
        S::Response: Msg,
    {
        let n = self.name(name)?;
        self.node
            .create_server(
                self.config.service_mapping,
                &n,
                &service_type::<S>(),
                qos::services(),
                qos::services(),
            )
            .map_err(creating("server", name, S::TYPE_NAME))
    }

    /// A client of service `S` at `name`, with ROS 2's service QoS.
    ///
    /// # Errors
    /// An invalid name, or the DDS entities cannot be created.
    pub fn client<S>(&mut self, name: &str) -> Result<ClientOf<S>, RuntimeError>
    where
        S: RosService,
        S::Request: Msg,
        S::Response: Msg,
    {
        let n = self.name(name)?;
        self.node
            .create_client(
                self.config.service_mapping,
                &n,
                &service_type::<S>(),
                qos::services(),
                qos::services(),
            )
            .map_err(creating("client", name, S::TYPE_NAME))
    }

    /// A server of action `A` at `name`, with rclcpp's action QoS
    /// ([`crate::action::server_qos`]).
    ///
    /// # Errors
    /// An invalid name, or the DDS entities cannot be created.
    pub fn action_server<A>(&mut self, name: &str) -> Result<ActionServerOf<A>, RuntimeError>
    where
        A: RosAction,
        A::Goal: Msg,
        A::Result: Msg,
        A::Feedback: Msg,
    {
        let n = self.name(name)?;
        self.node
            .create_action_server(
                self.config.service_mapping,
                &n,
                &action_type::<A>(),
                crate::action::server_qos(),
            )
            .map(AsyncActionServer::new)
            .map_err(creating("action server", name, A::TYPE_NAME))
    }

    /// A client of action `A` at `name`, with rclcpp's action QoS
    /// ([`crate::action::client_qos`]).
    ///
    /// # Errors
    /// An invalid name, or the DDS entities cannot be created.
    pub fn action_client<A>(&mut self, name: &str) -> Result<ActionClientOf<A>, RuntimeError>
    where
        A: RosAction,
        A::Goal: Msg,
        A::Result: Msg,
        A::Feedback: Msg,
    {
        let n = self.name(name)?;
        self.node
            .create_action_client(
                self.config.service_mapping,
                &n,
                &action_type::<A>(),
                crate::action::client_qos(),
            )
            .map_err(creating("action client", name, A::TYPE_NAME))
    }

    /// The topic `name` of message type `M`.
    ///
    /// # Errors
    /// An invalid name, or the topic cannot be created.
    pub fn topic<M: Msg>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic, RuntimeError> {
        let n = self.name(name)?;
        self.node
            .create_topic(&n, message_type::<M>(), qos)
            .map_err(creating("topic", name, M::TYPE_NAME))
    }

    /// A publisher of `M` on the topic `name` with `qos`.
    ///
    /// # Errors
    /// An invalid name, or the topic or publisher cannot be created.
    pub fn publisher<M: Msg>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Publisher<M>, RuntimeError> {
        let topic = self.topic::<M>(name, qos)?;
        self.node
            .create_publisher(&topic, Some(qos.clone()))
            .map_err(creating("publisher", name, M::TYPE_NAME))
    }

    /// A subscription to `M` on the topic `name` with `qos`.
    ///
    /// # Errors
    /// An invalid name, or the topic or subscription cannot be created.
    pub fn subscription<M: Msg>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Subscription<M>, RuntimeError> {
        self.subscription_as::<M>(name, qos, qos)
    }

    /// A subscription to `M` on the topic `name` (created with `topic_qos`) whose reader has
    /// `reader_qos` (e.g. a deeper history than the topic's writers keep).
    ///
    /// # Errors
    /// An invalid name, or the topic or subscription cannot be created.
    pub fn subscription_as<M: Msg>(
        &mut self,
        name: &str,
        topic_qos: &QosProfile,
        reader_qos: &QosProfile,
    ) -> Result<Subscription<M>, RuntimeError> {
        let topic = self.topic::<M>(name, topic_qos)?;
        self.node
            .create_subscription(&topic, Some(reader_qos.clone()))
            .map_err(creating("subscription", name, M::TYPE_NAME))
    }
}
