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
use crate::boundary::{mirror, viscous_velocity, PairState};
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

/// The gradients the MUSCL reconstruction reads (SCHEME.md section 5), of one particle
/// (`T = Real`, or `f32` as stored in mixed precision, see [`Stored`]) or of several in
/// lanes (`T = Lanes`, `Lanes32`): `grad p`, and of `grad u` only its rate of strain
/// `S = (grad u + grad u^T)/2`.
///
/// The reconstruction needs the slope of the normal velocity `u . e` along the pair,
/// `e . (grad u) x_ji`; with `x_ji = r e` that is `r e . (grad u) e`, in which the
/// antisymmetric part of `grad u` (the rotation) cancels, so `e . S x_ji` is the same
/// slope ([`Slopes::normal_velocity_change`]). The record holds `D + D(D+1)/2` values, 5
/// in 2-D and 9 in 3-D, where the whole velocity gradient took 6 and 12 ([`Slopes::LEN`];
/// [`SlopeField`] stores them without padding).
#[derive(Clone, Copy, Debug)]
pub struct Slopes<const D: usize, T = Real> {
    /// `grad p` (Pa/m).
    pub p: Vector<D, T>,
    /// The diagonal of the rate of strain, `S_aa = du_a/dx_a` (1/s).
    pub stretch: Vector<D, T>,
    /// Its off-diagonal components `S_ab = (du_a/dx_b + du_b/dx_a)/2`, `a < b`, in the
    /// order of [`shear_axes`], in the first `D(D-1)/2` slots (1 in 2-D, 3 in 3-D); the
    /// others are zero (1/s).
    pub shear: Vector<D, T>,
}

/// The axis pairs `(a, b)`, `a < b`, of the off-diagonal strain components, in their
/// order in [`Slopes::shear`]: `(0, 1)` in 2-D; `(0, 1), (0, 2), (1, 2)` in 3-D.
pub const fn shear_axes<const D: usize>() -> &'static [(usize, usize)] {
    const AXES: &[(usize, usize)] = &[(0, 1), (0, 2), (1, 2)];
    assert!(
        D <= 3,
        "the strain's off-diagonals fit a vector of D slots only up to 3-D"
    );
    AXES.split_at(D * D.saturating_sub(1) / 2).0
}

impl<const D: usize, T: Copy> Slopes<D, T> {
    /// Stored values per particle: `D + D(D+1)/2`.
    pub const LEN: usize = D + D + shear_axes::<D>().len();

    /// The record from its [`Slopes::LEN`] values, in the order `p`, `stretch`, `shear`.
    #[inline(always)]
    pub fn unpack(v: &[T], zero: T) -> Self {
        let v = &v[..Self::LEN];
        let ns = shear_axes::<D>().len();
        Slopes {
            p: Vector(std::array::from_fn(|a| v[a])),
            stretch: Vector(std::array::from_fn(|a| v[D + a])),
            shear: Vector(std::array::from_fn(|k| {
                if k < ns {
                    v[2 * D + k]
                } else {
                    zero
                }
            })),
        }
    }

    /// Writes the record's [`Slopes::LEN`] values into `out`, in the order of
    /// [`Slopes::unpack`].
    #[inline(always)]
    pub fn pack(&self, out: &mut [T]) {
        let out = &mut out[..Self::LEN];
        out[..D].copy_from_slice(&self.p.0);
        out[D..2 * D].copy_from_slice(&self.stretch.0);
        out[2 * D..].copy_from_slice(&self.shear.0[..shear_axes::<D>().len()]);
    }
}

impl<const D: usize, S: Stored> Default for Slopes<D, S> {
    fn default() -> Self {
        Slopes {
            p: Vector([S::default(); D]),
            stretch: Vector([S::default(); D]),
            shear: Vector([S::default(); D]),
        }
    }
}

impl<const D: usize, S: Stored> From<Gradients<D>> for Slopes<D, S> {
    /// The slopes of `g`, rounded to the stored type.
    fn from(g: Gradients<D>) -> Self {
        let s = Slopes::of(&g);
        Slopes {
            p: Vector(s.p.0.map(S::from_real)),
            stretch: Vector(s.stretch.0.map(S::from_real)),
            shear: Vector(s.shear.0.map(S::from_real)),
        }
    }
}

