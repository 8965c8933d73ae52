//! Particle shifting: a Fickian regularisation of the particle distribution (an addition to
//! SCHEME.md, which has none; Lind, Xu, Stansby & Rogers 2012, Skillen et al. 2013, with the
//! anti-clumping weight of the delta+-SPH of Sun, Colagrossi, Marrone & Zhang 2017).
//!
//! The low-dissipation Riemann solver (SCHEME.md section 3) has no dissipation in expansion
//! and the scheme (section 4) none of its own: particles that the flow strains and shears,
//! as in the jets of the patch test, drift away from a regular distribution, and the
//! corrected `div u` (section 10) of an irregular distribution carries particle-scale noise
//! that neither the Riemann solver nor the cleaning field `psi` removes. After each step the
//! particles are moved, not their velocities, down the gradient of the particle
//! concentration `C = sum_j V_j W_ij`:
//!
//! ```text
//! dr_i = -A h U dt  sum_j V_j [1 + R (W_ij / W(dx))^n] grad_i W_ij
//! ```
//!
//! with `U = u_ref` of the case (Sun et al. 2017 scale the shift by `Ma (2h)^2` per step
//! with a CFL-bound step, which is `A h U dt` with `A` of a few; Skillen et al. use the
//! local speed instead), `R = 0.2`, `n = 4` (the anti-clumping weight, which is what keeps
//! a pair from closing up) and `A` the case's `coefficient`. `dr` is capped at
//! `max_shift dx`. Boundary particles count in `C` with their mirrored volumes, so fluid
//! particles are shifted away from walls as from each other, never into them.
//!
//! Free surface (no shift across it): with `n_i = -grad C / |grad C|` the outward normal
//! and `M_i` the correction matrix of SCHEME.md section 5, a particle whose support is not
//! full in some direction (smallest eigenvalue of `M_i` below `surface`; 1 in the bulk,
//! about 1/2 at a flat free surface) moves only along the surface, `dr - (dr . n_i) n_i`,
//! and one whose support is less than `isolated` full on average (`trace(M_i)/D <
//! isolated`: jet tips, droplets, filaments) is not moved at all.
//!
//! Every one of these rules is a continuous ramp, not a switch: the normal component is
//! kept with the weight `s((lambda_min(M) - surface) / surface_width)`, the whole shift with
//! `s((trace(M)/D - isolated) / ISOLATED_RAMP)`, and the projection acts with the weight
//! `s(|grad C| h / NORMAL_RAMP)`, where `s` is the smoothstep `3x^2 - 2x^3` on `[0, 1]`.
//! A hard switch turns a round-off difference between a particle and its mirror image (the
//! pair sums run in different orders) into a jump of the whole normal shift on one side
//! only, and the patch test loses its mirror symmetry far beyond round-off (a switch at
//! `n.M n = 0.99`: 3.8e-10 m in 0.1 s at L/dx = 50, ten times the test's bound). The band
//! is tested on the smallest eigenvalue, a Lipschitz function of the positions, and not on
//! `n.M n`: in the bulk `grad C` is nearly zero and its direction, with `n.M n`, swings
//! with the smallest displacement.
//!
//! Known limitation: at L/dx = 200 the shifted R-div(u) patch test still loses its mirror
//! symmetry within 0.1 s (1 cm from round-off; 1.8e-13 m at L/dx = 100 and 8e-15 m at 50).
//! It takes both this projection and the cleaning's local decay speed `sqrt(max(p, 0)/rho)`:
//! without either the error stays below 1e-11 m. The asymmetry grows from about 0.04 s on,
//! by a factor of about 2 every 2 ms, at the root of the downward jet, in the particles
//! nearest the plane `x = 0` (0.2-0.4 dx from it). It is not the infinite slope of the
//! square root at `p = 0`: a floor on the decay speed (1 % or 5 % of `c0`) leaves it at
//! 1e-2 m. No shipped case switches shifting on.
//!
//! Conservation: masses and velocities are untouched, so mass and linear momentum are
//! conserved exactly as without shifting. Unlike Lind et al. (2012) the particle's `u`,
//! `rho` and `psi` are not corrected by a Taylor expansion to the new position (that would
//! break momentum conservation): the error is of the order of `|dr| |grad q|`, a fraction of
//! the truncation error for shifts of `O(h U dt)`. The pair sums run through the one
//! gather driver of [`crate::pairloop`], so the shift, like every rate, is bitwise the same
//! for any number of threads.
//!
use super::{Physics, SchemeKind};
use crate::boundary::{mirror, PairState};
use crate::math::{Matrix, Real, Vector};
use crate::pairloop::{Interaction, Pair};
use crate::particles::{Boundary, Fluid};
use serde::{Deserialize, Serialize};

