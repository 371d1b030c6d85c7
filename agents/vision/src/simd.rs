//! Running a kernel inside `pulp`'s function compiled for AVX2 (x86-64-v3), without
//! `unsafe` of ours: a `V3` token exists only once run-time detection found the features,
//! and [`avx2`] hands the kernel to `V3::vectorize`.

#![cfg(target_arch = "x86_64")]

use pulp::x86::V3;

/// Runs `f` (an `#[inline(always)]` closure) inside `simd.vectorize`, as a call that is
/// always inlined there: `pulp` calls a plain closure's body only at the compiler's
/// discretion, and where it is not inlined every vector operation in it becomes a call of
/// its own (the renderer's `ShadeRows` does the same for its rows).
#[inline(always)]
pub(crate) fn avx2<R>(simd: V3, f: impl FnOnce() -> R) -> R {
    simd.vectorize(Inlined(f))
}

/// The closure as `pulp`'s operation.
struct Inlined<F>(F);

impl<R, F: FnOnce() -> R> pulp::NullaryFnOnce for Inlined<F> {
    type Output = R;

    #[inline(always)]
    fn call(self) -> R {
        (self.0)()
    }
}
