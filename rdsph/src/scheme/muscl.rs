//! MUSCL reconstruction to the pair midpoint with the van Leer limiter (SCHEME.md section 5,
//! paper eqs. 5-6).
//!
//! For a scalar `phi` and the pair `(i, j)`, with `x_ji = x_j - x_i` and the corrected
//! gradients of [`super::gradient`]:
//!
//! ```text
//! delta = phi_j - phi_i
//! a_i   = gradhat(phi)_i . x_ji            a_j = gradhat(phi)_j . x_ji
//! vanleer(a, b) = 2ab/(a+b) if ab > 0 else 0
//! phi_L = phi_i + vanleer(a_i, delta)/2    phi_R = phi_j - vanleer(a_j, delta)/2
//! ```
//!
//! For a linear field `a_i = a_j = delta` and `phi_L = phi_R` (no dissipation); at an
//! extremum the slopes disagree in sign with `delta` and the reconstruction falls back to
//! first order. `vanleer` is odd (`vanleer(-a, -b) = -vanleer(a, b)`, bitwise), so the pair
//! seen from `j` gives exactly the swapped states: `(phi_L, phi_R)(j, i) = (phi_R, phi_L)(i, j)`.
//!
//! The R-div(u) scheme reconstructs `p` and the normal velocity `u . e`; the gradient of
//! `u . e` is `(grad u)^T e`, so its slope along `x_ji` is `e . (grad u) x_ji`, which only
//! the rate of strain enters ([`super::gradient::Slopes::normal_velocity_change`]).
//! Densities are rebuilt from the reconstructed pressures with the inverse EOS
//! ([`crate::eos::Tait::density`]). Wall pairs are not reconstructed.

use crate::math::{Real, Scalar, Vector};

/// Van Leer's limited average of two slopes: `2ab/(a+b)` when `ab > 0`, else 0.
#[inline(always)]
pub fn vanleer(a: Real, b: Real) -> Real {
    if a * b > 0.0 {
        2.0 * a * b / (a + b)
    } else {
        0.0
    }
}

/// Reconstructed `(phi_L, phi_R)` at the midpoint of the pair from the values `phi_i`,
/// `phi_j`, the gradients `grad_i`, `grad_j` (units of `phi` per m) and `x_ji = x_j - x_i`
/// (m); see the module docs for the formula.
///
/// `vanleer(a, delta)/2 = a delta/(a + delta)`; the two quotients of the pair share one
/// division (`1/((a_i + delta)(a_j + delta))`) and the limiter's switch is a select, not a
/// branch. Swapping
/// `i` and `j` flips the signs of `delta`, `a_i`, `a_j` and swaps the two denominators, so
/// the states of the pair seen from `j` are bitwise the swapped ones, as with [`vanleer`].
///
/// Written once for one pair (`T = Real`) and for lanes of pairs (`T = Lanes`); the rare
/// underflow fall-back is taken lane by lane.
#[inline(always)]
pub fn reconstruct<const D: usize, T: Scalar>(
    phi_i: T,
    phi_j: T,
    grad_i: &Vector<D, T>,
    grad_j: &Vector<D, T>,
    x_ji: &Vector<D, T>,
) -> (T, T) {
    reconstruct_along(phi_i, phi_j, grad_i.dot(x_ji), grad_j.dot(x_ji))
}

