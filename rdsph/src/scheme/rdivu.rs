//! The R-div(u) scheme: Riemann-based SPH with MUSCL reconstruction and divergence cleaning
//! (SCHEME.md section 4, paper eqs. 3, 4, 10; Fourtakas & Vacondio).
//!
//! ```text
//! drho_i/dt = 2 rho_i  sum_j V_j (u_i - U*) . grad_i W_ij
//! du_i/dt   = -(2/rho_i) sum_j V_j P* grad_i W_ij
//!             -(1/rho_i) sum_j V_j (psi_i + psi_j) grad_i W_ij       (cleaning only)
//!             + Morris viscosity (section 7) + g
//! dpsi_i/dt = 2 rho_i c0^2 sum_j V_j (u_i - U*) . grad_i W_ij - psi_i / tau_i
//! 1/tau_i   = sigma c_i / h,   c_i = kappa sqrt(max(p_i, 0)/rho_i)   (or c_i = c0)
//! ```
//!
//! `(u*, P*)` and `U*` come from the pairwise Riemann solver of [`super::riemann`] along
//! `e = (x_j - x_i)/r = -x_ij/r`, with left and right states reconstructed by
//! [`super::muscl`] for fluid pairs (from the gradients of a [`super::gradient`] sweep run
//! first) and first-order mirrored states of [`crate::boundary::mirror`] for wall pairs.
//! Fluid and wall pairs use the one pair function [`pair_terms`].
//!
//! The Riemann-only variant (SchemeKind `riemann`) is the same with `psi` switched off:
//! `psi` stays zero and none of its terms is evaluated.
//!
//! Momentum is conserved pair by pair: `m_i (2/rho_i) V_j P* grad_i W_ij = 2 V_i V_j P*
//! grad_i W_ij` is antisymmetric because `P*(i, j) = P*(j, i)`; the MUSCL states of the pair
//! seen from `j` are exactly the swapped ones, so this holds bitwise.

use super::gradient::{Dyad, SlopeField, Slopes};
use super::muscl::{reconstruct, reconstruct_along};
use super::riemann::{intermediate_velocity_with, star_with, Beta, Side};
use super::{viscous_acceleration, ForceSums, Physics, Rate};
use crate::boundary::{mirror, viscous_velocity, PairState, WallBalance};
use crate::eos::Tait;
use crate::math::{Lane, Lanes, Lanes32, Real, Scalar, Stored, Vector, LANES, LANES32};
use crate::pairloop::Precision;
use crate::pairloop::{Interaction, Pair};
use crate::particles::{Boundary, Fluid};
use serde::{Deserialize, Serialize};

/// Which speed sets the decay time of `psi` (SCHEME.md section 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DecaySpeed {
    /// `c_i = kappa sqrt(max(p_i, 0)/rho_i)`, the paper's eqs. 8-9.
    #[default]
    Local,
    /// `c_i = c0`, as in the dormant cleaning code of DualSPHysics 5.4.
    C0,
}

/// Parameters of the divergence cleaning: the `scheme.cleaning` table of a case.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Cleaning {
    /// Decay coefficient `sigma` of `1/tau = sigma c_i / h` (-). Default 1 (the paper's
    /// patch test).
    pub sigma: Real,
    /// Coefficient `kappa` of the local decay speed `c_i = kappa sqrt(max(p_i, 0)/rho_i)`
    /// (-). Default 1 (a choice: the paper gives no value).
    pub kappa: Real,
    /// Decay speed: `"local"` (`kappa sqrt(max(p, 0)/rho)`) or `"c0"`. Default `"local"`.
    pub decay_speed: DecaySpeed,
}

impl Default for Cleaning {
    fn default() -> Self {
        Self {
            sigma: 1.0,
            kappa: 1.0,
            decay_speed: DecaySpeed::Local,
        }
    }
}

