//! Domain decomposition for runs on several processes: the cells of the neighbour grid
//! ordered along a Morton (Z-order) space-filling curve, cut into contiguous ranges of
//! near-equal cost, one per rank, and the halo of each range.
//!
//! The curve keeps each range compact (a range of a Z-order curve is a union of few
//! aligned blocks), so a rank's halo, the cells next to its own that another rank owns,
//! stays close to the surface of a box of the same volume. The cost of a cell is what the
//! pair loops spend on it, the pairs its particles interact with (the lengths of their
//! neighbour lists), not its particle count: a cell at a free surface or a wall holds
//! fewer pairs than one in the bulk.
//!
//! Cells are numbered as in [`crate::neighbours::CellGrid`]: coordinates `c[k] <
//! dims[k]`, linear index `c[0] + dims[0] (c[1] + dims[1] c[2])`. The cell size is the
//! kernel support plus the lists' skin, so every neighbour of a particle lies in its cell
//! or in the `3^D - 1` cells around it, and those cells are all a rank needs beyond its
//! own ([`Decomposition::halo`]).

use crate::periodic::Periodic;

/// The imbalance (the largest range's cost over the mean) above which a decomposition is
/// cut again: 10 %. A step waits for the slowest rank, so an imbalance `I` costs every
/// step `I - 1` of its balanced time; a new cut costs about one step (the particles that
/// change rank migrate once, the lists are built again, which they are every 10 to 30
/// steps anyway). Checked at each list build, a new cut at `I = 1.1` repays itself within
/// ten steps, and below that bound the cost curve's own noise between list builds
/// (a few percent as particles cross cell faces) would trigger cuts that gain nothing.
pub const RECUT_IMBALANCE: f64 = 1.1;

/// The Morton key of the cell at coordinates `c`: the bits of the coordinates
/// interleaved, the first axis in the lowest bit. Coordinates must be below `2^(64/D)`
/// (`2^32` cells along an axis in 2-D, `2^21` in 3-D).
pub fn morton<const D: usize>(c: [usize; D]) -> u64 {
    let bits = 64 / D;
    let mut key = 0u64;
    for b in 0..bits {
        for (k, &ck) in c.iter().enumerate() {
            key |= (((ck >> b) & 1) as u64) << (b * D + k);
        }
    }
    key
}

/// Boundaries `b[0] = 0 <= b[1] <= ... <= b[n] = costs.len()` of `n` contiguous ranges of
/// `costs` (in curve order): range `r` is `b[r]..b[r + 1]`. Boundary `r` is placed where
/// the running total crosses `r/n` of the whole, on whichever side of the crossing cell
/// is nearer, so that every range's cost is within the largest single cost of the mean.
pub fn cut(costs: &[f64], n: usize) -> Vec<usize> {
    assert!(n > 0, "at least one range");
    let total: f64 = costs.iter().sum();
    let mut bounds = vec![0; n + 1];
    bounds[n] = costs.len();
    let (mut k, mut before) = (0usize, 0.0);
    for (r, b) in bounds.iter_mut().enumerate().take(n).skip(1) {
        let target = total * r as f64 / n as f64;
        // the first cell whose end passes the target
        while k < costs.len() && before + costs[k] < target {
            before += costs[k];
            k += 1;
        }
        // end the range before that cell or after it, whichever lands nearer the target
        if k < costs.len() && (before + costs[k] - target) < (target - before) {
            before += costs[k];
            k += 1;
        }
        *b = k;
    }
    bounds
}

/// The largest range's cost over the mean range cost (1 when balanced); 1 for a total of
/// zero.
pub fn imbalance(costs: &[f64], bounds: &[usize]) -> f64 {
    let n = bounds.len() - 1;
    let sums: Vec<f64> = bounds
        .windows(2)
        .map(|w| costs[w[0]..w[1]].iter().sum())
        .collect();
    let total: f64 = sums.iter().sum();
    if total <= 0.0 {
        return 1.0;
    }
    sums.iter().fold(0.0_f64, |m, &s| m.max(s)) * n as f64 / total
}

