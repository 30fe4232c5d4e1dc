//! Feeding a [`TfBuffer`] from `/tf` and `/tf_static` over DDS.

use std::sync::{Arc, RwLock};

use futures::StreamExt;
use lfd_msgs::geometry_msgs::TransformStamped;
use lfd_msgs::tf2_msgs::TFMessage;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use ros2_client::{Name, Node};

use crate::error::RuntimeError;
use crate::qos;
use crate::tf::{Nanos, TfBuffer};

/// T_parent_child of a message and its stamp; `None` for a non-finite or zero quaternion.
pub fn from_msg(t: &TransformStamped) -> Option<(Isometry3<f64>, Nanos)> {
    let (p, q) = (&t.transform.translation, &t.transform.rotation);
    let v = [p.x, p.y, p.z, q.x, q.y, q.z, q.w];
    let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !v.iter().all(|x| x.is_finite()) || norm < 1e-9 {
        return None;
    }
    let iso = Isometry3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    );
    let stamp = t.header.stamp.sec as i64 * 1_000_000_000 + t.header.stamp.nanosec as i64;
    Some((iso, stamp))
}

/// Adds every transform of a TFMessage to `buffer`; returns how many were malformed (skipped).
pub fn apply(buffer: &mut TfBuffer, msg: &TFMessage, is_static: bool) -> usize {
    let mut bad = 0;
    for t in &msg.transforms {
        match from_msg(t) {
            Some((iso, stamp)) if !t.child_frame_id.is_empty() && !t.header.frame_id.is_empty() => {
                buffer.insert(&t.header.frame_id, &t.child_frame_id, iso, stamp, is_static)
            }
            _ => bad += 1,
        }
    }
    bad
}

/// A TF buffer kept up to date from `/tf` and `/tf_static` by a background task.
#[derive(Clone, Default)]
pub struct TfListener {
    buffer: Arc<RwLock<TfBuffer>>,
}

impl TfListener {
    /// Subscribes to `/tf` (reliable, volatile) and `/tf_static` (transient local) and spawns
    /// a tokio task that feeds the buffer.
    ///
    /// # Errors
    /// Topic or subscription creation failed.
    pub fn start(node: &mut Node) -> Result<Self, RuntimeError> {
        Self::start_with_cache(node, 10_000_000_000)
    }

    /// As [`TfListener::start`], keeping `cache` nanoseconds of history (a recorder that looks
    /// up poses at the end of a long recording needs more than tf2's default 10 s).
    ///
    /// # Errors
    /// Topic or subscription creation failed.
    pub fn start_with_cache(node: &mut Node, cache: Nanos) -> Result<Self, RuntimeError> {
        let me = Self {
            buffer: Arc::new(RwLock::new(TfBuffer::new(cache))),
        };
        for (name, is_static) in [("tf", false), ("tf_static", true)] {
            let profile = if is_static {
                qos::tf_static()
            } else {
                qos::tf()
            };
            let topic_name = Name::new("/", name)
                .map_err(|e| RuntimeError::Ros(format!("name /{name}: {e:?}")))?;
            let topic = node
                .create_topic(
                    &topic_name,
                    crate::entities::message_type::<TFMessage>(),
                    &profile,
                )
                .map_err(|e| RuntimeError::Ros(format!("topic /{name}: {e:?}")))?;
            let sub = node
                .create_subscription::<TFMessage>(&topic, None)
                .map_err(|e| RuntimeError::Ros(format!("subscription /{name}: {e:?}")))?;
            let buffer = me.buffer.clone();
            tokio::spawn(async move {
                let stream = sub.async_stream();
                futures::pin_mut!(stream);
                while let Some(item) = stream.next().await {
                    match item {
                        Ok((msg, _)) => {
                            let bad = match buffer.write() {
                                Ok(mut b) => apply(&mut b, &msg, is_static),
                                Err(_) => return,
                            };
                            if bad > 0 {
                                log::warn!("/{name}: skipped {bad} malformed transform(s)");
                            }
                        }
                        Err(e) => log::warn!("/{name}: unreadable message: {e:?}"),
                    }
                }
            });
        }
        Ok(me)
    }

    /// T_target_source at `time` (`None`: latest common time); see [`TfBuffer::lookup`].
    ///
    /// # Errors
    /// As [`TfBuffer::lookup`].
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time: Option<Nanos>,
    ) -> Result<Isometry3<f64>, RuntimeError> {
        let b = self
            .buffer
            .read()
            .map_err(|_| RuntimeError::Ros("TF buffer lock poisoned".into()))?;
        Ok(b.lookup(target, source, time)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_msgs::geometry_msgs::{Quaternion as Q, Transform, Vector3};
    use lfd_msgs::std_msgs::Header;

    fn ts(parent: &str, child: &str, x: f64, sec: i32, w: f64) -> TransformStamped {
        TransformStamped {
            header: Header {
                stamp: lfd_msgs::builtin_interfaces::Time { sec, nanosec: 0 },
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 { x, y: 0.0, z: 0.0 },
                rotation: Q {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w,
                },
            },
        }
    }

    #[test]
    fn messages_fill_the_buffer_and_malformed_ones_are_skipped() {
        let mut b = TfBuffer::default();
        let msg = TFMessage {
            transforms: vec![
                ts("base_footprint", "torso_lift_link", 0.1, 0, 1.0),
                ts("torso_lift_link", "head", 0.2, 0, 0.0),
                ts("", "orphan", 0.0, 0, 1.0),
            ],
        };
        assert_eq!(apply(&mut b, &msg, true), 2);
        let t = b.lookup("base_footprint", "torso_lift_link", None).unwrap();
        assert!((t.translation.x - 0.1).abs() < 1e-15);
        assert!(b.lookup("base_footprint", "head", None).is_err());
    }
}