impl Cleaning {
    /// Decay speed `c_i` (m/s) of a particle with pressure `p` (Pa) and density `rho`
    /// (kg/m^3): `kappa sqrt(max(p, 0)/rho)`, or `c0` (m/s) with `decay_speed = "c0"`.
    /// It also bounds the time step, `dt <= C h / max_i c_i` (SCHEME.md section 8).
    #[inline(always)]
    pub fn speed(&self, p: Real, rho: Real, c0: Real) -> Real {
        match self.decay_speed {
            DecaySpeed::Local => self.kappa * (p.max(0.0) / rho).sqrt(),
            DecaySpeed::C0 => c0,
        }
    }

    /// Decay rate `1/tau = sigma c / h` (1/s) for decay speed `c` (m/s) and smoothing
    /// length `h` (m).
    #[inline(always)]
    pub fn rate(&self, c: Real, h: Real) -> Real {
        self.sigma * c / h
    }
}

/// Left and right Riemann states of a pair without reconstruction: the raw values of `si`
/// and `sj` (a fluid neighbour or a mirrored wall state), normal velocities along `e`.
#[inline(always)]
pub fn first_order_sides<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    e: &Vector<D, T>,
) -> (Side<T>, Side<T>) {
    (
        Side {
            rho: si.rho,
            p: si.p,
            u: si.v.dot(e),
        },
        Side {
            rho: sj.rho,
            p: sj.p,
            u: sj.v.dot(e),
        },
    )
}

/// The unit vector `e = x_ji / r` from `i` to `j` (`x_ji = x_j - x_i`, `r = |x_ji|`), by
/// one division and a product per component.
#[inline(always)]
pub fn unit<const D: usize, T: Scalar>(x_ji: &Vector<D, T>, r: T) -> Vector<D, T> {
    *x_ji * (T::splat(1.0) / r)
}

/// Left and right Riemann states of a fluid pair by MUSCL reconstruction (SCHEME.md
/// section 5) of `p` and `u . e` from the corrected gradients `gi`, `gj`;
/// `x_ji = x_j - x_i` (m) and `r = |x_ji|` (m). Densities are the inverse EOS of the
/// reconstructed pressures. Returns the states and `e = x_ji / r`, which shares its
/// division with the EOS's `1/(p_i + B)` and `1/(p_j + B)`: one division of the product
/// `r (p_i + B)(p_j + B)`, the same seen from `i` or `j`, so that the pair seen from `j`
/// still gives `-e` and the swapped states bitwise.
#[inline(always)]
pub fn muscl_sides<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    gi: &Slopes<D, T>,
    gj: &Slopes<D, T>,
    x_ji: &Vector<D, T>,
    r: T,
    eos: &Tait,
) -> ((Side<T>, Side<T>), Vector<D, T>) {
    let (b_i, b_j) = (si.p + T::splat(eos.b), sj.p + T::splat(eos.b));
    let b_ij = b_i * b_j;
    let inv_all = T::splat(1.0) / (r * b_ij);
    let e = *x_ji * (b_ij * inv_all);
    let inv = r * inv_all; // 1/((p_i + B)(p_j + B))
    let (p_l, p_r) = reconstruct(si.p, sj.p, &gi.p, &gj.p, x_ji);
    let dyad = Dyad::of(&e, x_ji);
    let (u_l, u_r) = reconstruct_along(
        si.v.dot(&e),
        sj.v.dot(&e),
        gi.normal_velocity_change(&dyad),
        gj.normal_velocity_change(&dyad),
    );
    let sides = (
        Side {
            rho: eos.density_from_inv(si.rho, si.p, p_l, b_j * inv),
            p: p_l,
            u: u_l,
        },
        Side {
            rho: eos.density_from_inv(sj.rho, sj.p, p_r, b_i * inv),
            p: p_r,
            u: u_r,
        },
    );
    (sides, e)
}

/// Contributions of one pair (or, `T = Lanes`, of several) to particle `i`'s sums.
#[derive(Clone, Copy, Debug)]
pub struct PairTerms<const D: usize, T = Real> {
    /// `du_i/dt` (m/s^2): pressure, cleaning and viscous terms.
    pub acc: Vector<D, T>,
    /// `2 V_j (u_i - U*) . grad_i W_ij` (1/s), about `-div u`; times `rho_i` it is the
    /// continuity term, times `rho_i c0^2` the source of `psi`.
    pub div: T,
}

