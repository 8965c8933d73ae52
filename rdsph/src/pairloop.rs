//! The one pair-loop driver every scheme runs on.
//!
//! An [`Interaction`] says what to do for one pair; [`gather`] does the looping. For each
//! fluid particle `i` it walks the fluid neighbours `j != i` and the boundary neighbours `w`
//! inside the kernel support, computes the pair geometry once ([`Pair`]) and hands it to the
//! interaction, which accumulates into a per-particle accumulator. Each `i` writes only its
//! own output slot (gather form), so the parallel loop needs no locks and every sum is taken
//! in the same order for any number of threads: results are bitwise reproducible.
//!
//! SIMD: an interaction that sets [`Interaction::LANES`] gets its listed fluid neighbours
//! [`LANES`] at a time ([`Interaction::fluid_lanes`]), with their geometry as [`Lanes`].
//! The pair functions are written once over [`crate::math::Scalar`], so the lane form
//! computes, lane by lane, exactly the operations of the one-pair form. Both forms add the
//! `m`-th neighbour's terms into lane `m % LANES` of interleaved partial sums
//! ([`crate::math::Partials`]; the lane form a whole group with one vector addition), so
//! the sums are bitwise those of the one-pair path (tested for every sweep), only several
//! times faster.
//!
//! Mixed precision: an interaction whose [`Interaction::mixed`] is true gets its fluid
//! neighbours [`LANES32`] at a time as `f32` lanes ([`Interaction::fluid_lanes32`],
//! [`crate::math::Lanes32`]): separations formed in `f64`, pair terms in `f32`, sums in
//! `f64`. This is the lists' path (every rate evaluation of a run); the grid path, for
//! sweeps without lists, evaluates the fluid pairs one by one in `f64`, the reference the
//! mixed sweep is tested against.
//!
//! Arithmetic path ([`crate::arch`]): each rayon task runs its particles through
//! [`crate::arch::dispatch_lanes`]. On a CPU with AVX2 and FMA each particle's sweep with
//! its lane forms (the driver, the interaction, the pair function, all inlined) is a
//! function compiled for those features (`Neighbourhood::one_v3`); elsewhere
//! the same sweep with the one-pair forms ([`Interaction::fluid`], or
//! [`Interaction::fluid32`] for mixed precision) is compiled for the baseline: the same
//! bits, as the lane forms' contract says. What the sweep calls out of line is compiled
//! for the baseline: the methods of [`Interaction`] that the hot loop calls are
//! `#[inline(always)]` (a lane operation out of line would still be correct, but slow).

use crate::arch;
use crate::kernel::Kernel;
use crate::math::{gather, Lane, Lanes, Lanes32, Real, Scalar, Vector, LANES, LANES32};
use crate::neighbours::{CellGrid, NeighbourList};
use crate::periodic::Periodic;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Arithmetic of a sweep's fluid-fluid pair terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f64` throughout (the default).
    #[default]
    Double,
    /// Pair terms in `f32` from `f64` separations, summed in `f64` (as DualSPHysics):
    /// eight pairs per AVX instruction instead of four.
    Mixed,
}

/// Pair geometry, computed once per pair by the driver: of one pair (`T = Real`) or of
/// [`LANES`] pairs at once (`T = Lanes`).
#[derive(Clone, Copy, Debug)]
pub struct Pair<const D: usize, T = Real> {
    /// `x_i - x_j` (m).
    pub xij: Vector<D, T>,
    /// `|x_i - x_j|` (m), strictly positive.
    pub r: T,
    /// `W(r)` (1/m^D).
    pub w: T,
    /// `W'(r)/r` (1/m^(D+2)).
    pub dw: T,
    /// `grad_i W_ij = W'(r)/r (x_i - x_j)` (1/m^(D+1)); points from `i` towards `j`.
    pub grad: Vector<D, T>,
}

