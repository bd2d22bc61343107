//! Compiled copies of the hot loops, one per x86-64 vector width.
//!
//! The loops (kernel rows, the SMO passes, the membership sums) are plain
//! Rust written so that the compiler vectorises them. [`multiversion!`]
//! compiles such a body three times — for AVX-512, for AVX2 and for the
//! baseline target — and picks the copy by an [`Isa`] at run time. No copy
//! uses fused multiply-adds (Rust never contracts `a * b + c`) and every
//! reduction has a fixed order, so all copies compute the same bits.

/// Which compiled copy to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Isa {
    /// The build target's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512F.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The widest instruction set this CPU supports (detected once, cached by
/// std).
#[inline]
pub(crate) fn best_isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Isa::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
    }
    Isa::Baseline
}

/// Defines `fn name(isa: Isa, args…) -> ret` that runs `body(args…)` (an
/// `#[inline(always)]` function) compiled for the instruction set `isa`
/// names. An `isa` the CPU does not support falls back to the baseline
/// copy, so the function is safe to call with any `Isa`.
macro_rules! multiversion {
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident $(<$($g:ident: $bound:path),+>)?
            (isa: Isa $(, $arg:ident: $ty:ty)* $(,)?) $(-> $ret:ty)? => $body:path;
    ) => {
        $(#[$attr])*
        #[inline]
        $vis fn $name $(<$($g: $bound),+>)? (isa: $crate::simd::Isa $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f")]
            fn avx512 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2 $(<$($g: $bound),+>)? ($($arg: $ty),*) $(-> $ret)? {
                $body($($arg),*)
            }
            match isa {
                #[cfg(target_arch = "x86_64")]
                $crate::simd::Isa::Avx512 if std::arch::is_x86_feature_detected!("avx512f") => {
                    // Safety: the CPU supports AVX-512F, checked on this line.
                    unsafe { avx512($($arg),*) }
                }
                #[cfg(target_arch = "x86_64")]
                $crate::simd::Isa::Avx2 if std::arch::is_x86_feature_detected!("avx2") => {
                    // Safety: the CPU supports AVX2, checked on this line.
                    unsafe { avx2($($arg),*) }
                }
                _ => $body($($arg),*),
            }
        }
    };
}
pub(crate) use multiversion;
