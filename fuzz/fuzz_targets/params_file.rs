//! libFuzzer entry of [`lfd_fuzz::params_file`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::params_file(data));
