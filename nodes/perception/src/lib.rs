//! Rope perception: colour-filtered rope clouds from RGB-D point clouds, and the perception node.
