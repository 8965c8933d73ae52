//! Exact summation of `f64` values: a sum whose result does not depend on the order of the
//! terms, nor on how they were split between threads or processes.
//!
//! A sum of floating-point numbers rounds after every addition, so its bits depend on the
//! order of the terms. The gather loops fix that order per particle; a sum over all
//! particles (the kinetic energy of `run.csv`, a body's load, the totals of a run on several
//! processes) would need one fixed order of all particles, which a decomposition into ranks
//! does not have. [`ExactSum`] keeps the sum exactly instead, as a fixed-point integer that
//! spans the whole range of `f64` (a "superaccumulator", Kulisch's long accumulator), and
//! rounds once, at the end: any order, any split, the same bits.
//!
//! The integer is held in 32-bit digits stored in `i64` limbs, so each addition adds to
//! three limbs without carrying; carries are propagated every 2^30 additions and before
//! the result is read. 544 bytes per accumulator; an addition costs a few nanoseconds.

/// Bits of a digit.
const DIGIT: u32 = 32;
/// Limbs: the bit positions of `f64` values run from `2^-1074` (position 0) to the top of
/// `f64::MAX` (position 2097); two limbs more take the carries of up to 2^64 maximal terms.
const LIMBS: usize = 68;
/// Additions between carry propagations: each adds less than `2^32` to a limb in absolute
/// value, so `2^30` of them keep every limb well inside `i64`.
const CARRY_EVERY: u32 = 1 << 30;

/// An exact sum of `f64` values (see the module documentation).
#[derive(Clone, Debug)]
pub struct ExactSum {
    limbs: [i64; LIMBS],
    /// Additions since the last carry propagation.
    pending: u32,
    /// Whether a NaN was added, and the infinities seen: `+inf` and `-inf` make NaN.
    nan: bool,
    pos_inf: bool,
    neg_inf: bool,
}

impl Default for ExactSum {
    fn default() -> Self {
        Self::new()
    }
}

impl ExactSum {
    /// The empty sum (zero).
    pub fn new() -> Self {
        Self {
            limbs: [0; LIMBS],
            pending: 0,
            nan: false,
            pos_inf: false,
            neg_inf: false,
        }
    }

    /// Adds `x` exactly.
    #[inline]
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            if x.is_nan() {
                self.nan = true;
            } else if x > 0.0 {
                self.pos_inf = true;
            } else {
                self.neg_inf = true;
            }
            return;
        }
        let bits = x.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as u32;
        let frac = bits & ((1u64 << 52) - 1);
        // x = m 2^(s - 1074): the integer m with its lowest bit at position s
        let (m, s) = if biased == 0 {
            (frac, 0)
        } else {
            (frac | (1u64 << 52), biased - 1)
        };
        if m == 0 {
            return;
        }
        let (limb, shift) = ((s / DIGIT) as usize, s % DIGIT);
        let wide = (m as u128) << shift;
        let mask = (1u128 << DIGIT) - 1;
        let digits = [
            (wide & mask) as i64,
            ((wide >> DIGIT) & mask) as i64,
            ((wide >> (2 * DIGIT)) & mask) as i64,
        ];
        if bits >> 63 == 0 {
            for (k, d) in digits.into_iter().enumerate() {
                self.limbs[limb + k] += d;
            }
        } else {
            for (k, d) in digits.into_iter().enumerate() {
                self.limbs[limb + k] -= d;
            }
        }
        self.pending += 1;
        if self.pending >= CARRY_EVERY {
            self.carry();
        }
    }

    /// Adds another sum (of other terms) to this one, exactly.
    pub fn merge(&mut self, other: &ExactSum) {
        let mut other = other.clone();
        other.carry();
        self.carry();
        for (a, b) in self.limbs.iter_mut().zip(other.limbs) {
            *a += b;
        }
        self.pending = 1;
        self.nan |= other.nan;
        self.pos_inf |= other.pos_inf;
        self.neg_inf |= other.neg_inf;
        self.carry();
    }

    /// Propagates the carries: every limb but the last in `[0, 2^32)`, the last holding
    /// the sign.
    fn carry(&mut self) {
        if self.pending == 0 {
            return;
        }
        for k in 0..LIMBS - 1 {
            let c = self.limbs[k] >> DIGIT;
            self.limbs[k] -= c << DIGIT;
            self.limbs[k + 1] += c;
        }
        self.pending = 0;
    }

    /// The sum, rounded once to the nearest `f64` (ties to even), `inf` beyond the range,
    /// NaN where a NaN or both infinities were added. In the subnormal range (below
    /// `2^-1022` in magnitude) the rounding may be off by one unit there; it is the same
    /// for every order of the terms in every case.
    pub fn value(&self) -> f64 {
        if self.nan || (self.pos_inf && self.neg_inf) {
            return f64::NAN;
        }
        if self.pos_inf {
            return f64::INFINITY;
        }
        if self.neg_inf {
            return f64::NEG_INFINITY;
        }
        let mut s = self.clone();
        s.carry();
        let negative = s.limbs[LIMBS - 1] < 0;
        if negative {
            // the magnitude: negate the two's-complement number of 32-bit digits
            let mut borrow = 0i64;
            for l in s.limbs.iter_mut() {
                let v = -*l - borrow;
                borrow = if v < 0 { 1 } else { 0 };
                *l = v + (borrow << DIGIT);
            }
        }
        let Some(top) = s.limbs.iter().rposition(|&l| l != 0) else {
            return 0.0;
        };
        // the three digits from the top one down, with every lower bit as a sticky bit
        // (at least 11 bits below the 53 that the conversion keeps, so it breaks ties only)
        let low = top.saturating_sub(2);
        let mut v: u128 = 0;
        for k in (low..=top).rev() {
            v = (v << DIGIT) | s.limbs[k] as u128;
        }
        if s.limbs[..low].iter().any(|&l| l != 0) {
            v |= 1;
        }
        let magnitude = scale(v as f64, DIGIT as i32 * low as i32 - 1074);
        if negative {
            -magnitude
        } else {
            magnitude
        }
    }
}

