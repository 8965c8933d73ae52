//! Mixed precision for the pair loops: [`Lanes32`], eight `f32` pairs in one AVX register.
//!
//! The particle state stays `f64`. A sweep in mixed precision (the classical scheme's
//! `precision = "mixed"`) forms each pair's separation `x_i - x_j` in `f64`, rounds it and
//! the neighbour's state to `f32`, evaluates the pair function in `f32` eight pairs at a
//! time, and adds the terms to `f64` sums ([`Lane::add_to`]). This is what DualSPHysics
//! does (positions in double, pair arithmetic in float), and twice the pairs per
//! instruction of [`Lanes`], with `f32` square roots and divisions, which are cheaper
//! still. Results differ from the double sweep by `f32` round-off in each pair term
//! (relative 1e-7 of the largest terms); they are still identical for any thread count,
//! as every sum keeps its fixed order.

use super::gather;
use super::{Lanes, Partials, Real, Scalar, LANES};
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Number of pairs a [`Lanes32`] holds: eight `f32`, one AVX register.
pub const LANES32: usize = 8;

/// [`LANES32`] values of one quantity in `f32`, one per pair (the mixed-precision pair
/// loops).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(32))]
pub struct Lanes32(pub [f32; LANES32]);

/// The lane types a pair loop runs in: [`Lanes`] (four `f64`, the default) or
/// [`Lanes32`] (eight `f32`, mixed precision).
pub trait Lane: Scalar {
    /// Lanes from `f64` values, rounded to the lane type (`f(k)` for lane `k`).
    fn from_fn(f: impl FnMut(usize) -> Real) -> Self;
    /// Lanes from `f32` values (`f(k)` for lane `k`), exact in either lane type.
    fn from_fn32(f: impl FnMut(usize) -> f32) -> Self;
    /// Adds the terms `t` of a group of fluid neighbours `m0 .. m0 + n` (`m0` a multiple of
    /// the group width, lane `k` the term of neighbour `m0 + k`, the lanes from `n` on left
    /// out) to interleaved `f64` partial sums: neighbour `m` into lane `m % LANES`, as
    /// [`Partials::add_lanes`] does.
    fn add_to<const N: usize>(t: [Self; N], m0: usize, n: usize, sums: &mut Partials<N>);
    /// Two lanes from groups of four `f64` lanes, `f(h)` for lanes `4h .. 4h + 4` of each,
    /// rounded to the lane type (the lanes of [`crate::math::gather::records`]).
    fn from_quads(f: impl FnMut(usize) -> (Lanes, Lanes)) -> (Self, Self);
}

impl Lane for Lanes {
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> Real) -> Self {
        Lanes::from_fn(f)
    }
    #[inline(always)]
    fn from_fn32(mut f: impl FnMut(usize) -> f32) -> Self {
        Lanes::from_fn(|k| f(k) as Real)
    }
    #[inline(always)]
    fn add_to<const N: usize>(t: [Self; N], m0: usize, n: usize, sums: &mut Partials<N>) {
        debug_assert_eq!(m0 % LANES, 0);
        sums.add_lanes(t, n);
    }
    #[inline(always)]
    fn from_quads(mut f: impl FnMut(usize) -> (Lanes, Lanes)) -> (Self, Self) {
        f(0)
    }
}

