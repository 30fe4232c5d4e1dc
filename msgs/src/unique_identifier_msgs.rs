//! `unique_identifier_msgs`: the UUID of action goals.

use serde::{Deserialize, Serialize};

/// `unique_identifier_msgs/msg/UUID`: 16 bytes (`uint8[16]`, no length prefix on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[allow(clippy::upper_case_acronyms)] // the ROS name
pub struct UUID {
    /// The bytes of the UUID.
    pub uuid: [u8; 16],
}
ros_message!(UUID, "unique_identifier_msgs", "msg", "UUID");