/// The cells of a grid of `dims` cut into `ranks` ranges along the Morton curve.
#[derive(Clone, Debug)]
pub struct Decomposition<const D: usize> {
    dims: [usize; D],
    /// The cells' linear indices in curve order.
    curve: Vec<u32>,
    /// `bounds[r]..bounds[r + 1]` is the range of `curve` that rank `r` owns.
    bounds: Vec<usize>,
    /// The owning rank of each cell, by linear index.
    owner: Vec<u32>,
    /// The axes that repeat: the cells around a cell continue across their faces.
    periodic: Periodic<D>,
}

impl<const D: usize> Decomposition<D> {
    /// Cuts the cells of a grid of `dims` into `ranks` ranges of near-equal cost;
    /// `cost(cell)` is the cost of the cell of that linear index.
    pub fn new(
        dims: [usize; D],
        periodic: Periodic<D>,
        ranks: usize,
        cost: impl Fn(usize) -> f64,
    ) -> Self {
        let cells: usize = dims.iter().product();
        assert!(
            cells <= u32::MAX as usize && ranks <= u32::MAX as usize,
            "too many cells or ranks"
        );
        let mut curve: Vec<(u64, u32)> = (0..cells)
            .map(|c| (morton(coordinates(c, dims)), c as u32))
            .collect();
        curve.sort_unstable();
        let curve: Vec<u32> = curve.into_iter().map(|(_, c)| c).collect();
        let mut d = Self {
            dims,
            curve,
            bounds: Vec::new(),
            owner: vec![0; cells],
            periodic,
        };
        d.recut(ranks, cost);
        d
    }

    /// Cuts the curve again for `ranks` ranks with the costs `cost(cell)`.
    pub fn recut(&mut self, ranks: usize, cost: impl Fn(usize) -> f64) {
        let costs = self.curve_costs(&cost);
        self.bounds = cut(&costs, ranks);
        for r in 0..ranks {
            for &c in &self.curve[self.bounds[r]..self.bounds[r + 1]] {
                self.owner[c as usize] = r as u32;
            }
        }
    }

    /// The costs of the cells in curve order.
    fn curve_costs(&self, cost: &impl Fn(usize) -> f64) -> Vec<f64> {
        self.curve.iter().map(|&c| cost(c as usize)).collect()
    }

    /// The imbalance of the current cut under the costs `cost(cell)` (see
    /// [`RECUT_IMBALANCE`]).
    pub fn imbalance(&self, cost: impl Fn(usize) -> f64) -> f64 {
        imbalance(&self.curve_costs(&cost), &self.bounds)
    }

    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The rank that owns the cell of linear index `cell`.
    pub fn owner(&self, cell: usize) -> usize {
        self.owner[cell] as usize
    }

    /// The cells rank `r` owns, in curve order.
    pub fn owned(&self, r: usize) -> &[u32] {
        &self.curve[self.bounds[r]..self.bounds[r + 1]]
    }

    /// The halo of rank `r`: the cells another rank owns that touch one of its own (the
    /// `3^D - 1` cells around it, across periodic faces too), sorted by linear index.
    pub fn halo(&self, r: usize) -> Vec<u32> {
        let mut halo = Vec::new();
        for &c in self.owned(r) {
            self.around(c as usize, |n| {
                if self.owner[n] as usize != r {
                    halo.push(n as u32);
                }
            });
        }
        halo.sort_unstable();
        halo.dedup();
        halo
    }

    /// The ranks other than its owner whose halo holds the cell of linear index `cell`
    /// (the owners of the cells around it), in increasing order: where a particle in that
    /// cell must be sent after every update of its state.
    pub fn sharing_ranks(&self, cell: usize) -> Vec<usize> {
        let own = self.owner[cell];
        let mut ranks = Vec::new();
        self.around(cell, |n| {
            let q = self.owner[n];
            if q != own && !ranks.contains(&(q as usize)) {
                ranks.push(q as usize);
            }
        });
        ranks.sort_unstable();
        ranks
    }

