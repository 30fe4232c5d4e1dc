//! libFuzzer entry of [`lfd_fuzz::urdf`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::urdf(data));