/// Pair terms of the R-div(u) scheme for particle `i` (state `si`) and neighbour `sj` (a
/// fluid particle or a mirrored wall state; `v_j` the velocity its viscous term sees, `sj.v`
/// but at a no-slip wall, see [`crate::boundary::viscous_velocity`]) with Riemann states
/// `l`, `r` along `e` (unit vector from `i` to `j`), SCHEME.md section 4:
///
/// ```text
/// acc = -(2/rho_i) V_j P* grad_i W_ij  -  [(1/rho_i) V_j (psi_i + psi_j) grad_i W_ij]
///       + Morris viscosity
/// div = 2 V_j (u_i - U*) . grad_i W_ij
/// ```
///
/// The bracket is evaluated only when `cleaning` is true. `dp_eq = P_R - P_L` in
/// equilibrium (hydrostatic head) is left out of the acoustic term of `u*`
/// ([`super::riemann::star_balanced`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn pair_terms<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    v_j: &Vector<D, T>,
    l: &Side<T>,
    r: &Side<T>,
    dp_eq: T,
    e: &Vector<D, T>,
    pair: &Pair<D, T>,
    beta: Beta,
    cleaning: bool,
    phys: &Physics<D>,
) -> PairTerms<D, T> {
    // the pair's three reciprocals, 1/(rho_L + rho_R), 1/(rho_i + rho_j) and
    // 1/(rho_i rho_j), from one division of a product that is the same seen from i or j
    let s_lr = l.rho + r.rho;
    let s_ij = si.rho + sj.rho;
    let p_ij = si.rho * sj.rho;
    let inv_all = T::splat(1.0) / (s_lr * s_ij * p_ij);
    let inv_lr = s_ij * p_ij * inv_all;
    let inv_ij = s_lr * p_ij * inv_all;
    let inv_rr = s_lr * s_ij * inv_all;
    let (u_star, p_star) = star_with(l, r, inv_lr, phys.eos.c0, beta, dp_eq);
    let u_int = intermediate_velocity_with(si.rho, &si.v, sj.rho, &sj.v, inv_ij, e, u_star);
    let vj = sj.m * si.rho * inv_rr; // m_j / rho_j
    let mut coef = T::splat(2.0) * p_star;
    if cleaning {
        coef += si.psi + sj.psi;
    }
    // -(V_j / rho_i) coef grad_i W_ij
    let mut acc = pair.grad * (-sj.m * coef * inv_rr);
    if phys.viscosity > 0.0 {
        acc += viscous_acceleration(si, sj, v_j, pair, phys);
    }
    PairTerms {
        acc,
        div: T::splat(2.0) * vj * (si.v - u_int).dot(&pair.grad),
    }
}

/// The force sweep of the Riemann schemes: continuity, momentum and (with cleaning) `psi`.
/// `S` is the type the slopes are stored in: `f64`, or `f32` in mixed precision, whose
/// `f32` lanes round them to `f32` anyway.
pub struct Forces<'a, const D: usize, S = Real> {
    /// Fluid state.
    pub fluid: &'a Fluid<D>,
    /// Boundary particles.
    pub boundary: &'a Boundary<D>,
    /// Corrected gradients of every fluid particle, for MUSCL; `None` for first order.
    pub gradients: Option<&'a SlopeField<D, S>>,
    /// Riemann solver dissipation.
    pub beta: Beta,
    /// Divergence cleaning; `None` for the Riemann-only scheme.
    pub cleaning: Option<Cleaning>,
    /// Physical constants.
    pub phys: &'a Physics<D>,
    /// Arithmetic of the fluid pair terms (`scheme.riemann.precision`).
    pub precision: Precision,
}

impl<const D: usize, S: Stored> Forces<'_, D, S> {
    /// The pair terms of one pair with its Riemann sides.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn terms(
        &self,
        si: &PairState<D>,
        sj: &PairState<D>,
        v_j: &Vector<D>,
        sides: (Side, Side),
        dp_eq: Real,
        e: &Vector<D>,
        pair: &Pair<D>,
    ) -> PairTerms<D> {
        pair_terms(
            si,
            sj,
            v_j,
            &sides.0,
            &sides.1,
            dp_eq,
            e,
            pair,
            self.beta,
            self.cleaning.is_some(),
            self.phys,
        )
    }
}