impl<const D: usize, T: Scalar> Pair<D, T> {
    /// Geometry of the pairs with separations `xij` inside the support, `r > 0`.
    #[inline(always)]
    pub fn from_separation<K: Kernel<D>>(kernel: &K, xij: Vector<D, T>) -> Self {
        let r = xij.norm2().sqrt();
        let (w, dw) = kernel.w_and_dw_over_r(r);
        Pair {
            xij,
            r,
            w,
            dw,
            grad: xij * dw,
        }
    }
}

impl<const D: usize, T: Scalar> Pair<D, T> {
    /// The geometry of lane `k`, as `Real`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Pair<D> {
        Pair {
            xij: self.xij.lane(k),
            r: self.r.get(k),
            w: self.w.get(k),
            dw: self.dw.get(k),
            grad: self.grad.lane(k),
        }
    }
}

/// What to compute for one particle and its neighbours. The defaults do nothing, so an
/// interaction implements only what it needs.
pub trait Interaction<const D: usize>: Sync {
    /// Per-particle accumulator.
    type Acc: Send;
    /// What is written for particle `i` at the end.
    type Out: Send;
    /// Fresh accumulator for particle `i`.
    fn init(&self, i: usize) -> Self::Acc;
    /// Contribution of fluid neighbour `j` (never `i` itself).
    fn fluid(&self, i: usize, j: usize, pair: &Pair<D>, acc: &mut Self::Acc);
    /// Whether this interaction has a lane form ([`Interaction::fluid_lanes`]) that the
    /// driver should use: it then hands over the listed fluid neighbours [`LANES`] at a
    /// time, with their geometry computed in lanes (SIMD).
    const LANES: bool = false;
    /// Contributions of the fluid neighbours `js[..n]` (`1 <= n <= LANES`; the lanes from
    /// `n` on repeat a valid neighbour and must be ignored), with the geometry of each in
    /// its lane of `pair`. Must give bitwise what [`Interaction::fluid`] gives for each in
    /// turn; the default does exactly that. The groups come in the neighbours' order, the
    /// first neighbour of each at a multiple of [`LANES`], and only the last group of a
    /// particle may be partial.
    #[inline(always)]
    fn fluid_lanes(
        &self,
        i: usize,
        js: &[usize; LANES],
        n: usize,
        pair: &Pair<D, Lanes>,
        acc: &mut Self::Acc,
    ) {
        for (k, &j) in js.iter().enumerate().take(n) {
            self.fluid(i, j, &pair.lane(k), acc);
        }
    }
    /// Whether the driver should run the lane form in mixed precision, through
    /// [`Interaction::fluid_lanes32`] (only read when [`Interaction::LANES`] is set).
    fn mixed(&self) -> bool {
        false
    }
    /// [`Interaction::fluid_lanes`] for [`LANES32`] neighbours in `f32` lanes (mixed
    /// precision), the same contract but for the bits: the terms are the `f32` evaluation
    /// of the pair function. The default hands each lane's geometry, widened to `f64`, to
    /// [`Interaction::fluid`].
    #[inline(always)]
    fn fluid_lanes32(
        &self,
        i: usize,
        js: &[usize; LANES32],
        n: usize,
        pair: &Pair<D, Lanes32>,
        acc: &mut Self::Acc,
    ) {
        for (k, &j) in js.iter().enumerate().take(n) {
            self.fluid(i, j, &pair.lane(k), acc);
        }
    }
    /// [`Interaction::fluid_lanes32`] for one neighbour `j` in `f32` (the portable path's
    /// form of a mixed sweep, [`crate::arch`]): bitwise what lane `k` of
    /// [`Interaction::fluid_lanes32`] gives for `js[k] = j`, its terms added to the same
    /// partial sums. The neighbours come one by one in the order the groups would hold
    /// them, the pairs outside the support too, as for the `f32` lanes. The default hands
    /// the geometry, widened to `f64`, to [`Interaction::fluid`], as the default
    /// [`Interaction::fluid_lanes32`] does.
    #[inline(always)]
    fn fluid32(&self, i: usize, j: usize, pair: &Pair<D, f32>, acc: &mut Self::Acc) {
        self.fluid(i, j, &pair.lane(0), acc);
    }
    /// Contribution of boundary particle `w`.
    fn wall(&self, _i: usize, _w: usize, _pair: &Pair<D>, _acc: &mut Self::Acc) {}
    /// Turns the accumulator into the output of particle `i`. By reference: the lane
    /// sweeps' accumulators hold particle `i`'s state and slopes in lanes, about a
    /// kilobyte, which a move into an out-of-line `finish` copied for every particle.
    fn finish(&self, i: usize, acc: &Self::Acc) -> Self::Out;
    /// Acceleration (m/s^2) that the contributions gathered in `acc` give particle `i`,
    /// body forces excluded; `None` for sweeps that exert no force. [`wall_loads`] uses it
    /// to measure what one boundary particle does to one fluid particle.
    fn acceleration(&self, _acc: &Self::Acc) -> Option<Vector<D>> {
        None
    }
}

