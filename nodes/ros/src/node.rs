//! Building a ROS 2 node from parameters: DDS domain, namespace, name, the loopback-only
//! switch, the service mapping, logging, and the standard parameter services.

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::{Context, Node, NodeName, NodeOptions, ParameterValue, ServiceMapping};
use rustdds::DomainParticipantBuilder;

use crate::error::RuntimeError;
use crate::params::{ParamSpec, ParamValue, Params, RosArgs};

/// Parameters every lfd node declares.
pub fn common_specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new(
            "loopback_only",
            ParamValue::Bool(false),
            "restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and simulated launches",
        ),
        ParamSpec::new(
            "domain_id",
            ParamValue::Integer(-1),
            "DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0",
        )
        .range(-1.0, 232.0),
        ParamSpec::new(
            "service_mapping",
            ParamValue::String("enhanced".into()),
            "request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds peers), basic",
        )
        .one_of(&["enhanced", "cyclone", "basic"]),
        ParamSpec::new(
            "log_level",
            ParamValue::String("info".into()),
            "log level of this node: error, warn, info, debug or trace",
        )
        .one_of(&["error", "warn", "info", "debug", "trace"]),
    ]
}

/// The resolved identity and transport settings of a node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeConfig {
    /// Node name.
    pub name: String,
    /// Namespace ("/" for none).
    pub namespace: String,
    /// DDS domain id.
    pub domain_id: u16,
    /// Restrict DDS to loopback.
    pub loopback_only: bool,
    /// Service request/reply mapping.
    pub service_mapping: ServiceMapping,
    /// Log level.
    pub log_level: log::LevelFilter,
}

fn domain_from_env() -> Result<u16, RuntimeError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| RuntimeError::Parameter {
                message: format!("ROS_DOMAIN_ID={v:?} is not a domain id in 0..=232"),
            }),
    }
}

/// Parses the service mapping name.
pub fn service_mapping(name: &str) -> Result<ServiceMapping, RuntimeError> {
    match name {
        "enhanced" => Ok(ServiceMapping::Enhanced),
        "cyclone" => Ok(ServiceMapping::Cyclone),
        "basic" => Ok(ServiceMapping::Basic),
        other => Err(RuntimeError::Parameter {
            message: format!(
                "parameter 'service_mapping': {other:?} is not one of enhanced, cyclone, basic"
            ),
        }),
    }
}

impl NodeConfig {
    /// Reads the common parameters.
    pub fn from_params(
        default_name: &str,
        args: &RosArgs,
        params: &Params,
    ) -> Result<Self, RuntimeError> {
        let domain = params.int("domain_id")?;
        let domain_id = if domain < 0 {
            domain_from_env()?
        } else {
            domain as u16
        };
        let level = args
            .log_level
            .clone()
            .map(Ok)
            .unwrap_or_else(|| params.str("log_level"))?;
        let log_level = level
            .parse::<log::LevelFilter>()
            .map_err(|_| RuntimeError::Parameter {
                message: format!(
                    "log level {level:?} is not one of error, warn, info, debug, trace"
                ),
            })?;
        Ok(Self {
            name: args
                .node_name
                .clone()
                .unwrap_or_else(|| default_name.to_string()),
            namespace: args.namespace.clone().unwrap_or_else(|| "/".to_string()),
            domain_id,
            loopback_only: params.bool("loopback_only")?,
            service_mapping: service_mapping(&params.str("service_mapping")?)?,
            log_level,
        })
    }
}

fn to_ros(v: &ParamValue) -> ParameterValue {
    match v {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Integer(i) => ParameterValue::Integer(*i),
        ParamValue::Double(d) => ParameterValue::Double(*d),
        ParamValue::String(s) => ParameterValue::String(s.clone()),
        ParamValue::BoolArray(a) => ParameterValue::BooleanArray(a.clone()),
        ParamValue::IntegerArray(a) => ParameterValue::IntegerArray(a.clone()),
        ParamValue::DoubleArray(a) => ParameterValue::DoubleArray(a.clone()),
        ParamValue::StringArray(a) => ParameterValue::StringArray(a.clone()),
    }
}

/// Converts a value from the parameter services back (None for types lfd does not use).
pub fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v {
        ParameterValue::Boolean(b) => ParamValue::Bool(*b),
        ParameterValue::Integer(i) => ParamValue::Integer(*i),
        ParameterValue::Double(d) => ParamValue::Double(*d),
        ParameterValue::String(s) => ParamValue::String(s.clone()),
        ParameterValue::BooleanArray(a) => ParamValue::BoolArray(a.clone()),
        ParameterValue::IntegerArray(a) => ParamValue::IntegerArray(a.clone()),
        ParameterValue::DoubleArray(a) => ParamValue::DoubleArray(a.clone()),
        ParameterValue::StringArray(a) => ParamValue::StringArray(a.clone()),
        _ => return None,
    })
}

/// A started node: its context, the node itself (spinner running) and its parameters.
pub struct NodeRuntime {
    /// The ROS 2 context (owns the DDS participant).
    pub context: Context,
    /// The node.
    pub node: Node,
    /// Parameter values as resolved at start (later `set_parameters` calls are visible through
    /// [`NodeRuntime::param`]).
    pub params: Params,
    /// Identity and transport.
    pub config: NodeConfig,
    specs: Vec<ParamSpec>,
}

