//! What a decomposition into ranks would exchange on a case, from the decomposition alone
//! (no MPI): `cargo run --release -p rdsph --features tools --example halo_volume --
//! CASE.toml END_TIME [KEY=VALUE]...` runs a 2-D case (without periodic axes) to END_TIME,
//! then cuts its cells along the Morton curve for 2 to 16 ranks with the pairs of each
//! cell as its cost (`rdsph::decomposition`) and prints, for each rank count, the
//! imbalance of the pairs and of the particles, and the halo: the particles of other ranks
//! within one cell of a rank's own, per rank (largest and mean) and over its own.

use rdsph::decomposition::Decomposition;
use rdsph::kernel::{Kernel, WendlandC2};
use rdsph::math::Real;
use rdsph::neighbours::CellGrid;
use rdsph::periodic::Periodic;
use rdsph::Simulation;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: halo_volume CASE.toml END_TIME [KEY=VALUE]...";
    let path = std::path::PathBuf::from(args.get(1).expect(usage));
    let end: Real = args.get(2).and_then(|a| a.parse().ok()).expect(usage);
    let case = rdsph::load_case(&path, &args[3..]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(case.dimension, 2, "{usage}: a 2-D case");
    let mut sim = Simulation::<2, WendlandC2<2>>::new(&case, &path.display().to_string())
        .unwrap_or_else(|e| panic!("{e}"));
    sim.advance_to(end).unwrap_or_else(|e| panic!("{e}"));
    let x = &sim.fluid().x;
    let support = WendlandC2::<2>::new(case.h()).support();
    let cell = support + case.neighbour_skin * case.h();
    let grid = CellGrid::build(x, cell);
    let cells: usize = grid.dims().iter().product();
    let (mut pairs, mut count) = (vec![0.0; cells], vec![0usize; cells]);
    for xi in x {
        let c = grid.cell_of(xi);
        pairs[c] += grid.neighbours_of(x, xi, support).len() as Real;
        count[c] += 1;
    }
    println!(
        "{}: {} fluid particles at t = {end} s, {} cells of {cell:.4} m, {:.1} pairs per particle",
        case.name,
        x.len(),
        cells,
        pairs.iter().sum::<Real>() / x.len() as Real
    );
    println!("ranks, imbalance of pairs, of particles, halo particles per rank (largest, mean), halo over own (largest)");
    for ranks in [2, 3, 4, 6, 8, 12, 16] {
        let d = Decomposition::new(grid.dims(), Periodic::none(), ranks, |c| pairs[c]);
        let imbalance_particles = d.imbalance(|c| count[c] as Real);
        let (mut largest, mut total, mut ratio) = (0usize, 0usize, 0.0_f64);
        for r in 0..ranks {
            let halo: usize = d.halo(r).iter().map(|&c| count[c as usize]).sum();
            let own: usize = d.owned(r).iter().map(|&c| count[c as usize]).sum();
            largest = largest.max(halo);
            total += halo;
            ratio = ratio.max(halo as Real / own.max(1) as Real);
        }
        println!(
            "{ranks:5} {:.4} {imbalance_particles:.4} {largest} {:.0} {ratio:.3}",
            d.imbalance(|c| pairs[c]),
            total as Real / ranks as Real
        );
    }
}
