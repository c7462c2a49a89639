//! AVX2 and AVX-512F vectors from `std::arch::x86_64`: the only `unsafe` code of the crate.
//!
//! # Safety
//!
//! The intrinsics are `unsafe` because they execute instructions the CPU may lack. The vector
//! types of this module are private to the `simd` module and are only ever instantiated inside
//! [`run_avx2`] and [`run_avx512`], which are compiled with the matching
//! `#[target_feature(enable = ...)]` and which `simd::run` calls only after
//! `is_x86_feature_detected!` confirmed the feature at run time. Every method is
//! `#[inline(always)]`, so it is compiled into those functions, with their features. Memory
//! accesses go through bounds-checked slices (`load`/`store` assert the length first), so the
//! unaligned loads and stores never touch memory outside the slice.
//!
//! No fused multiply-add is used: every intrinsic is one IEEE operation (add, sub, mul, div,
//! sqrt, compare, blend, sign-bit logic), and LLVM does not contract separate multiplies and adds
//! on its own in Rust.

use std::arch::x86_64::*;

use super::lanes;
use super::{Multi, Native, Queue, Stats};
use crate::point::PointResult;

/// One AVX `__m256d` (4 lanes).
#[derive(Clone, Copy)]
pub(crate) struct Avx2(__m256d);

/// One AVX-512 `__m512d` (8 lanes).
#[derive(Clone, Copy)]
pub(crate) struct Avx512(__m512d);

/// Wraps an intrinsic call; see the module's safety section for why it is sound.
macro_rules! intrinsic {
    ($e:expr) => {
        // Safety: only reached inside `run_avx2`/`run_avx512`, whose target features cover the
        // intrinsic and were detected at run time (module docs).
        unsafe { $e }
    };
}

impl Native for Avx2 {
    const LANES: usize = 4;
    type Mask = __m256d;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Avx2(intrinsic!(_mm256_set1_pd(x)))
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        assert!(s.len() >= 4);
        // Safety (memory): the slice holds at least 4 f64; `loadu` has no alignment requirement.
        Avx2(intrinsic!(_mm256_loadu_pd(s.as_ptr())))
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 4);
        // Safety (memory): the slice holds at least 4 f64; `storeu` has no alignment requirement.
        intrinsic!(_mm256_storeu_pd(s.as_mut_ptr(), self.0))
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Avx2(intrinsic!(_mm256_add_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Avx2(intrinsic!(_mm256_sub_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Avx2(intrinsic!(_mm256_mul_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Avx2(intrinsic!(_mm256_div_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Avx2(intrinsic!(_mm256_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Avx2(intrinsic!(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Avx2(intrinsic!(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> __m256d {
        intrinsic!(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> __m256d {
        intrinsic!(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn le(self, o: Self) -> __m256d {
        intrinsic!(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __m256d {
        intrinsic!(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn select(m: __m256d, t: Self, f: Self) -> Self {
        Avx2(intrinsic!(_mm256_blendv_pd(f.0, t.0, m)))
    }
    #[inline(always)]
    fn and(a: __m256d, b: __m256d) -> __m256d {
        intrinsic!(_mm256_and_pd(a, b))
    }
    #[inline(always)]
    fn or(a: __m256d, b: __m256d) -> __m256d {
        intrinsic!(_mm256_or_pd(a, b))
    }
    #[inline(always)]
    fn not(a: __m256d) -> __m256d {
        intrinsic!(_mm256_xor_pd(
            a,
            _mm256_castsi256_pd(_mm256_set1_epi64x(-1))
        ))
    }
    #[inline(always)]
    fn bits(m: __m256d) -> u64 {
        intrinsic!(_mm256_movemask_pd(m)) as u64
    }
}

impl Native for Avx512 {
    const LANES: usize = 8;
    type Mask = __mmask8;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Avx512(intrinsic!(_mm512_set1_pd(x)))
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        assert!(s.len() >= 8);
        // Safety (memory): the slice holds at least 8 f64; `loadu` has no alignment requirement.
        Avx512(intrinsic!(_mm512_loadu_pd(s.as_ptr())))
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 8);
        // Safety (memory): the slice holds at least 8 f64; `storeu` has no alignment requirement.
        intrinsic!(_mm512_storeu_pd(s.as_mut_ptr(), self.0))
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Avx512(intrinsic!(_mm512_add_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Avx512(intrinsic!(_mm512_sub_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Avx512(intrinsic!(_mm512_mul_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Avx512(intrinsic!(_mm512_div_pd(self.0, o.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Avx512(intrinsic!(_mm512_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn neg(self) -> Self {
        // The sign flip in the integer domain: `_mm512_xor_pd` would need AVX-512DQ.
        Avx512(intrinsic!(_mm512_castsi512_pd(_mm512_xor_si512(
            _mm512_castpd_si512(self.0),
            _mm512_set1_epi64(i64::MIN),
        ))))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Avx512(intrinsic!(_mm512_abs_pd(self.0)))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> __mmask8 {
        intrinsic!(_mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> __mmask8 {
        intrinsic!(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn le(self, o: Self) -> __mmask8 {
        intrinsic!(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __mmask8 {
        intrinsic!(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0))
    }
    #[inline(always)]
    fn select(m: __mmask8, t: Self, f: Self) -> Self {
        Avx512(intrinsic!(_mm512_mask_blend_pd(m, f.0, t.0)))
    }
    #[inline(always)]
    fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    fn not(a: __mmask8) -> __mmask8 {
        !a
    }
    #[inline(always)]
    fn bits(m: __mmask8) -> u64 {
        u64::from(m)
    }
}

/// Runs a queue on 8 AVX2 lanes (two `__m256d`), narrowing to 4 for the tail.
///
/// # Safety
///
/// The CPU must support AVX2 (checked by the caller with `is_x86_feature_detected!`).
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn run_avx2(
    queue: &Queue<'_>,
    home: usize,
    out: &mut Vec<(usize, PointResult)>,
) -> Stats {
    lanes::run::<Multi<Avx2, 2>, Multi<Avx2, 1>, Multi<Avx2, 1>, 8>(queue, home, out)
}

/// Runs a queue on 16 AVX-512 lanes (two `__m512d`), narrowing to 8 (one `__m512d`) for the
/// tail.
///
/// # Safety
///
/// The CPU must support AVX-512F (checked by the caller with `is_x86_feature_detected!`); it
/// implies AVX2.
#[target_feature(enable = "avx512f")]
pub(crate) unsafe fn run_avx512(
    queue: &Queue<'_>,
    home: usize,
    out: &mut Vec<(usize, PointResult)>,
) -> Stats {
    lanes::run::<Multi<Avx512, 2>, Multi<Avx512, 1>, Multi<Avx512, 1>, 16>(queue, home, out)
}
