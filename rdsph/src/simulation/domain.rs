//! The domain box and the fluid particles that leave it: removed (`domain.on_exit =
//! "remove"`, counted as lost) or left for the stability check to stop the run (`"stop"`).

use crate::case::{Case, OnExit};
use crate::integrate::HalfStep;
use crate::math::{Real, Vector};
use crate::particles::{retain, Fluid};
use crate::scheme::Rate;
use rayon::prelude::*;

/// The domain `[lo, hi]` of a run and what happens to a particle that leaves it.
#[derive(Clone, Copy, Debug)]
pub struct Domain<const D: usize> {
    /// Lower corner (m).
    pub lo: Vector<D>,
    /// Upper corner (m).
    pub hi: Vector<D>,
    /// What happens to a particle outside.
    pub on_exit: OnExit,
    /// Axes along which the domain repeats: no particle leaves through their faces.
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// The domain of a case (`[domain]`).
    pub fn of(case: &Case) -> Self {
        Self {
            lo: Vector::from_slice(&case.domain.min),
            hi: Vector::from_slice(&case.domain.max),
            on_exit: case.domain.on_exit,
            periodic: std::array::from_fn(|k| case.periodic_axes().contains(&k)),
        }
    }

    /// Whether `x` is inside (the faces included; any coordinate along a periodic axis).
    #[inline(always)]
    pub fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|k| self.periodic[k] || (x[k] >= self.lo[k] && x[k] <= self.hi[k]))
    }

    /// The box when leaving it stops the run, for the stability screen
    /// ([`crate::integrate::Screen::domain`]); `None` when particles that leave are removed.
    /// Periodic axes are unbounded there.
    pub fn stops_at(&self) -> Option<(Vector<D>, Vector<D>)> {
        let (mut lo, mut hi) = (self.lo, self.hi);
        for k in (0..D).filter(|&k| self.periodic[k]) {
            lo[k] = Real::NEG_INFINITY;
            hi[k] = Real::INFINITY;
        }
        (self.on_exit == OnExit::Stop).then_some((lo, hi))
    }

    /// Removes the fluid particles outside (with their rates and half-step state) unless
    /// leaving stops the run; returns how many were removed. A parallel test first: the
    /// mask is made only when some particle left.
    pub fn remove_exited(
        &self,
        fluid: &mut Fluid<D>,
        rates: &mut Vec<Rate<D>>,
        half: &mut HalfStep<D>,
    ) -> u64 {
        if self.on_exit == OnExit::Stop
            || fluid
                .x
                .par_iter()
                .with_min_len(4096)
                .all(|x| self.contains(x))
        {
            return 0;
        }
        let keep: Vec<bool> = fluid.x.iter().map(|x| self.contains(x)).collect();
        let removed = keep.iter().filter(|k| !**k).count();
        fluid.retain(&keep);
        retain(rates, &keep);
        retain(&mut half.v, &keep);
        retain(&mut half.rho, &keep);
        retain(&mut half.psi, &keep);
        removed as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Real;

    fn fluid(xs: &[[Real; 2]]) -> Fluid<2> {
        let mut f = Fluid::default();
        for x in xs {
            f.push(Vector(*x), Vector([x[0], 0.0]), 1000.0, 0.0, 1.0);
        }
        f
    }

    fn domain(on_exit: OnExit) -> Domain<2> {
        Domain {
            lo: Vector([0.0, 0.0]),
            hi: Vector([1.0, 1.0]),
            on_exit,
            periodic: [false; 2],
        }
    }

    #[test]
    fn particles_outside_are_removed_with_their_rates_and_half_step() {
        let mut f = fluid(&[[0.5, 0.5], [1.5, 0.5], [1.0, 1.0], [0.2, -1e-9]]);
        let mut rates: Vec<Rate<2>> = (0..4)
            .map(|k| Rate {
                drho: k as Real,
                ..Rate::default()
            })
            .collect();
        let mut half = HalfStep {
            v: f.v.clone(),
            rho: vec![10.0, 11.0, 12.0, 13.0],
            psi: Vec::new(),
        };
        let n = domain(OnExit::Remove).remove_exited(&mut f, &mut rates, &mut half);
        assert_eq!(n, 2);
        assert_eq!(f.id, vec![0, 2]);
        assert_eq!(
            rates.iter().map(|r| r.drho).collect::<Vec<_>>(),
            vec![0.0, 2.0]
        );
        assert_eq!(half.rho, vec![10.0, 12.0]);
        assert_eq!(half.v, vec![Vector([0.5, 0.0]), Vector([1.0, 0.0])]);
    }

    #[test]
    fn with_on_exit_stop_nobody_is_removed_and_the_screen_gets_the_box() {
        let mut f = fluid(&[[0.5, 0.5], [1.5, 0.5]]);
        let (mut rates, mut half) = (vec![Rate::default(); 2], HalfStep::default());
        let d = domain(OnExit::Stop);
        assert_eq!(d.remove_exited(&mut f, &mut rates, &mut half), 0);
        assert_eq!(f.len(), 2);
        assert!(d.stops_at().is_some());
        assert!(domain(OnExit::Remove).stops_at().is_none());
    }
}
