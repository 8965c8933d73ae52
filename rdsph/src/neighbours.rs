//! Cell-linked neighbour search built by a counting sort.
//!
//! Space is cut into cubic cells of the kernel support `2h` plus the Verlet skin (see
//! [`NeighbourList`]); all neighbours of a point lie in its cell and the `3^D - 1` cells
//! around it. Cells are numbered with the first axis
//! fastest, so in each row the three cells `(x-1, x, x+1)` are one contiguous range of the
//! sorted order: a 2-D query walks 3 ranges, a 3-D query 9.
//!
//! The sort is stable (particles keep their relative order inside a cell), so the order in
//! which a particle sees its neighbours, and therefore every floating-point sum of the pair
//! loops, is fixed by the positions alone and independent of the thread count.

use crate::arch;
use crate::math::{Real, Vector};
use crate::periodic::Periodic;
use rayon::prelude::*;

/// A cell-linked list over one set of points.
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    origin: Vector<D>,
    inv_cell: Real,
    cell: Real,
    dims: [usize; D],
    /// `start[c]..start[c+1]` is the range of `order` holding the points of cell `c`.
    start: Vec<u32>,
    /// Point indices sorted by cell; empty when `sorted`.
    order: Vec<u32>,
    /// Number of points.
    points: usize,
    /// The points are stored in cell order, so a range of the sorted order is a range of
    /// point indices (the pair loops then skip the indirection), and the order, the
    /// identity, is not kept (4 bytes per point less between list builds).
    sorted: bool,
    /// The axes that repeat: along each, the grid spans the period with
    /// `floor(L / cell)` cells (the last one up to twice as wide), without padding, and
    /// the walk around a cell continues across the faces.
    periodic: Periodic<D>,
}

impl<const D: usize> CellGrid<D> {
    /// Builds the grid over `points` with cell size `cell` (the kernel support).
    pub fn build(points: &[Vector<D>], cell: Real) -> Self {
        Self::build_periodic(points, cell, Periodic::none())
    }

    /// [`CellGrid::build`] in a domain that repeats along the axes of `periodic`, whose
    /// lengths must be at least three cells.
    pub fn build_periodic(points: &[Vector<D>], cell: Real, periodic: Periodic<D>) -> Self {
        let mut grid = Self {
            origin: Vector::zero(),
            inv_cell: 1.0,
            cell,
            dims: [1; D],
            start: Vec::new(),
            order: Vec::new(),
            points: 0,
            sorted: false,
            periodic,
        };
        grid.rebuild(points, cell);
        grid
    }

    /// The axes that repeat.
    #[inline(always)]
    pub fn periodic(&self) -> &Periodic<D> {
        &self.periodic
    }

    /// Rebuilds the grid over `points` in the buffers of the last build: a rate
    /// evaluation allocates nothing here, and holds no second grid at its memory peak.
    pub fn rebuild(&mut self, points: &[Vector<D>], cell: Real) {
        assert!(cell > 0.0, "cell size must be positive");
        let (lo, hi) = bounds(points);
        // one empty cell of padding on each side keeps the query loops branch-free at edges
        self.origin = lo - Vector::splat(cell);
        self.inv_cell = 1.0 / cell;
        self.cell = cell;
        for k in 0..D {
            self.dims[k] = (((hi[k] - self.origin[k]) * self.inv_cell).floor() as usize) + 2;
            if self.periodic.on(k) {
                let l = self.periodic.length(k);
                self.origin[k] = self.periodic.min(k);
                self.dims[k] = (l / cell).floor() as usize;
                assert!(
                    self.dims[k] >= 3,
                    "periodic length {l} below three cells of {cell}"
                );
            }
        }
        self.sort(points);
    }

