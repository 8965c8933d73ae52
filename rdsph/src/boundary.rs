//! Wall boundary condition by mirrored states (SCHEME.md section 6).
//!
//! Boundary particles carry no state of their own. For every fluid particle `i` near a
//! boundary particle `w`, a state is built from `i` and the wall:
//!
//! ```text
//! P_w   = P_i + rho_i (g - a_w) . (x_w - x_i)              hydrostatic correction (see below)
//! rho_w = rho(P_w)                                        inverse EOS
//! u_w   = u_i - 2 ((u_i - v_w) . n_w) n_w                 free slip
//!       = 2 v_w - u_i                                     no slip
//! m_w   = rho_w V_w
//! ```
//!
//! and the pair `(i, w)` is then handled by the very same pair function as a fluid pair.
//!
//! With `wall_no_slip = "viscous"` a no-slip wall shows the flux terms (continuity, the
//! Riemann states, artificial viscosity) the free-slip mirror and the viscous term the
//! linear extension of the fluid's velocity ([`WallNoSlip`]).
//!
//! The hydrostatic correction is limited so that a wall never pulls ([`WallPressure`]):
//! SCHEME.md clamps the head itself (`max(0, head)`, `raise_only`), which keeps the wall
//! pressure at `P_i` for wall particles *above* the fluid particle. On a vertical wall that
//! breaks the linear hydrostatic profile the wall should mirror: the particles above push
//! as hard as those below, and still water slides down vertical walls (0.1-0.25 m/s in a
//! 0.5 m tank). The default `no_tension` applies the full linear correction and only stops
//! it from lowering the wall pressure below zero: `P_w = P_i + max(rho_i head, -max(P_i, 0))`.
//! Both are exact where the hydrostatic wall pressure is positive below the particle.
//! Every scheme (classical, Riemann) and moving bodies share this one function.

use crate::math::{gather, Lane, Real, Vector};
use crate::particles::{Boundary, Fluid, Slip};
use crate::periodic::Periodic;
use crate::scheme::Physics;
use serde::{Deserialize, Serialize};

/// How the hydrostatic correction of the mirrored wall pressure is limited.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallPressure {
    /// Full linear correction, but never below zero: a wall never creates tension.
    #[default]
    NoTension,
    /// SCHEME.md section 6 literally: `P_i + rho_i max(0, head)`, the wall only ever raises
    /// the pressure.
    RaiseOnly,
}

impl WallPressure {
    /// Mirrored wall pressure from the particle's pressure `p` (Pa), density `rho` and the
    /// hydrostatic head `head = (g - a_w) . (x_w - x_i)` (m^2/s^2).
    #[inline(always)]
    pub fn wall_pressure(self, p: Real, rho: Real, head: Real) -> Real {
        match self {
            WallPressure::NoTension => p + (rho * head).max(-p.max(0.0)),
            WallPressure::RaiseOnly => p + rho * head.max(0.0),
        }
    }
}

/// What the mirrored wall state carries of the cleaning scalar `psi` (R-div(u)).
///
/// SCHEME.md section 6 builds the mirrored state from the particle's pressure, density and
/// velocity and says nothing of `psi`: walls carry no state of their own (`zero`). The
/// default `mirror` gives the wall the particle's own `psi`, as it gives it the particle's
/// pressure: `psi` then has a zero normal gradient at walls, and a uniform `psi` next to a
/// wall exerts no force, as it exerts none inside the fluid (the momentum equation feels
/// `psi_i + psi_j` as it feels `2 P*`). With `zero`, a particle whose `psi` is not zero
/// next to a wall is pushed by half of it only from the wall side
/// (`wall_models::a_uniform_psi_next_to_a_wall_is_force_free_only_when_mirrored`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallPsi {
    /// `psi_w = psi_i`: zero normal gradient.
    #[default]
    Mirror,
    /// `psi_w = 0`: walls carry no cleaning field (SCHEME.md section 6 read literally).
    Zero,
}

