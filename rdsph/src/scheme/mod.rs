//! Discretisation schemes. Each scheme is a set of [`Interaction`]s run by the one driver of
//! [`crate::pairloop`]; [`Scheme::rates`] fixes the order of their sweeps.
//!
//! - [`classical`]: weakly-compressible SPH with artificial viscosity and delta-SPH
//!   (SCHEME.md section 9), the paper's baseline;
//! - [`rdivu`]: the R-div(u) scheme (section 4), pairwise Riemann solver ([`riemann`],
//!   section 3) on MUSCL states ([`muscl`], section 5) plus divergence cleaning; without
//!   cleaning, the plain low-dissipation Riemann scheme.
//!
//! Shared pieces live here: the rate record every scheme produces, the physical constants,
//! Morris viscosity (section 7) and the corrected-gradient sweep (sections 5 and 10).
//!
//! - [`shifting`]: particle shifting after each step (an option for any scheme, not in
//!   SCHEME.md), run by [`crate::simulation::Simulation::step`] through the same driver.
//!
//! Sweep order of [`Scheme::rates`]: classical runs one force sweep; the Riemann schemes run
//! the [`gradient::GradientSweep`] (when MUSCL is on) into [`Workspace::gradients`] (or
//! [`Workspace::gradients32`] in mixed precision), then the [`rdivu::Forces`] sweep that
//! reads them.

pub mod classical;
pub mod gradient;
pub mod muscl;
pub mod rdivu;
pub mod riemann;
pub mod shifting;

use crate::boundary::PairState;
use crate::eos::Tait;
use crate::kernel::Kernel;
use crate::math::{Lane, Partials, Real, Scalar, Stored, Vector};
use crate::pairloop::{gather, gather_packed, wall_loads, Neighbourhood, Pair, Precision};
use crate::particles::{Boundary, Fluid};
use serde::{Deserialize, Serialize};

/// Time derivatives of one fluid particle's state.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rate<const D: usize> {
    /// `du/dt` (m/s^2), gravity included.
    pub acc: Vector<D>,
    /// `drho/dt` (kg/m^3/s).
    pub drho: Real,
    /// `dpsi/dt` (Pa/s).
    pub dpsi: Real,
}

/// The sums of a force sweep: `du/dt` and one scalar rate (classical: `drho/dt`,
/// R-div(u): `div`). Over the fluid neighbours they are interleaved sums ([`Partials`]:
/// the one-pair and the lane path add the same terms to the same lanes, so both give the
/// same bits); over the walls, which a sweep visits after the fluid, plain sums.
#[derive(Clone, Copy, Debug)]
pub struct ForceSums<const D: usize> {
    /// Fluid neighbours added so far.
    count: usize,
    acc: Partials<D>,
    rate: Partials<1>,
    wall_acc: Vector<D>,
    wall_rate: Real,
}

impl<const D: usize> Default for ForceSums<D> {
    fn default() -> Self {
        Self {
            count: 0,
            acc: Partials::ZERO,
            rate: Partials::ZERO,
            wall_acc: Vector::zero(),
            wall_rate: 0.0,
        }
    }
}

impl<const D: usize> ForceSums<D> {
    /// Adds the terms of the next fluid neighbour.
    #[inline(always)]
    pub fn add_fluid(&mut self, acc: Vector<D>, rate: Real) {
        self.acc.add_one(self.count, acc.0);
        self.rate.add_one(self.count, [rate]);
        self.count += 1;
    }

    /// Adds the terms of the next `n` fluid neighbours, one per lane (of `f64` or, mixed
    /// precision, `f32` lanes).
    #[inline(always)]
    pub fn add_fluid_lanes<T: Lane>(&mut self, acc: Vector<D, T>, rate: T, n: usize) {
        debug_assert_eq!(
            self.count % T::WIDTH,
            0,
            "groups start at a multiple of the width"
        );
        T::add_to(acc.0, self.count, n, &mut self.acc);
        T::add_to([rate], self.count, n, &mut self.rate);
        self.count += n;
    }

    /// Adds the terms of a wall neighbour.
    #[inline(always)]
    pub fn add_wall(&mut self, acc: Vector<D>, rate: Real) {
        self.wall_acc += acc;
        self.wall_rate += rate;
    }