    /// Counting sort of `points` into the cells of this origin, cell size and dims.
    fn sort(&mut self, points: &[Vector<D>]) {
        let ncell: usize = self.dims.iter().product();
        // counting sort without a copy of the cell indices (each is computed twice, which
        // is cheaper than 4 bytes per point): histogram in start[c + 1], exclusive prefix
        // sum, stable scatter that advances start[c] to the end of cell c, shift back
        let mut start = std::mem::take(&mut self.start);
        start.clear();
        start.resize(ncell + 1, 0);
        for x in points {
            start[self.cell_index(x) + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        self.points = points.len();
        self.order.clear();
        self.order.resize(points.len(), 0);
        for (i, x) in points.iter().enumerate() {
            let slot = &mut start[self.cell_index(x)];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        start.copy_within(0..ncell, 1);
        start[0] = 0;
        self.start = start;
        self.sorted = false;
        if self.order.iter().enumerate().all(|(k, &o)| k == o as usize) {
            self.drop_order();
        }
    }

    /// Marks the points as stored in cell order and drops the order, then the identity.
    fn drop_order(&mut self) {
        self.order = Vec::new();
        self.sorted = true;
    }

    /// The grid over `points` with the given origin and cells along each axis (a
    /// checkpoint's, [`BuiltAt`]) instead of those of the points' bounds: the grid of
    /// then, for points in the same cells.
    pub fn build_in(
        points: &[Vector<D>],
        cell: Real,
        origin: Vector<D>,
        dims: [usize; D],
        periodic: Periodic<D>,
    ) -> Self {
        assert!(cell > 0.0, "cell size must be positive");
        let mut grid = Self {
            origin,
            inv_cell: 1.0 / cell,
            cell,
            dims,
            start: Vec::new(),
            order: Vec::new(),
            points: 0,
            sorted: false,
            periodic,
        };
        grid.sort(points);
        grid
    }

    /// `x - origin` as an `f32` offset whose position `origin + offset` (in `f64`) lies in
    /// the cell of `x` ([`BuiltAt`]): rounded to nearest, then moved by an ulp at a time
    /// toward that cell where rounding carried it across a cell face. At most a step or
    /// two: cells span at least two `f32` ulps of the offsets as long as the grid has
    /// fewer than 2^22 cells along each axis, which case validation asks of the domain.
    pub fn offset_of(&self, x: &Vector<D>) -> Vector<D, f32> {
        let want = self.coords(x);
        Vector(std::array::from_fn(|k| {
            let mut v = (x[k] - self.origin[k]) as f32;
            for _ in 0..64 {
                let at = self.origin[k] + v as Real;
                let c = self.coord(k, at);
                if c == want[k] {
                    break;
                }
                v = if c > want[k] {
                    v.next_down()
                } else {
                    v.next_up()
                };
            }
            v
        }))
    }

    /// Puts the points in cell order: unless they are in it already, calls `reorder` with
    /// [`CellGrid::order`] (point `order[k]` moves to index `k`), which must reorder every
    /// array of the points by it ([`crate::particles::permute`]), and makes this the grid
    /// of the reordered points. The cells keep their ranges and the order, now the
    /// identity, is dropped; the next [`CellGrid::rebuild`] allocates it again (the lists
    /// are rebuilt every few dozen steps, and the memory peak is in the sweeps between,
    /// see [`crate::simulation::Simulation::evaluate`]).
    pub fn sort_points(&mut self, reorder: impl FnOnce(&[u32])) {
        if !self.sorted {
            reorder(&self.order);
            self.drop_order();
        }
    }

    /// Whether the points are stored in cell order ([`CellGrid::order`] is the identity).
    pub fn is_sorted(&self) -> bool {
        self.sorted
    }

    /// Cell size (m).
    pub fn cell_size(&self) -> Real {
        self.cell
    }

    /// The corner of cell 0 (m).
    pub fn origin(&self) -> Vector<D> {
        self.origin
    }

    /// Cells along each axis.
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    /// The linear index of the cell of `x` (first axis fastest; a point off the grid in
    /// the edge cell nearest it).
    pub fn cell_of(&self, x: &Vector<D>) -> usize {
        self.cell_index(x)
    }

    /// Point indices in cell order. Reordering the particle arrays by this permutation makes
    /// every cell a contiguous block of memory ([`CellGrid::sort_points`]). Empty when the
    /// points are already in cell order ([`CellGrid::is_sorted`]).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Cell coordinates of `x`. Truncation instead of `floor` (a library call on baseline
    /// x86-64): the two differ only for points more than one cell below the grid, where
    /// the clipped query ranges come out empty or a superset either way.
    #[inline(always)]
    fn coords(&self, x: &Vector<D>) -> [isize; D] {
        std::array::from_fn(|k| self.coord(k, x[k]))
    }

    /// Cell coordinate of `x` along axis `k`. Along a periodic axis `x` is taken modulo
    /// the length first (a particle may stand up to half the skin outside between list
    /// builds) and the last, wider cell takes the rest of the period.
    #[inline(always)]
    fn coord(&self, k: usize, x: Real) -> isize {
        let u = x - self.origin[k];
        if self.periodic.on(k) {
            let l = self.periodic.length(k);
            let u = if u < 0.0 {
                u + l
            } else if u >= l {
                u - l
            } else {
                u
            };
            ((u * self.inv_cell) as isize).clamp(0, self.dims[k] as isize - 1)
        } else {
            (u * self.inv_cell) as isize
        }
    }

    #[inline(always)]
    fn cell_index(&self, x: &Vector<D>) -> usize {
        let c = self.coords(x);
        let mut idx = 0usize;
        for k in (0..D).rev() {
            let ck = c[k].clamp(0, self.dims[k] as isize - 1) as usize;
            idx = idx * self.dims[k] + ck;
        }
        idx
    }

    /// Calls `f(j)` for every point `j` in the cells around `x`: a superset of the points
    /// closer than one cell size. The caller filters by distance.
    #[inline(always)]
    pub fn for_each_candidate(&self, x: &Vector<D>, mut f: impl FnMut(usize)) {
        self.for_each_range(
            x,
            #[inline(always)]
            |first, last| {
                if self.sorted {
                    (first..last).for_each(&mut f);
                } else {
                    for &j in &self.order[first..last] {
                        f(j as usize);
                    }
                }
            },
        );
    }

    /// Calls `f(first, last)` for each contiguous range `order[first..last]` of candidate
    /// neighbours of `x` (one per row of cells: 3 in 2-D, 9 in 3-D), in a fixed order.
    #[inline(always)]
    pub fn for_each_range(&self, x: &Vector<D>, mut f: impl FnMut(usize, usize)) {
        if self.points == 0 {
            return;
        }
        let c = self.coords(x);
        let n0 = self.dims[0] as isize;
        // range of cells along the first axis (contiguous), clipped to the grid; along a
        // periodic first axis the cells beyond a face are a second range on the other side
        let (x0, x1, wrapped) = if self.periodic.on(0) {
            match c[0] {
                0 => (0, 1, Some(n0 - 1)),
                c0 if c0 == n0 - 1 => (c0 - 1, c0, Some(0)),
                c0 => (c0 - 1, c0 + 1, None),
            }
        } else {
            ((c[0] - 1).max(0), (c[0] + 1).min(n0 - 1), None)
        };
        if x0 > x1 {
            return;
        }
        // iterate the 3^(D-1) rows of the other axes
        let rows = 3usize.pow(D as u32 - 1);
        'rows: for r in 0..rows {
            let mut rem = r;
            let mut stride = 1usize;
            // linear index of (0, c1 + o1, c2 + o2, ...)
            let mut lin = 0usize;
            for k in 1..D {
                stride *= self.dims[k - 1];
                let n = self.dims[k] as isize;
                let mut ck = c[k] + (rem % 3) as isize - 1;
                rem /= 3;
                if self.periodic.on(k) {
                    ck = ck.rem_euclid(n);
                } else if ck < 0 || ck >= n {
                    continue 'rows;
                }
                lin += ck as usize * stride;
            }
            if let Some(w) = wrapped.filter(|&w| w < x0) {
                self.range(lin + w as usize, lin + w as usize + 1, &mut f);
            }
            self.range(lin + x0 as usize, lin + x1 as usize + 1, &mut f);
            if let Some(w) = wrapped.filter(|&w| w > x1) {
                self.range(lin + w as usize, lin + w as usize + 1, &mut f);
            }
        }
    }

    /// `f(first, last)` for the points of cells `c0..c1` (one row), if any.
    #[inline(always)]
    fn range(&self, c0: usize, c1: usize, f: &mut impl FnMut(usize, usize)) {
        let first = self.start[c0] as usize;
        let last = self.start[c1] as usize;
        if first < last {
            f(first, last);
        }
    }

    /// All indices `j` with `|x - points[j]| < radius` (radius at most the cell size), in
    /// the grid's deterministic order. For queries outside the hot loops (probes, tests).
    pub fn neighbours_of(&self, points: &[Vector<D>], x: &Vector<D>, radius: Real) -> Vec<usize> {
        debug_assert!(radius <= self.cell * (1.0 + 1e-12));
        let r2 = radius * radius;
        let mut out = Vec::new();
        self.for_each_candidate(x, |j| {
            if self.periodic.separation(x, &points[j]).norm2() < r2 {
                out.push(j);
            }
        });
        out
    }
}

/// The neighbours of every fluid particle inside a radius, found once per rate evaluation
/// and then read by every sweep of that evaluation (the gradient and force sweeps of
/// R-div(u), or the one force sweep of classical SPH).
///
/// Walking the cell ranges examines about 3.5 candidates for every neighbour (2-D, cells of
/// the support `2h`), inside the pair loop. A sweep over the list does none of that.
///
/// Fluid neighbours are stored as bit masks over the candidates of the grid walk: bit `k`
/// of the masks of particle `i` says whether the `k`-th candidate of its row ranges
/// ([`CellGrid::for_each_range`], each range padded to whole `Mask` words) is inside the
/// radius. That is about 3 words of 32 bits per particle in 2-D instead of 4 bytes for
/// each of about 20 neighbours, and a sweep recovers the indices in the grid walk's own
/// order, so its sums are bitwise those of a sweep over the grid. Wall neighbours, a few
/// particles near the walls, are stored as indices.
///
/// Particles are grouped in blocks of `block` (a power of two) consecutive indices, each with its own
/// buffers, so the parallel build writes each block independently and the buffers keep
/// their capacity from one evaluation to the next.
///
/// Verlet lists: the lists keep the positions they were built from ([`BuiltAt`]). Built
/// with a radius `support + skin`, they hold every pair that is inside the support as long
/// as no point has moved more than `skin/2` since ([`NeighbourList::covers`]); the sweeps
/// then keep reading them and drop the listed pairs that are outside the support now.
#[derive(Clone, Debug)]
pub struct NeighbourList<const D: usize> {
    block: usize,
    blocks: Vec<ListBlock>,
    built: BuiltAt<D>,
}

impl<const D: usize> Default for NeighbourList<D> {
    fn default() -> Self {
        Self {
            block: 1,
            blocks: Vec::new(),
            built: BuiltAt::default(),
        }
    }
}

/// The positions neighbour lists were built from, as the lists keep them (and a
/// checkpoint stores them, to build the same lists again).
///
/// Fluid positions are `f32` offsets from the fluid grid's origin: 8 bytes per particle in
/// 2-D instead of 16. Each offset is rounded so that `origin + offset` lies in the grid
/// cell of the exact position (nudged by an `f32` ulp where rounding would carry it into
/// the next cell), because the masks are read with that cell. The rounding moves a
/// position by at most `slack` (about 1e-7 of the grid's extent), which
/// [`NeighbourList::covers`] adds to every displacement. Walls, a few particles, keep
/// `f64` positions.
#[derive(Clone, Debug, PartialEq)]
pub struct BuiltAt<const D: usize> {
    /// Fluid positions, as offsets from `origin` (m).
    pub x: Vec<Vector<D, f32>>,
    /// Origin of the offsets: the fluid grid's (m).
    pub origin: Vector<D>,
    /// The fluid grid's cells along each axis.
    pub dims: [usize; D],
    /// Largest distance between a stored fluid position and the exact one (m).
    pub slack: Real,
    /// Wall positions (m).
    pub wall_x: Vec<Vector<D>>,
}

impl<const D: usize> Default for BuiltAt<D> {
    fn default() -> Self {
        Self {
            x: Vec::new(),
            origin: Vector::zero(),
            dims: [1; D],
            slack: 0.0,
            wall_x: Vec::new(),
        }
    }
}

impl<const D: usize> BuiltAt<D> {
    /// Fluid position `i` (m): `origin + x[i]`, formed as the sweeps form it.
    #[inline(always)]
    pub fn position(&self, i: usize) -> Vector<D> {
        widen(&self.origin, &self.x[i])
    }
    /// Every fluid position (m).
    pub fn positions(&self) -> Vec<Vector<D>> {
        self.x.iter().map(|o| widen(&self.origin, o)).collect()
    }
}

/// `sqrt(max_i d2(a_i, b_i))` over two slices of the same length, in parallel: a zip that
/// the compiler vectorises (the lists' displacement test runs at every evaluation), on the
/// arithmetic path ([`crate::arch`]; `d2` is inlined into it). The maximum is the same
/// for any grouping.
#[inline(always)]
fn largest_distance<A: Sync, B: Sync>(
    a: &[A],
    b: &[B],
    d2: impl Fn(&A, &B) -> Real + Sync + Send,
) -> Real {
    const GROUP: usize = 4096;
    assert_eq!(a.len(), b.len());
    a.par_chunks(GROUP)
        .zip(b.par_chunks(GROUP))
        .map(|(a, b)| {
            arch::dispatch(
                #[inline(always)]
                || a.iter().zip(b).map(|(a, b)| d2(a, b)).fold(0.0, Real::max),
            )
        })
        .reduce(|| 0.0, Real::max)
        .sqrt()
}

/// `origin + offset` in `f64`.
#[inline(always)]
fn widen<const D: usize>(origin: &Vector<D>, offset: &Vector<D, f32>) -> Vector<D> {
    Vector(std::array::from_fn(|k| origin[k] + offset[k] as Real))
}

/// A word of neighbour bits. 32 bits rather than 64: a row range holds about 27 candidates
/// in 2-D (three cells of `2.1 h`), so most ranges take one 32-bit word where they took one
/// of 64 bits (the heap of `cases/bench_dambreak.toml` fell by 13 B per fluid particle;
/// 3-D: about 80 candidates, 3 words of 32 bits instead of 2 of 64). The walk reads the
/// same bits in the same order either way.
type Mask = u32;

/// Bits in a [`Mask`].
const MASK_BITS: usize = Mask::BITS as usize;

/// Lists of one block of particles: particle `k` of the block has the fluid masks
/// `words[mask_start[k]..mask_start[k+1]]` and the wall neighbours
/// `walls[wall_start[k]..wall_start[k+1]]`.
#[derive(Clone, Debug, Default)]
struct ListBlock {
    mask_start: Vec<u32>,
    words: Vec<Mask>,
    wall_start: Vec<u32>,
    walls: Vec<u32>,
}

/// Drops the growth slack of a reused buffer beyond a quarter of its length (the
/// capacity doubles as it grows): memory per particle.
fn trim<T>(v: &mut Vec<T>) {
    let n = v.len();
    if v.capacity() > n + n / 4 {
        v.shrink_to(n + n / 8);
    }
}

impl<const D: usize> NeighbourList<D> {
    /// Rebuilds the lists of the `fluid` points (gridded by `fluid_grid`) against the
    /// fluid itself and the `wall` points (gridded by `wall_grid`): every point closer than
    /// `radius` (at most the cell size), except the particle itself and any point at
    /// distance zero, which no kernel gradient can act along. Sweeps must read the fluid
    /// masks with the same `fluid_grid`. The positions are kept (see
    /// [`NeighbourList::covers`]).
    pub fn rebuild(
        &mut self,
        block: usize,
        fluid: &[Vector<D>],
        fluid_grid: &CellGrid<D>,
        wall: &[Vector<D>],
        wall_grid: &CellGrid<D>,
        radius: Real,
    ) {
        assert!(block.is_power_of_two(), "block size must be a power of two");
        debug_assert!(radius <= fluid_grid.cell * (1.0 + 1e-12));
        let nblocks = fluid.len().div_ceil(block);
        self.block = block;
        self.blocks.resize_with(nblocks, ListBlock::default);
        self.blocks.truncate(nblocks);
        let r2 = radius * radius;
        self.blocks.par_iter_mut().enumerate().for_each(|(b, lb)| {
            // on the arithmetic path (`crate::arch`), `masks` and `within` inlined into it
            arch::dispatch(
                #[inline(always)]
                || {
                    lb.mask_start.clear();
                    lb.words.clear();
                    lb.wall_start.clear();
                    lb.walls.clear();
                    let first = b * block;
                    let last = (first + block).min(fluid.len());
                    // exactly `block + 1` offsets: growth by doubling would double them
                    lb.mask_start.reserve_exact(last - first + 1);
                    lb.wall_start.reserve_exact(last - first + 1);
                    for x in &fluid[first..last] {
                        lb.mask_start.push(lb.words.len() as u32);
                        masks(x, fluid_grid, fluid, r2, &mut lb.words);
                        lb.wall_start.push(lb.walls.len() as u32);
                        within(x, wall_grid, wall, r2, &mut lb.walls);
                    }
                    lb.mask_start.push(lb.words.len() as u32);
                    lb.wall_start.push(lb.walls.len() as u32);
                    trim(&mut lb.words);
                    trim(&mut lb.walls);
                },
            )
        });
        let b = &mut self.built;
        b.origin = fluid_grid.origin;
        b.dims = fluid_grid.dims;
        b.x.clear();
        b.x.par_extend(fluid.par_iter().map(|x| fluid_grid.offset_of(x)));
        let origin = b.origin;
        b.slack = largest_distance(fluid, &b.x, |x, o| (*x - widen(&origin, o)).norm2());
        b.wall_x.clear();
        b.wall_x.extend_from_slice(wall);
    }

    /// Whether lists built with radius `support + skin` still hold every pair of `fluid`
    /// and `wall` closer than `support`: the same numbers of points, and the largest
    /// fluid displacement `d_f` and wall displacement `d_w` since the build with
    /// `2 d_f < skin` and `d_f + d_w < skin` (a pair's separation changes by at most the sum
    /// of its two displacements). `d_f` is measured from the stored positions plus their
    /// rounding `slack` ([`BuiltAt`]). Always false for `skin = 0`, where the lists are
    /// rebuilt at every evaluation. Exact comparisons in `f64`: a margin of `1e-9 skin`
    /// covers the rounding of the displacements.
    pub fn covers(&self, fluid: &[Vector<D>], wall: &[Vector<D>], skin: Real) -> bool {
        let b = &self.built;
        if fluid.len() != b.x.len() || wall.len() != b.wall_x.len() || skin <= 0.0 {
            return false;
        }
        let origin = b.origin;
        let d_f = largest_distance(fluid, &b.x, |x, o| (*x - widen(&origin, o)).norm2()) + b.slack;
        let d_w = largest_distance(wall, &b.wall_x, |x, then| (*x - *then).norm2());
        let budget = skin * (1.0 - 1e-9);
        2.0 * d_f < budget && d_f + d_w < budget
    }

    /// The positions the lists were built from.
    pub fn built_at(&self) -> &BuiltAt<D> {
        &self.built
    }

    /// Lists built again from a checkpoint's [`BuiltAt`] (`fluid` its positions, gridded
    /// by `fluid_grid` over the same cells as then, [`CellGrid::build_in`]): the same
    /// offsets, and the slack of the original build, so that [`NeighbourList::covers`]
    /// decides as it would have. The masks are rebuilt from the stored positions and can
    /// differ from the original ones only for pairs within `slack` of the radius, which
    /// are outside the support while the lists cover. `None` if the offsets do not come
    /// out the same.
    pub fn restore(
        block: usize,
        built: &BuiltAt<D>,
        fluid: &[Vector<D>],
        fluid_grid: &CellGrid<D>,
        wall_grid: &CellGrid<D>,
        radius: Real,
    ) -> Option<Self> {
        let mut list = NeighbourList::default();
        list.rebuild(block, fluid, fluid_grid, &built.wall_x, wall_grid, radius);
        if list.built.x != built.x || list.built.origin != built.origin {
            return None;
        }
        list.built.slack = built.slack;
        Some(list)
    }

    /// Block size the lists were built with.
    pub fn block(&self) -> usize {
        self.block
    }

    /// The particles that have listed wall neighbours, each with them (in index order,
    /// blocks in parallel): a scan of the lists' offsets, without a per-particle lookup of
    /// the others.
    pub fn with_walls(&self) -> impl ParallelIterator<Item = (usize, &[u32])> + '_ {
        self.blocks
            .par_iter()
            .enumerate()
            .flat_map_iter(move |(c, b)| {
                b.wall_start
                    .windows(2)
                    .enumerate()
                    .filter(|(_, s)| s[1] > s[0])
                    .map(move |(k, s)| (c * self.block + k, &b.walls[s[0] as usize..s[1] as usize]))
            })
    }

    /// Number of particles listed.
    pub fn len(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| b.mask_start.len().saturating_sub(1))
            .sum()
    }