/// Whether the Riemann schemes' wall pairs leave the hydrostatic head out of the acoustic
/// term of `u*` ([`crate::scheme::riemann::star_balanced`]).
///
/// SCHEME.md section 6 solves a wall pair with the plain solver (`none`): the mirrored
/// pressure differs from the particle's by the hydrostatic head `rho g dz`, so still water
/// next to a wall sees `u* = -g dz / (2 c0)`, a velocity into the wall that the continuity
/// equation turns into a density that grows near the bed. The default `hydrostatic` lets
/// only the departure from equilibrium drive `u*`, so water at rest stays at rest; the
/// paper corrects the wall's intermediate state by the hydrostatic condition for the same
/// reason (`wall_models::rdivu_still_water_needs_the_balanced_wall_state`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallBalance {
    /// `u*` driven by `P_L - P_R + rho g dz` at walls.
    #[default]
    Hydrostatic,
    /// The plain solver at walls (SCHEME.md section 6).
    None,
}

/// How a no-slip wall pair mirrors the velocity.
///
/// SCHEME.md section 6 gives a no-slip wall the one velocity `2 v_w - u_i` (`full`, the
/// default), so the continuity equation, the `div` of R-div(u) (the source of `psi`) and
/// the Riemann normal velocities see `2 (u_i - v_w)`, its tangential part included. Along a
/// uniform flat wall that part cancels by symmetry (the Poiseuille flow gives the same
/// digits with either choice); where the wall velocity jumps (a lid meeting fixed corner
/// columns) `2 sum_w V_w (u_i - v_w) . grad W` is a mass source of order `rho U / dx` that
/// no physical flow has, and it throws particles out of the cavity. And every layer gets
/// the same velocity, exact for the first layer seen from the first fluid row only: the
/// rows next to a wall in a plane Couette flow get `+-0.08 mu U/(rho L dx)` instead of 0.
///
/// `viscous` (Adami, Hu & Adams 2012; Morris, Fox & Zhu 1997) gives the flux terms the
/// free-slip mirror `u_i - 2 ((u_i - v_w) . n_w) n_w`, whose relative velocity is the
/// wall's normal motion alone, and the viscous term and the velocity gradient the linear
/// extension of the fluid's velocity through the surface ([`viscous_velocity`]): the lid
/// is no mass source (`wall_models::a_lid_meeting_fixed_corner_columns_is_no_mass_source`),
/// the Couette rows are exact, and the steady Poiseuille error halves. It is not the
/// default because the lid-driven cavity moves away from Ghia et al. with it (u RMS 0.055
/// against 0.035 U at L/dx = 30, 0.035 against 0.022 at 60, with classical SPH) and its
/// corner particles reach the walls' guard line (docs/validation.md, "Lid-driven cavity").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallNoSlip {
    /// `2 v_w - u_i` in every term (SCHEME.md section 6).
    #[default]
    Full,
    /// The free-slip mirror in the flux terms; the no-slip velocity, extended linearly
    /// through the surface, in the viscous term and the velocity gradient.
    Viscous,
}

/// The state of one side of a pair as the pair functions see it: of one pair (`T = Real`)
/// or of [`LANES`](crate::math::LANES) pairs at once (`T = Lanes`).
#[derive(Clone, Copy, Debug)]
pub struct PairState<const D: usize, T = Real> {
    /// Velocity (m/s).
    pub v: Vector<D, T>,
    /// Density (kg/m^3).
    pub rho: T,
    /// Pressure (Pa).
    pub p: T,
    /// Mass (kg); the volume is `m/rho`.
    pub m: T,
    /// Divergence-cleaning scalar (Pa).
    pub psi: T,
}

impl<const D: usize> PairState<D> {
    /// State of fluid particle `i`.
    #[inline(always)]
    pub fn of_fluid(f: &Fluid<D>, i: usize) -> Self {
        Self {
            v: f.v[i],
            rho: f.rho[i],
            p: f.p[i],
            m: f.mass[i],
            psi: f.psi[i],
        }
    }
    /// Volume `m/rho` (m^D).
    #[inline(always)]
    pub fn volume(&self) -> Real {
        self.m / self.rho
    }
}