    /// `du/dt` and the scalar rate over every pair so far.
    pub fn total(&self) -> (Vector<D>, Real) {
        (
            Vector(self.acc.total()) + self.wall_acc,
            self.rate.total()[0] + self.wall_rate,
        )
    }
}

/// Scheme selection.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SchemeConfig {
    /// Which scheme: `"rdivu"`, `"riemann"` or `"classical"`. Default `"rdivu"`.
    #[serde(default)]
    pub kind: SchemeKind,
    /// Parameters of the classical scheme (`[scheme.classical]`).
    #[serde(default)]
    pub classical: classical::Params,
    /// Riemann solver and MUSCL of the `riemann` and `rdivu` schemes (`[scheme.riemann]`).
    #[serde(default)]
    pub riemann: riemann::Params,
    /// Divergence cleaning of the `rdivu` scheme (`[scheme.cleaning]`).
    #[serde(default)]
    pub cleaning: rdivu::Cleaning,
    /// Particle shifting after every step, for any scheme (`[scheme.shifting]`; see
    /// [`shifting`]). Off by default.
    #[serde(default)]
    pub shifting: shifting::Shifting,
}

impl SchemeConfig {
    /// The ranges of the schemes' parameters: `Err((key, reason))` for the first one out
    /// of range (the case's validation names the file).
    pub fn check(&self) -> Result<(), (String, String)> {
        let out = |k: &str, reason: String| Err((format!("scheme.{k}"), reason));
        let non_negative = |k: &str, v: Real| {
            if v >= 0.0 && v.is_finite() {
                Ok(())
            } else {
                out(k, format!("must be >= 0, got {v}"))
            }
        };
        let positive = |k: &str, v: Real| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                out(k, format!("must be positive, got {v}"))
            }
        };
        let sh = &self.shifting;
        non_negative("shifting.coefficient", sh.coefficient)?;
        for (k, v) in [("surface", sh.surface), ("isolated", sh.isolated)] {
            if !(0.0..=1.0).contains(&v) {
                return out(
                    &format!("shifting.{k}"),
                    format!("must be in [0, 1], got {v}"),
                );
            }
        }
        non_negative("cleaning.sigma", self.cleaning.sigma)?;
        non_negative("cleaning.kappa", self.cleaning.kappa)?;
        positive("shifting.max_shift", sh.max_shift)?;
        positive("shifting.surface_width", sh.surface_width)?;
        Ok(())
    }
}

/// Physical constants every scheme needs.
#[derive(Clone, Copy, Debug)]
pub struct Physics<const D: usize> {
    /// Equation of state.
    pub eos: Tait,
    /// Gravity, the body force per unit mass (m/s^2).
    pub gravity: Vector<D>,
    /// The part of `gravity` that a fluid at rest balances by a pressure gradient, which
    /// the hydrostatic corrections use (mirrored wall pressures, the Fourtakas diffusion,
    /// the first-order Riemann states): `gravity` without its components along periodic
    /// axes, where the pressure is periodic and has no mean gradient, so that a body force
    /// along them (a Poiseuille flow's) is balanced by the walls' friction (m/s^2).
    pub hydrostatic: Vector<D>,
    /// Smoothing length (m).
    pub h: Real,
    /// Initial particle spacing (m).
    pub dx: Real,
    /// Dynamic viscosity `mu` (Pa s) of the Morris term; 0 switches it off.
    pub viscosity: Real,
    /// `eps h^2` (m^2) of the Morris term's denominator `r^2 + eps h^2`
    /// ([`VISCOSITY_REGULARISATION`]).
    pub viscosity_eps_h2: Real,
    /// Limit of the hydrostatic correction of mirrored wall pressures.
    pub wall_pressure: crate::boundary::WallPressure,
    /// What mirrored wall states carry of `psi`.
    pub wall_psi: crate::boundary::WallPsi,
    /// Whether the Riemann schemes' wall pairs are balanced for the hydrostatic head.
    pub wall_balance: crate::boundary::WallBalance,
    /// How no-slip walls mirror the velocity.
    pub wall_no_slip: crate::boundary::WallNoSlip,
}