    /// Whether no particle is listed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Calls `f(j)` for every listed fluid neighbour `j` of particle `i` (gridded by
    /// `grid`, the grid the lists were built with), in the grid walk's order.
    #[inline(always)]
    pub fn for_each_fluid(&self, i: usize, grid: &CellGrid<D>, mut f: impl FnMut(usize)) {
        // block is a power of two: a shift and a mask, not two integer divisions per call
        let b = &self.blocks[i >> self.block.trailing_zeros()];
        let k = i & (self.block - 1);
        let words = &b.words[b.mask_start[k] as usize..b.mask_start[k + 1] as usize];
        let mut w = 0;
        // the cells around the position of the build, which the masks are over
        grid.for_each_range(
            &self.built.position(i),
            #[inline(always)]
            |first, last| {
                for base in (first..last).step_by(MASK_BITS) {
                    let mut m = words[w];
                    w += 1;
                    while m != 0 {
                        let idx = base + m.trailing_zeros() as usize;
                        m &= m - 1;
                        f(if grid.sorted {
                            idx
                        } else {
                            grid.order[idx] as usize
                        });
                    }
                }
            },
        );
        debug_assert_eq!(w, words.len(), "lists built with another grid");
    }

    /// Listed wall neighbours of particle `i`, in the wall grid's order.
    #[inline(always)]
    pub fn walls(&self, i: usize) -> &[u32] {
        // block is a power of two: a shift and a mask, not two integer divisions per call
        let b = &self.blocks[i >> self.block.trailing_zeros()];
        let k = i & (self.block - 1);
        &b.walls[b.wall_start[k] as usize..b.wall_start[k + 1] as usize]
    }

