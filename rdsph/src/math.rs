//! Small fixed-size linear algebra. The only module that knows how vectors are stored.
//!
//! `Vector<D>` and `Matrix<D>` are plain arrays with the arithmetic the solver needs; every
//! physics module is generic over the dimension `D` (2 or 3) through them.

use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

pub mod exact_sum;
pub mod gather;
mod mixed;
pub use mixed::{Lane, Lanes32, Stored, LANES32};

/// Floating-point type of the solver state.
pub type Real = f64;

/// A `D`-dimensional vector. Its components are `Real` everywhere but in the pair
/// functions, which also compute on [`Lanes`]: several pairs at once, with the same
/// operations in the same order lane by lane.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(transparent)]
pub struct Vector<const D: usize, T = Real>(pub [T; D]);

impl<const D: usize, T: Scalar> Default for Vector<D, T> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize, T: Scalar> Vector<D, T> {
    /// The zero vector.
    #[inline(always)]
    pub const fn zero() -> Self {
        Vector([T::ZERO; D])
    }
    /// A vector with every component equal to `v`.
    #[inline(always)]
    pub const fn splat(v: T) -> Self {
        Vector([v; D])
    }
    /// The `Real` vector `v` in every lane.
    #[inline(always)]
    pub fn lift(v: &Vector<D>) -> Self {
        Vector(v.0.map(T::splat))
    }
    /// Dot product.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> T {
        let mut s = self.0[0] * o.0[0];
        for k in 1..D {
            s = self.0[k].mul_add(o.0[k], s);
        }
        s
    }
    /// Squared Euclidean norm.
    #[inline(always)]
    pub fn norm2(&self) -> T {
        self.dot(self)
    }
    /// Euclidean norm.
    #[inline(always)]
    pub fn norm(&self) -> T {
        self.norm2().sqrt()
    }
}

impl<const D: usize, T: Scalar> Vector<D, T> {
    /// The `Real` vector of lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vector<D> {
        Vector(self.0.map(|x| x.get(k)))
    }
}

impl<const D: usize> Vector<D> {
    /// Builds a vector from a slice of length `D` (panics otherwise: callers check lengths).
    pub fn from_slice(s: &[Real]) -> Self {
        let mut v = Self::zero();
        v.0.copy_from_slice(s);
        v
    }
    /// Unit vector in the same direction, or zero for the zero vector.
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        if n > 0.0 {
            *self * (1.0 / n)
        } else {
            Self::zero()
        }
    }
    /// Component-wise minimum.
    pub fn min(&self, o: &Self) -> Self {
        let mut r = *self;
        for k in 0..D {
            r.0[k] = r.0[k].min(o.0[k]);
        }
        r
    }
    /// Component-wise maximum.
    pub fn max(&self, o: &Self) -> Self {
        let mut r = *self;
        for k in 0..D {
            r.0[k] = r.0[k].max(o.0[k]);
        }
        r
    }
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }
    /// Outer product `self (x) o`, a `D x D` matrix with entries `self[a] * o[b]`.
    #[inline(always)]
    pub fn outer(&self, o: &Self) -> Matrix<D> {
        let mut m = Matrix::zero();
        for a in 0..D {
            for b in 0..D {
                m.0[a][b] = self.0[a] * o.0[b];
            }
        }
        m
    }
}

impl<const D: usize, T> Index<usize> for Vector<D, T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, k: usize) -> &T {
        &self.0[k]
    }
}
impl<const D: usize, T> IndexMut<usize> for Vector<D, T> {
    #[inline(always)]
    fn index_mut(&mut self, k: usize) -> &mut T {
        &mut self.0[k]
    }
}

macro_rules! vec_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const D: usize, T: Scalar> $tr for Vector<D, T> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut r = self;
                for k in 0..D {
                    r.0[k] = self.0[k] $op o.0[k];
                }
                r
            }
        }
    };
}
vec_binop!(Add, add, +);
vec_binop!(Sub, sub, -);

impl<const D: usize, T: Scalar> AddAssign for Vector<D, T> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] += o.0[k];
        }
    }
}
impl<const D: usize, T: Scalar> SubAssign for Vector<D, T> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        for k in 0..D {
            self.0[k] -= o.0[k];
        }
    }
}
impl<const D: usize, T: Scalar> Mul<T> for Vector<D, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        let mut r = self;
        for k in 0..D {
            r.0[k] = r.0[k] * s;
        }
        r
    }
}
impl<const D: usize> Mul<Vector<D>> for Real {
    type Output = Vector<D>;
    #[inline(always)]
    fn mul(self, v: Vector<D>) -> Vector<D> {
        v * self
    }
}
impl<const D: usize, T: Scalar> Div<T> for Vector<D, T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, s: T) -> Self {
        self * (T::splat(1.0) / s)
    }
}
impl<const D: usize, T: Scalar> Neg for Vector<D, T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self * T::splat(-1.0)
    }
}

