//! The neighbour search of a run: the cell grids of the fluid and of the walls, the Verlet
//! lists the sweeps read, when to build them again, and the fluid kept in cell order.
//!
//! The lists are built with radius `support + skin` and serve every evaluation until some
//! particle has moved half the skin ([`NeighbourList::covers`]). At each list build the
//! fluid (and the half-step state the second kick needs) is reordered by the cell grid of
//! its positions, so that the pair loops read each row of cells as one contiguous range of
//! the arrays. Whether the lists are rebuilt depends on a maximum over all particles, the
//! same for any thread count (ARCHITECTURE.md, "Why the pair loop is a gather").

use crate::integrate::HalfStep;
use crate::io::checkpoint as ckpt;
use crate::kernel::Kernel;
use crate::math::{Real, Vector};
use crate::neighbours::{BuiltAt, CellGrid, NeighbourList};
use crate::pairloop::{Neighbourhood, CHUNK};
use crate::particles::{permute, Boundary, Fluid};
use crate::periodic::Periodic;

/// Grids and lists of one run.
#[derive(Clone, Debug)]
pub struct Search<const D: usize> {
    fluid_grid: CellGrid<D>,
    wall_grid: CellGrid<D>,
    list: NeighbourList<D>,
    /// Skin of the lists beyond the support (m).
    skin: Real,
    /// Cell size of the grids and radius of the lists: the support plus the skin (m).
    cell: Real,
    /// Whether `fluid_grid` is the grid the lists were built with (false after a grid
    /// rebuild alone, which forces a list build at the next update).
    listed: bool,
    /// List builds so far.
    builds: u64,
    /// The axes that repeat: positions are wrapped into the domain at each list build.
    periodic: Periodic<D>,
}

impl<const D: usize> Search<D> {
    /// The grids of `fluid` and `boundary` for a kernel of support `support` and lists
    /// with a skin `skin` (m). The boundary particles are put in cell order once, here:
    /// they move only with bodies and moving walls. Along the axes of `periodic` the walls
    /// are wrapped into the domain. No lists yet: the first [`Search::update`] builds them.
    pub fn new(
        fluid: &Fluid<D>,
        boundary: &mut Boundary<D>,
        support: Real,
        skin: Real,
        periodic: Periodic<D>,
    ) -> Self {
        let cell = support + skin;
        periodic.wrap_all(&mut boundary.x);
        let mut wall_grid = CellGrid::build_periodic(&boundary.x, cell, periodic);
        wall_grid.sort_points(|order| boundary.permute(order));
        Self {
            fluid_grid: CellGrid::build_periodic(&fluid.x, cell, periodic),
            wall_grid,
            list: NeighbourList::default(),
            skin,
            cell,
            listed: false,
            builds: 0,
            periodic,
        }
    }

    /// The axes that repeat.
    pub fn periodic(&self) -> &Periodic<D> {
        &self.periodic
    }

    /// Cell size of the grids and radius of the lists (m).
    pub fn cell(&self) -> Real {
        self.cell
    }

    /// List builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// The lists (for the wall guard, which looks at each particle's listed walls).
    pub fn list(&self) -> &NeighbourList<D> {
        &self.list
    }

