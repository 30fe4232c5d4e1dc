//! `builtin_interfaces`: time stamps and durations.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: a point in time (seconds + nanoseconds since the epoch of
/// the clock).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, 0..1e9.
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces", "msg", "Time");

/// `builtin_interfaces/msg/Duration`: a signed duration (seconds + non-negative nanoseconds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds (may be negative).
    pub sec: i32,
    /// Nanoseconds, 0..1e9, added to `sec`.
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces", "msg", "Duration");

impl Time {
    /// The time `t` seconds after the epoch (rounded to nanoseconds, saturating).
    pub fn from_secs_f64(t: f64) -> Self {
        let (sec, nanosec) = split_secs(t);
        Self { sec, nanosec }
    }

    /// Seconds since the epoch.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// Nanoseconds since the epoch.
    ///
    /// # Example
    /// ```
    /// use lfd_msgs::builtin_interfaces::Time;
    /// let t = Time { sec: -2, nanosec: 500_000_000 };
    /// assert_eq!(t.as_nanos(), -1_500_000_000);
    /// assert_eq!(Time::from_nanos(t.as_nanos()), t);
    /// ```
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// The time `ns` nanoseconds after the epoch (seconds saturate at the i32 range).
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns
            .div_euclid(1_000_000_000)
            .clamp(i64::from(i32::MIN), i64::from(i32::MAX));
        Self {
            sec: sec as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }
}

impl Duration {
    /// A duration of `t` seconds (rounded to nanoseconds, saturating).
    pub fn from_secs_f64(t: f64) -> Self {
        let (sec, nanosec) = split_secs(t);
        Self { sec, nanosec }
    }

    /// The duration in seconds.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// A duration of `ns` nanoseconds (seconds saturate at the i32 range).
    pub fn from_nanos(ns: i64) -> Self {
        let t = Time::from_nanos(ns);
        Self {
            sec: t.sec,
            nanosec: t.nanosec,
        }
    }
}

/// Splits seconds into (floor seconds, nanoseconds in 0..1e9), saturating at the i32 range;
/// NaN gives 0.
fn split_secs(t: f64) -> (i32, u32) {
    if t.is_nan() {
        return (0, 0);
    }
    let total_ns = (t * 1e9).round();
    let min = f64::from(i32::MIN) * 1e9;
    let max = f64::from(i32::MAX) * 1e9 + 999_999_999.0;
    let total_ns = total_ns.clamp(min, max);
    let sec = (total_ns / 1e9).floor();
    let nanosec = (total_ns - sec * 1e9).clamp(0.0, 999_999_999.0);
    // Both are in range by the clamps above.
    (sec as i32, nanosec as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_round_trip() {
        let d = Duration::from_secs_f64(1.25);
        assert_eq!(
            d,
            Duration {
                sec: 1,
                nanosec: 250_000_000
            }
        );
        let d = Duration::from_secs_f64(-0.5);
        assert_eq!(
            d,
            Duration {
                sec: -1,
                nanosec: 500_000_000
            }
        );
        assert!((d.as_secs_f64() + 0.5).abs() < 1e-12);
        assert_eq!(Time::from_secs_f64(f64::INFINITY).sec, i32::MAX);
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
    }
}