impl<const D: usize> Slopes<D> {
    /// The slopes of `g`: its pressure gradient and the rate of strain of its velocity
    /// gradient.
    #[inline(always)]
    pub fn of(g: &Gradients<D>) -> Self {
        let u = &g.u.0;
        let mut shear = Vector::zero();
        for (k, &(a, b)) in shear_axes::<D>().iter().enumerate() {
            shear[k] = 0.5 * (u[a][b] + u[b][a]);
        }
        Slopes {
            p: g.p,
            stretch: Vector(std::array::from_fn(|a| u[a][a])),
            shear,
        }
    }
}

impl<const D: usize, S: Stored> Slopes<D, S> {
    /// The stored slopes as `f64` (exact).
    #[inline(always)]
    pub fn real(&self) -> Slopes<D> {
        Slopes {
            p: Vector(self.p.0.map(S::real)),
            stretch: Vector(self.stretch.0.map(S::real)),
            shear: Vector(self.shear.0.map(S::real)),
        }
    }
}

impl<const D: usize, T: Lane> Slopes<D, T> {
    /// The stored slopes of particles `js` (`W` the lane width), one per lane.
    #[inline(always)]
    pub fn of_particles<S: Stored, const W: usize>(g: &SlopeField<D, S>, js: &[usize; W]) -> Self {
        debug_assert_eq!(W, T::WIDTH);
        // room for the longest record, 3-D's
        let mut v = [T::ZERO; Slopes::<3>::LEN];
        S::gather(&g.values, Self::LEN, js, &mut v[..Self::LEN]);
        Self::unpack(&v, T::ZERO)
    }
    /// Lane 0 as `f32` slopes (plain loads: no lane operation, so on either path).
    #[inline(always)]
    pub fn first32(&self) -> Slopes<D, f32> {
        let f = |v: &Vector<D, T>| Vector(std::array::from_fn(|c| v[c].get(0) as f32));
        Slopes {
            p: f(&self.p),
            stretch: f(&self.stretch),
            shear: f(&self.shear),
        }
    }
    /// The one particle's stored slopes `s` in every lane.
    #[inline(always)]
    pub fn splat<S: Stored>(s: &Slopes<D, S>) -> Self {
        let s = s.real();
        Slopes {
            p: Vector::lift(&s.p),
            stretch: Vector::lift(&s.stretch),
            shear: Vector::lift(&s.shear),
        }
    }
}

impl<const D: usize, T: Scalar> Slopes<D, T> {
    /// The change of the normal velocity `u . e` over `x_ji` by these slopes,
    /// `e . S x_ji`, from the pair's [`Dyad`] (the same as `e . (grad u) x_ji`, see the
    /// type's docs).
    #[inline(always)]
    pub fn normal_velocity_change(&self, d: &Dyad<D, T>) -> T {
        let mut s = self.stretch.dot(&d.diag);
        for k in 0..shear_axes::<D>().len() {
            s = self.shear[k].mul_add(d.off[k], s);
        }
        s
    }
}

/// The symmetric products of a pair's unit vector `e` and separation `x_ji` that the
/// strain rate is contracted with: `diag_a = e_a x_a` and, for the axes `(a, b)` of
/// [`shear_axes`], `off_k = e_a x_b + e_b x_a`. Formed once per pair for both particles'
/// slopes, and bitwise the same seen from `j` (`-e`, `-x_ji`).
#[derive(Clone, Copy, Debug)]
pub struct Dyad<const D: usize, T = Real> {
    diag: Vector<D, T>,
    off: Vector<D, T>,
}

impl<const D: usize, T: Scalar> Dyad<D, T> {
    /// The products of `e` and `x_ji`.
    #[inline(always)]
    pub fn of(e: &Vector<D, T>, x_ji: &Vector<D, T>) -> Self {
        let mut off = Vector::zero();
        for (k, &(a, b)) in shear_axes::<D>().iter().enumerate() {
            off[k] = e[b].mul_add(x_ji[a], e[a] * x_ji[b]);
        }
        Dyad {
            diag: Vector(std::array::from_fn(|a| e[a] * x_ji[a])),
            off,
        }
    }
}

/// The slopes of every fluid particle, [`Slopes::LEN`] values of `S` each, one after the
/// other without padding: 40 bytes per particle in 2-D in `f64`, 20 in `f32`.
#[derive(Clone, Debug, Default)]
pub struct SlopeField<const D: usize, S = Real> {
    values: Vec<S>,
}

