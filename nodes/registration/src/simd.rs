//! Runtime CPU-feature dispatch for the few hot loops.
//!
//! The crate is compiled for the baseline x86-64 target (it must run on old robot computers);
//! the hot loops are written as plain `#[inline(always)]` functions that LLVM auto-vectorizes,
//! and [`dispatch!`] instantiates them inside `#[target_feature]` wrappers for AVX-512 and AVX2,
//! picking one at run time.

/// `dispatch!(f(args…))` calls `f` compiled for the best instruction set this CPU has.
macro_rules! dispatch {
    ($f:ident($($arg:expr),* $(,)?)) => {{
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx512f,avx2,fma")]
            unsafe fn avx512<R>(g: impl FnOnce() -> R) -> R {
                g()
            }
            #[target_feature(enable = "avx2,fma")]
            unsafe fn avx2<R>(g: impl FnOnce() -> R) -> R {
                g()
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports the features the wrapper is compiled with.
                unsafe { avx512(|| $f($($arg),*)) }
            } else if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: as above.
                unsafe { avx2(|| $f($($arg),*)) }
            } else {
                $f($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $f($($arg),*)
        }
    }};
}

pub(crate) use dispatch;