/// A lane type the driver hands groups of neighbours in: it picks the [`Interaction`]
/// method of its width (a trait, not a closure, so that the pair function is inlined into
/// the loop: a closure holding it stays a call per group, about 14 % slower).
pub trait GroupLane<const D: usize>: Lane {
    /// Whether the driver drops the listed pairs outside the support before forming the
    /// groups (the `f64` lanes, which must match the one-pair path bit for bit), or hands
    /// them over too (the `f32` lanes): the kernel is zero there, so their terms are
    /// exactly zero, and a lane costs less than the scalar distance test and its branch.
    const FILTERED: bool;
    /// Calls the lane form of `inter` for the group `js[..n]` (`W` the width of `Self`).
    fn hand<I: Interaction<D>, const W: usize>(
        inter: &I,
        i: usize,
        js: &[usize; W],
        n: usize,
        pair: &Pair<D, Self>,
        acc: &mut I::Acc,
    );
}

/// `js` as an array of width `B` (`A == B`, known at compile time).
#[inline(always)]
fn width<const A: usize, const B: usize>(js: &[usize; A]) -> &[usize; B] {
    js.as_slice().try_into().expect("group of the lane width")
}

impl<const D: usize> GroupLane<D> for Lanes {
    const FILTERED: bool = true;
    #[inline(always)]
    fn hand<I: Interaction<D>, const W: usize>(
        inter: &I,
        i: usize,
        js: &[usize; W],
        n: usize,
        pair: &Pair<D, Self>,
        acc: &mut I::Acc,
    ) {
        inter.fluid_lanes(i, width(js), n, pair, acc);
    }
}

impl<const D: usize> GroupLane<D> for Lanes32 {
    const FILTERED: bool = false;
    #[inline(always)]
    fn hand<I: Interaction<D>, const W: usize>(
        inter: &I,
        i: usize,
        js: &[usize; W],
        n: usize,
        pair: &Pair<D, Self>,
        acc: &mut I::Acc,
    ) {
        inter.fluid_lanes32(i, width(js), n, pair, acc);
    }
}

/// The neighbour structure of one rate evaluation: the fluid and boundary point sets with
/// their cell grids and the kernel.
pub struct Neighbourhood<'a, const D: usize, K: Kernel<D>> {
    /// Kernel (its support is the search radius).
    pub kernel: K,
    /// Fluid positions.
    pub fluid_x: &'a [Vector<D>],
    /// Grid over `fluid_x`.
    pub fluid_grid: &'a CellGrid<D>,
    /// Boundary positions.
    pub wall_x: &'a [Vector<D>],
    /// Grid over `wall_x`.
    pub wall_grid: &'a CellGrid<D>,
    /// The neighbour lists of these points ([`Neighbourhood::list_into`]), if built: the
    /// sweeps then read them instead of searching the grids. They may have been built at
    /// earlier positions with a skin, as long as they still cover these
    /// ([`NeighbourList::covers`]) and `fluid_grid` is the grid they were built with.
    pub list: Option<&'a NeighbourList<D>>,
}