impl Lane for Lanes32 {
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> Real) -> Self {
        // two f64 registers rounded to one of f32: 8 loads, 2 conversions
        let lo = Lanes::from_fn(&mut f);
        let hi = Lanes::from_fn(|k| f(k + LANES));
        ops::from_halves(lo, hi)
    }
    #[inline(always)]
    fn from_fn32(f: impl FnMut(usize) -> f32) -> Self {
        Lanes32(std::array::from_fn(f))
    }
    #[inline(always)]
    fn add_to<const N: usize>(t: [Self; N], m0: usize, n: usize, sums: &mut Partials<N>) {
        debug_assert_eq!(m0 % LANES, 0);
        // lanes 0..4 are neighbours m0 .. m0 + 4 (partial lanes 0..4), lanes 4..8 the next
        // four (the same partial lanes again): two f64 group additions, in that order
        let halves = t.map(ops::to_halves);
        sums.add_lanes(halves.map(|h| h.0), n.min(LANES));
        if n > LANES {
            sums.add_lanes(halves.map(|h| h.1), n - LANES);
        }
    }
    #[inline(always)]
    fn from_quads(mut f: impl FnMut(usize) -> (Lanes, Lanes)) -> (Self, Self) {
        let (a_lo, b_lo) = f(0);
        let (a_hi, b_hi) = f(1);
        (ops::from_halves(a_lo, a_hi), ops::from_halves(b_lo, b_hi))
    }
}

/// One `f32` pair at a time: mixed precision's portable form ([`crate::arch`]), which the
/// pair functions compute lane for lane as [`Lanes32`] does (the same operations, each the
/// IEEE-754 `f32` operation, and the same roundings from `f64`), added to the partial sums
/// one term at a time ([`Partials::add_one`]).
impl Lane for f32 {
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> Real) -> Self {
        f(0) as f32
    }
    #[inline(always)]
    fn from_fn32(mut f: impl FnMut(usize) -> f32) -> Self {
        f(0)
    }
    #[inline(always)]
    fn add_to<const N: usize>(t: [Self; N], m0: usize, n: usize, sums: &mut Partials<N>) {
        debug_assert_eq!(n, 1);
        sums.add_one(m0, t.map(|x| x as Real));
    }
    /// Lane 0 of `f(0)` (groups of one are gathered lane by lane, so this is not reached
    /// by [`crate::math::gather`]).
    #[inline(always)]
    fn from_quads(mut f: impl FnMut(usize) -> (Lanes, Lanes)) -> (Self, Self) {
        let (a, b) = f(0);
        (a.0[0] as f32, b.0[0] as f32)
    }
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const WIDTH: usize = 1;
    const TINY: Real = 1e-36;
    #[inline(always)]
    fn splat(v: Real) -> Self {
        v as f32
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        if a < b {
            yes
        } else {
            no
        }
    }
    #[inline(always)]
    fn any(self, f: impl Fn(Real) -> bool) -> bool {
        f(self as Real)
    }
    #[inline(always)]
    fn get(&self, _k: usize) -> Real {
        *self as Real
    }
    #[inline(always)]
    fn set(&mut self, _k: usize, v: Real) {
        *self = v as f32;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f32::mul_add(self, a, b)
    }
}

/// The floating-point type a per-particle field that only the pair loops read is stored
/// in: `f64`, or `f32` where every reader rounds it to `f32` anyway (the MUSCL slopes in
/// mixed precision), which halves its memory and changes no result of those readers.
pub trait Stored: Copy + Default + Send + Sync + 'static {
    /// `x` rounded to this type.
    fn from_real(x: Real) -> Self;
    /// The value as `f64` (exact).
    fn real(self) -> Real;
    /// The records `js` of `len` values each in `flat` (record after record) in lanes of
    /// `T`, `out[q]` field `q` (`W` the lane width): [`crate::math::gather::flat_records`]
    /// for `f64`; for `f32` lane by lane ([`Lane::from_fn32`], no round trip through `f64`).
    fn gather<T: Lane, const W: usize>(flat: &[Self], len: usize, js: &[usize; W], out: &mut [T]);
}

impl Stored for Real {
    #[inline(always)]
    fn from_real(x: Real) -> Self {
        x
    }
    #[inline(always)]
    fn real(self) -> Real {
        self
    }
    #[inline(always)]
    fn gather<T: Lane, const W: usize>(flat: &[Self], len: usize, js: &[usize; W], out: &mut [T]) {
        gather::flat_records(flat, len, js, out);
    }
}