/// [`reconstruct`] from the changes `a_i = gradhat(phi)_i . x_ji` and `a_j =
/// gradhat(phi)_j . x_ji` the two gradients give over the pair.
#[inline(always)]
pub fn reconstruct_along<T: Scalar>(phi_i: T, phi_j: T, a_i: T, a_j: T) -> (T, T) {
    let delta = phi_j - phi_i;
    let (ai_delta, aj_delta) = (a_i * delta, a_j * delta);
    // the limiter's switch, `a delta > 0`, as selects
    let one = T::splat(1.0);
    let d_i = T::select_lt(T::ZERO, ai_delta, a_i + delta, one);
    let d_j = T::select_lt(T::ZERO, aj_delta, a_j + delta, one);
    let prod = d_i * d_j;
    let inv = one / prod;
    let s_i = T::select_lt(T::ZERO, ai_delta, ai_delta * d_j * inv, T::ZERO);
    let s_j = T::select_lt(T::ZERO, aj_delta, aj_delta * d_i * inv, T::ZERO);
    let (mut l, mut r) = (phi_i + s_i, phi_j - s_j);
    if prod.any(|prod| prod.abs() < T::TINY) {
        for k in 0..T::WIDTH {
            if prod.get(k).abs() < T::TINY {
                // slopes so small that the shared denominator would underflow
                let (a_i, a_j, delta) = (a_i.get(k), a_j.get(k), delta.get(k));
                l.set(k, phi_i.get(k) + 0.5 * vanleer(a_i, delta));
                r.set(k, phi_j.get(k) - 0.5 * vanleer(a_j, delta));
            }
        }
    }
    (l, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Matrix;
    use crate::scheme::gradient::{Dyad, Gradients, Slopes};

    #[test]
    fn vanleer_is_symmetric_odd_and_limits() {
        assert_eq!(vanleer(1.0, 1.0), 1.0);
        assert_eq!(vanleer(2.0, 3.0), vanleer(3.0, 2.0));
        assert_eq!(vanleer(-2.0, -3.0), -vanleer(2.0, 3.0));
        assert_eq!(vanleer(1.0, -1.0), 0.0);
        assert_eq!(vanleer(0.0, 5.0), 0.0);
        // never larger than twice the smaller slope
        assert!(vanleer(1.0, 100.0) < 2.0);
    }

    /// The fused form agrees with the two van Leer averages to round-off, for slopes of
    /// every sign combination and size, including limited and tiny ones.
    #[test]
    fn fused_reconstruction_matches_vanleer() {
        let xji = Vector([0.01, -0.004]);
        let values = [-3.0e3, -2.5, -1e-7, 0.0, 1e-9, 0.3, 7.0, 4.0e4];
        let mut cases = 0;
        for &pi in &values {
            for &pj in &values {
                for &gi in &values {
                    for &gj in &values {
                        let (gi, gj) = (Vector([gi, 0.5 * gi]), Vector([-gj, gj]));
                        let (l, r) = reconstruct(pi, pj, &gi, &gj, &xji);
                        let d = pj - pi;
                        let l0 = pi + 0.5 * vanleer(gi.dot(&xji), d);
                        let r0 = pj - 0.5 * vanleer(gj.dot(&xji), d);
                        let tol = 1e-14 * (pi.abs() + pj.abs() + 1e-300);
                        assert!(
                            (l - l0).abs() <= tol,
                            "{pi} {pj} {gi:?} {gj:?}: {l} vs {l0}"
                        );
                        assert!(
                            (r - r0).abs() <= tol,
                            "{pi} {pj} {gi:?} {gj:?}: {r} vs {r0}"
                        );
                        // seen from j: bitwise the swapped states
                        let (l2, r2) = reconstruct(pj, pi, &gj, &gi, &(-xji));
                        assert_eq!((l2, r2), (r, l));
                        cases += 1;
                    }
                }
            }
        }
        assert_eq!(cases, 4096);
    }

    #[test]
    fn linear_fields_are_reconstructed_exactly() {
        let xi = Vector([0.1, -0.2]);
        let xj = Vector([0.112, -0.195]);
        let xji = xj - xi;
        // p = 3 + 40 x - 7 y
        let gp = Vector([40.0, -7.0]);
        let p = |x: &Vector<2>| 3.0 + gp.dot(x);
        let (pl, pr) = reconstruct(p(&xi), p(&xj), &gp, &gp, &xji);
        let mid = (xi + xj) * 0.5;
        assert!((pl - p(&mid)).abs() < 1e-13 && (pr - p(&mid)).abs() < 1e-13);
        // u = A x + b: the normal velocity u . e is linear too
        let a = Matrix([[0.5, -1.0], [2.0, 0.3]]);
        let b = Vector([0.2, -0.1]);
        let u = |x: &Vector<2>| a.mul_vec(x) + b;
        let e = xji.normalized();
        let grad = Gradients {
            p: gp,
            u: a,
            corrected: true,
            fill: 1.0,
        };
        let du = Slopes::of(&grad).normal_velocity_change(&Dyad::of(&e, &xji));
        let (ul, ur) = reconstruct_along(u(&xi).dot(&e), u(&xj).dot(&e), du, du);
        assert!((ul - u(&mid).dot(&e)).abs() < 1e-14);
        assert!((ur - u(&mid).dot(&e)).abs() < 1e-14);
        // the slope of u . e along x_ji is e . (grad u) x_ji
        assert!((du - e.dot(&a.mul_vec(&xji))).abs() < 1e-15);
    }

    #[test]
    fn extremum_falls_back_to_first_order() {
        let xji = Vector([0.01, 0.0]);
        // i sits at a maximum: its slope points down while the pair difference points up
        let (l, r) = reconstruct(5.0, 6.0, &Vector([-50.0, 0.0]), &Vector([100.0, 0.0]), &xji);
        assert_eq!(l, 5.0);
        assert!(r < 6.0 && r > 5.0);
        // both slopes against the difference: first order on both sides, no overshoot
        let (l, r) = reconstruct(5.0, 6.0, &Vector([-50.0, 0.0]), &Vector([-80.0, 0.0]), &xji);
        assert_eq!((l, r), (5.0, 6.0));
        // a steep slope cannot overshoot the neighbour's value
        let (l, r) = reconstruct(5.0, 6.0, &Vector([1e4, 0.0]), &Vector([1e4, 0.0]), &xji);
        assert!(l <= 6.0 && r >= 5.0);
    }

    #[test]
    fn swapping_the_pair_swaps_the_states_bitwise() {
        let (pi, pj) = (120.0, -35.5);
        let (gi, gj) = (Vector([-800.0, 30.0]), Vector([-1200.0, 71.0]));
        let xji = Vector([0.0093, -0.0041]);
        let (l, r) = reconstruct(pi, pj, &gi, &gj, &xji);
        let (l2, r2) = reconstruct(pj, pi, &gj, &gi, &(-xji));
        assert_eq!((l2, r2), (r, l));
    }
}