/// Whether `x_j` is a neighbour of `x_i`: `0 < |x_i - x_j|^2 < support2`, the separation
/// taken as its nearest image across periodic faces. The one test of every path (grid
/// walk, lists, lists with a skin), so that all see the same pairs.
#[inline(always)]
fn inside<const D: usize>(
    periodic: &Periodic<D>,
    xi: &Vector<D>,
    xj: &Vector<D>,
    support2: Real,
) -> bool {
    let r2 = periodic.separation(xi, xj).norm2();
    r2 < support2 && r2 != 0.0
}

/// Fluid particles handled per rayon task; keeps scheduling overhead small. Also the block
/// size of the neighbour lists.
pub const CHUNK: usize = 512;

impl<const D: usize, K: Kernel<D>> Neighbourhood<'_, D, K> {
    /// Geometry of the pair `(x_i, x_j)`, or `None` outside the support or at `r = 0`.
    #[inline(always)]
    fn pair(&self, xi: &Vector<D>, xj: &Vector<D>, support2: Real) -> Option<Pair<D>> {
        inside(self.periodic(), xi, xj, support2).then(|| self.geometry(xi, xj))
    }

    /// The axes that repeat (those of the fluid grid; the wall grid has the same).
    #[inline(always)]
    pub fn periodic(&self) -> &Periodic<D> {
        self.fluid_grid.periodic()
    }

    /// Geometry of a pair inside the support with `r > 0`.
    #[inline(always)]
    fn geometry(&self, xi: &Vector<D>, xj: &Vector<D>) -> Pair<D> {
        Pair::from_separation(&self.kernel, self.periodic().separation(xi, xj))
    }

    /// Calls `f(j)` for every point `j` of `points` (gridded by `grid`) with
    /// `0 < |x - x_j| < support`, in the grid's order. Where the points are stored in cell
    /// order (the fluid, after [`crate::Simulation::evaluate`] sorted it) each row of cells
    /// is read straight from the arrays, without the indirection through the grid's order.
    #[inline(always)]
    fn each_inside(
        &self,
        x: &Vector<D>,
        grid: &CellGrid<D>,
        points: &[Vector<D>],
        mut f: impl FnMut(usize),
    ) {
        let s2 = self.kernel.support() * self.kernel.support();
        let order = grid.order();
        grid.for_each_range(
            x,
            #[inline(always)]
            |first, last| {
                if grid.is_sorted() {
                    for j in first..last {
                        if inside(grid.periodic(), x, &points[j], s2) {
                            f(j);
                        }
                    }
                } else {
                    for &j in &order[first..last] {
                        if inside(grid.periodic(), x, &points[j as usize], s2) {
                            f(j as usize);
                        }
                    }
                }
            },
        );
    }

    /// [`Neighbourhood::each_inside`] with the pair geometry: `f(j, pair)`.
    #[inline(always)]
    fn visit(
        &self,
        x: &Vector<D>,
        grid: &CellGrid<D>,
        points: &[Vector<D>],
        mut f: impl FnMut(usize, &Pair<D>),
    ) {
        self.each_inside(
            x,
            grid,
            points,
            #[inline(always)]
            |j| f(j, &self.geometry(x, &points[j])),
        );
    }

    /// The geometry of the pairs `(x_i, x_j)`, `j` in `js`, in lanes of `T` (separations
    /// formed in `f64`, then rounded to the lane type). A method, not a closure, so that
    /// it is inlined at both of its calls.
    #[inline(always)]
    fn lane_geometry<T: Lane, const W: usize>(
        &self,
        xi: &Vector<D>,
        js: &[usize; W],
    ) -> Pair<D, T> {
        // x_i - x_j formed in f64 (its nearest image), then rounded to the lane type
        let periodic = self.periodic();
        let xij = gather::vectors_map(
            self.fluid_x,
            js,
            #[inline(always)]
            |c, xj| periodic.image_of(c, <Lanes as Scalar>::splat(xi[c]) - xj),
        );
        Pair::from_separation(&self.kernel, xij)
    }

    /// Hands the listed fluid neighbours of `i` inside the support to `f` in groups of
    /// `W` (the width of the lane type `T`), with their geometry in lanes:
    /// `f(js, n, pair)`, the first `n` of `js` real, the others repeating the last real
    /// one. The groups come in the neighbours' order, and only the last may be partial.
    #[inline(always)]
    fn fluid_groups<T: GroupLane<D>, const W: usize, I: Interaction<D>>(
        &self,
        i: usize,
        list: &NeighbourList<D>,
        inter: &I,
        acc: &mut I::Acc,
    ) {
        debug_assert_eq!(W, T::WIDTH);
        // the positions' slice and x_i as values, so that the walk keeps them in registers
        let fluid_x = self.fluid_x;
        let xi = fluid_x[i];
        let xi = &xi;
        let s2 = self.kernel.support() * self.kernel.support();
        let mut js = [0; W];
        let mut n = 0;
        list.for_each_fluid(
            i,
            self.fluid_grid,
            #[inline(always)]
            |j| {
                if !T::FILTERED || inside(self.periodic(), xi, &fluid_x[j], s2) {
                    js[n] = j;
                    n += 1;
                    if n == W {
                        T::hand(inter, i, &js, W, &self.lane_geometry(xi, &js), acc);
                        n = 0;
                    }
                }
            },
        );
        if n > 0 {
            let last = js[n - 1];
            js[n..].fill(last);
            T::hand(inter, i, &js, n, &self.lane_geometry(xi, &js), acc);
        }
    }

    /// Runs `inter` for fluid particle `i` over all its neighbours (`j != i`: the pair at
    /// `r = 0` is skipped), from the lists if there are any, else from the grids. Both
    /// visit the same pairs in the same order where the lists were built at these
    /// positions; lists built earlier with a skin hold more pairs, and those outside the
    /// support now are dropped here. On the arithmetic path ([`crate::arch`]).
    #[inline(always)]
    pub fn one<I: Interaction<D>>(&self, i: usize, inter: &I) -> I::Out {
        let mixed = I::LANES && inter.mixed();
        arch::dispatch_lanes(
            (),
            #[inline(always)]
            |(), on| match mixed {
                true => self.one_lanes::<I, true>(on, i, inter),
                false => self.one_lanes::<I, false>(on, i, inter),
            },
            #[inline(always)]
            |()| match mixed {
                true => self.one_in::<I, true, false>(i, inter),
                false => self.one_in::<I, false, false>(i, inter),
            },
        )
    }

    /// The `f32` geometry of the pair `(x_i, x_j)` ([`Neighbourhood::lane_geometry`] of one
    /// pair: the separation formed in `f64`, then rounded).
    #[inline(always)]
    fn geometry32(&self, xi: &Vector<D>, xj: &Vector<D>) -> Pair<D, f32> {
        let d = self.periodic().separation(xi, xj);
        let xij = Vector(std::array::from_fn(|c| d[c] as f32));
        Pair::from_separation(&self.kernel, xij)
    }

    /// The lane forms of [`Neighbourhood::one_in`] on the path `on` proves (`avx2+fma` on
    /// a CPU that has it, [`crate::arch::dispatch_lanes`]), compiled for its features in a
    /// function of its own (its reference arguments tell the compiler that nothing in the
    /// loop writes to them), which the compiler may inline.
    #[inline(always)]
    fn one_lanes<I: Interaction<D>, const MIXED: bool>(
        &self,
        on: arch::LaneForms,
        i: usize,
        inter: &I,
    ) -> I::Out {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `on` is made only on the `avx2+fma` path on a CPU that has it, and
            // `one_v3` needs that path's features
            let _ = on;
            unsafe { self.one_v3::<I, MIXED>(i, inter) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = on;
            self.one_in::<I, MIXED, true>(i, inter)
        }
    }

    arch::simd_fn! { v3,
        /// [`Neighbourhood::one_lanes`] on [`arch::Path::Avx2Fma`].
        fn one_v3<I: Interaction<D>, const MIXED: bool>(&self, i: usize, inter: &I) -> I::Out {
            self.one_in::<I, MIXED, true>(i, inter)
        }
    }

    /// [`Neighbourhood::one`] with the lane width fixed at compile time (`MIXED`: the
    /// `f32` lanes), so that a sweep's loop holds one lane form only, and the forms fixed
    /// (`LANE_FORMS`: the lane forms, on the `avx2+fma` path only; else the one-pair forms).
    #[inline(always)]
    fn one_in<I: Interaction<D>, const MIXED: bool, const LANE_FORMS: bool>(
        &self,
        i: usize,
        inter: &I,
    ) -> I::Out {
        let xi = &self.fluid_x[i];
        let mut acc = inter.init(i);
        let s2 = self.kernel.support() * self.kernel.support();
        match self.list {
            Some(list) => {
                if I::LANES && LANE_FORMS {
                    if MIXED {
                        self.fluid_groups::<Lanes32, LANES32, I>(i, list, inter, &mut acc);
                    } else {
                        self.fluid_groups::<Lanes, LANES, I>(i, list, inter, &mut acc);
                    }
                } else if I::LANES && MIXED {
                    // the `f32` lanes one at a time: every listed pair, as they get them
                    list.for_each_fluid(
                        i,
                        self.fluid_grid,
                        #[inline(always)]
                        |j| inter.fluid32(i, j, &self.geometry32(xi, &self.fluid_x[j]), &mut acc),
                    );
                } else {
                    list.for_each_fluid(
                        i,
                        self.fluid_grid,
                        #[inline(always)]
                        |j| {
                            if let Some(p) = self.pair(xi, &self.fluid_x[j], s2) {
                                inter.fluid(i, j, &p, &mut acc)
                            }
                        },
                    );
                }
                for &w in list.walls(i) {
                    let w = w as usize;
                    if let Some(p) = self.pair(xi, &self.wall_x[w], s2) {
                        inter.wall(i, w, &p, &mut acc);
                    }
                }
            }
            None => {
                self.visit(
                    xi,
                    self.fluid_grid,
                    self.fluid_x,
                    #[inline(always)]
                    |j, p| inter.fluid(i, j, p, &mut acc),
                );
                self.visit(
                    xi,
                    self.wall_grid,
                    self.wall_x,
                    #[inline(always)]
                    |w, p| inter.wall(i, w, p, &mut acc),
                );
            }
        }
        inter.finish(i, &acc)
    }

    /// Builds into `list` the neighbour lists of these positions (capacity is kept from
    /// one call to the next) with the radius of the fluid grid's cells: the kernel
    /// support plus the skin the grid was built with. A `Neighbourhood` with
    /// `list: Some(list)` then sweeps them.
    pub fn list_into(&self, list: &mut NeighbourList<D>) {
        list.rebuild(
            CHUNK,
            self.fluid_x,
            self.fluid_grid,
            self.wall_x,
            self.wall_grid,
            self.fluid_grid.cell_size(),
        );
    }
}

