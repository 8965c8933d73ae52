//! Classical weakly-compressible SPH, the paper's baseline (SCHEME.md section 9).
//!
//! ```text
//! drho_i/dt = sum_j m_j (u_i - u_j) . grad_i W_ij  +  D_i
//! du_i/dt   = -sum_j m_j [ (P_i + P_j)/(rho_i rho_j) + Pi_ij ] grad_i W_ij  + visc + g
//! ```
//!
//! with Monaghan's artificial viscosity `Pi_ij = -alpha c0 mu_ij / rho_ij`,
//! `mu_ij = h (u_ij . x_ij)/(r^2 + 0.01 h^2)` for approaching pairs (Monaghan 1992), and the
//! delta-SPH density diffusion
//! `D_i = 2 delta h c0 sum_j V_j (rho_i - rho_j - rho_ij^H) (x_ij . grad_i W_ij)/(r^2 + 0.01 h^2)`
//! where `rho_ij^H = 0` (Molteni & Colagrossi 2009) or the hydrostatic density difference
//! `rho(rho0 g . x_ij) - rho0` (Fourtakas et al. 2019), which removes the spurious diffusion
//! of the hydrostatic density gradient. Walls enter through the mirrored states of
//! [`crate::boundary`], with the same pair function.

use super::{viscous_acceleration, ForceSums, Physics, Rate};
use crate::boundary::{mirror, PairState};
use crate::math::{Lanes, Real, Scalar, Vector, LANES};
use crate::pairloop::{Interaction, Pair};
use crate::particles::{Boundary, Fluid};
use serde::{Deserialize, Serialize};

/// Density diffusion variant (delta-SPH).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Diffusion {
    /// No density diffusion.
    None,
    /// Molteni & Colagrossi (2009).
    #[default]
    Molteni,
    /// Fourtakas, Domínguez, Vacondio & Rogers (2019), hydrostatic-corrected.
    Fourtakas,
}

/// Parameters of the classical scheme.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Monaghan artificial viscosity coefficient `alpha` (-). Default 0.02.
    pub alpha: Real,
    /// Density diffusion coefficient `delta` (-). Default 0.1.
    pub delta: Real,
    /// Density diffusion variant. Default `"molteni"`.
    pub diffusion: Diffusion,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            alpha: 0.02,
            delta: 0.1,
            diffusion: Diffusion::Molteni,
        }
    }
}

/// Pair terms of the classical scheme for `i` with neighbour state `sj` (fluid or mirrored
/// wall): returns `(du_i/dt, drho_i/dt)` contributions (m/s^2, kg/m^3/s). Written once for
/// one pair (`T = Real`) and for [`LANES`] pairs at once (`T = Lanes`), with the same
/// operations in the same order.
///
/// [`LANES`]: crate::math::LANES
#[inline(always)]
pub fn pair_terms<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    pair: &Pair<D, T>,
    par: &Params,
    phys: &Physics<D>,
) -> (Vector<D, T>, T) {
    let h = phys.h;
    let c0 = phys.eos.c0;
    let vij = si.v - sj.v;
    let vdotx = vij.dot(&pair.xij);
    let r2 = pair.r * pair.r;
    // x_ij . grad_i W_ij
    let xdotgrad = pair.dw * r2;
    // the three reciprocals of the pair, 1/(r^2 + 0.01 h^2), 1/(rho_i rho_j) and
    // 1/(rho_i + rho_j), from a single division
    let r2e = r2 + T::splat(0.01 * h * h);
    let rr = si.rho * sj.rho;
    let rsum = si.rho + sj.rho;
    let inv_all = T::splat(1.0) / (r2e * rr * rsum);
    let inv_r2e = rr * rsum * inv_all;
    let inv_rr = r2e * rsum * inv_all;
    let inv_rsum = r2e * rr * inv_all;
    // continuity
    let mut drho = sj.m * vij.dot(&pair.grad);
    if par.diffusion != Diffusion::None {
        let mut drho_ij = si.rho - sj.rho;
        if par.diffusion == Diffusion::Fourtakas {
            let dp = T::splat(phys.eos.rho0) * Vector::lift(&phys.gravity).dot(&pair.xij);
            drho_ij -= phys.eos.density_excess(dp);
        }
        let vol_j = sj.m * si.rho * inv_rr; // m_j / rho_j
        drho += T::splat(2.0 * par.delta * h * c0) * vol_j * drho_ij * xdotgrad * inv_r2e;
    }
    // momentum: symmetric pressure term plus artificial viscosity for approaching pairs
    // (mu = 0 for receding ones; written without a branch, which mispredicted)
    let mu = T::splat(h) * vdotx.min(T::ZERO) * inv_r2e;
    let coef = (si.p + sj.p) * inv_rr - T::splat(2.0 * par.alpha * c0) * mu * inv_rsum;
    let mut acc = pair.grad * (-sj.m * coef);
    if phys.viscosity > 0.0 {
        acc += viscous_acceleration(si, sj, pair, phys);
    }
    (acc, drho)
}