/// What the pair functions compute in: a `Real`, or [`Lanes`]. Every operation acts lane
/// by lane exactly as on `Real`, so a pair function written over `T: Scalar` gives, in
/// lane `k` of its `Lanes` form, bitwise what its `Real` form gives for pair `k`.
pub trait Scalar:
    Copy
    + std::fmt::Debug
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// Zero in every lane.
    const ZERO: Self;
    /// Number of lanes.
    const WIDTH: usize;
    /// A positive product below which a shared denominator is treated as underflowed
    /// (its reciprocal would overflow): `1e-280` for `f64`, `1e-36` for `f32`.
    const TINY: Real;
    /// `v` in every lane.
    fn splat(v: Real) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// `self < o ? self : o` lane by lane (`Real::min` but for NaN and signed zeros, which
    /// `Real::min` leaves open: this one is defined, and is one instruction).
    fn min(self, o: Self) -> Self;
    /// `self > o ? self : o` lane by lane.
    fn max(self, o: Self) -> Self;
    /// `Real::abs` lane by lane.
    fn abs(self) -> Self;
    /// `yes` where `a < b`, `no` elsewhere, lane by lane (a branch-free select).
    fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self;
    /// Whether `f` holds in any lane (without a branch per lane: the common "no lane
    /// needs the rare path" test of the pair functions).
    fn any(self, f: impl Fn(Real) -> bool) -> bool;
    /// Lane `k` (`k < WIDTH`), as a `Real`.
    fn get(&self, k: usize) -> Real;
    /// Sets lane `k` to `v` (rounded to the lane type), to fix up some lanes one by one (a
    /// rare branch of a pair function).
    fn set(&mut self, k: usize, v: Real);
    /// `self * a + b` with one rounding: the fused multiply-add, for `Real` and the lanes
    /// alike, on every arithmetic path ([`crate::arch`]: an FMA instruction on `avx2+fma`,
    /// the platform's `fma` on the portable path), so that the one-pair and the lane forms
    /// of a pair function, and the paths, stay bitwise equal. Used where it keeps a pair
    /// function's symmetry exact: in dot products (`(-a) . b = -(a . b)` bitwise) and in
    /// terms whose operands are the same seen from `i` or `j`.
    fn mul_add(self, a: Self, b: Self) -> Self;
}

impl Scalar for Real {
    const ZERO: Self = 0.0;
    const WIDTH: usize = 1;
    const TINY: Real = 1e-280;
    #[inline(always)]
    fn splat(v: Real) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Real::sqrt(self)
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
        Real::abs(self)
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
        f(self)
    }
    #[inline(always)]
    fn get(&self, _k: usize) -> Real {
        *self
    }
    #[inline(always)]
    fn set(&mut self, _k: usize, v: Real) {
        *self = v;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Real::mul_add(self, a, b)
    }
}

/// Number of pairs a [`Lanes`] holds: four `f64`, one AVX2 register.
pub const LANES: usize = 4;

/// [`LANES`] values of one quantity, one per pair, computed together so that the compiler
/// can keep them in one vector register (the pair loops' SIMD form, `pairloop`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(32))]
pub struct Lanes(pub [Real; LANES]);

impl Lanes {
    /// Lanes from a function of the lane index.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> Real) -> Self {
        Lanes(std::array::from_fn(f))
    }
}

/// The lane-wise operations of [`Lanes`], with exactly the results of the `Real` ones of
/// [`Scalar`] (IEEE-754 operations are correctly rounded, and `min`, `max` and the select
/// are defined by the same comparison). On x86-64 they are the AVX instructions
/// themselves, one instruction on a 256-bit register each, and run only on the
/// `avx2+fma` arithmetic path ([`crate::arch`]); elsewhere a loop over the four lanes.
#[cfg(target_arch = "x86_64")]
mod lane_ops {
    use super::Lanes;
    use std::arch::x86_64::*;