/// Runs `inter` over every fluid particle, in parallel, writing `out[i]` for each `i`.
pub fn gather<const D: usize, K: Kernel<D>, I: Interaction<D>>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
    out: &mut [I::Out],
) {
    gather_packed(nb, inter, out, 1, |v, o| o[0] = v);
}

/// [`gather`] into records of `len` values each, one after the other in `out`: particle
/// `i`'s result is written by `put` into `out[i len..(i + 1) len]` (a result stored
/// without the padding its type would have, e.g. the MUSCL slopes).
pub fn gather_packed<const D: usize, K: Kernel<D>, I: Interaction<D>, E: Send>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
    out: &mut [E],
    len: usize,
    put: impl Fn(I::Out, &mut [E]) + Sync,
) {
    assert_eq!(out.len(), nb.fluid_x.len() * len);
    if I::LANES && inter.mixed() {
        gather_in::<D, K, I, E, true>(nb, inter, out, len, put)
    } else {
        gather_in::<D, K, I, E, false>(nb, inter, out, len, put)
    }
}

/// [`gather_packed`] with the lane width fixed ([`Neighbourhood::one_in`]), each rayon
/// task on the arithmetic path.
fn gather_in<const D: usize, K: Kernel<D>, I: Interaction<D>, E: Send, const MIXED: bool>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
    out: &mut [E],
    len: usize,
    put: impl Fn(I::Out, &mut [E]) + Sync,
) {
    out.par_chunks_mut(CHUNK * len)
        .enumerate()
        .for_each(|(c, chunk)| {
            arch::dispatch_lanes(
                chunk,
                #[inline(always)]
                |chunk, on| {
                    for (k, o) in chunk.chunks_exact_mut(len).enumerate() {
                        put(nb.one_lanes::<I, MIXED>(on, c * CHUNK + k, inter), o);
                    }
                },
                #[inline(always)]
                |chunk| {
                    for (k, o) in chunk.chunks_exact_mut(len).enumerate() {
                        put(nb.one_in::<I, MIXED, false>(c * CHUNK + k, inter), o);
                    }
                },
            )
        });
}

