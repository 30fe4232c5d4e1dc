//! Robot model: URDF loading, kinematic chains, forward kinematics, geometric Jacobians, collision geometry.
