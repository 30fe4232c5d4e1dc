//! libFuzzer entry of [`lfd_fuzz::poses_csv`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::poses_csv(data));
