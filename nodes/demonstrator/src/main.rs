//! The `demonstrator` binary (placeholder until the DDS backend lands).
fn main() {}