impl NodeRuntime {
    /// Resolves parameters and creates the context and node. Logging is initialized at the
    /// node's level (once per process).
    ///
    /// # Arguments
    /// * `default_name` — node name unless `-r __node:=` renames it.
    /// * `specs` — the node's own parameters ([`common_specs`] are added).
    /// * `args` — the parsed command line.
    pub fn start(
        default_name: &str,
        specs: &[ParamSpec],
        args: &RosArgs,
    ) -> Result<Self, RuntimeError> {
        let mut all = common_specs();
        all.extend(specs.iter().cloned());
        let name = args
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let ns = args.namespace.clone().unwrap_or_else(|| "/".to_string());
        let params = Params::resolve(&name, &ns, &all, args)?;
        let config = NodeConfig::from_params(default_name, args, &params)?;
        init_logging(config.log_level);
        let mut builder = DomainParticipantBuilder::new(config.domain_id);
        if config.loopback_only {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let participant = builder
            .build()
            .map_err(|e| RuntimeError::Ros(format!("cannot create DDS participant: {e:?}")))?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| RuntimeError::Ros(format!("cannot create ROS 2 context: {e:?}")))?;
        let mut options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true);
        for (k, v) in params.iter() {
            options = options.declare_parameter(k, to_ros(v));
        }
        let validator_specs = all.clone();
        options = options.parameter_validator(Box::new(move |name, value| {
            let result = match (
                validator_specs.iter().find(|s| s.name == name),
                from_ros(value),
            ) {
                (None, _) => Err(format!("parameter '{name}' is not declared")),
                (Some(_), None) => Err(format!("parameter '{name}': unsupported type")),
                (Some(spec), Some(v)) => spec
                    .accept(v, "set_parameters")
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
            };
            result
        }));
        let node_name = NodeName::new(&config.namespace, &config.name).map_err(|e| {
            RuntimeError::Parameter {
                message: format!(
                    "invalid node name {:?} in namespace {:?}: {e:?}",
                    config.name, config.namespace
                ),
            }
        })?;
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| RuntimeError::Ros(format!("cannot create node: {e:?}")))?;
        let spinner = node
            .spinner()
            .map_err(|e| RuntimeError::Ros(format!("cannot create spinner: {e:?}")))?;
        std::thread::Builder::new()
            .name("ros2-spinner".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    log::error!("spinner stopped: {e:?}");
                }
            })
            .map_err(|e| RuntimeError::Ros(format!("cannot start spinner thread: {e}")))?;
        log::info!(
            "node {}{} started on domain {}{}",
            if config.namespace == "/" {
                "/".to_string()
            } else {
                format!("{}/", config.namespace)
            },
            config.name,
            config.domain_id,
            if config.loopback_only {
                " (loopback only)"
            } else {
                ""
            }
        );
        Ok(Self {
            context,
            node,
            params,
            config,
            specs: all,
        })
    }

    /// The current value of a declared parameter (as possibly changed through the parameter
    /// services), falling back to the value resolved at start.
    pub fn param(&self, name: &str) -> Option<ParamValue> {
        self.node
            .get_parameter(name)
            .as_ref()
            .and_then(from_ros)
            .or_else(|| self.params.get(name).cloned())
    }

    /// The declarations (common and node-specific).
    pub fn specs(&self) -> &[ParamSpec] {
        &self.specs
    }
}

fn init_logging(level: log::LevelFilter) {
    // RustDDS reports every missing multicast route at warn level; keep its chatter out of the
    // node's log unless the user asked for debug output.
    let dds = if level >= log::LevelFilter::Debug {
        level
    } else {
        log::LevelFilter::Error.min(level)
    };
    let _ = env_logger::Builder::new()
        .filter_level(level)
        .filter_module("rustdds", dds)
        .filter_module(
            "ros2_client::distributions",
            log::LevelFilter::Error.min(level),
        )
        .format_timestamp_millis()
        .try_init();
}

/// Prints a node's parameters (for `--help-params`): name, type, default, description.
pub fn describe_params(specs: &[ParamSpec]) -> String {
    let mut all = common_specs();
    all.extend(specs.iter().cloned());
    all.iter()
        .map(|s| {
            format!(
                "{} ({}, default {}): {}",
                s.name,
                s.default.type_name(),
                s.default,
                s.description
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

impl NodeRuntime {
    /// The node-private name `~/base` (e.g. `/registration/register_clouds`).
    ///
    /// # Errors
    /// A base name that is not a valid ROS 2 name token.
    pub fn private_name(&self, base: &str) -> Result<ros2_client::Name, RuntimeError> {
        let ns = self.config.namespace.trim_end_matches('/');
        ros2_client::Name::new(&format!("{ns}/{}", self.config.name), base).map_err(|e| {
            RuntimeError::Parameter {
                message: format!("invalid name ~/{base}: {e:?}"),
            }
        })
    }

    /// A topic or service name as users write it: absolute (`/joint_states`), relative to the
    /// node's namespace (`joint_states`) or private (`~/markers`).
    ///
    /// # Errors
    /// An invalid ROS 2 name.
    pub fn name(&self, name: &str) -> Result<ros2_client::Name, RuntimeError> {
        if let Some(base) = name.strip_prefix("~/") {
            return self.private_name(base);
        }
        ros2_client::Name::parse(name).map_err(|e| RuntimeError::Parameter {
            message: format!("invalid ROS 2 name {name:?}: {e:?}"),
        })
    }
}

/// ROS time → `builtin_interfaces/Time`.
pub fn to_time(t: ros2_client::ROSTime) -> lfd_msgs::builtin_interfaces::Time {
    let ns = t.to_nanos();
    lfd_msgs::builtin_interfaces::Time {
        sec: ns.div_euclid(1_000_000_000) as i32,
        nanosec: ns.rem_euclid(1_000_000_000) as u32,
    }
}
