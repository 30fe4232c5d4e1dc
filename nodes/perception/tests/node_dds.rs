//! The perception node over real DDS (written below).