    /// The grids of the current positions, for the sweeps and queries outside a rate
    /// evaluation (they search the grids, not the lists).
    pub fn grids<'a, K: Kernel<D>>(
        &'a self,
        kernel: K,
        fluid_x: &'a [Vector<D>],
        wall_x: &'a [Vector<D>],
    ) -> Neighbourhood<'a, D, K> {
        Neighbourhood {
            kernel,
            fluid_x,
            fluid_grid: &self.fluid_grid,
            wall_x,
            wall_grid: &self.wall_grid,
            list: None,
        }
    }

    /// The grids and the lists, for the sweeps of a rate evaluation (after
    /// [`Search::update`] at these positions).
    pub fn listed<'a, K: Kernel<D>>(
        &'a self,
        kernel: K,
        fluid_x: &'a [Vector<D>],
        wall_x: &'a [Vector<D>],
    ) -> Neighbourhood<'a, D, K> {
        debug_assert!(self.listed, "lists not built for these positions");
        Neighbourhood {
            list: Some(&self.list),
            ..self.grids(kernel, fluid_x, wall_x)
        }
    }

    /// Whether the lists can serve these positions: built with the current fluid grid and
    /// still covering every pair inside the support.
    pub fn covers(&self, fluid_x: &[Vector<D>], wall_x: &[Vector<D>]) -> bool {
        self.listed && self.list.covers(fluid_x, wall_x, self.skin)
    }

    /// Makes the grids and lists serve the current positions: the wall grid rebuilt when
    /// walls move (`walls_move`); when the lists no longer cover the positions, the fluid
    /// grid rebuilt (the positions wrapped into the domain along periodic axes first),
    /// `fluid` and `half` reordered by it, and the lists built again.
    /// `before_rebuild` runs first in that case (to release memory the rebuild may reuse).
    pub fn update(
        &mut self,
        fluid: &mut Fluid<D>,
        half: &mut HalfStep<D>,
        wall_x: &[Vector<D>],
        walls_move: bool,
        before_rebuild: impl FnOnce(),
    ) {
        if walls_move {
            self.wall_grid.rebuild(wall_x, self.cell);
        }
        if self.covers(&fluid.x, wall_x) {
            return;
        }
        before_rebuild();
        self.periodic.wrap_all(&mut fluid.x);
        self.fluid_grid.rebuild(&fluid.x, self.cell);
        self.fluid_grid.sort_points(|order| {
            fluid.permute(order);
            permute(&mut half.v, order);
            permute(&mut half.rho, order);
            permute(&mut half.psi, order);
        });
        self.list.rebuild(
            CHUNK,
            &fluid.x,
            &self.fluid_grid,
            wall_x,
            &self.wall_grid,
            self.cell,
        );
        self.listed = true;
        self.builds += 1;
    }

    /// After particles moved outside a step's evaluation (shifting): the fluid grid
    /// rebuilt at `fluid_x` unless the lists still cover it (then so does the grid), in
    /// which case the next update keeps the lists.
    pub fn moved(&mut self, fluid_x: &[Vector<D>], wall_x: &[Vector<D>]) {
        if !self.covers(fluid_x, wall_x) {
            self.fluid_grid.rebuild(fluid_x, self.cell);
            self.listed = false;
        }
    }

    /// What a checkpoint keeps of the lists: the positions they were built from, if they
    /// serve the current grid.
    pub fn checkpoint(&self) -> Option<&BuiltAt<D>> {
        self.listed.then(|| self.list.built_at())
    }

    /// The grids and lists of a checkpoint's state (`fluid_x`, `wall_x`), built again from
    /// the positions the lists were built from (the fluid is stored in the cell order of
    /// those positions, so their grid comes out sorted, as it was). Without them (or if
    /// they do not fit) the next update builds new lists.
    pub fn restore(
        &mut self,
        lists: Option<ckpt::Lists<D>>,
        fluid_x: &[Vector<D>],
        wall_x: &[Vector<D>],
    ) {
        let cell = self.cell;
        let (nf, nb) = (fluid_x.len(), wall_x.len());
        let restored = match lists {
            Some(ckpt::Lists::Stored(b)) if b.x.len() == nf && b.wall_x.len() == nb => {
                let x = b.positions();
                let grid = CellGrid::build_in(&x, cell, b.origin, b.dims, self.periodic);
                let wall_grid = CellGrid::build_periodic(&b.wall_x, cell, self.periodic);
                NeighbourList::restore(CHUNK, &b, &x, &grid, &wall_grid, cell).map(|l| (l, grid))
            }
            Some(ckpt::Lists::Exact(x, bx)) if x.len() == nf && bx.len() == nb => {
                let grid = CellGrid::build_periodic(&x, cell, self.periodic);
                let wall_grid = CellGrid::build_periodic(&bx, cell, self.periodic);
                let mut list = NeighbourList::default();
                list.rebuild(CHUNK, &x, &grid, &bx, &wall_grid, cell);
                Some((list, grid))
            }
            _ => None,
        };
        match restored {
            Some((list, grid)) => {
                self.list = list;
                self.fluid_grid = grid;
                self.listed = true;
            }
            None => {
                self.fluid_grid = CellGrid::build_periodic(fluid_x, cell, self.periodic);
                self.listed = false;
            }
        }
        self.wall_grid = CellGrid::build_periodic(wall_x, cell, self.periodic);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC2;
    use crate::scheme::lanes_check::block;

    /// A block of fluid particles in reverse cell order, with a half-step state that
    /// tags each particle by its id.
    fn setup() -> (Fluid<2>, Boundary<2>, HalfStep<2>) {
        let (mut fluid, boundary) = block::<2>(12, 0.1, false);
        let n = fluid.len();
        let rev: Vec<u32> = (0..n as u32).rev().collect();
        fluid.permute(&rev);
        let half = HalfStep {
            v: fluid.id.iter().map(|&k| Vector([k as Real, 0.0])).collect(),
            rho: fluid.id.iter().map(|&k| k as Real).collect(),
            psi: Vec::new(),
        };
        (fluid, boundary, half)
    }

    #[test]
    fn the_first_update_sorts_the_fluid_and_keeps_the_half_step_with_it() {
        let (mut fluid, mut boundary, mut half) = setup();
        let h = 0.13;
        let mut s = Search::new(
            &fluid,
            &mut boundary,
            WendlandC2::<2>::new(h).support(),
            0.1 * h,
            Periodic::none(),
        );
        let mut released = false;
        s.update(&mut fluid, &mut half, &boundary.x, false, || {
            released = true
        });
        assert!(released && s.builds() == 1);
        assert!(s.fluid_grid.is_sorted());
        assert_ne!(fluid.id, (0..fluid.len() as u32).rev().collect::<Vec<_>>());
        for i in 0..fluid.len() {
            assert_eq!(
                half.rho[i], fluid.id[i] as Real,
                "half step left behind at {i}"
            );
            assert_eq!(half.v[i][0], fluid.id[i] as Real);
        }
        assert!(s.covers(&fluid.x, &boundary.x));
    }

    /// The setup's search with its lists built, and the skin (m): `h = 0.13`, skin `0.2 h`.
    fn listed() -> (Search<2>, Fluid<2>, Boundary<2>, HalfStep<2>, Real) {
        let (mut fluid, mut boundary, mut half) = setup();
        let h = 0.13;
        let skin = 0.2 * h;
        let support = WendlandC2::<2>::new(h).support();
        let mut s = Search::new(&fluid, &mut boundary, support, skin, Periodic::none());
        s.update(&mut fluid, &mut half, &boundary.x, false, || {});
        (s, fluid, boundary, half, skin)
    }

    #[test]
    fn lists_are_kept_within_half_the_skin_and_rebuilt_beyond() {
        let (mut s, mut fluid, boundary, mut half, skin) = listed();
        // every particle moves by 0.45 skin: still covered
        for x in &mut fluid.x {
            x[0] += 0.45 * skin;
        }
        s.update(&mut fluid, &mut half, &boundary.x, false, || {
            panic!("rebuilt")
        });
        assert_eq!(s.builds(), 1);
        // one more particle moves beyond half the skin: rebuilt
        fluid.x[7][0] += 0.1 * skin;
        s.update(&mut fluid, &mut half, &boundary.x, false, || {});
        assert_eq!(s.builds(), 2);
    }

    #[test]
    fn a_move_outside_an_evaluation_forces_a_list_build_only_beyond_the_skin() {
        let (mut s, mut fluid, boundary, mut half, skin) = listed();
        fluid.x[3][0] += 0.1 * skin;
        s.moved(&fluid.x, &boundary.x);
        assert!(s.covers(&fluid.x, &boundary.x));
        fluid.x[3][0] += skin;
        s.moved(&fluid.x, &boundary.x);
        assert!(!s.covers(&fluid.x, &boundary.x));
        s.update(&mut fluid, &mut half, &boundary.x, false, || {});
        assert_eq!(s.builds(), 2);
    }
}
