//! `std_srvs`: generic services (Trigger, Empty, SetBool).

use serde::{Deserialize, Serialize};

/// `std_srvs/srv/Trigger` request: empty (one placeholder byte on the wire, as rosidl does).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Trigger` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerResponse {
    /// Whether the action succeeded.
    pub success: bool,
    /// Informational, e.g. an error message.
    pub message: String,
}

ros_service!(
    /// `std_srvs/srv/Trigger`: do something, report success and a message.
    Trigger,
    TriggerRequest,
    TriggerResponse,
    "std_srvs",
    "Trigger"
);

/// `std_srvs/srv/Empty` request: empty (one placeholder byte on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EmptyRequest {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Empty` response: empty (one placeholder byte on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EmptyResponse {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}

ros_service!(
    /// `std_srvs/srv/Empty`: no request data, no response data.
    Empty,
    EmptyRequest,
    EmptyResponse,
    "std_srvs",
    "Empty"
);

/// `std_srvs/srv/SetBool` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolRequest {
    /// The value to set (e.g. enable / disable).
    pub data: bool,
}

/// `std_srvs/srv/SetBool` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolResponse {
    /// Whether the value was set.
    pub success: bool,
    /// Informational, e.g. an error message.
    pub message: String,
}

ros_service!(
    /// `std_srvs/srv/SetBool`: set a boolean.
    SetBool,
    SetBoolRequest,
    SetBoolResponse,
    "std_srvs",
    "SetBool"
);
