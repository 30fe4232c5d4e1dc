//! libFuzzer entry of [`lfd_fuzz::ros_args`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::ros_args(data));
