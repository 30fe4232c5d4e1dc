//! libFuzzer entry of [`lfd_fuzz::cdr`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| lfd_fuzz::cdr(data));
