//! The portable engine: `wide::f64x4` at the target's baseline features (two SSE2 `f64x2` on
//! x86-64, NEON on aarch64, plain arrays elsewhere). No `unsafe` here.

use wide::{f64x4, CmpGe, CmpGt, CmpLe, CmpLt};

use super::lanes;
use super::{Multi, Native, Queue, Stats};
use crate::point::PointResult;

/// One `wide::f64x4`.
#[derive(Clone, Copy)]
pub(crate) struct Wide4(f64x4);

impl Native for Wide4 {
    const LANES: usize = 4;
    type Mask = f64x4;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Wide4(f64x4::splat(x))
    }
    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        let a: [f64; 4] = s[..4].try_into().expect("4 lanes");
        Wide4(f64x4::from(a))
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[..4].copy_from_slice(&self.0.to_array());
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Wide4(self.0 + o.0)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Wide4(self.0 - o.0)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Wide4(self.0 * o.0)
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        Wide4(self.0 / o.0)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Wide4(self.0.sqrt())
    }
    #[inline(always)]
    fn neg(self) -> Self {
        Wide4(self.0 ^ f64x4::splat(-0.0))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Wide4(self.0 & f64x4::splat(f64::from_bits(!(1u64 << 63))))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> f64x4 {
        self.0.cmp_ge(o.0)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> f64x4 {
        self.0.cmp_gt(o.0)
    }
    #[inline(always)]
    fn le(self, o: Self) -> f64x4 {
        self.0.cmp_le(o.0)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> f64x4 {
        self.0.cmp_lt(o.0)
    }
    #[inline(always)]
    fn select(m: f64x4, t: Self, f: Self) -> Self {
        Wide4(m.blend(t.0, f.0))
    }
    #[inline(always)]
    fn and(a: f64x4, b: f64x4) -> f64x4 {
        a & b
    }
    #[inline(always)]
    fn or(a: f64x4, b: f64x4) -> f64x4 {
        a | b
    }
    #[inline(always)]
    fn not(a: f64x4) -> f64x4 {
        a ^ f64x4::splat(f64::from_bits(u64::MAX))
    }
    #[inline(always)]
    fn bits(m: f64x4) -> u64 {
        m.move_mask() as u64
    }
}

/// Runs a queue on 8 portable lanes (two `f64x4`), narrowing to 4 for the tail.
pub(crate) fn run(queue: &Queue<'_>, home: usize, out: &mut Vec<(usize, PointResult)>) -> Stats {
    lanes::run::<Multi<Wide4, 2>, Multi<Wide4, 1>, Multi<Wide4, 1>, 8>(queue, home, out)
}
