//! Grasps beyond an arm's reach ([`short_grasp`]): a plan that ends short of the grasp that
//! follows would close on nothing, so the policy passes the segment over before anything
//! moves (`grasp_reach_tolerance`).

use lfd_robot::pr2::Arm;

use crate::segment::{ArmConfig, MiniSegment};

/// The arm of `moving` whose gripper the next mini-segment `next` closes (one not `holding`
/// already, per configured arm), and how far its plan ends from that grasp (m;
/// `end_position_errors`, in the order of `moving`): the farthest such arm, `None` when
/// `next` closes none of them.
///
/// ```
/// use lfd_executor::reach::short_grasp;
/// use lfd_executor::segment::MiniSegment;
/// use lfd_executor::ArmConfig;
/// use lfd_robot::pr2::Arm;
/// let arms = ArmConfig::pr2();
/// let i = arms.iter().position(|a| a.arm == Arm::Right).unwrap();
/// let right = &arms[i];
/// let mut closed = vec![Some(false); arms.len()];
/// closed[i] = Some(true);
/// let n = arms.len();
/// let next = MiniSegment { start: 3, end: 5, closed, opening: vec![0.0; n], moving: vec![true; n] };
/// let free = vec![false; n];
/// // The right arm's approach ends 11.5 cm short of the grasp that follows.
/// assert_eq!(short_grasp(&arms, &[right], &next, &free, &[0.115]), Some((Arm::Right, 0.115)));
/// // Already holding the rope, it does not close again; a mini-segment that closes nothing.
/// let mut holding = free.clone();
/// holding[i] = true;
/// assert_eq!(short_grasp(&arms, &[right], &next, &holding, &[0.115]), None);
/// let open = MiniSegment { closed: vec![Some(false); n], ..next };
/// assert_eq!(short_grasp(&arms, &[right], &open, &free, &[0.115]), None);
/// ```
pub fn short_grasp(
    arms: &[ArmConfig],
    moving: &[&ArmConfig],
    next: &MiniSegment,
    holding: &[bool],
    end_position_errors: &[f64],
) -> Option<(Arm, f64)> {
    moving
        .iter()
        .zip(end_position_errors)
        .filter_map(|(a, &d)| {
            let i = arms.iter().position(|b| b.arm == a.arm)?;
            let closes = next.closed.get(i).copied().flatten() == Some(true)
                && !holding.get(i).copied().unwrap_or(false);
            closes.then_some((a.arm, d))
        })
        .max_by(|x, y| x.1.total_cmp(&y.1))
}