    /// Total number of listed pairs (fluid-fluid, fluid-wall).
    pub fn pairs(&self) -> (usize, usize) {
        self.blocks.iter().fold((0, 0), |n, b| {
            let fluid: u32 = b.words.iter().map(|m| m.count_ones()).sum();
            (n.0 + fluid as usize, n.1 + b.walls.len())
        })
    }

    /// Bytes held by the lists (their capacity).
    pub fn bytes(&self) -> usize {
        self.blocks
            .iter()
            .map(|b| {
                4 * (b.mask_start.capacity() + b.wall_start.capacity() + b.walls.capacity())
                    + size_of::<Mask>() * b.words.capacity()
            })
            .sum()
    }
}

/// Appends to `out` the masks of the candidates around `x` (one bit per candidate of each
/// row range, ranges padded to whole words) that are closer than `sqrt(r2)` and not at
/// distance zero. `x` and `r2` are copied in as values so that they stay in registers.
#[inline(always)]
fn masks<const D: usize>(
    x: &Vector<D>,
    grid: &CellGrid<D>,
    points: &[Vector<D>],
    r2: Real,
    out: &mut Vec<Mask>,
) {
    let x = *x;
    let periodic = *grid.periodic();
    let near = move |p: &Vector<D>| {
        let d2 = periodic.image(x - *p).norm2();
        d2 < r2 && d2 != 0.0
    };
    grid.for_each_range(
        &x,
        #[inline(always)]
        |first, last| {
            for base in (first..last).step_by(MASK_BITS) {
                let end = (base + MASK_BITS).min(last);
                let mut m: Mask = 0;
                if grid.sorted {
                    for (k, p) in points[base..end].iter().enumerate() {
                        m |= (near(p) as Mask) << k;
                    }
                } else {
                    for (k, &j) in grid.order[base..end].iter().enumerate() {
                        m |= (near(&points[j as usize]) as Mask) << k;
                    }
                }
                out.push(m);
            }
        },
    );
}