impl<const D: usize, S: Stored> Forces<'_, D, S> {
    /// The pair terms of a group of `W` neighbours in lanes of `T` (the driver's groups),
    /// with particle `i`'s state `si` and slopes `gi` in every lane.
    #[inline(always)]
    fn lane_terms<T: Lane, const W: usize>(
        &self,
        si: &PairState<D, T>,
        gi: Option<&Slopes<D, T>>,
        js: &[usize; W],
        pair: &Pair<D, T>,
    ) -> PairTerms<D, T> {
        let sj = PairState::of_fluids(self.fluid, js, self.cleaning.is_some());
        let x_ji = -pair.xij;
        // `r` is never below 1e-30 m in a listed pair the double lanes see (they drop
        // `r = 0`), so the guard changes no bit there; the `f32` lanes get every listed
        // pair, and a coincident one must give zero terms, not `0/0`
        let r = pair.r.max(T::splat(1e-30));
        let (sides, dp_eq, e) = match (self.gradients, gi) {
            (Some(g), Some(gi)) => {
                let gj = Slopes::of_particles(g, js);
                let (sides, e) = muscl_sides(si, &sj, gi, &gj, &x_ji, r, &self.phys.eos);
                (sides, T::ZERO, e)
            }
            _ => {
                let e = unit(&x_ji, r);
                let g = Vector::lift(&self.phys.hydrostatic);
                let dp_eq = T::splat(self.phys.eos.rho0) * g.dot(&x_ji);
                (first_order_sides(si, &sj, &e), dp_eq, e)
            }
        };
        pair_terms(
            si,
            &sj,
            &sj.v,
            &sides.0,
            &sides.1,
            dp_eq,
            &e,
            pair,
            self.beta,
            self.cleaning.is_some(),
            self.phys,
        )
    }
}

/// Accumulator of the force sweep: particle `i`'s own state and slopes (loaded once, also
/// in every lane) and its sums of `du/dt` and `div`.
pub struct Sums<const D: usize> {
    si: PairState<D>,
    si_lanes: PairState<D, Lanes>,
    slopes_lanes: Option<Slopes<D, Lanes>>,
    si_lanes32: PairState<D, Lanes32>,
    slopes_lanes32: Option<Slopes<D, Lanes32>>,
    sums: ForceSums<D>,
}

