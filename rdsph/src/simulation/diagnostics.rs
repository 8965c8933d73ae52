//! Global diagnostics of the fluid, the columns of `run.csv` (docs/output.md).

use super::snapshot::DivU;
use crate::math::exact_sum::ExactSum;
use crate::math::Real;
use crate::particles::Fluid;

/// Global diagnostics of the fluid.
#[derive(Clone, Copy, Debug, Default)]
pub struct Diagnostics {
    /// `sum m |u|^2 / 2` (J, or J/m in 2-D).
    pub kinetic_energy: Real,
    /// `sum m` (kg, or kg/m in 2-D).
    pub mass: Real,
    /// `max |u|` (m/s).
    pub max_speed: Real,
    /// Volume-weighted RMS of `div u` (1/s).
    pub div_u_l2: Real,
    /// `max |div u|` (1/s).
    pub div_u_max: Real,
}

impl Diagnostics {
    /// The diagnostics of `fluid`, `div_u` its divergence: its norms are taken over the
    /// interior of the fluid (volume-weighted RMS and maximum over [`DivU::interior`]).
    /// The sums are exact and rounded once ([`ExactSum`]): the same bits for any order of
    /// the particles, any thread count and any split between ranks.
    pub fn of<const D: usize>(fluid: &Fluid<D>, div_u: &DivU) -> Self {
        let f = fluid;
        let mut d = Diagnostics::default();
        let (mut energy, mut mass, mut vol, mut div2) = (
            ExactSum::new(),
            ExactSum::new(),
            ExactSum::new(),
            ExactSum::new(),
        );
        for i in 0..f.len() {
            let v2 = f.v[i].norm2();
            energy.add(0.5 * f.mass[i] * v2);
            mass.add(f.mass[i]);
            d.max_speed = d.max_speed.max(v2.sqrt());
            if div_u.interior(i) {
                let (vi, di) = (f.mass[i] / f.rho[i], div_u.at[i].value);
                vol.add(vi);
                div2.add(vi * di * di);
                d.div_u_max = d.div_u_max.max(di.abs());
            }
        }
        d.kinetic_energy = energy.value();
        d.mass = mass.value();
        let (vol, div2) = (vol.value(), div2.value());
        d.div_u_l2 = if vol > 0.0 { (div2 / vol).sqrt() } else { 0.0 };
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;
    use crate::simulation::snapshot::DivUAt;

    #[test]
    fn energy_mass_and_the_interior_norms_of_div_u() {
        let mut f = Fluid::<2>::default();
        f.push(Vector::zero(), Vector([3.0, 4.0]), 1000.0, 0.0, 2.0);
        f.push(Vector::zero(), Vector([0.0, 1.0]), 500.0, 0.0, 1.0);
        f.push(Vector::zero(), Vector([0.0, 0.0]), 1000.0, 0.0, 1.0);
        let at = |value, fill, defined| DivUAt {
            value,
            fill,
            defined,
        };
        // the third is near the surface: not in the norms
        let div = DivU {
            at: vec![
                at(1.0, 1.0, true),
                at(-2.0, 0.95, true),
                at(100.0, 0.5, true),
            ],
        };
        let d = Diagnostics::of(&f, &div);
        assert_eq!(d.kinetic_energy, 0.5 * 2.0 * 25.0 + 0.5);
        assert_eq!(d.mass, 4.0);
        assert_eq!(d.max_speed, 5.0);
        assert_eq!(d.div_u_max, 2.0);
        // volumes 2e-3 and 2e-3: RMS of 1 and -2
        assert!((d.div_u_l2 - 2.5f64.sqrt()).abs() < 1e-15);
    }
}