/// Like [`gather`], collecting into a new vector.
pub fn gather_vec<const D: usize, K: Kernel<D>, I: Interaction<D>>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
) -> Vec<I::Out> {
    let n = nb.fluid_x.len();
    (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|i| nb.one(i, inter))
        .collect()
}

/// [`gather_vec`] with the forms chosen (tests): the lane forms (`None` where they cannot
/// run, an x86-64 CPU without AVX2 and FMA) or the one-pair forms of the portable path.
#[cfg(test)]
pub(crate) fn gather_vec_forms<const D: usize, K: Kernel<D>, I: Interaction<D>>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
    lane_forms: bool,
) -> Option<Vec<I::Out>> {
    let n = nb.fluid_x.len();
    let mixed = I::LANES && inter.mixed();
    if lane_forms {
        arch::with_lanes(|_| match mixed {
            true => (0..n)
                .map(|i| nb.one_in::<I, true, true>(i, inter))
                .collect(),
            false => (0..n)
                .map(|i| nb.one_in::<I, false, true>(i, inter))
                .collect(),
        })
    } else {
        Some(match mixed {
            true => (0..n)
                .map(|i| nb.one_in::<I, true, false>(i, inter))
                .collect(),
            false => (0..n)
                .map(|i| nb.one_in::<I, false, false>(i, inter))
                .collect(),
        })
    }
}