/// Appends to `out` the points of `points` (gridded by `grid`) with `0 < |x - x_j|^2 < r2`,
/// in the grid's order.
///
/// `x` and `r2` are copied into the loops as values: behind references, the stores to `out`
/// could alias them and they would be reloaded for every candidate. The accept/reject test
/// stays a branch: neighbouring particles see nearly the same candidates, so it predicts
/// well, and a branch-free version (write every index, advance the fill count by the test)
/// is about three times slower: its stores form a chain of dependent fill counts.
#[inline(always)]
fn within<const D: usize>(
    x: &Vector<D>,
    grid: &CellGrid<D>,
    points: &[Vector<D>],
    r2: Real,
    out: &mut Vec<u32>,
) {
    let x = *x;
    let periodic = *grid.periodic();
    let near = move |p: &Vector<D>| {
        let d2 = periodic.image(x - *p).norm2();
        d2 < r2 && d2 != 0.0
    };
    grid.for_each_range(
        &x,
        #[inline(always)]
        |first, last| {
            if grid.sorted {
                for (k, p) in points[first..last].iter().enumerate() {
                    if near(p) {
                        out.push((first + k) as u32);
                    }
                }
            } else {
                for &j in &grid.order[first..last] {
                    if near(&points[j as usize]) {
                        out.push(j);
                    }
                }
            }
        },
    );
}

