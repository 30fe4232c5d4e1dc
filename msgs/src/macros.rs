//! Macros implementing the type-name traits.

/// Implements [`RosMessage`] for a struct.
macro_rules! ros_message {
    ($t:ty, $package:literal, $kind:literal, $name:literal) => {
        ros_message!($t, $package, $kind, $name, "");
    };
    ($t:ty, $package:literal, $kind:literal, $name:literal, $suffix:literal) => {
        impl $crate::RosMessage for $t {
            const TYPE: (&'static str, &'static str, &'static str) =
                ($package, $kind, concat!($name, $suffix));
            const TYPE_NAME: &'static str = concat!($package, "/", $kind, "/", $name, $suffix);
        }
        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $t {}
    };
}

/// Declares a service marker type and implements [`RosService`] for it, and [`RosMessage`] for
/// its request and response.
macro_rules! ros_service {
    ($(#[$doc:meta])* $t:ident, $req:ty, $resp:ty, $package:literal, $name:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct $t;

        impl $crate::RosService for $t {
            type Request = $req;
            type Response = $resp;
            const TYPE: (&'static str, &'static str, &'static str) = ($package, "srv", $name);
            const TYPE_NAME: &'static str = concat!($package, "/srv/", $name);
        }

        ros_message!($req, $package, "srv", $name, "_Request");
        ros_message!($resp, $package, "srv", $name, "_Response");
    };
}

/// Declares an action marker type and implements [`RosAction`] for it, and [`RosMessage`] for
/// its goal, result and feedback.
macro_rules! ros_action {
    ($(#[$doc:meta])* $t:ident, $goal:ty, $result:ty, $feedback:ty, $package:literal, $name:literal) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct $t;

        impl $crate::RosAction for $t {
            type Goal = $goal;
            type Result = $result;
            type Feedback = $feedback;
            const TYPE: (&'static str, &'static str, &'static str) = ($package, "action", $name);
            const TYPE_NAME: &'static str = concat!($package, "/action/", $name);
        }

        ros_message!($goal, $package, "action", $name, "_Goal");
        ros_message!($result, $package, "action", $name, "_Result");
        ros_message!($feedback, $package, "action", $name, "_Feedback");
    };
}