impl<const D: usize, S: Stored> SlopeField<D, S> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.values.len() / Slopes::<D, S>::LEN
    }
    /// True when it holds no particle.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    /// Particle `i`'s slopes.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Slopes<D, S> {
        let len = Slopes::<D, S>::LEN;
        Slopes::unpack(&self.values[i * len..(i + 1) * len], S::default())
    }
    /// Holds `n` particles (new ones zero).
    pub fn resize(&mut self, n: usize) {
        self.values.resize(n * Slopes::<D, S>::LEN, S::default());
    }
    /// The stored values, particle after particle, to write.
    pub fn values_mut(&mut self) -> &mut [S] {
        &mut self.values
    }
}

impl<const D: usize, S: Stored> FromIterator<Slopes<D, S>> for SlopeField<D, S> {
    fn from_iter<I: IntoIterator<Item = Slopes<D, S>>>(records: I) -> Self {
        let mut values = Vec::new();
        for s in records {
            let at = values.len();
            values.resize(at + Slopes::<D, S>::LEN, S::default());
            s.pack(&mut values[at..]);
        }
        SlopeField { values }
    }
}

/// Below this `|det M|` the correction matrix is singular (`M` is about the identity in a
/// full support).
const MIN_DET: Real = 1e-12;

/// Inverse of the correction matrix when it is well conditioned (see module docs).
///
/// `rcond = D / (|M| |M^-1|) = D |det M| / (|M| |adj M|)`, so `rcond >= MIN_RCOND` is tested
/// squared, `(D det M)^2 >= MIN_RCOND^2 |M|^2 |adj M|^2`: the branch then waits on
/// products only, while the inverse's divisions run beside it. `rcond` itself would chain
/// two square roots and a division after those divisions, on the path of every particle's
/// `finish` (which takes about 2 % of an R-div(u) step's samples in this form:
/// docs/performance.md, "Where the time goes").
#[inline]
pub fn correction_inverse<const D: usize>(m: &Matrix<D>) -> Option<Matrix<D>> {
    let det = m.regular_det(MIN_DET)?;
    let adj = m.adjugate();
    let well = (D as Real * det).powi(2) >= MIN_RCOND * MIN_RCOND * m.norm2() * adj.norm2();
    well.then(|| adj.over(det))
}

