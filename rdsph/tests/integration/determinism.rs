//! Results are bitwise identical for any number of threads (gather loops, stable sorts).

use crate::common;

use rdsph::kernel::WendlandC2;
use rdsph::Simulation;

fn state_bits(n_threads: usize, case: &rdsph::Case) -> Vec<u64> {
    common::with_threads(n_threads, || {
        let mut sim = Simulation::<2, WendlandC2<2>>::new(case, "dambreak.toml").unwrap();
        for _ in 0..150 {
            sim.step();
        }
        let f = &sim.fluid;
        let mut bits = vec![sim.time.to_bits(), sim.dt.to_bits()];
        for i in 0..f.len() {
            bits.push(f.id[i] as u64);
            bits.extend(f.x[i].0.iter().map(|v| v.to_bits()));
            bits.extend(f.v[i].0.iter().map(|v| v.to_bits()));
            bits.push(f.rho[i].to_bits());
            bits.push(f.p[i].to_bits());
            bits.push(f.psi[i].to_bits());
        }
        bits
    })
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    // large enough (> 20k particles) that the parallel paths of the grid build are taken
    let case = common::case("dambreak.toml", &["dx=0.0095"]);
    let a = state_bits(1, &case);
    let b = state_bits(2, &case);
    assert!(a.len() > 20_000 * 6);
    assert!(a == b, "states differ between 1 and 2 threads");
}

#[test]
fn particle_shifting_keeps_identical_bits() {
    // the shifting sweep is a gather too (walls, a free surface and a splash)
    let set = [
        "dx=0.0095",
        "scheme.shifting.apply_to=all",
        "scheme.shifting.coefficient=20",
    ];
    let case = common::case("dambreak.toml", &set);
    let a = state_bits(1, &case);
    let b = state_bits(2, &case);
    assert!(
        a == b,
        "states differ between 1 and 2 threads with shifting"
    );
    let plain = state_bits(2, &common::case("dambreak.toml", &["dx=0.0095"]));
    assert!(a != plain, "shifting moved the particles");
}