impl<const D: usize, S: Stored> Interaction<D> for Forces<'_, D, S> {
    type Acc = Sums<D>;
    type Out = Rate<D>;
    #[inline(always)]
    fn init(&self, i: usize) -> Sums<D> {
        let si = PairState::of_fluid(self.fluid, i);
        let slopes = self.gradients.map(|g| g.get(i));
        Sums {
            si,
            si_lanes: PairState::splat(&si),
            slopes_lanes: slopes.as_ref().map(Slopes::splat),
            si_lanes32: PairState::splat(&si),
            slopes_lanes32: slopes.as_ref().map(Slopes::splat),
            sums: ForceSums::default(),
        }
    }
    #[inline(always)]
    fn fluid(&self, i: usize, j: usize, pair: &Pair<D>, acc: &mut Sums<D>) {
        let si = acc.si;
        let sj = PairState::of_fluid(self.fluid, j);
        // e = (x_j - x_i)/r = -x_ij/r
        let x_ji = -pair.xij;
        // MUSCL reconstructs a hydrostatic pressure exactly to the midpoint; first-order
        // states differ by the hydrostatic head rho0 g . (x_j - x_i)
        let (sides, dp_eq, e) = match self.gradients {
            Some(g) => {
                let (gi, gj) = (g.get(i).real(), g.get(j).real());
                let (sides, e) = muscl_sides(&si, &sj, &gi, &gj, &x_ji, pair.r, &self.phys.eos);
                (sides, 0.0, e)
            }
            None => {
                let e = unit(&x_ji, pair.r);
                let dp_eq = self.phys.eos.rho0 * self.phys.hydrostatic.dot(&x_ji);
                (first_order_sides(&si, &sj, &e), dp_eq, e)
            }
        };
        let t = self.terms(&si, &sj, &sj.v, sides, dp_eq, &e, pair);
        acc.sums.add_fluid(t.acc, t.div);
    }
    const LANES: bool = true;
    /// [`Interaction::fluid`] for `LANES` neighbours at once, added to the same partial
    /// sums: bitwise the same sums.
    #[inline(always)]
    fn fluid_lanes(
        &self,
        _i: usize,
        js: &[usize; LANES],
        n: usize,
        pair: &Pair<D, Lanes>,
        acc: &mut Sums<D>,
    ) {
        let t = self.lane_terms(&acc.si_lanes, acc.slopes_lanes.as_ref(), js, pair);
        acc.sums.add_fluid_lanes(t.acc, t.div, n);
    }
    /// The terms hold `grad W` (zero beyond the support, where `e` stays finite); `e`
    /// is guarded against `r = 0`.
    fn mixed(&self) -> bool {
        self.precision == Precision::Mixed
    }
    /// The pair terms of `LANES32` neighbours in `f32`.
    #[inline(always)]
    fn fluid_lanes32(
        &self,
        _i: usize,
        js: &[usize; LANES32],
        n: usize,
        pair: &Pair<D, Lanes32>,
        acc: &mut Sums<D>,
    ) {
        let t = self.lane_terms(&acc.si_lanes32, acc.slopes_lanes32.as_ref(), js, pair);
        acc.sums.add_fluid_lanes(t.acc, t.div, n);
    }
    /// The pair terms of one neighbour in `f32`: lane for lane [`Interaction::fluid_lanes32`].
    #[inline(always)]
    fn fluid32(&self, _i: usize, j: usize, pair: &Pair<D, f32>, acc: &mut Sums<D>) {
        let si = acc.si_lanes32.first32();
        let gi = acc.slopes_lanes32.as_ref().map(Slopes::first32);
        let t = self.lane_terms(&si, gi.as_ref(), &[j], pair);
        acc.sums.add_fluid_lanes(t.acc, t.div, 1);
    }
    #[inline(always)]
    fn wall(&self, _i: usize, w: usize, pair: &Pair<D>, acc: &mut Sums<D>) {
        let si = acc.si;
        let sw = mirror(&si, &pair.xij, self.boundary, w, self.phys);
        let e = unit(&-pair.xij, pair.r);
        // no reconstruction across walls: first-order mirrored states, whose pressure
        // differs from the particle's by the hydrostatic correction alone
        let dp_eq = match self.phys.wall_balance {
            WallBalance::Hydrostatic => sw.p - si.p,
            WallBalance::None => 0.0,
        };
        let vw = viscous_velocity(&si.v, &pair.xij, &sw, self.boundary, w, self.phys);
        let t = self.terms(
            &si,
            &sw,
            &vw,
            first_order_sides(&si, &sw, &e),
            dp_eq,
            &e,
            pair,
        );
        acc.sums.add_wall(t.acc, t.div);
    }
    fn finish(&self, i: usize, acc: &Sums<D>) -> Rate<D> {
        let (a, div) = acc.sums.total();
        let rho = self.fluid.rho[i];
        let dpsi = match self.cleaning {
            Some(c) => {
                let c0 = self.phys.eos.c0;
                let speed = c.speed(self.fluid.p[i], rho, c0);
                rho * c0 * c0 * div - self.fluid.psi[i] * c.rate(speed, self.phys.h)
            }
            None => 0.0,
        };
        Rate {
            acc: a + self.phys.gravity,
            drho: rho * div,
            dpsi,
        }
    }
    fn acceleration(&self, acc: &Sums<D>) -> Option<Vector<D>> {
        Some(acc.sums.total().0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, WendlandC2};
    use crate::math::Matrix;
    use crate::scheme::gradient::Gradients;
    use crate::scheme::riemann::star;

    fn phys(viscosity: Real) -> Physics<2> {
        Physics {
            eos: Tait::new(1000.0, 20.0, 7.0),
            gravity: Vector::zero(),
            hydrostatic: Vector::zero(),
            h: 0.013,
            dx: 0.01,
            viscosity,
            viscosity_eps_h2: crate::scheme::VISCOSITY_REGULARISATION * 0.013 * 0.013,
            wall_pressure: Default::default(),
            wall_psi: Default::default(),
            wall_balance: Default::default(),
            wall_no_slip: Default::default(),
        }
    }

    fn pair_of(xi: &Vector<2>, xj: &Vector<2>, h: Real) -> Pair<2> {
        let k = WendlandC2::<2>::new(h);
        let xij = *xi - *xj;
        let r = xij.norm();
        let (w, dw) = k.w_and_dw_over_r(r);
        Pair {
            xij,
            r,
            w,
            dw,
            grad: xij * dw,
        }
    }

    fn state(v: Vector<2>, p: Real, psi: Real, eos: &Tait) -> PairState<2> {
        let rho = eos.density(p);
        PairState {
            v,
            rho,
            p,
            m: 0.1,
            psi,
        }
    }

    /// The sides, `(u*, P*)` and pair terms of `(a, b)` as the sweep computes them.
    fn solve(
        sa: &PairState<2>,
        sb: &PairState<2>,
        ga: &Gradients<2>,
        gb: &Gradients<2>,
        pair: &Pair<2>,
        beta: Beta,
        phys: &Physics<2>,
    ) -> ((Real, Real), PairTerms<2>) {
        let x_ji = -pair.xij;
        let (ga, gb) = (Slopes::of(ga), Slopes::of(gb));
        let ((l, r), e) = muscl_sides(sa, sb, &ga, &gb, &x_ji, pair.r, &phys.eos);
        let t = pair_terms(sa, sb, &sb.v, &l, &r, 0.0, &e, pair, beta, true, phys);
        (star(&l, &r, phys.eos.c0, beta), t)
    }

    #[test]
    fn pair_seen_from_both_sides_gives_same_p_star_and_opposite_forces() {
        let ph = phys(1e-3);
        let xi = Vector([0.1, 0.2]);
        let xj = Vector([0.1093, 0.1958]);
        let si = state(Vector([0.9, -0.1]), 850.0, 12.0, &ph.eos);
        let sj = state(Vector([-0.8, 0.25]), 300.0, -4.0, &ph.eos);
        // gradients that make MUSCL act on both sides (same sign as the differences)
        let gi = Gradients {
            p: Vector([-4e4, 1e4]),
            u: Matrix([[-120.0, 10.0], [15.0, 30.0]]),
            corrected: true,
            fill: 1.0,
        };
        let gj = Gradients {
            p: Vector([-7e4, 2e3]),
            u: Matrix([[-200.0, -5.0], [40.0, 8.0]]),
            corrected: true,
            fill: 1.0,
        };
        let pij = pair_of(&xi, &xj, ph.h);
        let pji = pair_of(&xj, &xi, ph.h);
        for beta in [Beta::Limited { eta: 3.0 }, Beta::Acoustic] {
            let ((u1, p1), t1) = solve(&si, &sj, &gi, &gj, &pij, beta, &ph);
            let ((u2, p2), t2) = solve(&sj, &si, &gj, &gi, &pji, beta, &ph);
            assert_eq!(p1, p2, "P*(i,j) = P*(j,i) bitwise");
            assert_eq!(u1, -u2, "u* flips with e");
            // the reconstruction did act: P* differs from the first-order one
            let e = -pij.xij / pij.r;
            let (l0, r0) = first_order_sides(&si, &sj, &e);
            assert_ne!(star(&l0, &r0, ph.eos.c0, beta).1, p1);
            // m_i a_ij + m_j a_ji = 0: pressure, cleaning and viscous forces antisymmetric
            let f = t1.acc * si.m + t2.acc * sj.m;
            let scale = (t1.acc * si.m).norm();
            assert!(f.norm() < 1e-14 * scale, "net pair force {f:?} vs {scale}");
        }
    }

    #[test]
    fn uniform_flow_has_no_pair_terms() {
        let ph = phys(0.0);
        let xi = Vector([0.0, 0.0]);
        let xj = Vector([0.008, 0.005]);
        let s = state(Vector([0.7, -0.3]), 0.0, 0.0, &ph.eos);
        let pair = pair_of(&xi, &xj, ph.h);
        let e = -pair.xij / pair.r;
        let (l, r) = first_order_sides(&s, &s, &e);
        let t = pair_terms(
            &s,
            &s,
            &s.v,
            &l,
            &r,
            0.0,
            &e,
            &pair,
            Beta::Acoustic,
            true,
            &ph,
        );
        assert!(t.div.abs() < 1e-12 && t.acc.norm() < 1e-12, "{t:?}");
    }

    #[test]
    fn approaching_pair_compresses_and_repels() {
        let ph = phys(0.0);
        let xi = Vector([0.0, 0.0]);
        let xj = Vector([0.01, 0.0]);
        let si = state(Vector([0.5, 0.0]), 0.0, 0.0, &ph.eos);
        let sj = state(Vector([-0.5, 0.0]), 0.0, 0.0, &ph.eos);
        let pair = pair_of(&xi, &xj, ph.h);
        let e = -pair.xij / pair.r;
        let (l, r) = first_order_sides(&si, &sj, &e);
        let t = pair_terms(
            &si,
            &sj,
            &sj.v,
            &l,
            &r,
            0.0,
            &e,
            &pair,
            Beta::Limited { eta: 3.0 },
            false,
            &ph,
        );
        assert!(t.div > 0.0, "density rises: {}", t.div);
        assert!(t.acc[0] < 0.0, "i is pushed away from j: {:?}", t.acc);
    }

    #[test]
    fn decay_speed_is_local_or_c0() {
        let c = Cleaning::default();
        assert_eq!(c.speed(4000.0, 1000.0, 20.0), 2.0);
        assert_eq!(c.speed(-50.0, 1000.0, 20.0), 0.0);
        let c0 = Cleaning {
            decay_speed: DecaySpeed::C0,
            ..c
        };
        assert_eq!(c0.speed(4000.0, 1000.0, 20.0), 20.0);
        assert!((c.rate(2.0, 0.01) - 200.0).abs() < 1e-12);
    }
    /// The lane (SIMD) form of the force sweep gives bitwise the per-pair form: MUSCL and
    /// first order, with and without cleaning, both `beta`, viscosity on and off, 2-D and
    /// 3-D. `c0 = 20 m/s` with random pressures puts some MUSCL densities outside the EOS
    /// series' range, so both of its branches are mixed within lanes.
    fn lanes_match_pairs<const D: usize>(n: usize) {
        use crate::pairloop::gather_vec;
        use crate::scheme::gradient::GradientSweep;
        use crate::scheme::lanes_check::{assert_lanes_match, block, Setup};
        let (fluid, boundary) = block::<D>(n, 0.01, true);
        let setup = Setup::new(&fluid, &boundary);
        for (muscl, cleaning, beta, viscosity) in [
            (true, true, Beta::Limited { eta: 3.0 }, 1e-3),
            (true, false, Beta::Acoustic, 0.0),
            (false, true, Beta::Limited { eta: 3.0 }, 0.0),
            (false, false, Beta::Acoustic, 1e-3),
        ] {
            let phys = setup.phys(viscosity);
            let sweep = GradientSweep::new(&fluid, &boundary, &phys);
            let gradients: SlopeField<D> =
                gather_vec::<D, _, GradientSweep<D, Slopes<D>>>(&setup.neighbourhood(), &sweep)
                    .into_iter()
                    .collect();
            let forces = Forces {
                fluid: &fluid,
                boundary: &boundary,
                gradients: muscl.then_some(&gradients),
                beta,
                cleaning: cleaning.then(Cleaning::default),
                phys: &phys,
                precision: Default::default(),
            };
            assert_lanes_match(&setup.neighbourhood(), &forces);
        }
    }

    #[test]
    fn lane_sweep_is_bitwise_the_pair_sweep_2d() {
        lanes_match_pairs::<2>(17);
    }

    #[test]
    fn lane_sweep_is_bitwise_the_pair_sweep_3d() {
        lanes_match_pairs::<3>(7);
    }

    /// The gradient sweep (slopes stored in `S`) and force sweep of R-div(u) over `nb`.
    fn sweeps<const D: usize, K: Kernel<D>, S: Stored>(
        nb: &crate::pairloop::Neighbourhood<'_, D, K>,
        fluid: &Fluid<D>,
        boundary: &Boundary<D>,
        phys: &Physics<D>,
        muscl: bool,
        cleaning: bool,
        precision: Precision,
    ) -> Vec<Rate<D>> {
        use crate::pairloop::gather_vec;
        use crate::scheme::gradient::GradientSweep;
        let sweep = GradientSweep::new(fluid, boundary, phys);
        let gradients: SlopeField<D, S> =
            gather_vec::<D, _, GradientSweep<D, Slopes<D, S>>>(nb, &sweep)
                .into_iter()
                .collect();
        let forces = Forces {
            fluid,
            boundary,
            gradients: muscl.then_some(&gradients),
            beta: Beta::Limited { eta: 3.0 },
            cleaning: cleaning.then(Cleaning::default),
            phys,
            precision,
        };
        if precision == Precision::Mixed {
            // the f32 lanes and their one-pair form (the portable path's), bitwise
            crate::scheme::lanes_check::assert_lanes_match(nb, &forces);
        }
        gather_vec(nb, &forces)
    }

    /// Mixed precision (the force sweep in `f32` lanes, over lists with a skin of 0.3 h;
    /// the slopes stored in `f32`, as the solver stores them) against double: the rates'
    /// largest deviation relative to the largest rate, for MUSCL and first order, with and
    /// without cleaning, 2-D and 3-D.
    fn mixed_deviation<const D: usize>(n: usize) -> Vec<(Real, Real)> {
        use crate::scheme::lanes_check::{block, relative_deviation, Setup};
        let (fluid, boundary) = block::<D>(n, 0.01, true);
        let setup = Setup::new(&fluid, &boundary);
        let skin = setup.with_skin(0.3);
        let mut out = Vec::new();
        for (muscl, cleaning, viscosity) in [(true, true, 1e-3), (false, false, 0.0)] {
            let phys = setup.phys(viscosity);
            let rates = |precision: Precision| match precision {
                Precision::Double => sweeps::<D, _, Real>(
                    &setup.neighbourhood(),
                    &fluid,
                    &boundary,
                    &phys,
                    muscl,
                    cleaning,
                    precision,
                ),
                Precision::Mixed => sweeps::<D, _, f32>(
                    &skin.neighbourhood(&fluid, &boundary),
                    &fluid,
                    &boundary,
                    &phys,
                    muscl,
                    cleaning,
                    precision,
                ),
            };
            let (exact, approx) = (rates(Precision::Double), rates(Precision::Mixed));
            out.push(relative_deviation(&exact, &approx, phys.gravity));
        }
        out
    }

    /// Mixed precision changes the R-div(u) rates by `f32` round-off only, as for the
    /// classical scheme (`classical::tests`), with the same bound: the pair terms go
    /// through the MUSCL limiter, two EOS series and the Riemann solver, each a few `f32`
    /// operations deep, and the deviation stays some 1e-7 to 1e-6 of the largest rate
    /// (printed).
    #[test]
    fn mixed_precision_is_the_double_sweep_to_f32_round_off() {
        let d2 = mixed_deviation::<2>(17);
        let d3 = mixed_deviation::<3>(7);
        for (a, d) in d2.into_iter().chain(d3) {
            println!("relative deviation: du/dt {a:.2e}, drho/dt {d:.2e}");
            assert!(a < 5e-6 && d < 5e-6, "relative deviation {a:.2e} {d:.2e}");
            assert!(
                a > 0.0 && d > 0.0,
                "mixed precision should not be bitwise double"
            );
        }
    }
}