/// The default `eps` of the Morris term's denominator `r^2 + eps h^2`.
///
/// SCHEME.md section 7 (after Morris et al. 1997) has `eps = 0.01`. The term only keeps the
/// pair function finite at `r = 0`, where every kernel of rdsph already has
/// `x_ij . grad W / r^2 = W'(r)/r` finite, and it costs accuracy: on a square lattice at
/// `h = 1.5 dx` the operator applied to `u = y^2` gives 0.985 of the exact Laplacian with
/// 0.01 (1.25 % from the regulariser, 0.26 % the lattice sum) and 0.997 with 1e-4, so a
/// steady Poiseuille flow comes out 1.5 % too fast at every resolution
/// (`poiseuille::poiseuille_flow_converges`, docs/validation.md). `1e-4` keeps a pair at
/// `r = 0.1 h` within 1 % of the unregularised term.
pub const VISCOSITY_REGULARISATION: Real = 1e-4;

/// Morris et al. (1997) laminar viscosity with the particles' physical velocities
/// (SCHEME.md section 7):
/// `sum_j m_j (mu_i + mu_j)/(rho_i rho_j) (x_ij . grad_i W_ij)/(r^2 + eps h^2) (u_i - u_j)`
/// (`eps` = [`VISCOSITY_REGULARISATION`] by default, `Physics::viscosity_eps_h2`),
/// with `u_j = v_j`: the neighbour's velocity, or a wall's [`crate::boundary::viscous_velocity`].
#[inline(always)]
pub fn viscous_acceleration<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    v_j: &Vector<D, T>,
    pair: &Pair<D, T>,
    phys: &Physics<D>,
) -> Vector<D, T> {
    let xdotgrad = pair.dw * pair.r * pair.r;
    let coef = sj.m * T::splat(2.0) * T::splat(phys.viscosity) / (si.rho * sj.rho) * xdotgrad
        / (pair.r * pair.r + T::splat(phys.viscosity_eps_h2));
    (si.v - *v_j) * coef
}

/// Which scheme a case runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// R-div(u): Riemann solver, MUSCL and divergence cleaning (section 4). The default.
    #[default]
    Rdivu,
    /// Low-dissipation Riemann SPH: R-div(u) without `psi` (section 4, last paragraph).
    Riemann,
    /// Classical weakly-compressible SPH (section 9).
    Classical,
}

impl SchemeKind {
    /// Name as written in case files and outputs.
    pub fn name(&self) -> &'static str {
        match self {
            SchemeKind::Rdivu => "rdivu",
            SchemeKind::Riemann => "riemann",
            SchemeKind::Classical => "classical",
        }
    }
}

/// A scheme with its parameters, ready to evaluate rates.
#[derive(Clone, Copy, Debug)]
pub enum Scheme {
    /// Classical SPH.
    Classical(classical::Params),
    /// Riemann SPH without divergence cleaning.
    Riemann(riemann::Params),
    /// R-div(u): Riemann SPH with divergence cleaning.
    Rdivu(riemann::Params, rdivu::Cleaning),
}

/// Buffers a scheme reuses from one rate evaluation to the next (supplied by the caller).
#[derive(Clone, Debug, Default)]
pub struct Workspace<const D: usize> {
    /// Corrected gradients of every fluid particle, the slopes MUSCL reads (Riemann
    /// schemes with MUSCL, double precision).
    pub gradients: gradient::SlopeField<D>,
    /// The same slopes stored in `f32`, for the Riemann schemes in mixed precision: their
    /// `f32` lanes round each slope to `f32` anyway, so this changes no result and halves
    /// the record (20 bytes per particle in 2-D instead of 40). One of the two is filled.
    pub gradients32: gradient::SlopeField<D, f32>,
    /// Wall-clock seconds spent in gradient sweeps so far.
    pub gradient_seconds: f64,
    /// Wall-clock seconds spent in force sweeps so far.
    pub force_seconds: f64,
}

impl<const D: usize> Workspace<D> {
    /// Frees the slopes. Each rate evaluation computes them before it reads them, so this
    /// changes no result; it makes room while the neighbour lists are rebuilt. (With
    /// glibc the freed buffer goes back to the system only above its mmap threshold,
    /// which the `rdsph` binary fixes at 128 KiB; a program that embeds the library keeps
    /// glibc's dynamic threshold unless it sets one.)
    pub fn release_slopes(&mut self) {
        self.gradients = Default::default();
        self.gradients32 = Default::default();
    }
}