impl<const D: usize, T: Lane> PairState<D, T> {
    /// States of the fluid particles `js` (`W` the lane width), one per lane. `psi` is read
    /// only when `with_psi` (it is left zero otherwise, for sweeps that do not use it).
    #[inline(always)]
    pub fn of_fluids<const W: usize>(f: &Fluid<D>, js: &[usize; W], with_psi: bool) -> Self {
        debug_assert_eq!(W, T::WIDTH);
        // every array cut to one length and each index checked once against it, so that
        // the compiler drops the per-array bounds checks (five per neighbour otherwise)
        let n = f.rho.len();
        let (v, rho, p, m, psi) = (&f.v[..n], &f.rho[..n], &f.p[..n], &f.mass[..n], &f.psi[..n]);
        // one test of the whole group (one branch, not one per lane)
        assert!(js.iter().all(|&j| j < n), "neighbour index out of range");
        Self {
            v: gather::vectors(v, js),
            rho: T::from_fn(|k| rho[js[k]]),
            p: T::from_fn(|k| p[js[k]]),
            m: T::from_fn(|k| m[js[k]]),
            psi: if with_psi {
                T::from_fn(|k| psi[js[k]])
            } else {
                T::ZERO
            },
        }
    }
    /// Lane 0 as one `f32` state (plain loads: no lane operation, so on either path).
    #[inline(always)]
    pub fn first32(&self) -> PairState<D, f32> {
        let f = |x: &T| x.get(0) as f32;
        PairState {
            v: Vector(std::array::from_fn(|c| f(&self.v[c]))),
            rho: f(&self.rho),
            p: f(&self.p),
            m: f(&self.m),
            psi: f(&self.psi),
        }
    }
    /// The one state `s` in every lane.
    #[inline(always)]
    pub fn splat(s: &PairState<D>) -> Self {
        Self {
            v: Vector::lift(&s.v),
            rho: T::splat(s.rho),
            p: T::splat(s.p),
            m: T::splat(s.m),
            psi: T::splat(s.psi),
        }
    }
}

/// Mirrored state of boundary particle `w` seen from fluid particle `i` with state `si`, at
/// separation `xiw = x_i - x_w` (the pair's, its nearest image across periodic sides;
/// SCHEME.md section 6), as the flux terms see it; gravity, EOS, the [`WallPressure`]
/// limit, what the wall carries of `psi` ([`WallPsi`]) and the velocity of a no-slip wall
/// ([`WallNoSlip`]) come from `phys`. [`viscous_velocity`] is the velocity the viscous
/// term sees.
/// `si.p` must be the EOS pressure of `si.rho` (as every fluid state is): the mirrored
/// density is found from it.
#[inline(always)]
pub fn mirror<const D: usize>(
    si: &PairState<D>,
    xiw: &Vector<D>,
    b: &Boundary<D>,
    w: usize,
    phys: &Physics<D>,
) -> PairState<D> {
    let head = (phys.hydrostatic - b.a[w]).dot(&-*xiw);
    let p = phys.wall_pressure.wall_pressure(si.p, si.rho, head);
    // from the particle's own state: p differs from p_i by the head over a support, so
    // this is the EOS series rather than the iteration of `Tait::density` (which would
    // cost about a fifth of a 3-D dam-break step)
    debug_assert!(
        (phys.eos.pressure(si.rho) - si.p).abs() <= 1e-12 * (phys.eos.b + si.p.abs()),
        "fluid state off its EOS: rho {} p {}",
        si.rho,
        si.p
    );
    let rho = phys.eos.density_from(si.rho, si.p, p);
    let v = match (b.slip[w], phys.wall_no_slip) {
        (Slip::NoSlip, WallNoSlip::Full) => b.v[w] * 2.0 - si.v,
        _ => {
            let n = b.normal[w];
            si.v - n * (2.0 * (si.v - b.v[w]).dot(&n))
        }
    };
    PairState {
        v,
        rho,
        p,
        m: rho * b.volume[w],
        psi: match phys.wall_psi {
            WallPsi::Mirror => si.psi,
            WallPsi::Zero => 0.0,
        },
    }
}

/// The largest factor `beta` of the no-slip wall's relative velocity in the viscous term,
/// `u_i - u_w = beta (u_i - v_w)` ([`viscous_velocity`]): `1 + d_w/d_i` reaches 4 for the
/// second wall layer seen from the first fluid row (`d_w = 1.5 dx`, `d_i = 0.5 dx`), the
/// deepest layer that row reaches inside the support at `h = 1.5 dx`; the limit holds the
/// wall's viscous stiffness there for a particle that comes closer to the surface.
pub const NO_SLIP_BETA_MAX: Real = 4.0;