    /// What a rank sends to the others: for particles in the cells `cells` (the rank's
    /// own particles, in its order), `sends[q]` lists the positions in `cells` of those
    /// that rank `q` holds in its halo, in that order (empty for the rank itself and for
    /// ranks that are not neighbours).
    pub fn sends(&self, cells: &[u32]) -> Vec<Vec<u32>> {
        let mut sends = vec![Vec::new(); self.ranks()];
        let mut last: Option<(u32, Vec<usize>)> = None;
        for (i, &c) in cells.iter().enumerate() {
            // particles come in cell order: ask the grid once per cell
            if last.as_ref().is_none_or(|l| l.0 != c) {
                last = Some((c, self.sharing_ranks(c as usize)));
            }
            if let Some((_, ranks)) = &last {
                for &q in ranks {
                    sends[q].push(i as u32);
                }
            }
        }
        sends
    }

    /// Calls `f` with the linear index of every cell in the `3^D` block around `cell`,
    /// `cell` itself included, each once; off the grid along an axis that does not
    /// repeat there is no cell, across a periodic face the walk wraps.
    pub fn around(&self, cell: usize, mut f: impl FnMut(usize)) {
        let c = coordinates(cell, self.dims);
        let mut seen: [usize; 27] = [usize::MAX; 27];
        let mut n_seen = 0;
        'offsets: for m in 0..3usize.pow(D as u32) {
            let mut lin = 0;
            let mut stride = 1;
            let mut code = m;
            for k in 0..D {
                let off = (code % 3) as isize - 1;
                code /= 3;
                let mut ck = c[k] as isize + off;
                let n = self.dims[k] as isize;
                if ck < 0 || ck >= n {
                    if !self.periodic.on(k) {
                        continue 'offsets;
                    }
                    ck = ck.rem_euclid(n);
                }
                lin += ck as usize * stride;
                stride *= self.dims[k];
            }
            // a periodic axis of fewer than three cells meets the same cell twice
            if seen[..n_seen].contains(&lin) {
                continue;
            }
            seen[n_seen] = lin;
            n_seen += 1;
            f(lin);
        }
    }
}