    #[inline(always)]
    fn v(a: Lanes) -> __m256d {
        crate::arch::check_lanes();
        bytemuck::must_cast(a.0)
    }
    #[inline(always)]
    fn l(a: __m256d) -> Lanes {
        Lanes(bytemuck::must_cast(a))
    }
    // SAFETY (every `unsafe` below): the intrinsics need AVX (and FMA for `mul_add`), and
    // the lane operations run only on the `avx2+fma` path, on a CPU that has them: the
    // driver hands lanes to the pair functions only inside `arch::dispatch_lanes`' lane
    // closure, and tests run them through `arch::with_lanes` (`v` checks it in debug
    // builds, `arch::check_lanes`).
    macro_rules! binop {
        ($($f:ident: $intrinsic:ident),*) => {$(
            #[inline(always)]
            pub fn $f(a: Lanes, b: Lanes) -> Lanes {
                l(unsafe { $intrinsic(v(a), v(b)) })
            }
        )*};
    }
    // `min` is `a < b ? a : b` and `max` `a > b ? a : b`: the definitions of vminpd and
    // vmaxpd, and of `Scalar::min` and `max` on `Real`
    binop!(add: _mm256_add_pd, sub: _mm256_sub_pd, mul: _mm256_mul_pd, div: _mm256_div_pd,
        min: _mm256_min_pd, max: _mm256_max_pd);
    /// Flips the sign bits, as `-x` does.
    #[inline(always)]
    pub fn neg(a: Lanes) -> Lanes {
        l(unsafe { _mm256_xor_pd(v(a), _mm256_set1_pd(-0.0)) })
    }
    #[inline(always)]
    pub fn sqrt(a: Lanes) -> Lanes {
        l(unsafe { _mm256_sqrt_pd(v(a)) })
    }
    /// Clears the sign bits, as `abs` does.
    #[inline(always)]
    pub fn abs(a: Lanes) -> Lanes {
        l(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), v(a)) })
    }
    #[inline(always)]
    pub fn select_lt(a: Lanes, b: Lanes, yes: Lanes, no: Lanes) -> Lanes {
        let lt = unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(v(a), v(b)) };
        l(unsafe { _mm256_blendv_pd(v(no), v(yes), lt) })
    }
    #[inline(always)]
    pub fn mul_add(a: Lanes, b: Lanes, c: Lanes) -> Lanes {
        l(unsafe { _mm256_fmadd_pd(v(a), v(b), v(c)) })
    }
}

/// The portable form of the lane operations (see the AVX one): the same results lane by
/// lane.
#[cfg(not(target_arch = "x86_64"))]
mod lane_ops {
    use super::{Lanes, Real, Scalar};

    #[inline(always)]
    fn zip(a: Lanes, b: Lanes, f: impl Fn(Real, Real) -> Real) -> Lanes {
        Lanes::from_fn(|k| f(a.0[k], b.0[k]))
    }
    macro_rules! binop {
        ($($f:ident: $op:expr),*) => {$(
            #[inline(always)]
            pub fn $f(a: Lanes, b: Lanes) -> Lanes {
                zip(a, b, $op)
            }
        )*};
    }
    binop!(add: |x, y| x + y, sub: |x, y| x - y, mul: |x, y| x * y, div: |x, y| x / y,
        min: Scalar::min, max: Scalar::max);
    #[inline(always)]
    pub fn neg(a: Lanes) -> Lanes {
        Lanes(a.0.map(|x| -x))
    }
    #[inline(always)]
    pub fn sqrt(a: Lanes) -> Lanes {
        Lanes(a.0.map(Real::sqrt))
    }
    #[inline(always)]
    pub fn abs(a: Lanes) -> Lanes {
        Lanes(a.0.map(Real::abs))
    }
    #[inline(always)]
    pub fn select_lt(a: Lanes, b: Lanes, yes: Lanes, no: Lanes) -> Lanes {
        Lanes::from_fn(|k| Real::select_lt(a.0[k], b.0[k], yes.0[k], no.0[k]))
    }
    #[inline(always)]
    pub fn mul_add(a: Lanes, b: Lanes, c: Lanes) -> Lanes {
        Lanes::from_fn(|k| Real::mul_add(a.0[k], b.0[k], c.0[k]))
    }
}

macro_rules! lanes_binop {
    ($tr:ident, $f:ident, $atr:ident, $af:ident) => {
        impl $tr for Lanes {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                lane_ops::$f(self, o)
            }
        }
        impl $atr for Lanes {
            #[inline(always)]
            fn $af(&mut self, o: Self) {
                *self = lane_ops::$f(*self, o);
            }
        }
    };
}
lanes_binop!(Add, add, AddAssign, add_assign);
lanes_binop!(Sub, sub, SubAssign, sub_assign);
impl Mul for Lanes {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        lane_ops::mul(self, o)
    }
}
impl Div for Lanes {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        lane_ops::div(self, o)
    }
}
impl Neg for Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        lane_ops::neg(self)
    }
}