impl Stored for f32 {
    #[inline(always)]
    fn from_real(x: Real) -> Self {
        x as f32
    }
    #[inline(always)]
    fn real(self) -> Real {
        self as Real
    }
    #[inline(always)]
    fn gather<T: Lane, const W: usize>(flat: &[Self], len: usize, js: &[usize; W], out: &mut [T]) {
        // each record's fields as one slice (one bounds check per record, not per field)
        let recs: [&[f32]; W] = js.map(|j| &flat[j * len..(j + 1) * len]);
        for (q, o) in out.iter_mut().enumerate().take(len) {
            *o = T::from_fn32(|k| recs[k][q]);
        }
    }
}

/// The lane-wise operations of [`Lanes32`], each the correctly rounded IEEE-754 `f32`
/// operation of every lane. On x86-64 they are the AVX instructions themselves, which run
/// only on the `avx2+fma` arithmetic path ([`crate::arch`], as for [`Lanes`]); elsewhere a
/// loop over the lanes.
#[cfg(target_arch = "x86_64")]
mod ops {
    use super::{Lanes, Lanes32};
    use std::arch::x86_64::*;

    #[inline(always)]
    fn v(a: Lanes32) -> __m256 {
        crate::arch::check_lanes();
        bytemuck::must_cast(a.0)
    }
    #[inline(always)]
    fn l(a: __m256) -> Lanes32 {
        Lanes32(bytemuck::must_cast(a))
    }
    #[inline(always)]
    fn vd(a: Lanes) -> __m256d {
        crate::arch::check_lanes();
        bytemuck::must_cast(a.0)
    }
    #[inline(always)]
    fn ld(a: __m256d) -> Lanes {
        Lanes(bytemuck::must_cast(a))
    }
    // SAFETY (every `unsafe` below): the intrinsics need AVX (and FMA for `mul_add`), and
    // the lane operations run only on the `avx2+fma` path, on a CPU that has them (as in
    // `math::lane_ops`; `v` and `vd` check it in debug builds).
    macro_rules! binop {
        ($($f:ident: $intrinsic:ident),*) => {$(
            #[inline(always)]
            pub fn $f(a: Lanes32, b: Lanes32) -> Lanes32 {
                l(unsafe { $intrinsic(v(a), v(b)) })
            }
        )*};
    }
    // `min` is `a < b ? a : b` and `max` `a > b ? a : b`, as for `Lanes`
    binop!(add: _mm256_add_ps, sub: _mm256_sub_ps, mul: _mm256_mul_ps, div: _mm256_div_ps,
        min: _mm256_min_ps, max: _mm256_max_ps);
    #[inline(always)]
    pub fn neg(a: Lanes32) -> Lanes32 {
        l(unsafe { _mm256_xor_ps(v(a), _mm256_set1_ps(-0.0)) })
    }
    #[inline(always)]
    pub fn sqrt(a: Lanes32) -> Lanes32 {
        l(unsafe { _mm256_sqrt_ps(v(a)) })
    }
    #[inline(always)]
    pub fn abs(a: Lanes32) -> Lanes32 {
        l(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), v(a)) })
    }
    #[inline(always)]
    pub fn select_lt(a: Lanes32, b: Lanes32, yes: Lanes32, no: Lanes32) -> Lanes32 {
        let lt = unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(v(a), v(b)) };
        l(unsafe { _mm256_blendv_ps(v(no), v(yes), lt) })
    }
    #[inline(always)]
    pub fn mul_add(a: Lanes32, b: Lanes32, c: Lanes32) -> Lanes32 {
        l(unsafe { _mm256_fmadd_ps(v(a), v(b), v(c)) })
    }
    /// Lanes 0..4 from `lo`, 4..8 from `hi`, each rounded to nearest (`as f32`).
    #[inline(always)]
    pub fn from_halves(lo: Lanes, hi: Lanes) -> Lanes32 {
        l(unsafe { _mm256_set_m128(_mm256_cvtpd_ps(vd(hi)), _mm256_cvtpd_ps(vd(lo))) })
    }
    /// Lanes 0..4 and 4..8 widened to `f64` (exact).
    #[inline(always)]
    pub fn to_halves(a: Lanes32) -> (Lanes, Lanes) {
        let a = v(a);
        unsafe {
            (
                ld(_mm256_cvtps_pd(_mm256_castps256_ps128(a))),
                ld(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(a))),
            )
        }
    }
}

