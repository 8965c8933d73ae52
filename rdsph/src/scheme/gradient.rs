//! First-order-consistent (corrected) gradients of pressure and velocity
//! (SCHEME.md sections 5 and 10; Liu & Liu 2006, Bonet & Lok 1999).
//!
//! ```text
//! M_i            = sum_j V_j grad_i W_ij (x) (x_j - x_i)        ~ identity inside the fluid
//! gradhat(phi)_i = M_i^-1 sum_j V_j (phi_j - phi_i) grad_i W_ij
//! div(u)_i       = trace(gradhat(u)_i)
//! ```
//!
//! Boundary particles enter with their mirrored states, so a particle next to a wall sees a
//! full support. Near a free surface `M_i` becomes singular; there the uncorrected sums are
//! used instead. The switch is the normalised reciprocal condition number
//! `rcond = D / (|M|_F |M^-1|_F)` (1 for the identity): `M_i^-1` is used when
//! `rcond >= MIN_RCOND`.

use super::Physics;
use crate::boundary::{mirror, PairState};
use crate::math::gather::{self, Record};
use crate::math::{Lane, Lanes, Matrix, Partials, Real, Scalar, Stored, Vector, LANES};
use crate::pairloop::{Interaction, Pair};
use crate::particles::{Boundary, Fluid};

/// Below this normalised reciprocal condition number the correction matrix is not inverted.
/// A particle at a flat free surface (half support) has `rcond` about 0.5 in 2-D; an
/// isolated particle or a thin filament goes to zero.
pub const MIN_RCOND: Real = 0.1;

/// Corrected gradients of one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct Gradients<const D: usize> {
    /// `grad p` (Pa/m).
    pub p: Vector<D>,
    /// `grad u`, row `a` is `grad u_a` (1/s).
    pub u: Matrix<D>,
    /// Whether `M_i^-1` was applied.
    pub corrected: bool,
    /// How full the kernel support is, `trace(M_i)/D`: 1 inside the fluid, about 0.75 at a
    /// flat free surface in 2-D (the eigenvalue normal to the surface is about 1/2).
    pub fill: Real,
}

impl<const D: usize> Gradients<D> {
    /// `div u` (1/s).
    pub fn div_u(&self) -> Real {
        (0..D).map(|a| self.u.0[a][a]).sum()
    }
}

/// The gradients the MUSCL reconstruction reads, `grad p` and the rows of `grad u`, of one
/// particle (`T = Real`, or `f32` as stored in mixed precision, see [`Stored`]) or of
/// several in lanes (`T = Lanes`, `Lanes32`).
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct Slopes<const D: usize, T = Real> {
    /// `grad p` (Pa/m).
    pub p: Vector<D, T>,
    /// Row `a` is `grad u_a` (1/s).
    pub u: [Vector<D, T>; D],
}

// SAFETY: `Slopes` is `repr(C)` over `Vector<D, E>` and `[Vector<D, E>; D]`, both
// `repr(transparent)` arrays of `E`: `D + D * D` values of `E` in a row.
unsafe impl<const D: usize, E: Copy> Record<E> for Slopes<D, E> {
    const LEN: usize = D + D * D;
}

impl<const D: usize, S: Stored> Default for Slopes<D, S> {
    fn default() -> Self {
        Slopes {
            p: Vector([S::default(); D]),
            u: [Vector([S::default(); D]); D],
        }
    }
}

impl<const D: usize, S: Stored> From<Gradients<D>> for Slopes<D, S> {
    /// The slopes of `g`, rounded to the stored type.
    fn from(g: Gradients<D>) -> Self {
        let s = Slopes::of(&g);
        Slopes {
            p: Vector(s.p.0.map(S::from_real)),
            u: s.u.map(|row| Vector(row.0.map(S::from_real))),
        }
    }
}

impl<const D: usize> Slopes<D> {
    /// The slopes of `g`.
    #[inline(always)]
    pub fn of(g: &Gradients<D>) -> Self {
        Slopes {
            p: g.p,
            u: g.u.rows(),
        }
    }
}

impl<const D: usize, S: Stored> Slopes<D, S> {
    /// The stored slopes as `f64` (exact).
    #[inline(always)]
    pub fn real(&self) -> Slopes<D> {
        Slopes {
            p: Vector(self.p.0.map(S::real)),
            u: self.u.map(|row| Vector(row.0.map(S::real))),
        }
    }
}

