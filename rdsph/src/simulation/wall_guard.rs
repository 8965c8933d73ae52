//! The wall guard: a fluid particle that the drift carried more than
//! [`crate::boundary::KEEP_OUT_MARGIN`] spacings behind a wall surface is put back to that
//! distance and its approach is stopped ([`crate::boundary::penetration`],
//! [`crate::boundary::keep_out`]). A safety net for the rare particle that the pair forces
//! let in; it does not act on a particle in front of the walls.

use crate::boundary::{keep_out, penetration, KEEP_OUT_MARGIN};
use crate::math::{Real, Vector};
use crate::neighbours::NeighbourList;
use crate::particles::{Boundary, Fluid};
use crate::periodic::Periodic;

/// A fluid particle the guard put back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PutBack<const D: usize> {
    /// The boundary particle whose surface it was behind.
    pub wall: usize,
    /// Where the particle is now (m).
    pub at: Vector<D>,
    /// The momentum it gained, `m (u' - u)` of its half-step velocity, the one its next
    /// velocity is kicked from (kg m/s; per metre in 2-D). A body it was put back from
    /// takes the opposite, so that fluid and body together keep their momentum.
    pub momentum: Vector<D>,
}

/// Puts back every fluid particle found behind a wall surface: its position to the
/// guard's line, and from its velocity `fluid.v` and its half-step velocity `half_v` (the
/// one the last kick starts from) the part that still moves it into the wall. Returns the
/// particles put back, in index order.
///
/// The walls looked at are each particle's listed wall neighbours in `list` (those of the
/// last list build, within the support plus the skin then; the nearest wall particle of a
/// particle that crossed a surface since is among them unless it moved a skin since). The
/// particles behind a wall are found in parallel and put back in index order: the same for
/// any thread count. `dx` is the particle spacing (m). Does nothing when the lists are not
/// those of `fluid` (no list built yet, or particles removed since).
pub fn keep_out_of_walls<const D: usize>(
    list: &NeighbourList<D>,
    fluid: &mut Fluid<D>,
    half_v: &mut [Vector<D>],
    boundary: &Boundary<D>,
    periodic: &Periodic<D>,
    dx: Real,
) -> Vec<PutBack<D>> {
    use rayon::prelude::*;
    if boundary.is_empty() || list.len() != fluid.len() || half_v.len() != fluid.len() {
        return Vec::new();
    }
    let margin = KEEP_OUT_MARGIN * dx;
    // only the particles with wall neighbours (a few per cent of them)
    let x = &fluid.x;
    let behind: Vec<(usize, Real, usize)> = list
        .with_walls()
        .filter_map(|(i, walls)| {
            let walls = walls.iter().map(|&w| w as usize);
            penetration(&x[i], walls, boundary, periodic, margin).map(|(d, w)| (i, d, w))
        })
        .collect();
    behind
        .iter()
        .map(|&(i, d, w)| {
            let before = half_v[i];
            let vs = &mut [&mut fluid.v[i], &mut half_v[i]];
            keep_out(&mut fluid.x[i], vs, d, w, boundary);
            PutBack {
                wall: w,
                at: fluid.x[i],
                momentum: (half_v[i] - before) * fluid.mass[i],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::HalfStep;
    use crate::kernel::{Kernel, WendlandC2};
    use crate::scheme::lanes_check::block;
    use crate::simulation::search::Search;

    #[test]
    fn a_particle_behind_the_wall_is_put_on_the_line_and_the_others_are_left_alone() {
        // a block over a wall row at y = -dx/2 whose surface (depth dx/2) is y = 0
        let dx = 0.1;
        let (mut fluid, mut boundary) = block::<2>(8, dx, false);
        let mut half = HalfStep {
            v: fluid.v.clone(),
            rho: fluid.rho.clone(),
            psi: Vec::new(),
        };
        let support = WendlandC2::<2>::new(1.3 * dx).support();
        let mut s = Search::new(
            &fluid,
            &mut boundary,
            support,
            0.1 * support,
            Periodic::none(),
        );
        s.update(&mut fluid, &mut half, &boundary.x, false, || {});
        // the particle nearest (0.35, 0): moved to y = -0.4 dx (0.15 dx past the line at
        // -KEEP_OUT_MARGIN dx) and moving down
        let i = (0..fluid.len())
            .min_by(|&a, &b| {
                let d = |k: usize| (fluid.x[k] - Vector([0.35, 0.0])).norm2();
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        fluid.x[i][1] = -0.4 * dx;
        fluid.v[i] = Vector([0.3, -2.0]);
        half.v[i] = Vector([0.3, -1.0]);
        let before = fluid.clone();
        let back = keep_out_of_walls(
            s.list(),
            &mut fluid,
            &mut half.v,
            &boundary,
            &Periodic::none(),
            dx,
        );
        assert_eq!(back.len(), 1);
        // the momentum of the half-step velocity it lost, at its new position
        assert_eq!(back[0].momentum.0, [0.0, fluid.mass[i]]);
        assert_eq!(back[0].at, fluid.x[i]);
        let line = -KEEP_OUT_MARGIN * dx;
        assert!((fluid.x[i][1] - line).abs() < 1e-12, "{:?}", fluid.x[i].0);
        assert_eq!(fluid.x[i][0], before.x[i][0]);
        // the approach stopped, the tangential motion kept (the wall is at rest)
        assert_eq!(fluid.v[i].0, [0.3, 0.0]);
        assert_eq!(half.v[i].0, [0.3, 0.0]);
        for k in (0..fluid.len()).filter(|&k| k != i) {
            assert_eq!(fluid.x[k], before.x[k], "particle {k} moved");
            assert_eq!(fluid.v[k], before.v[k]);
        }
        // a second pass finds nobody
        assert!(keep_out_of_walls(
            s.list(),
            &mut fluid,
            &mut half.v,
            &boundary,
            &Periodic::none(),
            dx
        )
        .is_empty());
    }
}