/// Force (N; N/m in 2-D) of the fluid on each boundary particle of `walls`:
/// `f_w = -sum_i m_i a_iw` over the fluid neighbours `i` of `w`, where `a_iw` is what the
/// pair `(i, w)` alone adds to the acceleration of `i` in `inter` (the same call of
/// [`Interaction::wall`] with the same pair geometry as in [`gather`]). The fluid force on
/// a body is thus minus the body's force on the fluid, term by term. Each `w` writes only
/// its own slot: reproducible for any number of threads.
///
/// # Panics
/// If `inter` exerts no force ([`Interaction::acceleration`] gives `None`).
pub fn wall_loads<const D: usize, K: Kernel<D>, I: Interaction<D>>(
    nb: &Neighbourhood<'_, D, K>,
    inter: &I,
    mass: &[Real],
    walls: &[u32],
) -> Vec<Vector<D>> {
    let s2 = nb.kernel.support() * nb.kernel.support();
    walls
        .par_iter()
        .with_min_len(64)
        .map(|&w| {
            arch::dispatch(
                #[inline(always)]
                || {
                    let xw = &nb.wall_x[w as usize];
                    let mut f = Vector::zero();
                    nb.fluid_grid.for_each_candidate(
                        xw,
                        #[inline(always)]
                        |i| {
                            if let Some(p) = nb.pair(&nb.fluid_x[i], xw, s2) {
                                let mut acc = inter.init(i);
                                inter.wall(i, w as usize, &p, &mut acc);
                                let a = inter
                                    .acceleration(&acc)
                                    .expect("wall_loads needs a force sweep");
                                f -= a * mass[i];
                            }
                        },
                    );
                    f
                },
            )
        })
        .collect()
}