/// Anti-clumping coefficient `R` of the shifting weight (Sun et al. 2017).
pub const ANTI_CLUMP_R: Real = 0.2;
/// Anti-clumping exponent `n` of the shifting weight (Sun et al. 2017).
pub const ANTI_CLUMP_N: i32 = 4;

/// Which schemes a case's shifting applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ApplyTo {
    /// No shifting (SCHEME.md). The default.
    #[default]
    None,
    /// The Riemann schemes (`riemann`, `rdivu`), which have no dissipation in expansion;
    /// classical SPH keeps its own regularisation (artificial viscosity, delta-SPH).
    Riemann,
    /// Every scheme.
    All,
}

impl ApplyTo {
    /// Whether a run of scheme `kind` is shifted.
    pub fn applies(&self, kind: SchemeKind) -> bool {
        match self {
            ApplyTo::None => false,
            ApplyTo::Riemann => kind != SchemeKind::Classical,
            ApplyTo::All => true,
        }
    }
}

/// Width of the isolated-particle ramp in `trace(M)/D` (-): no shift below `isolated`, the
/// full shift above `isolated + ISOLATED_RAMP`.
pub const ISOLATED_RAMP: Real = 0.1;
/// `|grad C| h` (-) above which the outward normal `-grad C/|grad C|` is trusted in full;
/// below it the free-surface projection fades out (a truncated support gives `|grad C| h`
/// of 0.1 or more, a full one round-off, whose direction means nothing).
pub const NORMAL_RAMP: Real = 0.01;

/// The smoothstep `3x^2 - 2x^3` of `x` clamped to `[0, 1]`: 0 below 0, 1 above 1, with a
/// continuous first derivative.
#[inline]
pub fn smoothstep(x: Real) -> Real {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Parameters of the particle shifting: the `scheme.shifting` table of a case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shifting {
    /// Which schemes are shifted after every step: `"none"`, `"riemann"` (the `riemann` and
    /// `rdivu` kinds) or `"all"`. Default `"none"` (SCHEME.md has no shifting;
    /// see docs/validation.md, "Colliding patches", for the patch test).
    pub apply_to: ApplyTo,
    /// Coefficient `A` of `dr = -A h U dt grad C` (-). Default 2, within the range 1-6 of
    /// Skillen et al. (2013) and below the 4 that Sun et al.'s (2017) `Ma (2h)^2` amounts to.
    pub coefficient: Real,
    /// Below this support fill in the emptiest direction, the smallest eigenvalue of `M`,
    /// the shift is tangential only, and above `surface + surface_width` it is not
    /// restricted, with a smooth ramp between (-). Default 0.98: the particles within about `2h` of a free surface, whose
    /// `grad C` is dominated by the truncated support rather than by the distribution
    /// (a lattice gives 0.50, 0.84 and 0.997 in the first three layers with `h = 1.5 dx`;
    /// a band that lets the deformed third layer, 0.94-0.97, be pushed out against the
    /// first two excites acoustic waves: docs/validation.md).
    pub surface: Real,
    /// Width of the free-surface ramp in the smallest eigenvalue of `M` (-): the normal component grows from
    /// none at `surface` to all of it at `surface + surface_width`. Default 0.02 (a steeper
    /// ramp amplifies round-off: module docs). Positive.
    pub surface_width: Real,
    /// Below this mean support fill, `trace(M)/D`, a particle is not shifted at all, above
    /// `isolated + ISOLATED_RAMP` it is shifted in full, with a smooth ramp between (-).
    /// Default 0.5 (a flat free surface has 0.75).
    pub isolated: Real,
    /// Cap on `|dr|` per step, as a fraction of `dx` (-). Default 0.05.
    pub max_shift: Real,
}

impl Default for Shifting {
    fn default() -> Self {
        Self {
            apply_to: ApplyTo::None,
            coefficient: 2.0,
            surface: 0.98,
            surface_width: 0.02,
            isolated: 0.5,
            max_shift: 0.05,
        }
    }
}

/// The shifting sweep: `dr_i` of every fluid particle for a step `dt`.
pub struct ShiftSweep<'a, const D: usize> {
    /// Fluid state (at the end of the step).
    pub fluid: &'a Fluid<D>,
    /// Boundary particles.
    pub boundary: &'a Boundary<D>,
    /// Physical constants.
    pub phys: &'a Physics<D>,
    /// The parameters.
    pub params: Shifting,
    /// `W(dx)` (1/m^D) of the case's kernel.
    pub w_dx: Real,
    /// `A h U dt` (m^2).
    pub scale: Real,
}

