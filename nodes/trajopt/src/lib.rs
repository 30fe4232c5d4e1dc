//! Trajectory optimization (TrajOpt-style sequential convex optimization) and the trajopt node.