/// The portable form of the [`Lanes32`] operations: the same results lane by lane.
#[cfg(not(target_arch = "x86_64"))]
mod ops {
    use super::{Lanes, Lanes32};
    use crate::math::LANES;

    #[inline(always)]
    fn zip(a: Lanes32, b: Lanes32, f: impl Fn(f32, f32) -> f32) -> Lanes32 {
        Lanes32(std::array::from_fn(|k| f(a.0[k], b.0[k])))
    }
    macro_rules! binop {
        ($($f:ident: $op:expr),*) => {$(
            #[inline(always)]
            pub fn $f(a: Lanes32, b: Lanes32) -> Lanes32 {
                zip(a, b, $op)
            }
        )*};
    }
    binop!(add: |x, y| x + y, sub: |x, y| x - y, mul: |x, y| x * y, div: |x, y| x / y,
        min: |x, y| if x < y { x } else { y }, max: |x, y| if x > y { x } else { y });
    #[inline(always)]
    pub fn neg(a: Lanes32) -> Lanes32 {
        Lanes32(a.0.map(|x| -x))
    }
    #[inline(always)]
    pub fn sqrt(a: Lanes32) -> Lanes32 {
        Lanes32(a.0.map(f32::sqrt))
    }
    #[inline(always)]
    pub fn abs(a: Lanes32) -> Lanes32 {
        Lanes32(a.0.map(f32::abs))
    }
    #[inline(always)]
    pub fn select_lt(a: Lanes32, b: Lanes32, yes: Lanes32, no: Lanes32) -> Lanes32 {
        Lanes32(std::array::from_fn(|k| {
            if a.0[k] < b.0[k] {
                yes.0[k]
            } else {
                no.0[k]
            }
        }))
    }
    #[inline(always)]
    pub fn mul_add(a: Lanes32, b: Lanes32, c: Lanes32) -> Lanes32 {
        Lanes32(std::array::from_fn(|k| {
            f32::mul_add(a.0[k], b.0[k], c.0[k])
        }))
    }
    #[inline(always)]
    pub fn from_halves(lo: Lanes, hi: Lanes) -> Lanes32 {
        Lanes32(std::array::from_fn(|k| {
            if k < LANES {
                lo.0[k] as f32
            } else {
                hi.0[k - LANES] as f32
            }
        }))
    }
    #[inline(always)]
    pub fn to_halves(a: Lanes32) -> (Lanes, Lanes) {
        (
            Lanes::from_fn(|k| a.0[k] as f64),
            Lanes::from_fn(|k| a.0[k + LANES] as f64),
        )
    }
}

macro_rules! lanes32_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident) => {
        impl $tr for Lanes32 {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                ops::$f(self, o)
            }
        }
        impl $atr for Lanes32 {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = ops::$f(*self, o);
            }
        }
    };
}
lanes32_binop!(Add, add, AddAssign, add_assign);
lanes32_binop!(Sub, sub, SubAssign, sub_assign);
impl Mul for Lanes32 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        ops::mul(self, o)
    }
}
impl Div for Lanes32 {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        ops::div(self, o)
    }
}
impl Neg for Lanes32 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        ops::neg(self)
    }
}