/// The coordinates of the cell of linear index `cell` in a grid of `dims`.
pub fn coordinates<const D: usize>(cell: usize, dims: [usize; D]) -> [usize; D] {
    let mut c = [0; D];
    let mut rest = cell;
    for k in 0..D {
        c[k] = rest % dims[k];
        rest /= dims[k];
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_morton_key_interleaves_the_coordinates_bits() {
        assert_eq!(morton([0b11usize, 0b00]), 0b0101);
        assert_eq!(morton([0b00usize, 0b11]), 0b1010);
        assert_eq!(morton([1usize, 0, 1]), 0b101);
        assert_eq!(morton([0usize, 0, 2]), 0b100_000);
        // a bijection on a 16 x 16 grid
        let mut keys: Vec<u64> = (0..256).map(|c| morton(coordinates(c, [16, 16]))).collect();
        keys.sort_unstable();
        assert_eq!(keys, (0..256).collect::<Vec<u64>>());
    }

    #[test]
    fn the_cut_keeps_every_range_within_the_largest_cost_of_the_mean() {
        // deterministic pseudo-random costs, some cells empty
        let mut s = 12345u64;
        let costs: Vec<f64> = (0..1000)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let v = (s >> 33) % 100;
                if v < 20 {
                    0.0
                } else {
                    v as f64
                }
            })
            .collect();
        let total: f64 = costs.iter().sum();
        let largest = costs.iter().fold(0.0_f64, |m, &c| m.max(c));
        for n in [1, 2, 3, 4, 7, 16, 64] {
            let b = cut(&costs, n);
            assert_eq!((b[0], b[n]), (0, costs.len()));
            assert!(b.windows(2).all(|w| w[0] <= w[1]), "{b:?}");
            for w in b.windows(2) {
                let sum: f64 = costs[w[0]..w[1]].iter().sum();
                assert!(
                    (sum - total / n as f64).abs() <= largest,
                    "{n} ranks: a range of {sum}, mean {}",
                    total / n as f64
                );
            }
            assert!(imbalance(&costs, &b) <= 1.0 + largest * n as f64 / total);
        }
    }

    #[test]
    fn more_ranks_than_cells_leave_some_ranks_empty_but_cover_every_cell() {
        let b = cut(&[1.0, 1.0, 1.0], 5);
        assert_eq!(b.len(), 6);
        assert_eq!((b[0], b[5]), (0, 3));
        assert!(b.windows(2).all(|w| w[0] <= w[1]));
    }

    /// Rank `r`'s own cells and its halo hold every cell that a pair with one particle in
    /// an owned cell can reach (any two points less than a cell apart), checked against
    /// all pairs of cells of 2-D and 3-D grids, periodic or not.
    fn on<const D: usize>(axes: &[usize]) -> Periodic<D> {
        Periodic::new(
            crate::math::Vector::zero(),
            crate::math::Vector::splat(1.0),
            axes,
        )
    }

    #[test]
    fn the_halo_holds_every_cell_within_reach_of_an_owned_cell() {
        fn check<const D: usize>(dims: [usize; D], periodic: Periodic<D>, ranks: usize) {
            let d = Decomposition::new(dims, periodic, ranks, |c| 1.0 + (c % 7) as f64);
            let cells: usize = dims.iter().product();
            for r in 0..ranks {
                let halo = d.halo(r);
                for &c in d.owned(r) {
                    let a = coordinates(c as usize, dims);
                    for n in 0..cells {
                        let b = coordinates(n, dims);
                        // brute force: every axis within one cell, across a periodic face too
                        let near = (0..D).all(|k| {
                            let diff = a[k].abs_diff(b[k]);
                            diff <= 1 || (periodic.on(k) && diff == dims[k] - 1)
                        });
                        if near && d.owner(n) != r {
                            assert!(halo.binary_search(&(n as u32)).is_ok(), "{dims:?}: {n}");
                        }
                    }
                }
                // and nothing more: every halo cell is another rank's and touches an own one
                for &h in &halo {
                    assert_ne!(d.owner(h as usize), r);
                    let mut touches = false;
                    d.around(h as usize, |n| touches |= d.owner(n) == r);
                    assert!(touches);
                }
            }
        }
        check([13, 9], Periodic::none(), 4);
        check([13, 9], on(&[0]), 3);
        check([8, 8], on(&[0, 1]), 5);
        check([7, 5, 6], Periodic::none(), 4);
        check([7, 5, 6], on(&[2]), 7);
    }

    /// A rank that holds its own cells' points and its halo's, in the order of the whole
    /// set, and builds its grid with the whole grid's origin and cells, finds for each of
    /// its points exactly the neighbours of the whole set's grid, in the same order: the
    /// pair sums of a rank are then bitwise those of one process. Random points, moved
    /// after a first sort as between two list builds, 2-D and 3-D, periodic or not.
    #[test]
    fn a_rank_with_its_halo_walks_the_neighbours_of_the_whole_grid_in_its_order() {
        use crate::math::Vector;
        use crate::neighbours::CellGrid;
        fn check<const D: usize>(n: usize, ranks: usize, periodic_axes: &[usize], seed: u64) {
            let mut s = seed;
            let mut uniform = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            let periodic = Periodic::new(Vector::zero(), Vector::splat(1.0), periodic_axes);
            let cell = 0.11;
            let mut pts: Vec<Vector<D>> = (0..n)
                .map(|_| Vector(std::array::from_fn(|_| uniform())))
                .collect();
            // a first list build puts the points in cell order, then they move
            let mut g = CellGrid::build_periodic(&pts, cell, periodic);
            g.sort_points(|order| pts = order.iter().map(|&k| pts[k as usize]).collect());
            for x in &mut pts {
                for k in 0..D {
                    x[k] = (x[k] + 0.02 * (uniform() - 0.5)).clamp(0.0, 1.0 - 1e-9);
                }
            }
            let whole = CellGrid::build_periodic(&pts, cell, periodic);
            let d = Decomposition::new(whole.dims(), periodic, ranks, |c| (c % 5) as f64 + 1.0);
            for r in 0..ranks {
                let halo = d.halo(r);
                let mine = |i: usize| d.owner(whole.cell_of(&pts[i])) == r;
                let held: Vec<usize> = (0..n)
                    .filter(|&i| {
                        let c = whole.cell_of(&pts[i]);
                        d.owner(c) == r || halo.binary_search(&(c as u32)).is_ok()
                    })
                    .collect();
                let local: Vec<Vector<D>> = held.iter().map(|&i| pts[i]).collect();
                let grid = CellGrid::build_in(&local, cell, whole.origin(), whole.dims(), periodic);
                for (l, &i) in held.iter().enumerate() {
                    if !mine(i) {
                        continue;
                    }
                    let expected = whole.neighbours_of(&pts, &pts[i], cell);
                    let got: Vec<usize> = grid
                        .neighbours_of(&local, &local[l], cell)
                        .into_iter()
                        .map(|k| held[k])
                        .collect();
                    assert_eq!(got, expected, "rank {r}, point {i}");
                }
            }
        }
        check::<2>(3000, 4, &[], 1);
        check::<2>(3000, 3, &[0], 2);
        check::<2>(2000, 5, &[0, 1], 3);
        check::<3>(4000, 4, &[], 4);
        check::<3>(4000, 3, &[1, 2], 5);
    }

    /// Every rank's particles sent to rank `r` are exactly the particles in `r`'s halo
    /// cells, each sent once, by its owner, in the owner's order.
    #[test]
    fn the_sends_deliver_each_halo_particle_once() {
        fn check<const D: usize>(dims: [usize; D], periodic: Periodic<D>, ranks: usize) {
            let d = Decomposition::new(dims, periodic, ranks, |c| 1.0 + (c % 3) as f64);
            let cells: usize = dims.iter().product();
            // three particles in every other cell, numbered globally in cell order
            let cell_of: Vec<u32> = (0..cells as u32)
                .filter(|c| c % 2 == 0)
                .flat_map(|c| [c, c, c])
                .collect();
            let mut received = vec![Vec::new(); ranks];
            for q in 0..ranks {
                let own: Vec<usize> = (0..cell_of.len())
                    .filter(|&i| d.owner(cell_of[i] as usize) == q)
                    .collect();
                let own_cells: Vec<u32> = own.iter().map(|&i| cell_of[i]).collect();
                let sends = d.sends(&own_cells);
                assert!(sends[q].is_empty());
                for (r, list) in sends.iter().enumerate() {
                    assert!(list.windows(2).all(|w| w[0] < w[1]), "in order");
                    received[r].extend(list.iter().map(|&k| own[k as usize]));
                }
            }
            for (r, got) in received.iter_mut().enumerate() {
                let halo = d.halo(r);
                let mut expected: Vec<usize> = (0..cell_of.len())
                    .filter(|&i| halo.binary_search(&cell_of[i]).is_ok())
                    .collect();
                got.sort_unstable();
                expected.sort_unstable();
                assert_eq!(*got, expected, "rank {r}");
            }
        }
        check([13, 9], Periodic::none(), 4);
        check([8, 8], on(&[0, 1]), 5);
        check([7, 5, 6], on(&[2]), 3);
    }

    /// A range of the curve is compact: on a 64 x 64 grid cut in 16, each rank's halo is
    /// within twice the perimeter of a square of the same area.
    #[test]
    fn ranges_of_the_curve_are_compact() {
        let d = Decomposition::new([64, 64], Periodic::none(), 16, |_| 1.0);
        for r in 0..16 {
            let n = d.owned(r).len() as f64;
            let square = 4.0 * n.sqrt() + 4.0;
            let halo = d.halo(r).len() as f64;
            assert!(halo <= 2.0 * square, "rank {r}: {halo} halo cells for {n}");
        }
        assert!(d.imbalance(|_| 1.0) < 1.0 + 16.0 / 4096.0 + 1e-12);
    }
}