/// The stored type of the MUSCL slopes with its [`Workspace`] buffer: `f64` in
/// [`Workspace::gradients`], `f32` in [`Workspace::gradients32`].
trait SlopeBuffer: Stored {
    fn slopes<const D: usize>(work: &Workspace<D>) -> &gradient::SlopeField<D, Self>;
    fn slopes_mut<const D: usize>(work: &mut Workspace<D>) -> &mut gradient::SlopeField<D, Self>;
}

impl SlopeBuffer for Real {
    fn slopes<const D: usize>(work: &Workspace<D>) -> &gradient::SlopeField<D> {
        &work.gradients
    }
    fn slopes_mut<const D: usize>(work: &mut Workspace<D>) -> &mut gradient::SlopeField<D> {
        &mut work.gradients
    }
}

impl SlopeBuffer for f32 {
    fn slopes<const D: usize>(work: &Workspace<D>) -> &gradient::SlopeField<D, f32> {
        &work.gradients32
    }
    fn slopes_mut<const D: usize>(work: &mut Workspace<D>) -> &mut gradient::SlopeField<D, f32> {
        &mut work.gradients32
    }
}

impl Scheme {
    /// The scheme a case's `[scheme]` table selects: the one place that maps a
    /// [`SchemeKind`] to its parameters (ARCHITECTURE.md, "Adding a scheme").
    pub fn of(config: &crate::case::SchemeConfig) -> Self {
        match config.kind {
            SchemeKind::Classical => Scheme::Classical(config.classical),
            SchemeKind::Riemann => Scheme::Riemann(config.riemann),
            SchemeKind::Rdivu => Scheme::Rdivu(config.riemann, config.cleaning),
        }
    }

    /// True when the scheme evolves the cleaning scalar `psi`.
    pub fn uses_psi(&self) -> bool {
        self.cleaning().is_some()
    }

    /// The divergence-cleaning parameters, when the scheme evolves `psi`.
    pub fn cleaning(&self) -> Option<rdivu::Cleaning> {
        match self {
            Scheme::Rdivu(_, c) => Some(*c),
            Scheme::Classical(_) | Scheme::Riemann(_) => None,
        }
    }

