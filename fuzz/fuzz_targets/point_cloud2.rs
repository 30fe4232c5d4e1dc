//! libFuzzer entry of [`lfd_fuzz::point_cloud2`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::point_cloud2(data));
