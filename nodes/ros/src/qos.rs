//! QoS profiles matching ROS 2's (rmw/qos_profiles.h), not the DDS library's defaults.

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;

/// `rmw_qos_profile_sensor_data`: best effort, volatile, keep last 5 (camera clouds).
pub fn sensor_data() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
}

/// `rmw_qos_profile_default`: reliable, volatile, keep last 10 (commands, results).
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// `rmw_qos_profile_services_default`: reliable, volatile, keep last 10.
pub fn services() -> QosProfile {
    reliable()
}

/// Latched data (`/tf_static`, `robot_description`, last registration markers): reliable,
/// transient local, keep last 1.
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/tf_static` as tf2_ros publishes it: like [`latched`] but keep last 100 so late joiners
/// get every static frame.
pub fn tf_static() -> QosProfile {
    latched().history(History::KeepLast { depth: 100 })
}

/// `/tf`: reliable, volatile, keep last 100.
pub fn tf() -> QosProfile {
    reliable().history(History::KeepLast { depth: 100 })
}

/// Recording subscriptions (`/joint_states` by the demo library): reliable, volatile, keep
/// last 1000, so a burst is not dropped before the node takes it.
pub fn recording() -> QosProfile {
    reliable().history(History::KeepLast { depth: 1000 })
}