    /// The force sweep of the Riemann schemes, reading the gradients stored in `S` in
    /// `work`.
    fn riemann_forces<'a, const D: usize, S: SlopeBuffer>(
        &self,
        params: &riemann::Params,
        fluid: &'a Fluid<D>,
        boundary: &'a Boundary<D>,
        phys: &'a Physics<D>,
        work: &'a Workspace<D>,
    ) -> rdivu::Forces<'a, D, S> {
        rdivu::Forces {
            fluid,
            boundary,
            gradients: params.muscl.then_some(S::slopes(work)),
            beta: params.beta(),
            cleaning: self.cleaning(),
            phys,
            precision: params.precision,
        }
    }

    /// Gradient sweep (with MUSCL) into the slopes stored in `S`, then the force sweep of
    /// the Riemann schemes into `out`.
    #[allow(clippy::too_many_arguments)]
    fn riemann_rates<const D: usize, K: Kernel<D>, S: SlopeBuffer>(
        &self,
        params: &riemann::Params,
        nb: &Neighbourhood<'_, D, K>,
        fluid: &Fluid<D>,
        boundary: &Boundary<D>,
        phys: &Physics<D>,
        work: &mut Workspace<D>,
        out: &mut [Rate<D>],
    ) {
        if params.muscl {
            let sweep = gradient::GradientSweep::new(fluid, boundary, phys);
            let t = std::time::Instant::now();
            let slopes = S::slopes_mut(work);
            slopes.resize(fluid.len());
            let put = |s: gradient::Slopes<D, S>, out: &mut [S]| s.pack(out);
            gather_packed(
                nb,
                &sweep,
                slopes.values_mut(),
                gradient::Slopes::<D, S>::LEN,
                put,
            );
            work.gradient_seconds += t.elapsed().as_secs_f64();
        }
        let forces = self.riemann_forces::<D, S>(params, fluid, boundary, phys, work);
        let t = std::time::Instant::now();
        gather(nb, &forces, out);
        work.force_seconds += t.elapsed().as_secs_f64();
    }

    /// Force of the fluid on each boundary particle of `walls` (see
    /// [`crate::pairloop::wall_loads`]), with the force sweep of the last call of
    /// [`Scheme::rates`] (whose gradients `work` still holds).
    pub fn wall_loads<const D: usize, K: Kernel<D>>(
        &self,
        nb: &Neighbourhood<'_, D, K>,
        fluid: &Fluid<D>,
        boundary: &Boundary<D>,
        phys: &Physics<D>,
        work: &Workspace<D>,
        walls: &[u32],
    ) -> Vec<Vector<D>> {
        match self {
            Scheme::Classical(params) => {
                let forces = classical::Forces::new(fluid, boundary, *params, phys);
                wall_loads(nb, &forces, &fluid.mass, walls)
            }
            Scheme::Riemann(params) | Scheme::Rdivu(params, _) => match params.precision {
                Precision::Double => {
                    let forces =
                        self.riemann_forces::<D, Real>(params, fluid, boundary, phys, work);
                    wall_loads(nb, &forces, &fluid.mass, walls)
                }
                Precision::Mixed => {
                    let forces = self.riemann_forces::<D, f32>(params, fluid, boundary, phys, work);
                    wall_loads(nb, &forces, &fluid.mass, walls)
                }
            },
        }
    }

    /// Fills `out[i]` with the rates of every fluid particle. `fluid.p` must be current.
    pub fn rates<const D: usize, K: Kernel<D>>(
        &self,
        nb: &Neighbourhood<'_, D, K>,
        fluid: &Fluid<D>,
        boundary: &Boundary<D>,
        phys: &Physics<D>,
        work: &mut Workspace<D>,
        out: &mut [Rate<D>],
    ) {
        match self {
            Scheme::Classical(params) => {
                let forces = classical::Forces::new(fluid, boundary, *params, phys);
                let t = std::time::Instant::now();
                gather(nb, &forces, out);
                work.force_seconds += t.elapsed().as_secs_f64();
            }
            Scheme::Riemann(params) | Scheme::Rdivu(params, _) => {
                match params.precision {
                    Precision::Double => self
                        .riemann_rates::<D, K, Real>(params, nb, fluid, boundary, phys, work, out),
                    Precision::Mixed => self
                        .riemann_rates::<D, K, f32>(params, nb, fluid, boundary, phys, work, out),
                }
            }
        }
    }
}

/// Test support: checks that an interaction's lane form gives bitwise its per-pair form.
#[cfg(test)]
pub(crate) mod lanes_check {
    use super::{Physics, Rate};
    use crate::boundary::WallPressure;
    use crate::eos::Tait;
    use crate::kernel::{Kernel, WendlandC2};
    use crate::math::{Real, Vector};
    use crate::neighbours::{CellGrid, NeighbourList};
    use crate::pairloop::{gather_vec_forms, Interaction, Neighbourhood, Pair};
    use crate::particles::{Boundary, Fluid, Slip};