/// `x 2^e`, by powers of two that are normal numbers (exact unless the result overflows
/// or falls in the subnormal range).
fn scale(mut x: f64, mut e: i32) -> f64 {
    let pow2 = |k: i32| f64::from_bits(((k + 1023) as u64) << 52);
    while e > 1000 {
        x *= pow2(1000);
        e -= 1000;
    }
    while e < -1000 {
        x *= pow2(-1000);
        e += 1000;
    }
    x * pow2(e)
}

/// The exact sum of `values`, rounded once.
pub fn exact_sum(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut s = ExactSum::new();
    values.into_iter().for_each(|v| s.add(v));
    s.value()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values over a wide range of magnitudes and both signs.
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s
        };
        (0..n)
            .map(|_| {
                let m = (next() >> 11) as f64 / (1u64 << 53) as f64;
                let e = (next() % 120) as i32 - 60;
                let sign = if next() & 1 == 0 { 1.0 } else { -1.0 };
                sign * m * 2f64.powi(e)
            })
            .collect()
    }

    #[test]
    fn any_order_and_any_split_give_the_same_bits() {
        let v = values(5000, 7);
        let reference = exact_sum(v.iter().copied()).to_bits();
        let mut w = v.clone();
        w.reverse();
        assert_eq!(exact_sum(w.iter().copied()).to_bits(), reference);
        let mut u = v.clone();
        u.sort_by(|a, b| a.total_cmp(b));
        assert_eq!(exact_sum(u.iter().copied()).to_bits(), reference);
        for parts in [2, 3, 7, 64] {
            let mut total = ExactSum::new();
            for chunk in v.chunks(v.len().div_ceil(parts)) {
                let mut s = ExactSum::new();
                chunk.iter().for_each(|&x| s.add(x));
                total.merge(&s);
            }
            assert_eq!(total.value().to_bits(), reference, "{parts} parts");
        }
        // a naive sum of the same terms in two orders differs: the test can fail
        let naive = |xs: &[f64]| xs.iter().sum::<f64>().to_bits();
        assert_ne!(naive(&v), naive(&u));
    }

    /// Terms that are integers times `2^-40`: their exact sum is the `i128` sum of the
    /// integers, and `i128 as f64` rounds to nearest, ties to even.
    #[test]
    fn the_sum_is_the_exact_sum_rounded_once() {
        let mut s = 99u64;
        let mut total: i128 = 0;
        let mut acc = ExactSum::new();
        for _ in 0..20000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let k = (s >> 14) as i64 - (1i64 << 49);
            total += k as i128;
            acc.add(k as f64 * 2f64.powi(-40));
        }
        assert_eq!(acc.value(), total as f64 * 2f64.powi(-40));
        // cancellation that a running sum loses entirely
        assert_eq!(exact_sum([1e100, 1.0, -1e100]), 1.0);
        assert_eq!(exact_sum([f64::MAX, f64::MAX, -f64::MAX]), f64::MAX);
        // a tie rounds to even, a sticky bit far below breaks it upward
        let half_ulp = 2f64.powi(-53);
        assert_eq!(exact_sum([1.0, half_ulp]), 1.0);
        assert_eq!(exact_sum([1.0, half_ulp, 1e-300]), 1.0f64.next_up());
        assert_eq!(exact_sum([1.0, half_ulp, -1e-300]), 1.0);
        assert_eq!(exact_sum([-1.0, -half_ulp, -1e-300]), -(1.0f64.next_up()));
        // subnormal terms add exactly
        let tiny = f64::from_bits(1);
        assert_eq!(
            exact_sum(std::iter::repeat_n(tiny, 1 << 20)),
            2f64.powi(-1054)
        );
    }

    #[test]
    fn zeros_infinities_and_nan() {
        assert_eq!(exact_sum([]).to_bits(), 0.0f64.to_bits());
        assert_eq!(exact_sum([0.0, -0.0, 3.5, -3.5]), 0.0);
        assert_eq!(exact_sum([f64::MAX, f64::MAX]), f64::INFINITY);
        assert_eq!(exact_sum([-f64::MAX, -f64::MAX]), f64::NEG_INFINITY);
        assert_eq!(exact_sum([1.0, f64::INFINITY]), f64::INFINITY);
        assert!(exact_sum([f64::INFINITY, f64::NEG_INFINITY]).is_nan());
        assert!(exact_sum([1.0, f64::NAN]).is_nan());
    }

    #[test]
    fn carries_keep_the_sum_across_many_additions() {
        // the largest digits in every limb, added and carried many times over
        let mut a = ExactSum::new();
        let x = f64::MAX;
        for _ in 0..1000 {
            a.add(x);
            a.add(-x);
            a.add(1.5);
        }
        a.carry();
        for _ in 0..1000 {
            a.add(-1.5);
        }
        assert_eq!(a.value(), 0.0);
        let mut b = ExactSum::new();
        for _ in 0..3 {
            b.add(x);
        }
        b.add(-x);
        b.add(-x);
        assert_eq!(b.value(), x);
    }
}
