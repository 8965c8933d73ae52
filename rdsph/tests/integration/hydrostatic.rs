//! Still water in a tank (cases/hydrostatic.toml), classical scheme.
//!
//! Started from the hydrostatic state, the water must stay at rest: after the start-up
//! transient (the free-surface layer and the walls adjust by a fraction of `dx`) the probe
//! pressures must be `rho0 g depth` within 2 %, no particle may cross a wall, and the
//! kinetic energy of the transient must decay.

use crate::common;

use rdsph::kernel::WendlandC2;
use rdsph::Simulation;

#[test]
fn still_water_stays_hydrostatic() {
    let case = common::case("hydrostatic.toml", &[]);
    let mut sim = Simulation::<2, WendlandC2<2>>::new(&case, "hydrostatic.toml").unwrap();
    let g = 9.81;
    let rho0 = case.rho0;
    let surface = 0.5;
    let depths: Vec<f64> = sim.probes.iter().map(|(_, x)| surface - x[1]).collect();
    let dx = case.dx();
    let mut ke = Vec::new();
    let mut sums = vec![0.0; depths.len()];
    let mut n = 0;
    let (t_end, t_avg) = (3.0, 2.0);
    let samples = 300;
    for k in 1..=samples {
        let t = t_end * k as f64 / samples as f64;
        sim.advance_to(t).unwrap();
        let f = &sim.fluid;
        ke.push(
            (0..f.len())
                .map(|i| 0.5 * f.mass[i] * f.v[i].norm2())
                .sum::<f64>(),
        );
        // walls: x in [0, 1], bed at y = 0; a particle centre may not come closer than dx/4
        for x in &f.x {
            assert!(
                x[0] > 0.25 * dx && x[0] < 1.0 - 0.25 * dx && x[1] > 0.25 * dx,
                "particle crossed a wall: {:?} at t = {t}",
                x.0
            );
        }
        if t > t_avg {
            for (s, p) in sums.iter_mut().zip(sim.probe_pressures()) {
                *s += p;
            }
            n += 1;
        }
    }
    for ((name, _), (s, d)) in sim.probes.iter().zip(sums.iter().zip(&depths)) {
        let p = s / n as f64;
        let exact = rho0 * g * d;
        let err = (p - exact).abs() / exact;
        println!(
            "probe {name}: depth {d:.3} m, mean p {p:.1} Pa, rho0 g d {exact:.1} Pa, error {:.2} %",
            100.0 * err
        );
        assert!(err < 0.02, "probe {name}: {p} vs {exact}");
    }
    let peak = ke.iter().cloned().fold(0.0, f64::max);
    let late = ke[ke.len() - 30..].iter().sum::<f64>() / 30.0;
    // the potential energy of the column is rho0 g H^2/2 * L = 1226 J/m; the transient is
    // a tiny fraction of it and must be damped
    println!("kinetic energy: peak {peak:.4e} J/m, last 0.3 s mean {late:.4e} J/m");
    assert!(peak < 1e-3 * 1226.0, "transient too strong: {peak}");
    assert!(
        late < 0.5 * peak,
        "kinetic energy does not decay: {late} vs peak {peak}"
    );
}
