//! libFuzzer entry of [`lfd_fuzz::pcd`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::pcd(data));