impl<'a, const D: usize> ShiftSweep<'a, D> {
    /// The sweep for a step `dt` (s) with reference speed `u_ref` (m/s) and `W(dx)` (1/m^D).
    pub fn new(
        fluid: &'a Fluid<D>,
        boundary: &'a Boundary<D>,
        phys: &'a Physics<D>,
        params: Shifting,
        w_dx: Real,
        u_ref: Real,
        dt: Real,
    ) -> Self {
        Self {
            fluid,
            boundary,
            phys,
            params,
            w_dx,
            scale: params.coefficient * phys.h * u_ref * dt,
        }
    }
}

/// Accumulator: `M_i`, the weighted `grad C` and the plain `grad C`.
pub struct ShiftAcc<const D: usize> {
    si: PairState<D>,
    m: Matrix<D>,
    grad_c: Vector<D>,
    weighted: Vector<D>,
}

impl<const D: usize> ShiftSweep<'_, D> {
    #[inline(always)]
    fn add(&self, vj: Real, pair: &Pair<D>, acc: &mut ShiftAcc<D>) {
        let g = pair.grad * vj;
        acc.m += g.outer(&(-pair.xij));
        acc.grad_c += g;
        let q = pair.w / self.w_dx;
        acc.weighted += g * (1.0 + ANTI_CLUMP_R * q.powi(ANTI_CLUMP_N));
    }
}

impl<const D: usize> Interaction<D> for ShiftSweep<'_, D> {
    type Acc = ShiftAcc<D>;
    type Out = Vector<D>;
    #[inline(always)]
    fn init(&self, i: usize) -> ShiftAcc<D> {
        ShiftAcc {
            si: PairState::of_fluid(self.fluid, i),
            m: Matrix::zero(),
            grad_c: Vector::zero(),
            weighted: Vector::zero(),
        }
    }
    #[inline(always)]
    fn fluid(&self, _i: usize, j: usize, pair: &Pair<D>, acc: &mut ShiftAcc<D>) {
        let vj = self.fluid.mass[j] / self.fluid.rho[j];
        self.add(vj, pair, acc);
    }
    #[inline(always)]
    fn wall(&self, _i: usize, w: usize, pair: &Pair<D>, acc: &mut ShiftAcc<D>) {
        let si = acc.si;
        let sw = mirror(&si, &pair.xij, self.boundary, w, self.phys);
        self.add(sw.volume(), pair, acc);
    }
    fn finish(&self, _i: usize, acc: &ShiftAcc<D>) -> Vector<D> {
        shift(
            &acc.m,
            &acc.grad_c,
            &acc.weighted,
            self.scale,
            (self.phys.h, self.phys.dx),
            &self.params,
        )
    }
}