impl<const D: usize, T: Lane> Slopes<D, T> {
    /// The stored slopes of particles `js` (`W` the lane width), one per lane.
    #[inline(always)]
    pub fn of_particles<S: Stored, const W: usize>(g: &[Slopes<D, S>], js: &[usize; W]) -> Self {
        debug_assert_eq!(W, T::WIDTH);
        let mut out = Slopes {
            p: Vector([T::ZERO; D]),
            u: [Vector([T::ZERO; D]); D],
        };
        S::gather(g, js, gather::fields_mut(&mut out));
        out
    }
    /// The one particle's stored slopes `s` in every lane.
    #[inline(always)]
    pub fn splat<S: Stored>(s: &Slopes<D, S>) -> Self {
        let s = s.real();
        Slopes {
            p: Vector::lift(&s.p),
            u: s.u.map(|row| Vector::lift(&row)),
        }
    }
}

/// Inverse of the correction matrix when it is well conditioned (see module docs).
pub fn correction_inverse<const D: usize>(m: &Matrix<D>) -> Option<Matrix<D>> {
    let inv = m.try_inverse(1e-12)?;
    let rcond = D as Real / (m.norm() * inv.norm());
    (rcond >= MIN_RCOND).then_some(inv)
}

/// The gradient sweep. It writes a record `O` per particle: the whole [`Gradients`] (the
/// default, for the `div u` diagnostics) or only the [`Slopes`] that MUSCL reads (the
/// solver's sweep: 48 bytes per particle in 2-D instead of 64).
pub struct GradientSweep<'a, const D: usize, O = Gradients<D>> {
    /// Fluid state.
    pub fluid: &'a Fluid<D>,
    /// Boundary particles.
    pub boundary: &'a Boundary<D>,
    /// Physical constants.
    pub phys: &'a Physics<D>,
    record: std::marker::PhantomData<fn() -> O>,
}

impl<'a, const D: usize, O> GradientSweep<'a, D, O> {
    /// The sweep over `fluid` with walls `boundary`.
    pub fn new(fluid: &'a Fluid<D>, boundary: &'a Boundary<D>, phys: &'a Physics<D>) -> Self {
        GradientSweep {
            fluid,
            boundary,
            phys,
            record: std::marker::PhantomData,
        }
    }
}

/// Accumulator: `M` (by rows), the raw pressure-gradient sum and the raw velocity-gradient
/// sums (by rows) over the `count` fluid neighbours so far, as interleaved sums
/// ([`Partials`]); the same three over the walls; and particle `i`'s own state (also in
/// every lane).
#[derive(Clone, Copy, Debug)]
pub struct GradAcc<const D: usize> {
    si: PairState<D>,
    si_lanes: PairState<D, Lanes>,
    count: usize,
    m: [Partials<D>; D],
    p: Partials<D>,
    u: [Partials<D>; D],
    walls: (Matrix<D>, Vector<D>, Matrix<D>),
}

/// The factors of what one pair (or, `T = Lanes`, several) adds to the sums, with
/// `g = V_j grad_i W_ij`: `M` gets the rows `g_a (x_j - x_i)`, the pressure gradient
/// `g (p_j - p_i)` and the velocity gradient the rows `g (u_j - u_i)_a`, each product
/// added by a fused multiply-add ([`crate::math::Scalar::mul_add`]).
#[derive(Clone, Copy, Debug)]
struct PairFactors<const D: usize, T> {
    g: Vector<D, T>,
    x_ji: Vector<D, T>,
    dp: T,
    du: Vector<D, T>,
}

#[inline(always)]
fn pair_factors<const D: usize, T: Scalar>(
    si: &PairState<D, T>,
    sj: &PairState<D, T>,
    pair: &Pair<D, T>,
) -> PairFactors<D, T> {
    PairFactors {
        g: pair.grad * (sj.m / sj.rho),
        // (x_j - x_i) = -x_ij
        x_ji: -pair.xij,
        dp: sj.p - si.p,
        du: sj.v - si.v,
    }
}

impl<const D: usize> GradAcc<D> {
    /// Adds the terms of the next fluid neighbour.
    #[inline(always)]
    fn add_one(&mut self, f: &PairFactors<D, Real>) {
        for a in 0..D {
            self.m[a].mul_add_one(self.count, f.x_ji.0, f.g[a]);
            self.u[a].mul_add_one(self.count, f.g.0, f.du[a]);
        }
        self.p.mul_add_one(self.count, f.g.0, f.dp);
        self.count += 1;
    }