/// The classical scheme's single sweep: continuity and momentum.
pub struct Forces<'a, const D: usize> {
    /// Fluid state.
    pub fluid: &'a Fluid<D>,
    /// Boundary particles.
    pub boundary: &'a Boundary<D>,
    /// Scheme parameters.
    pub params: Params,
    /// Physical constants.
    pub phys: &'a Physics<D>,
}

impl<'a, const D: usize> Forces<'a, D> {
    /// The sweep over `fluid` with walls `boundary`.
    pub fn new(
        fluid: &'a Fluid<D>,
        boundary: &'a Boundary<D>,
        params: Params,
        phys: &'a Physics<D>,
    ) -> Self {
        Self {
            fluid,
            boundary,
            params,
            phys,
        }
    }
}

/// Accumulator of the classical sweep: particle `i`'s own state (loaded once, also in
/// every lane) and its sums of `du/dt` and `drho/dt`.
pub struct Sums<const D: usize> {
    si: PairState<D>,
    si_lanes: PairState<D, Lanes>,
    sums: ForceSums<D>,
}

impl<const D: usize> Interaction<D> for Forces<'_, D> {
    type Acc = Sums<D>;
    type Out = Rate<D>;
    #[inline(always)]
    fn init(&self, i: usize) -> Sums<D> {
        let si = PairState::of_fluid(self.fluid, i);
        Sums {
            si,
            si_lanes: PairState::splat(&si),
            sums: ForceSums::default(),
        }
    }
    #[inline(always)]
    fn fluid(&self, _i: usize, j: usize, pair: &Pair<D>, acc: &mut Sums<D>) {
        let sj = PairState::of_fluid(self.fluid, j);
        let (a, d) = pair_terms(&acc.si, &sj, pair, &self.params, self.phys);
        acc.sums.add_fluid(a, d);
    }
    const LANES: bool = true;
    /// The pair terms of `LANES` neighbours at once, added to the same partial sums:
    /// bitwise [`Interaction::fluid`] for each.
    #[inline(always)]
    fn fluid_lanes(
        &self,
        _i: usize,
        js: &[usize; LANES],
        n: usize,
        pair: &Pair<D, Lanes>,
        acc: &mut Sums<D>,
    ) {
        let sj = PairState::of_fluids(self.fluid, js, false);
        let (a, d) = pair_terms(&acc.si_lanes, &sj, pair, &self.params, self.phys);
        acc.sums.add_fluid_lanes(a, d, n);
    }
    #[inline(always)]
    fn wall(&self, i: usize, w: usize, pair: &Pair<D>, acc: &mut Sums<D>) {
        let sw = mirror(&acc.si, &self.fluid.x[i], self.boundary, w, self.phys);
        let (a, d) = pair_terms(&acc.si, &sw, pair, &self.params, self.phys);
        acc.sums.add_wall(a, d);
    }
    fn finish(&self, _i: usize, acc: Sums<D>) -> Rate<D> {
        let (a, drho) = acc.sums.total();
        Rate {
            acc: a + self.phys.gravity,
            drho,
            dpsi: 0.0,
        }
    }
    fn acceleration(&self, acc: &Sums<D>) -> Option<Vector<D>> {
        Some(acc.sums.total().0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Tait;
    use crate::scheme::lanes_check::{assert_lanes_match, block, Setup};

    /// The lane (SIMD) form of the sweep gives bitwise the per-pair form, with every
    /// option of the pair function on, in 2-D and 3-D. `c0 = 20 m/s` puts most Fourtakas
    /// terms outside the EOS series' range and `c0 = 200 m/s` inside it, so both branches
    /// of `density_excess` are mixed within lanes.
    fn lanes_match_pairs<const D: usize>(n: usize) {
        let (fluid, boundary) = block::<D>(n, 0.01, false);
        let setup = Setup::new(&fluid, &boundary);
        for (c0, viscosity, diffusion) in [
            (20.0, 1e-3, Diffusion::Fourtakas),
            (200.0, 0.0, Diffusion::Fourtakas),
            (20.0, 0.0, Diffusion::Molteni),
            (20.0, 0.0, Diffusion::None),
        ] {
            let mut phys = setup.phys(viscosity);
            phys.eos = Tait::new(1000.0, c0, 7.0);
            let params = Params {
                diffusion,
                ..Params::default()
            };
            let forces = Forces::new(&fluid, &boundary, params, &phys);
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
}