impl Scalar for Lanes32 {
    const ZERO: Self = Lanes32([0.0; LANES32]);
    const WIDTH: usize = LANES32;
    const TINY: Real = 1e-36;
    /// `v` rounded to `f32` in every lane (plain stores, legal on either path, as for
    /// [`Lanes`]).
    #[inline(always)]
    fn splat(v: Real) -> Self {
        Lanes32([v as f32; LANES32])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        ops::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        ops::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        ops::max(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        ops::abs(self)
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        ops::select_lt(a, b, yes, no)
    }
    #[inline(always)]
    fn any(self, f: impl Fn(Real) -> bool) -> bool {
        self.0.iter().fold(false, |a, &x| a | f(x as Real))
    }
    #[inline(always)]
    fn get(&self, k: usize) -> Real {
        self.0[k] as Real
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: Real) {
        self.0[k] = v as f32;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        ops::mul_add(self, a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of every sign and size, subnormal and zero included, and the lane functions
    /// of eight of them.
    fn samples() -> Vec<Lanes32> {
        let xs: Vec<f32> = [
            0.0, -0.0, 1.0, -1.5, 3.25e-3, 7.0e4, -2.5e-41, 1.0e-30, 0.1, -0.7, 13.0, 1e8, -3.0e-5,
            0.333, 2.0, -2.0,
        ]
        .to_vec();
        (0..xs.len())
            .map(|s| Lanes32(std::array::from_fn(|k| xs[(s + 3 * k) % xs.len()])))
            .collect()
    }

    /// Every lane operation is the `f32` operation of each lane, bit for bit.
    #[test]
    fn lane_operations_are_the_f32_operations() {
        crate::arch::with_lanes(|_| {
            let s = samples();
            let same = |a: Lanes32, f: &dyn Fn(usize) -> f32| {
                for k in 0..LANES32 {
                    assert_eq!(a.0[k].to_bits(), f(k).to_bits(), "lane {k}");
                }
            };
            for a in &s {
                for b in &s {
                    let (x, y) = (a.0, b.0);
                    same(*a + *b, &|k| x[k] + y[k]);
                    same(*a - *b, &|k| x[k] - y[k]);
                    same(*a * *b, &|k| x[k] * y[k]);
                    same(*a / *b, &|k| x[k] / y[k]);
                    same(a.min(*b), &|k| if x[k] < y[k] { x[k] } else { y[k] });
                    same(a.max(*b), &|k| if x[k] > y[k] { x[k] } else { y[k] });
                    same(Lanes32::select_lt(*a, *b, *b, *a), &|k| {
                        if x[k] < y[k] {
                            y[k]
                        } else {
                            x[k]
                        }
                    });
                }
                let x = a.0;
                same(-*a, &|k| -x[k]);
                same(a.abs(), &|k| x[k].abs());
                same(a.abs().sqrt(), &|k| x[k].abs().sqrt());
            }
        });
    }

    /// The conversions round each `f64` to nearest `f32` and widen exactly, and a group
    /// added to the partial sums gives the sums of its terms one by one, lane `m % 4`.
    #[test]
    fn conversions_and_group_sums() {
        crate::arch::with_lanes(|_| {
            let x = |k: usize| 0.1 * (k as Real + 1.0) - 0.37 * k as Real * k as Real;
            let a = <Lanes32 as Lane>::from_fn(x);
            for k in 0..LANES32 {
                assert_eq!(a.0[k], x(k) as f32);
                assert_eq!(a.get(k), x(k) as f32 as f64);
            }
            for n in 1..=LANES32 {
                let mut group = Partials::<1>::ZERO;
                let mut one = Partials::<1>::ZERO;
                // a first group of four f64 neighbours, then the f32 group
                let first = Lanes::from_fn(|k| 1.0 / (k as Real + 3.0));
                group.add_lanes([first], LANES);
                Lane::add_to([a], LANES, n, &mut group);
                for k in 0..LANES {
                    one.add_one(k, [first.0[k]]);
                }
                for k in 0..n {
                    one.add_one(LANES + k, [a.get(k)]);
                }
                assert_eq!(
                    group.total()[0].to_bits(),
                    one.total()[0].to_bits(),
                    "n = {n}"
                );
            }
        });
    }
}