    /// `I` without its lane form: the driver calls the per-pair path.
    struct PerPair<'a, I>(&'a I);

    impl<const D: usize, I: Interaction<D>> Interaction<D> for PerPair<'_, I> {
        type Acc = I::Acc;
        type Out = I::Out;
        fn init(&self, i: usize) -> I::Acc {
            self.0.init(i)
        }
        fn fluid(&self, i: usize, j: usize, pair: &Pair<D>, acc: &mut I::Acc) {
            self.0.fluid(i, j, pair, acc)
        }
        fn wall(&self, i: usize, w: usize, pair: &Pair<D>, acc: &mut I::Acc) {
            self.0.wall(i, w, pair, acc)
        }
        fn finish(&self, i: usize, acc: &I::Acc) -> I::Out {
            self.0.finish(i, acc)
        }
    }

    /// The EOS of the blocks and of [`Setup::phys`]: water with `c0 = 20 m/s`.
    pub fn water() -> Tait {
        Tait::new(1000.0, 20.0, 7.0)
    }

    /// A jittered block of fluid with random velocities and densities (and their EOS
    /// pressures) over a wall row (random `psi` too when `psi`), hashed so that every
    /// neighbour count (and so every lane remainder) occurs.
    pub fn block<const D: usize>(n: usize, dx: Real, psi: bool) -> (Fluid<D>, Boundary<D>) {
        let hash = |k: usize, s: usize| {
            let z = (k as u64)
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add(s as u64)
                .wrapping_mul(0xBF58_476D_1CE4_E5B9);
            ((z >> 11) as Real / (1u64 << 53) as Real) - 0.5
        };
        let mut fluid = Fluid::default();
        for k in 0..n.pow(D as u32) {
            let mut x = Vector::<D>::zero();
            let mut rest = k;
            for c in 0..D {
                x[c] = ((rest % n) as Real + 0.3 * hash(k, c)) * dx;
                rest /= n;
            }
            let v = Vector(std::array::from_fn(|c| hash(k, 10 + c)));
            // pressures of the EOS of `Setup::phys`, as in a run (`boundary::mirror` needs it)
            let rho = 1000.0 * (1.0 + 0.01 * hash(k, 20));
            let p = water().pressure(rho);
            fluid.push(x, v, rho, p, 1000.0 * dx.powi(D as i32));
            if psi {
                *fluid.psi.last_mut().unwrap() = 50.0 * hash(k, 22);
            }
        }
        let mut boundary = Boundary::default();
        for k in 0..n {
            let mut x = Vector::<D>::zero();
            x[0] = k as Real * dx;
            x[D - 1] = -0.5 * dx;
            boundary.x.push(x);
            let mut normal = Vector::zero();
            normal[D - 1] = 1.0;
            boundary.normal.push(normal);
            boundary.depth.push(0.5 * dx);
            boundary.v.push(Vector::zero());
            boundary.a.push(Vector::zero());
            boundary.volume.push(dx.powi(D as i32));
            boundary.group.push(0);
            boundary
                .slip
                .push(if k % 2 == 0 { Slip::Free } else { Slip::NoSlip });
        }
        (fluid, boundary)
    }

    /// Grids and neighbour lists of a block, with the kernel (h = 1.3 dx).
    pub struct Setup<'a, const D: usize> {
        fluid: &'a Fluid<D>,
        boundary: &'a Boundary<D>,
        kernel: WendlandC2<D>,
        grids: (CellGrid<D>, CellGrid<D>),
        list: NeighbourList<D>,
    }

    impl<'a, const D: usize> Setup<'a, D> {
        pub fn new(fluid: &'a Fluid<D>, boundary: &'a Boundary<D>) -> Self {
            let kernel = WendlandC2::<D>::new(1.3 * 0.01);
            let grids = (
                CellGrid::build(&fluid.x, kernel.support()),
                CellGrid::build(&boundary.x, kernel.support()),
            );
            let mut setup = Setup {
                fluid,
                boundary,
                kernel,
                grids,
                list: NeighbourList::default(),
            };
            let mut list = NeighbourList::default();
            setup.neighbourhood().list_into(&mut list);
            setup.list = list;
            setup
        }
        /// The neighbourhood, with the lists once they are built.
        pub fn neighbourhood(&self) -> Neighbourhood<'_, D, WendlandC2<D>> {
            Neighbourhood {
                kernel: self.kernel,
                fluid_x: &self.fluid.x,
                fluid_grid: &self.grids.0,
                wall_x: &self.boundary.x,
                wall_grid: &self.grids.1,
                list: (!self.list.is_empty()).then_some(&self.list),
            }
        }
        /// Water (`c0 = 20 m/s`), gravity along the last axis, dynamic viscosity
        /// `viscosity`.
        pub fn phys(&self, viscosity: Real) -> Physics<D> {
            let mut gravity = Vector::zero();
            gravity[D - 1] = -9.81;
            Physics {
                eos: water(),
                gravity,
                hydrostatic: gravity,
                h: self.kernel.h(),
                dx: 0.01,
                viscosity,
                viscosity_eps_h2: super::VISCOSITY_REGULARISATION
                    * self.kernel.h()
                    * self.kernel.h(),
                wall_pressure: WallPressure::NoTension,
                wall_psi: Default::default(),
                wall_balance: Default::default(),
                wall_no_slip: Default::default(),
            }
        }
    }

    /// Grids and lists of a [`Setup`]'s block built with a skin: lists that hold pairs
    /// beyond the support, as a run's Verlet lists do.
    pub struct Skin<const D: usize> {
        kernel: WendlandC2<D>,
        grids: (CellGrid<D>, CellGrid<D>),
        list: NeighbourList<D>,
    }

    impl<const D: usize> Setup<'_, D> {
        /// Lists built with radius `support + skin_h h`.
        pub fn with_skin(&self, skin_h: Real) -> Skin<D> {
            let radius = self.kernel.support() + skin_h * self.kernel.h();
            let mut skin = Skin {
                kernel: self.kernel,
                grids: (
                    CellGrid::build(&self.fluid.x, radius),
                    CellGrid::build(&self.boundary.x, radius),
                ),
                list: NeighbourList::default(),
            };
            let mut list = NeighbourList::default();
            skin.neighbourhood(self.fluid, self.boundary)
                .list_into(&mut list);
            skin.list = list;
            skin
        }
    }

    impl<const D: usize> Skin<D> {
        /// The neighbourhood over these lists (grids only before they are built).
        pub fn neighbourhood<'a>(
            &'a self,
            fluid: &'a Fluid<D>,
            boundary: &'a Boundary<D>,
        ) -> Neighbourhood<'a, D, WendlandC2<D>> {
            Neighbourhood {
                kernel: self.kernel,
                fluid_x: &fluid.x,
                fluid_grid: &self.grids.0,
                wall_x: &boundary.x,
                wall_grid: &self.grids.1,
                list: (!self.list.is_empty()).then_some(&self.list),
            }
        }
    }

    /// Largest deviation of the rates `b` from `a`, relative to the largest `|du/dt - g|`
    /// and `|drho/dt|` of `a`: `(acc, drho)`. Asserts that `b` is finite.
    pub fn relative_deviation<const D: usize>(
        a: &[Rate<D>],
        b: &[Rate<D>],
        g: Vector<D>,
    ) -> (Real, Real) {
        assert!(b.iter().all(|r| r.acc.is_finite() && r.drho.is_finite()));
        let max = |f: &dyn Fn(&Rate<D>, &Rate<D>) -> Real| {
            a.iter().zip(b).map(|(a, b)| f(a, b)).fold(0.0, Real::max)
        };
        let acc_scale = max(&|a, _| (a.acc - g).norm());
        let drho_scale = max(&|a, _| a.drho.abs());
        (
            max(&|a, b| (a.acc - b.acc).norm()) / acc_scale,
            max(&|a, b| (a.drho - b.drho).abs()) / drho_scale,
        )
    }

    /// Asserts that the lane form of `inter` (it must have one) gives bitwise the
    /// outputs of its per-pair form over the lists of `nb` (compared through `bits`), and
    /// that these are not all zero. In mixed precision the lane form is the `f32` lanes and
    /// the per-pair form [`Interaction::fluid32`] (the portable path's, `crate::arch`). On
    /// an x86-64 CPU without AVX2 and FMA, where the lane forms cannot run, it checks
    /// nothing.
    pub fn assert_lanes_match_by<const D: usize, K: Kernel<D>, I: Interaction<D>>(
        nb: &Neighbourhood<'_, D, K>,
        inter: &I,
        bits: impl Fn(&I::Out) -> Vec<u64>,
    ) {
        assert!(I::LANES && nb.list.is_some());
        let Some(lanes) = gather_vec_forms(nb, inter, true) else {
            println!("no lane forms on this CPU: not checked");
            return;
        };
        let pairs = match inter.mixed() {
            true => gather_vec_forms(nb, inter, false),
            false => gather_vec_forms(nb, &PerPair(inter), false),
        }
        .expect("the one-pair forms run anywhere");
        for (a, b) in lanes.iter().zip(&pairs) {
            assert_eq!(bits(a), bits(b));
        }
        assert!(pairs.iter().any(|o| bits(o).iter().any(|&b| b != 0)));
    }

    /// [`assert_lanes_match_by`] for a force sweep.
    pub fn assert_lanes_match<const D: usize, K: Kernel<D>, I: Interaction<D, Out = Rate<D>>>(
        nb: &Neighbourhood<'_, D, K>,
        inter: &I,
    ) {
        assert_lanes_match_by(nb, inter, |r| {
            let mut b: Vec<u64> = r.acc.0.iter().map(|a| a.to_bits()).collect();
            b.extend([r.drho.to_bits(), r.dpsi.to_bits()]);
            b
        });
    }
}
