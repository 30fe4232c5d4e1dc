//! The simulated PR2 stand-in: XPBD rope physics, grippers, RGB-D camera, knot judge, and the sim node.