/// Bounding box of a point set (a unit box at the origin for an empty set).
fn bounds<const D: usize>(points: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    if points.is_empty() {
        return (Vector::zero(), Vector::splat(1.0));
    }
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (SplitMix64) so the tests need no RNG crate.
    pub(crate) struct Rng(u64);
    impl Rng {
        pub fn new(seed: u64) -> Self {
            Rng(seed)
        }
        pub fn uniform(&mut self) -> Real {
            self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            z ^= z >> 31;
            (z >> 11) as Real / (1u64 << 53) as Real
        }
    }

    fn brute<const D: usize>(pts: &[Vector<D>], x: &Vector<D>, r: Real) -> Vec<usize> {
        (0..pts.len())
            .filter(|&j| (*x - pts[j]).norm2() < r * r)
            .collect()
    }

    /// The grid's neighbour sets against brute force, for the points as given and for the
    /// same points in cell order, whose grid keeps no order (the walks over index ranges).
    fn compare<const D: usize>(pts: &[Vector<D>], radius: Real) {
        let g = CellGrid::build(pts, radius);
        let sorted: Vec<Vector<D>> = g.order().iter().map(|&k| pts[k as usize]).collect();
        let gs = CellGrid::build(&sorted, radius);
        assert!(!g.is_sorted() && gs.is_sorted() && gs.order().is_empty());
        for (pts, g) in [(pts, &g), (&sorted[..], &gs)] {
            let mut total = 0;
            for x in pts {
                let mut a = g.neighbours_of(pts, x, radius);
                a.sort_unstable();
                let b = brute(pts, x, radius);
                total += b.len();
                assert_eq!(a, b, "neighbour sets differ at {:?}", x);
            }
            assert!(total > pts.len(), "test must exercise real neighbours");
        }
    }

    #[test]
    fn random_points_match_brute_force_2d_3d() {
        let mut rng = Rng::new(7);
        let p2: Vec<Vector<2>> = (0..1500)
            .map(|_| Vector([rng.uniform() * 1.3 - 0.2, rng.uniform() * 0.7]))
            .collect();
        compare(&p2, 0.06);
        let p3: Vec<Vector<3>> = (0..1500)
            .map(|_| {
                Vector([
                    rng.uniform(),
                    rng.uniform() * 0.5,
                    rng.uniform() * 0.8 - 3.0,
                ])
            })
            .collect();
        compare(&p3, 0.15);
    }

    /// Nearest-image neighbours by brute force.
    fn brute_periodic<const D: usize>(
        per: &Periodic<D>,
        pts: &[Vector<D>],
        x: &Vector<D>,
        r: Real,
    ) -> Vec<usize> {
        (0..pts.len())
            .filter(|&j| per.separation(x, &pts[j]).norm2() < r * r)
            .collect()
    }

    /// Random points in a box periodic along some axes (points up to a few per cent of a
    /// cell outside the faces, as between list builds): the grid walk, and the lists with
    /// a skin (fluid and walls), find exactly the nearest-image neighbours of brute force,
    /// with periods of 3 cells (every cell of the walk distinct) and of a fractional
    /// number of cells (the last cell wider).
    #[test]
    fn periodic_grids_and_lists_match_brute_force_2d_3d() {
        fn check<const D: usize>(lo: [Real; D], hi: [Real; D], axes: &[usize], r: Real) {
            let per = Periodic::new(Vector(lo), Vector(hi), axes);
            let mut rng = Rng::new(11 + D as u64);
            let pts: Vec<Vector<D>> = (0..1200)
                .map(|_| {
                    Vector(std::array::from_fn(|k| {
                        let u = rng.uniform() * 1.04 - 0.02;
                        lo[k] + u * (hi[k] - lo[k])
                    }))
                })
                .collect();
            let g = CellGrid::build_periodic(&pts, r, per);
            let mut total = 0;
            for x in &pts {
                let mut a = g.neighbours_of(&pts, x, r);
                a.sort_unstable();
                let b = brute_periodic(&per, &pts, x, r);
                total += b.len();
                assert_eq!(a, b, "neighbour sets differ at {x:?}");
            }
            assert!(total > 4 * pts.len(), "too few neighbours: {total}");
            // lists with a skin, the fluid against itself and against a wall set
            let skin = 0.1 * r;
            let wall: Vec<Vector<D>> = pts
                .iter()
                .step_by(7)
                .map(|p| per.wrap(&(*p + Vector::splat(0.37 * r))))
                .collect();
            let fluid: Vec<Vector<D>> = pts.iter().map(|p| per.wrap(p)).collect();
            let gf = CellGrid::build_periodic(&fluid, r + skin, per);
            let gw = CellGrid::build_periodic(&wall, r + skin, per);
            let mut list = NeighbourList::default();
            list.rebuild(64, &fluid, &gf, &wall, &gw, r + skin);
            let mut rng = Rng::new(3);
            let now: Vec<Vector<D>> = fluid
                .iter()
                .map(|p| *p + Vector(std::array::from_fn(|_| (rng.uniform() - 0.5) * 0.6 * skin)))
                .collect();
            assert!(list.covers(&now, &wall, skin));
            for (i, xi) in now.iter().enumerate() {
                let mut v = Vec::new();
                list.for_each_fluid(i, &gf, |j| {
                    if j != i && per.separation(xi, &now[j]).norm2() < r * r {
                        v.push(j)
                    }
                });
                v.sort_unstable();
                let want: Vec<usize> = brute_periodic(&per, &now, xi, r)
                    .into_iter()
                    .filter(|&j| j != i)
                    .collect();
                assert_eq!(v, want, "listed fluid neighbours of {i}");
                let mut w: Vec<usize> = list
                    .walls(i)
                    .iter()
                    .map(|&w| w as usize)
                    .filter(|&w| per.separation(xi, &wall[w]).norm2() < r * r)
                    .collect();
                w.sort_unstable();
                assert_eq!(w, brute_periodic(&per, &wall, xi, r), "walls of {i}");
            }
        }
        check::<2>([0.0, -0.2], [0.34, 0.4], &[0], 0.1);
        check::<2>([0.0, 0.0], [0.37, 0.345], &[0, 1], 0.1);
        check::<2>([-1.0, 0.0], [-0.5, 0.35], &[1], 0.1);
        check::<3>([0.0, 0.0, 0.0], [0.35, 0.34, 0.42], &[0, 1, 2], 0.1);
        check::<3>([0.0, 0.0, 0.0], [0.5, 0.3, 0.34], &[2], 0.1);
    }

    /// Lattice points with the radius an exact multiple of the spacing put many points on
    /// cell faces and exactly at distance `radius`: the strict `<` must be honoured.
    #[test]
    fn lattice_points_on_cell_edges_match_brute_force_2d_3d() {
        let dx = 0.1;
        let p2: Vec<Vector<2>> = (0..30 * 20)
            .map(|k| Vector([(k % 30) as Real * dx, (k / 30) as Real * dx]))
            .collect();
        compare(&p2, 2.0 * dx);
        let p3: Vec<Vector<3>> = (0..10 * 9 * 8)
            .map(|k| {
                Vector([
                    (k % 10) as Real * dx,
                    ((k / 10) % 9) as Real * dx,
                    (k / 90) as Real * dx,
                ])
            })
            .collect();
        compare(&p3, 2.0 * dx);
    }

    #[test]
    fn query_far_outside_the_grid_finds_nothing() {
        let pts = vec![Vector([0.0, 0.0]), Vector([0.05, 0.0])];
        let g = CellGrid::build(&pts, 0.1);
        assert!(g.neighbours_of(&pts, &Vector([50.0, -3.0]), 0.1).is_empty());
        let empty: Vec<Vector<2>> = vec![];
        let g = CellGrid::build(&empty, 0.1);
        assert!(g.neighbours_of(&empty, &Vector([0.0, 0.0]), 0.1).is_empty());
    }

    #[test]
    fn order_is_a_permutation_grouped_by_cell() {
        let mut rng = Rng::new(3);
        let pts: Vec<Vector<2>> = (0..500)
            .map(|_| Vector([rng.uniform(), rng.uniform()]))
            .collect();
        let g = CellGrid::build(&pts, 0.1);
        let mut o = g.order().to_vec();
        o.sort_unstable();
        assert_eq!(o, (0..500u32).collect::<Vec<_>>());
        let cells: Vec<usize> = g
            .order()
            .iter()
            .map(|&k| g.cell_index(&pts[k as usize]))
            .collect();
        assert!(cells.windows(2).all(|w| w[0] <= w[1]));
    }

    /// Points of `pts` near `x` as the grid finds them, in its order, without `x` itself.
    fn expected<const D: usize>(
        g: &CellGrid<D>,
        pts: &[Vector<D>],
        x: &Vector<D>,
        r: Real,
    ) -> Vec<u32> {
        g.neighbours_of(pts, x, r)
            .into_iter()
            .filter(|&j| (*x - pts[j]).norm2() != 0.0)
            .map(|j| j as u32)
            .collect()
    }

    /// The lists hold exactly the neighbours the grid walk finds, in its order, for
    /// unsorted and sorted fluid, a separate wall set, and blocks that do not divide the
    /// particle count; rebuilding into used buffers gives the same lists.
    fn check_lists<const D: usize>(fluid: &[Vector<D>], wall: &[Vector<D>], r: Real) {
        let g = CellGrid::build(fluid, r);
        let sorted: Vec<Vector<D>> = g.order().iter().map(|&k| fluid[k as usize]).collect();
        let gs = CellGrid::build(&sorted, r);
        assert!(gs.is_sorted() && !g.is_sorted(), "both walks are exercised");
        let gw = CellGrid::build(wall, r);
        let mut list = NeighbourList::default();
        for (pts, grid) in [(fluid, &g), (&sorted[..], &gs)] {
            for block in [8, 512] {
                list.rebuild(block, pts, grid, wall, &gw, r);
                assert_eq!(list.len(), pts.len());
                let (mut nf, mut nw) = (0, 0);
                for (i, x) in pts.iter().enumerate() {
                    let mut f = Vec::new();
                    list.for_each_fluid(i, grid, |j| f.push(j as u32));
                    let w = list.walls(i);
                    assert_eq!(f, expected(grid, pts, x, r), "fluid list of {i}");
                    assert_eq!(w, &expected(&gw, wall, x, r)[..], "wall list of {i}");
                    nf += f.len();
                    nw += w.len();
                }
                assert_eq!(list.pairs(), (nf, nw));
                assert!(nf > 4 * pts.len() && nw > 0, "real neighbours: {nf} {nw}");
            }
        }
        // the trimmed buffers keep at most a quarter of slack; the starts (2 per
        // particle) may have doubled
        let words: usize = fluid
            .iter()
            .map(|x| {
                let mut n = 0;
                gs.for_each_range(x, |a, b| n += (b - a).div_ceil(MASK_BITS));
                n
            })
            .sum();
        let (_, nw) = list.pairs();
        let blocks = fluid.len().div_ceil(512);
        let bound =
            size_of::<Mask>() * words * 5 / 4 + 4 * (nw * 5 / 4 + 4 * fluid.len() + 16 * blocks);
        assert!(list.bytes() <= bound, "{} > {bound}", list.bytes());
    }

    #[test]
    fn neighbour_lists_match_the_grid_walk_2d_3d() {
        let mut rng = Rng::new(11);
        let f2: Vec<Vector<2>> = (0..1200)
            .map(|_| Vector([rng.uniform(), rng.uniform() * 0.6]))
            .collect();
        let w2: Vec<Vector<2>> = (0..100)
            .map(|k| Vector([k as Real * 0.01, -0.01]))
            .collect();
        check_lists(&f2, &w2, 0.05);
        let f3: Vec<Vector<3>> = (0..1500)
            .map(|_| Vector([rng.uniform(), rng.uniform() * 0.5, rng.uniform() * 0.5]))
            .collect();
        let w3: Vec<Vector<3>> = (0..400)
            .map(|k| Vector([(k % 20) as Real * 0.05, (k / 20) as Real * 0.025, -0.02]))
            .collect();
        check_lists(&f3, &w3, 0.12);
    }

    /// Verlet lists: built with radius `r + skin` over cells of `r + skin`, after every
    /// point moved by up to `0.49 skin` ([`NeighbourList::covers`] holds), the listed pairs
    /// closer than `r` now are exactly the pairs closer than `r` now (brute force), and the
    /// grid's walk still finds them all; one point moved by `0.51 skin` fails `covers`,
    /// as does a fluid or wall displacement pair summing past the skin.
    fn check_verlet<const D: usize>(n: usize, r: Real, skin: Real) {
        let mut rng = Rng::new(7 + D as u64);
        let cube = |rng: &mut Rng| Vector::<D>(std::array::from_fn(|_| rng.uniform() * 0.4));
        let built: Vec<Vector<D>> = (0..n).map(|_| cube(&mut rng)).collect();
        let wall_built: Vec<Vector<D>> = (0..n / 10).map(|_| cube(&mut rng)).collect();
        let cell = r + skin;
        let g = CellGrid::build(&built, cell);
        let gw = CellGrid::build(&wall_built, cell);
        let mut list = NeighbourList::default();
        list.rebuild(64, &built, &g, &wall_built, &gw, cell);
        let jiggle = |pts: &[Vector<D>], rng: &mut Rng, amp: Real| -> Vec<Vector<D>> {
            pts.iter()
                .map(|x| {
                    let d = Vector::<D>(std::array::from_fn(|_| rng.uniform() - 0.5));
                    *x + d * (amp / d.norm2().sqrt().max(1e-12))
                })
                .collect()
        };
        let now = jiggle(&built, &mut rng, 0.49 * skin);
        let wall_now = jiggle(&wall_built, &mut rng, 0.01 * skin);
        assert!(list.covers(&now, &wall_now, skin));
        let near = |x: &Vector<D>, y: &Vector<D>| {
            let d2 = (*x - *y).norm2();
            d2 < r * r && d2 != 0.0
        };
        let mut pairs = 0;
        for (i, x) in now.iter().enumerate() {
            let mut listed = Vec::new();
            list.for_each_fluid(i, &g, |j| {
                if near(x, &now[j]) {
                    listed.push(j)
                }
            });
            listed.sort_unstable();
            let brute: Vec<usize> = (0..n).filter(|&j| near(x, &now[j])).collect();
            assert_eq!(listed, brute, "fluid neighbours of {i}");
            let mut walls: Vec<usize> = list.walls(i).iter().map(|&w| w as usize).collect();
            walls.retain(|&w| near(x, &wall_now[w]));
            walls.sort_unstable();
            let brute: Vec<usize> = (0..wall_now.len())
                .filter(|&w| near(x, &wall_now[w]))
                .collect();
            assert_eq!(walls, brute, "wall neighbours of {i}");
            let mut from_grid = g.neighbours_of(&now, x, r);
            from_grid.retain(|&j| j != i && near(x, &now[j]));
            from_grid.sort_unstable();
            assert_eq!(from_grid, listed, "grid walk of {i}");
            pairs += listed.len();
        }
        assert!(pairs > 4 * n, "real neighbours: {pairs}");
        let mut far = now.clone();
        far[n / 2] = built[n / 2] + Vector::splat(0.51 * skin / (D as Real).sqrt());
        assert!(!list.covers(&far, &wall_now, skin));
        let wall_far = jiggle(&wall_built, &mut rng, 0.52 * skin);
        assert!(!list.covers(&now, &wall_far, skin));
        assert!(
            !list.covers(&now[1..], &wall_now, skin),
            "a particle removed"
        );
        assert!(
            !list.covers(&built, &wall_built, 0.0),
            "no skin: always rebuilt"
        );
    }

    #[test]
    fn verlet_lists_hold_every_pair_within_half_the_skin_2d_3d() {
        check_verlet::<2>(1500, 0.03, 0.006);
        check_verlet::<3>(2000, 0.06, 0.01);
    }

    /// The lists' `f32` positions lie in the cells of the exact ones, also for points a
    /// few `f64` ulps from a cell face (where rounding to `f32` alone would cross it),
    /// within `slack` of them, and `slack` is an `f32` ulp of the extent at most.
    #[test]
    fn stored_positions_stay_in_their_cells() {
        let cell = 0.1;
        let mut pts = Vec::new();
        for k in 1..40 {
            let face = 0.3 + k as Real * cell;
            for d in [-3.0, -1.0, 0.0, 1.0, 3.0] {
                let x = face + d * face * Real::EPSILON;
                pts.push(Vector([x, 1.7 - x / 3.0]));
            }
        }
        let g = CellGrid::build(&pts, cell);
        let none: Vec<Vector<2>> = vec![];
        let mut list = NeighbourList::default();
        list.rebuild(64, &pts, &g, &none, &CellGrid::build(&none, cell), cell);
        let b = list.built_at();
        let mut moved: Real = 0.0;
        let mut crossing = 0;
        for (i, x) in pts.iter().enumerate() {
            assert_eq!(g.coords(&b.position(i)), g.coords(x), "point {i}");
            moved = moved.max((b.position(i) - *x).norm2().sqrt());
            let rounded = Vector(std::array::from_fn(|k| {
                b.origin[k] + (x[k] - b.origin[k]) as f32 as Real
            }));
            crossing += (g.coords(&rounded) != g.coords(x)) as usize;
        }
        assert!(crossing > 0, "some points need the nudge");
        assert_eq!(b.slack, moved);
        let extent = 40.0 * cell;
        assert!(
            b.slack <= 2.0 * extent * f32::EPSILON as Real,
            "{}",
            b.slack
        );
    }

    /// Lists built again from what they store ([`NeighbourList::restore`] over
    /// [`CellGrid::build_in`]) visit the same pairs within the support, in the same order,
    /// and decide [`NeighbourList::covers`] as the original lists do.
    #[test]
    fn restored_lists_are_the_built_ones() {
        let (r, skin) = (0.03, 0.006);
        let cell = r + skin;
        let mut rng = Rng::new(5);
        let pts: Vec<Vector<2>> = (0..1500)
            .map(|_| Vector([rng.uniform() * 0.4 + 2.0, rng.uniform() * 0.4]))
            .collect();
        let wall: Vec<Vector<2>> = (0..60)
            .map(|k| Vector([2.0 + k as Real * 0.007, -0.005]))
            .collect();
        let g = CellGrid::build(&pts, cell);
        let gw = CellGrid::build(&wall, cell);
        let mut list = NeighbourList::default();
        list.rebuild(64, &pts, &g, &wall, &gw, cell);
        let b = list.built_at().clone();
        let x = b.positions();
        let g2 = CellGrid::build_in(&x, cell, b.origin, b.dims, Periodic::none());
        let back = NeighbourList::restore(64, &b, &x, &g2, &gw, cell).expect("same offsets");
        assert_eq!(back.built_at(), &b);
        let now: Vec<Vector<2>> = pts
            .iter()
            .map(|p| *p + Vector([0.3 * skin, -0.2 * skin]))
            .collect();
        for (i, xi) in now.iter().enumerate() {
            let within = |l: &NeighbourList<2>, g: &CellGrid<2>| {
                let mut v = Vec::new();
                l.for_each_fluid(i, g, |j| {
                    if (*xi - now[j]).norm2() < r * r {
                        v.push(j)
                    }
                });
                let w: Vec<u32> = l
                    .walls(i)
                    .iter()
                    .copied()
                    .filter(|&w| (*xi - wall[w as usize]).norm2() < r * r)
                    .collect();
                (v, w)
            };
            assert_eq!(within(&list, &g), within(&back, &g2), "neighbours of {i}");
        }
        for d in [0.49, 0.499_999, 0.5] {
            let mut moved = pts.clone();
            moved[7][0] += d * skin;
            assert_eq!(
                list.covers(&moved, &wall, skin),
                back.covers(&moved, &wall, skin),
                "moved by {d} skin"
            );
        }
    }

    #[test]
    fn coincident_points_are_not_listed() {
        let pts = vec![Vector([0.0, 0.0]), Vector([0.0, 0.0]), Vector([0.03, 0.0])];
        let g = CellGrid::build(&pts, 0.1);
        let none: Vec<Vector<2>> = vec![];
        let gw = CellGrid::build(&none, 0.1);
        let mut list = NeighbourList::default();
        list.rebuild(512, &pts, &g, &none, &gw, 0.1);
        let of = |i: usize| {
            let mut f = Vec::new();
            list.for_each_fluid(i, &g, |j| f.push(j));
            f
        };
        assert_eq!(of(0), vec![2]);
        assert_eq!(of(2).len(), 2);
        assert!(list.walls(0).is_empty());
    }
}