/// The gradient sweep. It writes a record `O` per particle: the whole [`Gradients`] (the
/// default, for the `div u` diagnostics) or only the [`Slopes`] that MUSCL reads (the
/// solver's sweep, into a [`SlopeField`] through [`crate::pairloop::gather_packed`]: 40
/// bytes per particle in 2-D instead of 64).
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
    #[inline(always)]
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
    fn wall(&self, _i: usize, w: usize, pair: &Pair<D>, acc: &mut GradAcc<D>) {
        // the velocity gradient sees a no-slip wall's no-slip velocity, the physical field
        let mut sw = mirror(&acc.si, &pair.xij, self.boundary, w, self.phys);
        sw.v = viscous_velocity(&acc.si.v, &pair.xij, &sw, self.boundary, w, self.phys);
        acc.add_wall(&pair_factors(&acc.si, &sw, pair));
    }
    // kept out of line: inlined into the pair loop, it makes the whole sweep about 13 %
    // slower
    #[inline(never)]
    fn finish(&self, _i: usize, acc: &GradAcc<D>) -> O {
        // out of line, on the arithmetic path (`crate::arch`): its matrix products in AVX
        // where the CPU has it
        crate::arch::dispatch(
            #[inline(always)]
            || {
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
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pairloop::gather_vec;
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

    /// Uniform numbers in `[lo, hi)` from a linear congruential generator seeded with
    /// `seed`: the same sequence on every run.
    fn uniform_from(seed: u64) -> impl FnMut(Real, Real) -> Real {
        let mut state = seed;
        move |lo, hi| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((state >> 11) as Real / (1u64 << 53) as Real)
        }
    }

    /// A velocity gradient with rotation: the strain rate's slope of `u . e` along a pair
    /// is that of the whole gradient, `e . (grad u) x_ji`, the same bitwise seen from `j`,
    /// and the record packs to `D + D(D+1)/2` values and back.
    fn strain_slope_is_the_gradients<const D: usize>() {
        let mut uniform = uniform_from(0x5eed_u64 + D as u64);
        for _ in 0..200 {
            let g = Gradients::<D> {
                p: Vector(std::array::from_fn(|_| uniform(-1e4, 1e4))),
                u: Matrix(std::array::from_fn(|_| {
                    std::array::from_fn(|_| uniform(-50.0, 50.0))
                })),
                corrected: true,
                fill: 1.0,
            };
            let x_ji = Vector::<D>(std::array::from_fn(|_| uniform(-0.01, 0.01)));
            let e = x_ji.normalized();
            let s = Slopes::of(&g);
            let change = s.normal_velocity_change(&Dyad::of(&e, &x_ji));
            let whole = e.dot(&g.u.mul_vec(&x_ji));
            let scale = 50.0 * 0.01 * D as Real;
            assert!((change - whole).abs() < 1e-14 * scale, "{change} {whole}");
            let seen_from_j = s.normal_velocity_change(&Dyad::of(&-e, &-x_ji));
            assert_eq!(seen_from_j.to_bits(), change.to_bits());
            let mut v = vec![0.0; Slopes::<D>::LEN];
            s.pack(&mut v);
            let back = Slopes::<D>::unpack(&v, 0.0);
            assert_eq!(
                (back.p.0, back.stretch.0, back.shear.0),
                (s.p.0, s.stretch.0, s.shear.0)
            );
        }
        assert_eq!(Slopes::<D>::LEN, D + D * (D + 1) / 2);
    }

    /// The squared test of `correction_inverse` gives the verdict of `rcond >= MIN_RCOND`
    /// computed as written in the module docs, and its inverse is bitwise `try_inverse`'s,
    /// over matrices from the identity to singular ones, 2-D and 3-D.
    fn correction_inverse_is_the_rcond_test<const D: usize>() {
        let mut uniform = uniform_from(0xc0de_u64 + D as u64);
        let (mut kept, mut refused) = (0, 0);
        for _ in 0..20_000 {
            // one direction squeezed by up to 10^3, the others about 1, plus noise
            let squeeze = 10f64.powf(uniform(-3.0, 0.0));
            let m = Matrix::<D>(std::array::from_fn(|a| {
                std::array::from_fn(|b| {
                    let diag = match (a == b, a) {
                        (true, 0) => squeeze,
                        (true, _) => 1.0,
                        _ => 0.0,
                    };
                    diag + uniform(-0.3, 0.3)
                })
            }));
            let got = correction_inverse(&m);
            let Some(inv) = m.try_inverse(MIN_DET) else {
                assert!(got.is_none());
                continue;
            };
            let rcond = D as Real / (m.norm() * inv.norm());
            if (rcond - MIN_RCOND).abs() < 1e-12 {
                continue;
            }
            assert_eq!(got.is_some(), rcond >= MIN_RCOND, "rcond {rcond}, {m:?}");
            if let Some(g) = got {
                kept += 1;
                for a in 0..D {
                    for b in 0..D {
                        assert_eq!(g.0[a][b].to_bits(), inv.0[a][b].to_bits());
                    }
                }
            } else {
                refused += 1;
            }
        }
        // both verdicts were exercised
        assert!(
            kept > 1000 && refused > 1000,
            "kept {kept}, refused {refused}"
        );
    }

    /// The gradient sweep with the raw sums instead of the gradients: `M_i`, the
    /// uncorrected pressure gradient and the uncorrected velocity gradient.
    struct RawSums<'a, const D: usize>(GradientSweep<'a, D>);

    impl<const D: usize> Interaction<D> for RawSums<'_, D> {
        type Acc = GradAcc<D>;
        type Out = (Matrix<D>, Vector<D>, Matrix<D>);
        fn init(&self, i: usize) -> GradAcc<D> {
            self.0.init(i)
        }
        fn fluid(&self, i: usize, j: usize, pair: &Pair<D>, acc: &mut GradAcc<D>) {
            self.0.fluid(i, j, pair, acc)
        }
        fn wall(&self, i: usize, w: usize, pair: &Pair<D>, acc: &mut GradAcc<D>) {
            self.0.wall(i, w, pair, acc)
        }
        fn finish(&self, _i: usize, acc: &GradAcc<D>) -> Self::Out {
            acc.totals()
        }
    }

    /// Largest entry of `a - b` over the largest entry of `b`.
    fn relative_error<const D: usize>(a: &Matrix<D>, b: &Matrix<D>) -> Real {
        let max = |m: &dyn Fn(usize, usize) -> Real| {
            (0..D * D)
                .map(|k| m(k / D, k % D).abs())
                .fold(0.0, Real::max)
        };
        max(&|r, c| a.0[r][c] - b.0[r][c]) / max(&|r, c| b.0[r][c])
    }

    /// The corrected gradient is exact for linear fields on a disordered particle set:
    /// `M_i^-1 sum_j V_j (a . x_ji) grad_i W_ij = M_i^-1 M_i a = a` whatever the positions
    /// and volumes, so on a lattice jittered by up to 0.3 dx per axis, with volumes
    /// varying by 1 %, the gradients of `p = p0 + a . x` and `u = u0 + B x` are `a` and `B`
    /// to round-off at every interior particle (support full: 4 spacings from the block's
    /// edges, more than the support `2.6 dx` plus the jitter). The uncorrected sums are
    /// not: the jitter puts `M_i` a few per cent to tens of per cent off the identity, and
    /// they must be off by more than 1 % somewhere, or the set would not test the
    /// correction.
    fn corrected_gradient_is_exact_for_linear_fields<const D: usize>(n: usize) {
        let dx = 0.01;
        let mut uniform = uniform_from(0x11ea_u64 + D as u64);
        let a = Vector::<D>(std::array::from_fn(|_| uniform(-1e4, 1e4)));
        let b = Matrix::<D>(std::array::from_fn(|_| {
            std::array::from_fn(|_| uniform(-50.0, 50.0))
        }));
        let (p0, u0) = (
            2.0e3,
            Vector::<D>(std::array::from_fn(|_| uniform(-1.0, 1.0))),
        );
        let mut fluid = Fluid::<D>::default();
        let mut interior = Vec::new();
        for k in 0..n.pow(D as u32) {
            let mut x = Vector::<D>::zero();
            let (mut rest, mut inside) = (k, true);
            for c in 0..D {
                let l = rest % n;
                x[c] = (l as Real + uniform(-0.3, 0.3)) * dx;
                inside &= l >= 4 && l + 4 < n;
                rest /= n;
            }
            let rho = 1000.0 * (1.0 + uniform(-0.01, 0.01));
            fluid.push(
                x,
                u0 + b.mul_vec(&x),
                rho,
                p0 + a.dot(&x),
                1000.0 * dx.powi(D as i32),
            );
            if inside {
                interior.push(k);
            }
        }
        let boundary = Boundary::default();
        let setup = Setup::new(&fluid, &boundary);
        let phys = setup.phys(0.0);
        let nb = setup.neighbourhood();
        let sweep: GradientSweep<D> = GradientSweep::new(&fluid, &boundary, &phys);
        let corrected = gather_vec(&nb, &sweep);
        let raw = gather_vec(&nb, &RawSums(GradientSweep::new(&fluid, &boundary, &phys)));
        // a vector as the first row of a matrix, to compare it like the velocity gradients
        let as_row = |v: &Vector<D>| {
            Matrix::<D>(std::array::from_fn(|r| if r == 0 { v.0 } else { [0.0; D] }))
        };
        let a_row = as_row(&a);
        let (mut exact, mut plain, mut m_off): (Real, Real, Real) = (0.0, 0.0, 0.0);
        for &i in &interior {
            let g = &corrected[i];
            assert!(
                g.corrected,
                "interior particle {i} not corrected: fill {}",
                g.fill
            );
            exact = exact
                .max(relative_error(&as_row(&g.p), &a_row))
                .max(relative_error(&g.u, &b));
            let (m, p, u) = &raw[i];
            plain = plain
                .max(relative_error(&as_row(p), &a_row))
                .max(relative_error(u, &b));
            m_off = m_off.max(relative_error(m, &Matrix::identity()));
        }
        println!(
            "{D}-D, {} interior of {} particles: corrected gradients off by {exact:.1e}, \
             uncorrected by {plain:.3}, M off the identity by {m_off:.3} (largest entries)",
            interior.len(),
            fluid.len()
        );
        // round-off: `p_j - p_i ~ |a| dx` out of `p ~ p0` loses a digit, the sums over
        // some 20 (2-D) or 70 (3-D) neighbours and the inverse of a well-conditioned `M`
        // (within 25 % of the identity) a few more: measured 2e-15
        assert!(exact < 1e-12, "{D}-D: corrected gradient off by {exact}");
        assert!(
            plain > 1e-2,
            "{D}-D: the uncorrected gradient is exact too ({plain})"
        );
    }

    #[test]
    fn corrected_gradient_is_exact_for_linear_fields_on_a_disordered_set() {
        corrected_gradient_is_exact_for_linear_fields::<2>(16);
        corrected_gradient_is_exact_for_linear_fields::<3>(12);
    }

    #[test]
    fn correction_inverse_tests_rcond_squared() {
        correction_inverse_is_the_rcond_test::<2>();
        correction_inverse_is_the_rcond_test::<3>();
    }

    #[test]
    fn strain_slope_is_the_gradients_slope() {
        strain_slope_is_the_gradients::<2>();
        strain_slope_is_the_gradients::<3>();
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