/// Kernel interpolation at arbitrary points from the fluid set: `f(j, W(x - x_j))` is
/// called for every fluid particle in the support of `x`, in the grid's fixed order.
pub fn for_each_fluid_near<const D: usize, K: Kernel<D>>(
    nb: &Neighbourhood<'_, D, K>,
    x: &Vector<D>,
    mut f: impl FnMut(usize, Real),
) {
    let s2 = nb.kernel.support() * nb.kernel.support();
    nb.fluid_grid.for_each_candidate(x, |j| {
        let r2 = nb.periodic().separation(x, &nb.fluid_x[j]).norm2();
        if r2 < s2 {
            f(j, nb.kernel.w(r2.sqrt()));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC2;

    /// A sum that depends on the order of its terms, so that a different visiting order
    /// shows in the bits.
    struct OrderedSum;

    impl Interaction<2> for OrderedSum {
        type Acc = Real;
        type Out = Real;
        fn init(&self, i: usize) -> Real {
            i as Real
        }
        fn fluid(&self, _i: usize, j: usize, p: &Pair<2>, acc: &mut Real) {
            *acc = *acc * 0.999 + p.w * (j as Real + 0.5) + p.grad[0];
        }
        fn wall(&self, _i: usize, w: usize, p: &Pair<2>, acc: &mut Real) {
            *acc = *acc * 0.998 - p.w * (w as Real + 0.25) + p.grad[1];
        }
        fn finish(&self, _i: usize, acc: &Real) -> Real {
            *acc
        }
    }

    /// A sweep over the neighbour lists gives bitwise the sweep over the grids, for fluid
    /// in cell order (the runs) and not.
    #[test]
    fn list_sweep_is_bitwise_the_grid_sweep() {
        let kernel = WendlandC2::<2>::new(0.013);
        let mut fluid: Vec<Vector<2>> = (0..3000)
            .map(|k| {
                let (a, b) = ((k % 60) as Real, (k / 60) as Real);
                Vector([
                    a * 0.01 + 1e-3 * (b * 0.7).sin(),
                    b * 0.01 + 1e-3 * (a * 1.3).cos(),
                ])
            })
            .collect();
        let wall: Vec<Vector<2>> = (0..80)
            .map(|k| Vector([k as Real * 0.008, -0.004]))
            .collect();
        let wall_grid = CellGrid::build(&wall, kernel.support());
        for sorted in [false, true] {
            let mut grid = CellGrid::build(&fluid, kernel.support());
            if sorted {
                grid.sort_points(|order| {
                    fluid = order.iter().map(|&k| fluid[k as usize]).collect();
                });
            }
            assert_eq!(grid.is_sorted(), sorted);
            let mut nb = Neighbourhood {
                kernel,
                fluid_x: &fluid,
                fluid_grid: &grid,
                wall_x: &wall,
                wall_grid: &wall_grid,
                list: None,
            };
            let from_grid = gather_vec(&nb, &OrderedSum);
            let mut list = NeighbourList::default();
            nb.list_into(&mut list);
            nb.list = Some(&list);
            let from_list = gather_vec(&nb, &OrderedSum);
            assert!(from_grid
                .iter()
                .zip(&from_list)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert!(from_grid.iter().any(|&s| s != 0.0));
        }
    }
}