/// The velocity boundary particle `w` shows the viscous term and the velocity gradient of
/// fluid particle `i` (velocity `v_i`, at `xiw = x_i - x_w`), whose flux-term mirror
/// ([`mirror`]) is `sw`.
///
/// A free-slip wall: `sw.v`. A no-slip wall: the linear extension of the fluid's velocity
/// through the surface, `u_w = v_w - (d_w/d_i) (u_i - v_w)` (Morris, Fox & Zhu 1997), with
/// `d_w` the wall particle's depth below the surface and `d_i` the fluid particle's height
/// above it along `n_w`, so that the relative velocity is `beta (u_i - v_w)`,
/// `beta = min(1 + d_w/d_i, `[`NO_SLIP_BETA_MAX`]`)`, with `wall_no_slip = "viscous"`;
/// with `"full"` (default) the mirror's `2 v_w - u_i` for every layer (`beta = 2`).
#[inline(always)]
pub fn viscous_velocity<const D: usize>(
    v_i: &Vector<D>,
    xiw: &Vector<D>,
    sw: &PairState<D>,
    b: &Boundary<D>,
    w: usize,
    phys: &Physics<D>,
) -> Vector<D> {
    match (b.slip[w], phys.wall_no_slip) {
        (Slip::Free, _) => sw.v,
        (Slip::NoSlip, WallNoSlip::Full) => sw.v,
        (Slip::NoSlip, WallNoSlip::Viscous) => {
            let d_i = xiw.dot(&b.normal[w]) - b.depth[w];
            // d_w / d_i <= beta_max - 1, written without dividing by a small d_i
            let ratio = if b.depth[w] < (NO_SLIP_BETA_MAX - 1.0) * d_i {
                b.depth[w] / d_i
            } else {
                NO_SLIP_BETA_MAX - 1.0
            };
            b.v[w] - (*v_i - b.v[w]) * ratio
        }
    }
}

/// How far a particle centre may be behind a wall surface before the guard acts, in
/// particle spacings. Near a wall the centres hover about the surface within a few
/// hundredths of `dx`, up to 0.27 `dx` in the cavity at L/dx = 90, and the mirrored states
/// push them back; a quarter spacing lets that be and stops a particle well before the
/// first layer of the wall (half a spacing behind the surface).
pub const KEEP_OUT_MARGIN: Real = 0.25;

/// How far a fluid particle at `x` is behind the line `margin` (m) behind the wall surface,
/// and the wall particle that says so: the nearest of the boundary particles `walls` (`w`
/// owns the points nearer to it than to any other, a Voronoi cell of the wall), if `x` lies
/// behind that line of `w`, `(x - x_w) . n_w < depth_w - margin`. Returns `(distance
/// behind the line (m), w)`, or `None` when `x` is in front of it.
///
/// Why: the mirrored states give no restoring force to a particle inside a wall. Every
/// wall neighbour mirrors the particle's own state, so at `r` from a wall particle the
/// pressure push is the same whether the particle is in front of it or behind it; once a
/// particle is behind the first layer the pushes from the layers around it cancel, and
/// the flow can carry it through the wall (docs/validation.md, the L/dx = 60 cavity).
/// [`crate::Simulation`] puts such a particle back on the line ([`keep_out`]).
pub fn penetration<const D: usize>(
    x: &Vector<D>,
    walls: impl IntoIterator<Item = usize>,
    b: &Boundary<D>,
    periodic: &Periodic<D>,
    margin: Real,
) -> Option<(Real, usize)> {
    let mut best = (Real::INFINITY, usize::MAX);
    for w in walls {
        let r2 = periodic.separation(x, &b.x[w]).norm2();
        if r2 < best.0 {
            best = (r2, w);
        }
    }
    let w = best.1;
    if w == usize::MAX {
        return None;
    }
    let behind = b.depth[w] - margin - periodic.separation(x, &b.x[w]).dot(&b.normal[w]);
    (behind > 0.0).then_some((behind, w))
}

