//! The transferred tool poses fitted to the scene before they are planned: a corrective
//! segment's grasps levelled, moved onto the rope's ends where it took the ends
//! ([`crate::rope_end`]) and snapped onto the rope, and its places put where the
//! demonstration put them ([`crate::corrective`]); a grasp that missed retried on the rope; each
//! grasp taking one strand ([`crate::strand`]); and every release on the table
//! ([`crate::table`]). The policy calls [`fit_to_scene`] once per step, in that order.

use lfd_msgs::geometry_msgs::Pose;
use lfd_msgs::sensor_msgs::PointCloud2;

use crate::corrective::{
    level_grasps, place_on_table, snap_grasp_at, snap_grasps, snap_off_rope_grasps, OFF_ROPE,
};
use crate::policy::{PolicyConfig, Segment};
use crate::rope_end::take_ends;
use crate::strand::{one_strand, NarrowGrasp};
use crate::table::keep_places_in;

/// Fits `transferred` (segment `seg`'s tool poses, transferred onto `scene`) to the scene as
/// the settings `c` say; `retry` is the grasp (tool frame, sample) of this segment that closed
/// on nothing in the step before, if any.
///
/// # Returns
/// The grasps that take one strand, with the opening to command before each.
pub(crate) fn fit_to_scene(
    c: &PolicyConfig,
    step: u32,
    seg: &Segment,
    scene: &PointCloud2,
    retry: Option<(usize, usize)>,
    transferred: &mut [Vec<Pose>],
) -> Vec<NarrowGrasp> {
    let motion = &seg.motion;
    let (demo_id, segment_index) = (&motion.demo_id, motion.segment_index);
    let corrective = seg.is_recovery && c.recovery_places_on_table;
    let retry = retry.filter(|_| !seg.is_recovery && c.retry_grasp_snap > 0.0);
    let one = !seg.is_recovery && c.grasp_one_strand;
    let off_rope = !seg.is_recovery && c.off_rope_grasp_snap > 0.0;
    // The scene's points, decoded once, when a rule below reads them.
    let scene_n = (corrective && (c.recovery_grasp_snap > 0.0 || c.recovery_grasp_ends > 0.0)
        || retry.is_some()
        || one
        || off_rope)
        .then(|| lfd_msgs::point_cloud2::decode(scene).ok().map(|c| c.points))
        .flatten();
    if corrective {
        if c.recovery_level_grasps {
            level_grasps(motion, transferred, c.closed_below);
        }
        if c.recovery_grasp_ends > 0.0 {
            let look_n = lfd_msgs::point_cloud2::decode(&seg.look).map(|c| c.points);
            if let (Some(scene_n), Ok(look_n)) = (&scene_n, look_n) {
                let taken = take_ends(
                    motion,
                    transferred,
                    &look_n,
                    scene_n,
                    c.closed_below,
                    c.recovery_grasp_ends,
                );
                for g in taken {
                    log::info!(
                        "step {step}: the grasp at sample {} of {} took the rope {:.3} m in from its end: it moves {:.3} m to as far in from the scene's rope's end",
                        g.grasp,
                        motion.tool_frames.get(g.frame).map_or("?", String::as_str),
                        g.from_end,
                        g.moved
                    );
                }
            }
        }
        if c.recovery_grasp_snap > 0.0 {
            if let Some(scene_n) = &scene_n {
                snap_grasps(
                    motion,
                    transferred,
                    scene_n,
                    c.closed_below,
                    c.recovery_grasp_snap,
                );
            }
        }
        place_on_table(motion, transferred, c.closed_below);
    }
    // (A corrective segment's grasps are on the cloud already, `recovery_grasp_snap`, and a
    // move after `place_on_table` would shift its places.)
    if let Some((frame, grasp)) = retry {
        if let Some(scene_n) = &scene_n {
            log::info!(
                "step {step}: retrying the grasp at sample {grasp} of {demo_id} segment {segment_index} on the nearest rope point"
            );
            snap_grasp_at(
                motion,
                transferred,
                scene_n,
                c.closed_below,
                c.retry_grasp_snap,
                frame,
                grasp,
            );
        }
    }
    if off_rope {
        if let Some(scene_n) = &scene_n {
            let moved = snap_off_rope_grasps(
                motion,
                transferred,
                scene_n,
                c.closed_below,
                OFF_ROPE,
                c.off_rope_grasp_snap,
            );
            for g in moved {
                log::info!(
                    "step {step}: the grasp at sample {} of {} lay {:.3} m from the scene's rope: it moves onto the nearest rope point",
                    g.grasp,
                    motion.tool_frames.get(g.frame).map_or("?", String::as_str),
                    g.off
                );
            }
        }
    }
    let mut narrowed = Vec::new();
    if one {
        if let Some(scene_n) = &scene_n {
            narrowed = one_strand(motion, transferred, scene_n, c.closed_below, &c.strand);
        }
        for g in &narrowed {
            log::info!(
                "step {step}: the rope between the jaws of the grasp at sample {} of {} reaches {:.3} m across: the grasp moves {:.3} m onto the point nearest their centre, and they open {:.3} m",
                g.grasp,
                motion.tool_frames.get(g.frame).map_or("?", String::as_str),
                g.reach,
                g.moved,
                g.opening
            );
        }
    }
    if let Some(region) = &c.place_region {
        for m in keep_places_in(motion, transferred, c.closed_below, region) {
            log::info!(
                "step {step}: the release at sample {} of {} lay beyond place_region: it moves ({:.3}, {:.3}) m",
                m.release,
                motion.tool_frames.get(m.frame).map_or("?", String::as_str),
                m.moved[0],
                m.moved[1]
            );
        }
    }
    narrowed
}