    /// Adds the terms of the next `n` fluid neighbours, one per lane.
    #[inline(always)]
    fn add_lanes(&mut self, f: &PairFactors<D, Lanes>, n: usize) {
        debug_assert_eq!(self.count % LANES, 0, "groups start at a multiple of LANES");
        for a in 0..D {
            self.m[a].mul_add_lanes(f.x_ji.0, f.g[a], n);
            self.u[a].mul_add_lanes(f.g.0, f.du[a], n);
        }
        self.p.mul_add_lanes(f.g.0, f.dp, n);
        self.count += n;
    }

    /// Adds the terms of a wall neighbour.
    #[inline(always)]
    fn add_wall(&mut self, f: &PairFactors<D, Real>) {
        let (m, p, u) = &mut self.walls;
        for a in 0..D {
            for b in 0..D {
                m.0[a][b] = Scalar::mul_add(f.x_ji[b], f.g[a], m.0[a][b]);
                u.0[a][b] = Scalar::mul_add(f.g[b], f.du[a], u.0[a][b]);
            }
            p[a] = Scalar::mul_add(f.g[a], f.dp, p[a]);
        }
    }

    /// `M`, the raw pressure gradient and the raw velocity gradient over every pair.
    fn totals(&self) -> (Matrix<D>, Vector<D>, Matrix<D>) {
        let (wm, wp, wu) = &self.walls;
        let rows = |r: &[Partials<D>; D], w: &Matrix<D>| {
            Matrix(std::array::from_fn(|a| {
                let t = r[a].total();
                std::array::from_fn(|b| t[b] + w.0[a][b])
            }))
        };
        (
            rows(&self.m, wm),
            Vector(self.p.total()) + *wp,
            rows(&self.u, wu),
        )
    }
}

impl<const D: usize, O: From<Gradients<D>> + Send> Interaction<D> for GradientSweep<'_, D, O> {
    type Acc = GradAcc<D>;
    type Out = O;
    #[inline(always)]
    fn init(&self, i: usize) -> GradAcc<D> {
        let si = PairState::of_fluid(self.fluid, i);
        GradAcc {
            si,
            si_lanes: PairState::splat(&si),
            count: 0,
            m: [Partials::ZERO; D],
            p: Partials::ZERO,
            u: [Partials::ZERO; D],
            walls: (Matrix::zero(), Vector::zero(), Matrix::zero()),
        }
    }
    #[inline(always)]
    fn fluid(&self, _i: usize, j: usize, pair: &Pair<D>, acc: &mut GradAcc<D>) {
        let sj = PairState::of_fluid(self.fluid, j);
        acc.add_one(&pair_factors(&acc.si, &sj, pair));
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
        acc: &mut GradAcc<D>,
    ) {
        let sj = PairState::of_fluids(self.fluid, js, false);
        acc.add_lanes(&pair_factors(&acc.si_lanes, &sj, pair), n);
    }
    #[inline(always)]
    fn wall(&self, i: usize, w: usize, pair: &Pair<D>, acc: &mut GradAcc<D>) {
        let sw = mirror(&acc.si, &self.fluid.x[i], self.boundary, w, self.phys);
        acc.add_wall(&pair_factors(&acc.si, &sw, pair));
    }
    // kept out of line: inlined into the pair loop it made the whole sweep 13 % slower
    #[inline(never)]
    fn finish(&self, _i: usize, acc: GradAcc<D>) -> O {
        let (m, p, u) = acc.totals();
        let fill = (0..D).map(|a| m.0[a][a]).sum::<Real>() / D as Real;
        let g = match correction_inverse(&m) {
            // gradhat = M^-1 g for each scalar; for the velocity rows: (M^-1 g_a)^T = g_a^T M^-T
            Some(inv) => Gradients {
                p: inv.mul_vec(&p),
                u: u * inv.transpose(),
                corrected: true,
                fill,
            },
            None => Gradients {
                p,
                u,
                corrected: false,
                fill,
            },
        };
        g.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheme::lanes_check::{assert_lanes_match_by, block, Setup};

    /// The lane form of the gradient sweep gives bitwise its per-pair form, 2-D and 3-D.
    fn lanes_match_pairs<const D: usize>(n: usize) {
        let (fluid, boundary) = block::<D>(n, 0.01, false);
        let setup = Setup::new(&fluid, &boundary);
        let phys = setup.phys(0.0);
        let sweep: GradientSweep<D> = GradientSweep::new(&fluid, &boundary, &phys);
        assert_lanes_match_by(&setup.neighbourhood(), &sweep, |g| {
            let mut b: Vec<u64> = g.p.0.iter().map(|x| x.to_bits()).collect();
            b.extend(g.u.0.iter().flatten().map(|x| x.to_bits()));
            b.extend([g.fill.to_bits(), g.corrected as u64]);
            b
        });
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