/// Puts a fluid particle that is `behind` metres behind the guard's line of wall particle
/// `w` ([`penetration`]) back on that line, and takes from each of its velocities `vs` the
/// part that still moves it into the wall relative to the wall (the normal part of
/// `v - v_w` where it is negative). A safety net for the rare particle that the pair
/// forces let in: it does not act on a particle in front of the walls.
pub fn keep_out<const D: usize>(
    x: &mut Vector<D>,
    vs: &mut [&mut Vector<D>],
    behind: Real,
    w: usize,
    b: &Boundary<D>,
) {
    let n = b.normal[w];
    *x += n * behind;
    for v in vs.iter_mut() {
        let into = (**v - b.v[w]).dot(&n);
        if into < 0.0 {
            **v -= n * into;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;

    fn phys(g: Vector<2>, wall_pressure: WallPressure) -> Physics<2> {
        Physics {
            eos: Tait::new(1000.0, 20.0, 7.0),
            gravity: g,
            hydrostatic: g,
            h: 0.013,
            dx: 0.01,
            viscosity: 0.0,
            viscosity_eps_h2: 0.0,
            wall_pressure,
            wall_psi: WallPsi::Mirror,
            wall_balance: WallBalance::Hydrostatic,
            wall_no_slip: WallNoSlip::Full,
        }
    }

    fn one_wall(slip: Slip, vw: Vector<2>) -> Boundary<2> {
        Boundary {
            x: vec![Vector([0.0, -0.01])],
            normal: vec![Vector([0.0, 1.0])],
            depth: vec![0.005],
            v: vec![vw],
            a: vec![Vector::zero()],
            volume: vec![1e-4],
            group: vec![0],
            slip: vec![slip],
        }
    }

    #[test]
    fn free_slip_reverses_normal_velocity_only_and_adds_hydrostatic_head() {
        let eos = Tait::new(1000.0, 20.0, 7.0);
        let g = Vector([0.0, -9.81]);
        let si = PairState {
            v: Vector([0.3, -0.2]),
            rho: eos.density(50.0),
            p: 50.0,
            m: 0.1,
            psi: 2.0,
        };
        let b = one_wall(Slip::Free, Vector([0.0, 0.0]));
        let xi = Vector([0.0, 0.01]);
        let ph = phys(g, WallPressure::RaiseOnly);
        let s = mirror(&si, &(xi - b.x[0]), &b, 0, &ph);
        assert!((s.v[0] - 0.3).abs() < 1e-15 && (s.v[1] - 0.2).abs() < 1e-15);
        assert!((s.p - (50.0 + si.rho * 9.81 * 0.02)).abs() < 1e-9);
        assert!((eos.pressure(s.rho) - s.p).abs() < 1e-8);
        assert!((s.m - s.rho * 1e-4).abs() < 1e-15);
        // the same with the default limit (positive head: identical)
        let s2 = mirror(
            &si,
            &(xi - b.x[0]),
            &b,
            0,
            &phys(g, WallPressure::NoTension),
        );
        assert_eq!(s2.p, s.p);
        // a wall above the particle (negative head): raise_only keeps P_i, no_tension
        // lowers it linearly but never below zero
        let xi_below = Vector([0.0, -0.05]);
        let s = mirror(&si, &(xi_below - b.x[0]), &b, 0, &ph);
        assert_eq!(s.p, si.p);
        let s = mirror(
            &si,
            &(xi_below - b.x[0]),
            &b,
            0,
            &phys(g, WallPressure::NoTension),
        );
        assert!((s.p - (50.0_f64 - 1000.0 * 9.81 * 0.04).max(0.0)).abs() < 1e-12);
        assert_eq!(s.p, 0.0);
        let xi_close = Vector([0.0, -0.0105]);
        let s = mirror(
            &si,
            &(xi_close - b.x[0]),
            &b,
            0,
            &phys(g, WallPressure::NoTension),
        );
        assert!((s.p - (50.0 - si.rho * 9.81 * 0.0005)).abs() < 1e-9);
        // a particle under tension is mirrored as it is, not pulled further
        let tense = PairState {
            p: -30.0,
            rho: eos.density(-30.0),
            ..si
        };
        let s = mirror(
            &tense,
            &(xi_below - b.x[0]),
            &b,
            0,
            &phys(g, WallPressure::NoTension),
        );
        assert_eq!(s.p, -30.0);
    }

    /// A tank corner of two walls three layers thick (`dx = 0.1`, bed `y < 0`, right wall
    /// `x > 1`), laid by the case geometry.
    fn corner() -> Boundary<2> {
        let faces = [[false, true], [true, false], [false, false]];
        let (x, normal, depth) = crate::case::geometry::box_wall::<2>(
            &Vector([0.0, 0.0]),
            &Vector([1.0, 1.0]),
            faces,
            3,
            0.1,
        );
        let n = x.len();
        Boundary {
            x,
            normal,
            depth,
            v: vec![Vector([0.0, 0.0]); n],
            a: vec![Vector::zero(); n],
            volume: vec![0.01; n],
            group: vec![0; n],
            slip: vec![Slip::Free; n],
        }
    }

    #[test]
    fn penetration_is_the_depth_behind_the_nearest_wall_surface() {
        let b = corner();
        let all = || 0..b.len();
        // in the fluid, however close to the walls or the corner: nothing
        for x in [
            [0.5, 0.5],
            [0.5, 0.001],
            [0.999, 0.5],
            [0.999, 0.001],
            [0.95, 0.03],
        ] {
            assert_eq!(
                penetration(&Vector(x), all(), &b, &Periodic::none(), 0.0),
                None,
                "{x:?}"
            );
        }
        // behind the bed, in the first and the third layer, and behind the right wall
        for (x, behind) in [
            ([0.52, -0.03], 0.03),
            ([0.47, -0.27], 0.27),
            ([1.13, 0.6], 0.13),
        ] {
            let (d, w) =
                penetration(&Vector(x), all(), &b, &Periodic::none(), 0.0).expect("inside");
            assert!(
                (d - behind).abs() < 1e-12,
                "{x:?}: {d} behind, not {behind}"
            );
            let back = Vector(x) + b.normal[w] * d;
            assert!(back[0] <= 1.0 + 1e-12 && back[1] >= -1e-12, "{back:?}");
            // with a margin: only what is beyond it
            let m = 0.02;
            let (d, _) = penetration(&Vector(x), all(), &b, &Periodic::none(), m)
                .expect("beyond the margin");
            assert!((d - (behind - m)).abs() < 1e-12);
        }
        // within the margin: nothing
        assert_eq!(
            penetration(&Vector([0.52, -0.03]), all(), &b, &Periodic::none(), 0.04),
            None
        );
        // inside the corner block: put back on the fluid side of the corner
        let x = Vector([1.04, -0.04]);
        let (d, w) = penetration(&x, all(), &b, &Periodic::none(), 0.0).expect("inside");
        let back = x + b.normal[w] * d;
        assert!(back[0] <= 1.0 + 1e-12 && back[1] >= -1e-12, "{back:?}");
        // no wall listed: nothing to say
        assert_eq!(
            penetration(&Vector([0.5, -0.03]), 0..0, &b, &Periodic::none(), 0.0),
            None
        );
    }

    #[test]
    fn keep_out_restores_the_surface_and_stops_the_approach_only() {
        let mut b = corner();
        let x0 = Vector([0.52, -0.03]);
        let (d, w) = penetration(&x0, 0..b.len(), &b, &Periodic::none(), 0.0).unwrap();
        let (mut x, mut v1, mut v2) = (x0, Vector([0.3, -2.0]), Vector([0.3, 0.5]));
        keep_out(&mut x, &mut [&mut v1, &mut v2], d, w, &b);
        assert!((x[1]).abs() < 1e-12 && x[0] == x0[0], "{x:?}");
        // the approach is removed, the tangential velocity and a receding one are kept
        assert_eq!(v1.0, [0.3, 0.0]);
        assert_eq!(v2.0, [0.3, 0.5]);
        assert_eq!(
            penetration(&x, 0..b.len(), &b, &Periodic::none(), 0.0),
            None
        );
        // relative to a moving wall (a bed rising at 1 m/s): no slower than the bed
        b.v.iter_mut().for_each(|v| *v = Vector([0.0, 1.0]));
        let (mut x, mut v) = (x0, Vector([0.3, 0.5]));
        keep_out(&mut x, &mut [&mut v], d, w, &b);
        assert_eq!(v.0, [0.3, 1.0]);
    }

    #[test]
    fn no_slip_mirrors_relative_velocity_of_moving_wall() {
        let b = one_wall(Slip::NoSlip, Vector([1.0, 0.0]));
        let si = PairState {
            v: Vector([0.4, 0.1]),
            rho: 1000.0,
            p: 0.0,
            m: 0.1,
            psi: 0.0,
        };
        let s = mirror(
            &si,
            &Vector([0.0, 0.0]),
            &b,
            0,
            &phys(Vector::zero(), WallPressure::NoTension),
        );
        // the average of the two states moves with the wall
        let avg = (s.v + si.v) * 0.5;
        assert!((avg[0] - 1.0).abs() < 1e-15 && avg[1].abs() < 1e-15);
    }
}