/// `dr` of one particle from its correction matrix `m`, `grad C` (`grad_c`, 1/m), the
/// weighted gradient `weighted`, `scale = A h U dt` (m^2), the smoothing length `h` (m) and
/// `dx` (m), with the free-surface rules of the module docs.
pub fn shift<const D: usize>(
    m: &Matrix<D>,
    grad_c: &Vector<D>,
    weighted: &Vector<D>,
    scale: Real,
    (h, dx): (Real, Real),
    p: &Shifting,
) -> Vector<D> {
    let fill = (0..D).map(|a| m.0[a][a]).sum::<Real>() / D as Real;
    let moved = smoothstep((fill - p.isolated) / ISOLATED_RAMP);
    if moved == 0.0 {
        return Vector::zero();
    }
    let mut dr = *weighted * (-scale * moved);
    let g = grad_c.norm();
    let trust = smoothstep(g * h / NORMAL_RAMP);
    if trust > 0.0 {
        // outward normal: C falls towards the free surface
        let n = *grad_c * (-1.0 / g);
        let keep = smoothstep((m.min_symmetric_eigenvalue() - p.surface) / p.surface_width);
        dr -= n * (dr.dot(&n) * (1.0 - keep) * trust);
    }
    let cap = p.max_shift * dx;
    let len = dr.norm();
    if len > cap {
        dr = dr * (cap / len);
    }
    dr
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Shifting {
        Shifting {
            apply_to: ApplyTo::All,
            ..Shifting::default()
        }
    }

    #[test]
    fn bulk_particle_moves_down_the_concentration_gradient() {
        let m = Matrix([[1.0, 0.0], [0.0, 1.0]]);
        let g = Vector([0.3, 0.0]);
        let dr = shift(&m, &g, &g, 1e-3, (1.0, 1.0), &params());
        assert!(dr[0] < 0.0 && dr[1] == 0.0, "{dr:?}");
        assert!((dr[0] + 3e-4).abs() < 1e-15);
    }

    #[test]
    fn surface_particle_moves_only_along_the_surface() {
        // support half empty along +y (the outward normal, grad C points to -y)
        let m = Matrix([[1.0, 0.0], [0.0, 0.5]]);
        let g = Vector([0.0, -2.0]);
        let w = Vector([0.1, -2.0]);
        let dr = shift(&m, &g, &w, 1e-3, (1.0, 1.0), &params());
        assert!(dr[1].abs() < 1e-18, "no shift across the surface: {dr:?}");
        assert!(dr[0] < 0.0);
    }

    #[test]
    fn isolated_particle_and_cap() {
        let m = Matrix([[0.3, 0.0], [0.0, 0.3]]);
        let g = Vector([1.0, 1.0]);
        assert_eq!(
            shift(&m, &g, &g, 1.0, (1.0, 1.0), &params()),
            Vector::zero()
        );
        let m = Matrix([[1.0, 0.0], [0.0, 1.0]]);
        let dr = shift(&m, &g, &g, 1.0, (1.0, 1.0), &params());
        assert!(
            (dr.norm() - 0.05).abs() < 1e-15,
            "capped at 0.05 dx: {dr:?}"
        );
    }

    /// The shift is continuous in its inputs across every threshold: inputs that differ by
    /// round-off (a particle and its mirror image) give shifts that differ by round-off
    /// times a bounded slope, not by a jump (the hard switches this replaced failed this).
    #[test]
    fn shift_is_continuous_across_the_thresholds() {
        let p = params();
        let eps = 1e-12;
        let scale = 1e-3;
        // (m, grad C) placed exactly on each threshold: the surface band, the isolated fill,
        // and a vanishing grad C at a half-empty support
        let cases: [(Matrix<2>, Vector<2>); 3] = [
            (Matrix([[1.0, 0.0], [0.0, p.surface]]), Vector([0.05, -0.3])),
            (
                Matrix([[p.isolated, 0.0], [0.0, p.isolated]]),
                Vector([0.2, 0.1]),
            ),
            (Matrix([[1.0, 0.0], [0.0, 0.5]]), Vector([1e-6, 0.0])),
        ];
        for (m, g) in cases {
            let w = g * 1.1 + Vector([0.01, 0.02]);
            let base = shift(&m, &g, &w, scale, (1.0, 1.0), &p);
            for (da, dg) in [(eps, 0.0), (-eps, 0.0), (0.0, eps), (0.0, -eps)] {
                let mut m2 = m;
                m2.0[0][0] += da;
                m2.0[1][1] += da;
                let g2 = g + Vector([dg, dg]);
                let d = shift(&m2, &g2, &w, scale, (1.0, 1.0), &p) - base;
                // slope bound: |dr| times the steepest ramp's slope (1.5 / width), four times
                // over for the several terms a perturbation moves; a switch jumps by |dr|
                let slope = 1.5 / NORMAL_RAMP.min(p.surface_width).min(ISOLATED_RAMP);
                let bound = 4.0 * eps * slope * w.norm() * scale;
                assert!(d.norm() <= bound, "jump {d:?} at m = {m:?}, grad C = {g:?}");
            }
        }
    }

    #[test]
    fn smoothstep_ends_and_midpoint() {
        assert_eq!(smoothstep(-1.0), 0.0);
        assert_eq!(smoothstep(0.0), 0.0);
        assert_eq!(smoothstep(0.5), 0.5);
        assert_eq!(smoothstep(1.0), 1.0);
        assert_eq!(smoothstep(7.0), 1.0);
    }
}