impl Scalar for Lanes {
    const ZERO: Self = Lanes([0.0; LANES]);
    const WIDTH: usize = LANES;
    const TINY: Real = 1e-280;
    /// Plain stores, so legal on either path (the initial state of a lane sweep's
    /// accumulator is splatted on both; on the lane path they are one broadcast).
    #[inline(always)]
    fn splat(v: Real) -> Self {
        Lanes([v; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        lane_ops::sqrt(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        lane_ops::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        lane_ops::max(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        lane_ops::abs(self)
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        lane_ops::select_lt(a, b, yes, no)
    }
    #[inline(always)]
    fn any(self, f: impl Fn(Real) -> bool) -> bool {
        self.0.iter().fold(false, |a, &x| a | f(x))
    }
    #[inline(always)]
    fn get(&self, k: usize) -> Real {
        self.0[k]
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: Real) {
        self.0[k] = v;
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        lane_ops::mul_add(self, a, b)
    }
}

/// `t` in its first `n` lanes and zero in the others (`1 <= n <= LANES`): the real lanes of
/// a driver's group, whose last group may be partial.
#[inline(always)]
fn first_lanes(t: Lanes, n: usize) -> Lanes {
    if n == LANES {
        t
    } else {
        Lanes::select_lt(
            Lanes([0.0, 1.0, 2.0, 3.0]),
            Lanes::splat(n as Real),
            t,
            Lanes::ZERO,
        )
    }
}

/// Interleaved partial sums of `N` quantities over a particle's fluid neighbours: the term of
/// the `m`-th neighbour goes into lane `m % LANES` of each partial sum, and the total of a
/// quantity is `((l0 + l1) + l2) + l3`. The one-pair path adds each term into its lane
/// ([`Partials::add_one`]), the lane path a whole group of [`LANES`] neighbours with one
/// vector addition per quantity ([`Partials::add_lanes`]): both add the same terms to the
/// same partial sums in the same order, so their totals agree bitwise, and the lane path
/// needs no shuffle to take its lanes apart. The order is fixed by the neighbours' order
/// alone, so it does not depend on the thread count either.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Partials<const N: usize>(pub [Lanes; N]);

impl<const N: usize> Partials<N> {
    /// All sums zero.
    pub const ZERO: Self = Partials([Lanes([0.0; LANES]); N]);

    /// Adds the terms `t` of the neighbour with index `m` (counted from zero in the order
    /// the sweep visits them) into lane `m % LANES`.
    #[inline(always)]
    pub fn add_one(&mut self, m: usize, t: [Real; N]) {
        let k = m % LANES;
        for (s, t) in self.0.iter_mut().zip(t) {
            s.0[k] += t;
        }
    }

    /// Adds the terms of a group of neighbours `m0 .. m0 + n` with `m0` a multiple of
    /// [`LANES`] (the driver's groups): lane `k` of `t` is the term of neighbour `m0 + k`;
    /// the lanes from `n` on are left out (a partial sum is never `-0`, so adding `+0` to
    /// it changes no bit).
    #[inline(always)]
    pub fn add_lanes(&mut self, t: [Lanes; N], n: usize) {
        for (s, t) in self.0.iter_mut().zip(t) {
            *s += first_lanes(t, n);
        }
    }

    /// [`Partials::add_one`] of the terms `a[q] * b`, each product added in one fused
    /// multiply-add ([`Scalar::mul_add`]).
    #[inline(always)]
    pub fn mul_add_one(&mut self, m: usize, a: [Real; N], b: Real) {
        let k = m % LANES;
        for (s, a) in self.0.iter_mut().zip(a) {
            s.0[k] = Scalar::mul_add(a, b, s.0[k]);
        }
    }

    /// [`Partials::add_lanes`] of the terms `a[q] * b`, as [`Partials::mul_add_one`] does
    /// for each lane: bitwise the same sums. The lanes from `n` on add `a[q] * 0` (their
    /// `a` repeat a real neighbour's, so they are finite), which changes no bit.
    #[inline(always)]
    pub fn mul_add_lanes(&mut self, a: [Lanes; N], b: Lanes, n: usize) {
        let b = first_lanes(b, n);
        for (s, a) in self.0.iter_mut().zip(a) {
            *s = a.mul_add(b, *s);
        }
    }

    /// `((l0 + l1) + l2) + l3` of each quantity.
    #[inline(always)]
    pub fn total(&self) -> [Real; N] {
        self.0
            .map(|s| s.0.iter().skip(1).fold(s.0[0], |a, &l| a + l))
    }
}

/// A `D x D` matrix, row-major: `m.0[row][col]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrix<const D: usize>(pub [[Real; D]; D]);

impl<const D: usize> Default for Matrix<D> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize> Matrix<D> {
    /// The zero matrix.
    pub const fn zero() -> Self {
        Matrix([[0.0; D]; D])
    }
    /// The identity matrix.
    pub fn identity() -> Self {
        let mut m = Self::zero();
        for k in 0..D {
            m.0[k][k] = 1.0;
        }
        m
    }
    /// Matrix-vector product.
    #[inline(always)]
    pub fn mul_vec(&self, v: &Vector<D>) -> Vector<D> {
        let mut r = Vector::zero();
        for a in 0..D {
            let mut s = 0.0;
            for b in 0..D {
                s += self.0[a][b] * v.0[b];
            }
            r.0[a] = s;
        }
        r
    }
    /// Transpose.
    pub fn transpose(&self) -> Self {
        let mut r = Self::zero();
        for a in 0..D {
            for b in 0..D {
                r.0[a][b] = self.0[b][a];
            }
        }
        r
    }
    /// The rows as vectors.
    #[inline(always)]
    pub fn rows(&self) -> [Vector<D>; D] {
        self.0.map(Vector)
    }
    /// Row `a` as a vector.
    #[inline(always)]
    pub fn row(&self, a: usize) -> Vector<D> {
        Vector(self.0[a])
    }
    /// Determinant (D = 1, 2 or 3).
    pub fn det(&self) -> Real {
        let m = &self.0;
        match D {
            1 => m[0][0],
            2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
            3 => {
                m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                    - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
            }
            _ => unreachable!("only 1-, 2- and 3-D are supported"),
        }
    }
    /// Smallest eigenvalue of the symmetric part `(M + M^T)/2` (D = 1, 2 or 3), in closed
    /// form (the trigonometric solution of the cubic in 3-D). It is a Lipschitz function of
    /// the entries (Weyl's inequality), unlike any eigenvector, and invariant under a
    /// reflection of the axes: mirror images give the same value to round-off.
    pub fn min_symmetric_eigenvalue(&self) -> Real {
        let m = &self.0;
        let s = |a: usize, b: usize| 0.5 * (m[a][b] + m[b][a]);
        match D {
            1 => m[0][0],
            2 => {
                let (a, b, d) = (m[0][0], s(0, 1), m[1][1]);
                0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
            }
            3 => {
                let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
                let off = s(0, 1) * s(0, 1) + s(0, 2) * s(0, 2) + s(1, 2) * s(1, 2);
                let diag = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2);
                let p = ((diag + 2.0 * off) / 6.0).sqrt();
                if p <= Real::EPSILON * q.abs() {
                    return q;
                }
                // B = (M - q I)/p; r = det(B)/2 in [-1, 1]
                let mut b = Matrix::<3>::zero();
                for a in 0..3 {
                    for c in 0..3 {
                        b.0[a][c] = (s(a, c) - if a == c { q } else { 0.0 }) / p;
                    }
                }
                let r = (0.5 * b.det()).clamp(-1.0, 1.0);
                let phi = r.acos() / 3.0;
                q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
            }
            _ => unreachable!("only 1-, 2- and 3-D are supported"),
        }
    }
    /// Frobenius norm.
    pub fn norm(&self) -> Real {
        self.norm2().sqrt()
    }
    /// Squared Frobenius norm, the sum of the squared entries.
    #[inline]
    pub fn norm2(&self) -> Real {
        self.0.iter().flatten().map(|x| x * x).sum::<Real>()
    }
    /// The adjugate, `det(M) M^-1` (D = 1, 2 or 3): the transposed cofactors.
    #[inline]
    pub fn adjugate(&self) -> Self {
        let m = &self.0;
        let mut r = Self::zero();
        match D {
            1 => r.0[0][0] = 1.0,
            2 => {
                r.0[0][0] = m[1][1];
                r.0[0][1] = -m[0][1];
                r.0[1][0] = -m[1][0];
                r.0[1][1] = m[0][0];
            }
            3 => {
                for a in 0..3 {
                    for b in 0..3 {
                        // cofactor of (b, a) gives entry (a, b)
                        let (r0, r1) = ((b + 1) % 3, (b + 2) % 3);
                        let (c0, c1) = ((a + 1) % 3, (a + 2) % 3);
                        r.0[a][b] = m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
                    }
                }
            }
            _ => unreachable!("only 1-, 2- and 3-D are supported"),
        }
        r
    }
    /// The determinant, or `None` when it is NaN or `|det|` is not above `min_det`.
    #[inline]
    pub fn regular_det(&self, min_det: Real) -> Option<Real> {
        let d = self.det();
        (d.abs() > min_det).then_some(d)
    }
    /// Inverse by the adjugate, or `None` when `|det|` is below `min_det`.
    pub fn try_inverse(&self, min_det: Real) -> Option<Self> {
        let d = self.regular_det(min_det)?;
        Some(self.adjugate().over(d))
    }
    /// Every entry divided by `d` (a division each, not a product with `1/d`).
    #[inline]
    pub fn over(&self, d: Real) -> Self {
        Matrix(self.0.map(|row| row.map(|x| x / d)))
    }
}

impl<const D: usize> Add for Matrix<D> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut r = self;
        for a in 0..D {
            for b in 0..D {
                r.0[a][b] += o.0[a][b];
            }
        }
        r
    }
}
impl<const D: usize> AddAssign for Matrix<D> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const D: usize> Mul<Real> for Matrix<D> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: Real) -> Self {
        let mut r = self;
        for a in 0..D {
            for b in 0..D {
                r.0[a][b] *= s;
            }
        }
        r
    }
}
impl<const D: usize> Mul for Matrix<D> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut r = Self::zero();
        for a in 0..D {
            for b in 0..D {
                let mut s = 0.0;
                for k in 0..D {
                    s += self.0[a][k] * o.0[k][b];
                }
                r.0[a][b] = s;
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::arch::{self, Path};

    /// `mul_add` rounds once, for `Real` and `f32` on every path (`(1 + e)(1 - e) - 1 =
    /// -e^2` exactly, which an unfused form rounds to zero), and the lanes' is lane by lane
    /// that of `Real` (where the lanes run).
    #[test]
    fn mul_add_fuses_on_every_path_and_in_lanes() {
        let e = (2.0 as Real).powi(-30);
        let (a, b, c) = (1.0 + e, 1.0 - e, -1.0);
        let e32 = (2.0f32).powi(-14);
        for path in Path::ALL {
            let Some(()) = arch::on(path, || {
                assert_eq!(Scalar::mul_add(a, b, c), -e * e, "{path}");
                assert_eq!(Scalar::mul_add(1.0 + e32, 1.0 - e32, -1.0f32), -e32 * e32);
                assert_eq!(
                    Vector([a, 3.0]).dot(&Vector([b, 0.5])),
                    Scalar::mul_add(3.0, 0.5, a * b)
                );
            }) else {
                continue;
            };
        }
        arch::with_lanes(|_| {
            let lanes = |x: Real| Lanes::from_fn(|k| x * (k + 1) as Real);
            let got = lanes(a).mul_add(lanes(b), lanes(c));
            for k in 0..LANES {
                let s = (k + 1) as Real;
                assert_eq!(got.0[k], Scalar::mul_add(a * s, b * s, c * s));
            }
            let l32 = |x: f32| Lanes32([x; LANES32]);
            let got32 = l32(1.0 + e32).mul_add(l32(1.0 - e32), l32(-1.0));
            assert_eq!(got32, l32(-e32 * e32));
        });
    }

    /// Inputs of every sign and size, zeros, subnormals and infinities included.
    fn awkward(k: usize) -> Real {
        const X: [Real; 15] = [
            0.0,
            -0.0,
            1.0,
            -1.5,
            3.0e-310,
            -2.5e-300,
            7.25e3,
            1e300,
            -1e-5,
            0.1,
            Real::INFINITY,
            Real::NEG_INFINITY,
            2.0,
            -0.7,
            1.0 / 3.0,
        ];
        X[(k * 7 + k / 15) % 15]
            * if k.is_multiple_of(5) {
                1.0 + 1e-9 * k as Real
            } else {
                1.0
            }
    }

    /// Bits with every NaN the same (NaN payloads are not promised: a NaN stops a run).
    fn bits64(x: Real) -> u64 {
        if x.is_nan() {
            u64::MAX
        } else {
            x.to_bits()
        }
    }
    fn bits32(x: f32) -> u64 {
        if x.is_nan() {
            u64::MAX
        } else {
            x.to_bits() as u64
        }
    }

    /// Every lane operation of `Lanes` and `Lanes32` is, lane by lane, bitwise the
    /// operation of the one-pair forms (`Real`, `f32`) that the portable path runs
    /// ([`crate::arch`]), on inputs of every kind, the roundings from `f64` included.
    #[test]
    fn lane_operations_are_the_one_pair_operations() {
        arch::with_lanes(|_| {
            for s in 0..200 {
                let [a, b, c] = [s, s + 17, s + 5].map(|t| Lanes::from_fn(|k| awkward(t + 3 * k)));
                type Op = fn(Real, Real, Real) -> Real;
                let ops: [(Lanes, Op); 11] = [
                    (a + b, |x, y, _| x + y),
                    (a - b, |x, y, _| x - y),
                    (a * b, |x, y, _| x * y),
                    (a / b, |x, y, _| x / y),
                    (-a, |x, _, _| -x),
                    (Scalar::abs(a).sqrt(), |x, _, _| {
                        Scalar::sqrt(Scalar::abs(x))
                    }),
                    (a.sqrt(), |x, _, _| Scalar::sqrt(x)),
                    (Scalar::min(a, b), |x, y, _| Scalar::min(x, y)),
                    (Scalar::max(a, b), |x, y, _| Scalar::max(x, y)),
                    (Lanes::select_lt(a, b, b, c), |x, y, z| {
                        Real::select_lt(x, y, y, z)
                    }),
                    (a.mul_add(b, c), |x, y, z| Scalar::mul_add(x, y, z)),
                ];
                for (q, (l, f)) in ops.iter().enumerate() {
                    for k in 0..LANES {
                        let want = f(a.0[k], b.0[k], c.0[k]);
                        assert_eq!(bits64(l.0[k]), bits64(want), "op {q} lane {k}");
                    }
                }
                let f = |x: Lanes, y: Lanes| {
                    <Lanes32 as Lane>::from_fn(|k| [x, y][k / LANES].0[k % LANES])
                };
                let (a32, b32, c32) = (f(a, b), f(b, c), f(c, a));
                type Op32 = fn(f32, f32, f32) -> f32;
                let ops32: [(Lanes32, Op32); 10] = [
                    (a32 + b32, |x, y, _| x + y),
                    (a32 - b32, |x, y, _| x - y),
                    (a32 * b32, |x, y, _| x * y),
                    (a32 / b32, |x, y, _| x / y),
                    (-a32, |x, _, _| -x),
                    (Scalar::abs(a32).sqrt(), |x, _, _| {
                        Scalar::sqrt(Scalar::abs(x))
                    }),
                    (Scalar::min(a32, b32), |x, y, _| Scalar::min(x, y)),
                    (Scalar::max(a32, b32), |x, y, _| Scalar::max(x, y)),
                    (Lanes32::select_lt(a32, b32, b32, c32), |x, y, z| {
                        f32::select_lt(x, y, y, z)
                    }),
                    (a32.mul_add(b32, c32), |x, y, z| Scalar::mul_add(x, y, z)),
                ];
                for (q, (l, f)) in ops32.iter().enumerate() {
                    for k in 0..LANES32 {
                        let want = f(a32.0[k], b32.0[k], c32.0[k]);
                        assert_eq!(bits32(l.0[k]), bits32(want), "f32 op {q} lane {k}");
                        // the rounding from f64 of `Lane::from_fn` and of `f32`'s
                        let x = [a, b][k / LANES].0[k % LANES];
                        assert_eq!(bits32(a32.0[k]), bits32(<f32 as Lane>::from_fn(|_| x)));
                    }
                }
                // the f32 group's terms added as the one-pair form adds them
                let mut group = Partials::<1>::ZERO;
                let mut one = Partials::<1>::ZERO;
                Lane::add_to([a32 * b32], 0, 7, &mut group);
                for k in 0..7 {
                    Lane::add_to([a32.0[k] * b32.0[k]], k, 1, &mut one);
                }
                assert_eq!(group.total().map(bits64), one.total().map(bits64));
            }
        });
    }

    #[test]
    fn inverse_times_matrix_is_identity_2d_3d() {
        let m2 = Matrix([[2.0, 1.0], [0.5, 3.0]]);
        let i2 = m2.try_inverse(1e-12).unwrap() * m2;
        assert!((i2.0[0][0] - 1.0).abs() < 1e-14 && i2.0[0][1].abs() < 1e-14);
        let m3 = Matrix([[2.0, 1.0, 0.3], [0.5, 3.0, -1.0], [0.1, 0.2, 1.5]]);
        let i3 = m3 * m3.try_inverse(1e-12).unwrap();
        for a in 0..3 {
            for b in 0..3 {
                let e = if a == b { 1.0 } else { 0.0 };
                assert!((i3.0[a][b] - e).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn singular_matrix_has_no_inverse() {
        let m = Matrix([[1.0, 2.0], [2.0, 4.0]]);
        assert!(m.try_inverse(1e-12).is_none());
    }

    /// The smallest eigenvalue of rotated diagonal matrices is the smallest diagonal entry,
    /// in 2-D and 3-D, also for repeated eigenvalues.
    #[test]
    fn min_symmetric_eigenvalue_of_rotated_diagonals() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let r2 = Matrix([[c, -s], [s, c]]);
        let d2 = Matrix([[0.5, 0.0], [0.0, 1.0]]);
        let m2 = r2 * d2 * r2.transpose();
        assert!((m2.min_symmetric_eigenvalue() - 0.5).abs() < 1e-14);
        // rotation about z then about x
        let rz = Matrix([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]);
        let rx = Matrix([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]);
        let r3 = rx * rz;
        for (diag, min) in [
            ([0.8, 0.5, 1.0], 0.5),
            ([1.0, 1.0, 0.7], 0.7),
            ([0.6, 0.6, 0.9], 0.6),
            ([1.0, 1.0, 1.0], 1.0),
        ] {
            let mut d3 = Matrix::<3>::zero();
            for k in 0..3 {
                d3.0[k][k] = diag[k];
            }
            let m3 = r3 * d3 * r3.transpose();
            let l = m3.min_symmetric_eigenvalue();
            assert!((l - min).abs() < 1e-12, "{diag:?}: {l}");
        }
        assert_eq!(Matrix([[0.25]]).min_symmetric_eigenvalue(), 0.25);
    }
    /// Interleaved sums: adding terms one by one into their lanes and adding them four at a
    /// time (a partial group at the end) give bitwise the same totals, which are the
    /// documented `((l0 + l1) + l2) + l3` of the lane sums; on terms whose sum depends on
    /// the order, that is not the sequential sum, so the test sees the order.
    #[test]
    fn partial_sums_one_by_one_and_in_lanes_agree() {
        crate::arch::with_lanes(|_| {
            let terms: Vec<[Real; 2]> = (0..11)
                .map(|m| {
                    let x = (m as Real * 0.7).sin() * 10f64.powi(m % 5 * 4);
                    [x, -x / 3.0 + 1e-3]
                })
                .collect();
            let mut one = Partials::<2>::ZERO;
            for (m, t) in terms.iter().enumerate() {
                one.add_one(m, *t);
            }
            let mut lanes = Partials::<2>::ZERO;
            for group in terms.chunks(LANES) {
                let t = std::array::from_fn(|c| {
                    Lanes::from_fn(|k| group.get(k).map_or(Real::NAN, |t| t[c]))
                });
                lanes.add_lanes(t, group.len());
            }
            let bits = |p: &Partials<2>| p.total().map(Real::to_bits);
            assert_eq!(
                bits(&one),
                bits(&lanes),
                "padding lanes left out, NaN included"
            );
            for c in 0..2 {
                let lane = |k: usize| (k..11).step_by(4).fold(0.0, |a, m| a + terms[m][c]);
                let expect = ((lane(0) + lane(1)) + lane(2)) + lane(3);
                assert_eq!(one.total()[c].to_bits(), expect.to_bits());
            }
            let sequential = terms.iter().fold(0.0, |a, t| a + t[0]);
            assert_ne!(one.total()[0].to_bits(), sequential.to_bits());
        });
    }

    /// Every `Lanes` operation is, lane by lane, bitwise the `Real` one, signed zeros and
    /// the select included.
    #[test]
    fn lanes_are_reals_lane_by_lane() {
        crate::arch::with_lanes(|_| {
            let a = Lanes([1.5, -0.0, 3.0e-7, -2.5]);
            let b = Lanes([0.0, 0.0, -4.0, 7.25e3]);
            type Op = fn(Real, Real) -> Real;
            let ops: [(Lanes, Op); 8] = [
                (a + b, |x, y| x + y),
                (a - b, |x, y| x - y),
                (a * b, |x, y| x * y),
                (a / Lanes([2.0, 3.0, -4.0, 7.0]), |x, _| x),
                (Scalar::min(a, b), |x, y| if x < y { x } else { y }),
                (Scalar::max(a, b), |x, y| if x > y { x } else { y }),
                (
                    Lanes::select_lt(a, b, a, b),
                    |x, y| if x < y { x } else { y },
                ),
                (-a, |x, _| -x),
            ];
            for (k, (lanes, f)) in ops.iter().enumerate() {
                for l in 0..LANES {
                    let want = if k == 3 {
                        a.0[l] / [2.0, 3.0, -4.0, 7.0][l]
                    } else {
                        f(a.0[l], b.0[l])
                    };
                    assert_eq!(lanes.0[l].to_bits(), want.to_bits(), "op {k} lane {l}");
                }
            }
            let s = Scalar::sqrt(Lanes([4.0, 2.0, 0.0, 1e-300]));
            let v = Vector::<2, Lanes>([a, b]);
            for l in 0..LANES {
                assert_eq!(s.0[l], [4.0, 2.0, 0.0, 1e-300][l].sqrt());
                assert_eq!(Scalar::abs(a).0[l].to_bits(), a.0[l].abs().to_bits());
                let vl = v.lane(l);
                assert_eq!(v.norm2().0[l].to_bits(), vl.norm2().to_bits());
            }
        });
    }
}
