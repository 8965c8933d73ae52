//! 2-D dam break on a dry bed (cases/dambreak.toml) against the surge-front measurements
//! of Martin & Moyce (1952), `data/martin_moyce_1952.csv` (column width a, height 2a).
//!
//! The experiment's time origin carries the release of the gate, so every inviscid
//! computation of this flow leads the measured front by a nearly constant time offset
//! once the front is established (the measured and computed front speeds agree). The test
//! therefore checks, over the measured points with `T in [0.8, 2.6]` (before the front
//! reaches the far wall at `Z = 4`):
//! 1. the best time shift `dT` between computation and measurement lies in `[0, 0.45]`: the
//!    computation may lead (gate delay) but not lag, and by at most a few percent of the
//!    run (at M&M's scale `a = 57 mm`, `dT = 0.45` is 24 ms, the order of the gate opening);
//! 2. after that shift the front positions match within 3 % RMS (the digitised points
//!    scatter by about 2 % about a smooth curve), which tests the front's acceleration and speed;
//!
//! The shallow-water (Ritter) front `Z = 1 + 2T` must bound the front from above.

use crate::common;

use rdsph::kernel::WendlandC2;
use rdsph::Simulation;

fn martin_moyce() -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../data/martin_moyce_1952.csv"
    ))
    .unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .map(|l| {
            let mut it = l.split(',').map(|v| v.trim().parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect()
}

#[test]
fn surge_front_matches_martin_moyce() {
    surge_front(&[]);
}

/// The same run and bounds with the R-div(u) scheme.
#[test]
fn surge_front_matches_martin_moyce_with_rdivu() {
    surge_front(&["scheme.kind=rdivu"]);
}

/// The same run and bounds in mixed precision (`f32` pair terms, `f64` sums).
#[test]
fn surge_front_matches_martin_moyce_in_mixed_precision() {
    surge_front(&["scheme.classical.precision=mixed"]);
}

/// The front `Z = x_front/a` of `cases/dambreak.toml` (with `overrides`) at 150 instants up
/// to `T = 3`, with `(0, 0.99)` first; asserts that no particle crosses a wall or is lost.
fn computed_front(overrides: &[&str]) -> Vec<(f64, f64)> {
    let case = common::case("dambreak.toml", overrides);
    let a: f64 = 1.0; // column width (m)
    let tscale = (2.0 * 9.81 / a).sqrt(); // T = t sqrt(2g/a)
    let mut sim = Simulation::<2, WendlandC2<2>>::new(&case, "dambreak.toml").unwrap();
    let n0 = sim.fluid().len();
    let t_end = 3.0 / tscale;
    let mut front = vec![(0.0, 0.99)];
    let n = 150;
    for k in 1..=n {
        let t = t_end * k as f64 / n as f64;
        sim.advance_to(t).unwrap();
        let z = sim.fluid().x.iter().map(|x| x[0]).fold(f64::MIN, f64::max) / a;
        front.push((t * tscale, z));
        for x in &sim.fluid().x {
            assert!(
                x[0] > 0.0 && x[0] < 4.0 && x[1] > 0.0,
                "particle crossed a wall: {:?}",
                x.0
            );
        }
    }
    // the particles' masses never change: the count is the mass check
    assert_eq!(sim.fluid().len(), n0, "no particle may be lost");
    front
}

/// The measured points with `T in [0.8, 2.6]`, before the front reaches the far wall.
fn fitted_data() -> Vec<(f64, f64)> {
    martin_moyce()
        .into_iter()
        .filter(|p| p.0 >= 0.8 && p.0 <= 2.6)
        .collect()
}

/// The RMS relative deviation of `front` from the measurements with the computation
/// shifted by `dt`, `Z_sim(T - dT) ~ Z_exp(T)`.
fn shifted_rms(front: &[(f64, f64)], dt: f64) -> f64 {
    let data = fitted_data();
    (data
        .iter()
        .map(|p| ((common::interp(front, p.0 - dt) - p.1) / p.1).powi(2))
        .sum::<f64>()
        / data.len() as f64)
        .sqrt()
}

/// The best time shift in `[-0.5, 0.5]` (steps of 0.005) and the RMS deviation after it.
fn best_shift(front: &[(f64, f64)]) -> (f64, f64) {
    (-100..=100)
        .map(|k| k as f64 * 0.005)
        .map(|dt| (dt, shifted_rms(front, dt)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

fn surge_front(overrides: &[&str]) {
    let front = computed_front(overrides);
    let data = fitted_data();
    assert!(data.len() >= 4);
    let (best_dt, best_rms) = best_shift(&front);
    println!(
        "unshifted RMS deviation {:.1} %, best shift dT = {best_dt:.3}, RMS after shift {:.2} %",
        100.0 * shifted_rms(&front, 0.0),
        100.0 * best_rms
    );
    for p in &data {
        println!(
            "T = {:.3}: measured Z = {:.3}, computed Z = {:.3}",
            p.0,
            p.1,
            common::interp(&front, p.0)
        );
    }
    // 1. best time shift: Z_sim(T - dT) ~ Z_exp(T)
    assert!((0.0..=0.45).contains(&best_dt), "time shift {best_dt}");
    // 2. shape after the shift
    assert!(best_rms < 0.03, "RMS after shift {best_rms}");
    // Ritter's shallow-water front is an upper bound
    for &(t, z) in &front {
        assert!(
            z <= 1.0 + 2.0 * t + 0.02,
            "front {z} beyond the shallow-water bound at T = {t}"
        );
    }
}

/// Convergence of the front with resolution, `a/dx = 25, 50, 100` (1,250 to 20,000
/// particles), for both schemes. The computed front converges to a limit of its own: the
/// RMS difference of `Z` over `T in [0.8, 2.6]` between successive resolutions must fall
/// (observed order `log2` of their ratio, printed), and at every resolution the fit to
/// the measurements keeps the bounds of the CI test (time shift in `[0, 0.45]`; RMS after
/// it below 3 %, plus `dx/a` at the coarse resolution, where the front is a particle
/// position known only to a spacing).
#[test]
#[ignore = "long: about 10 minutes in --release"]
fn surge_front_converges() {
    let times: Vec<f64> = (0..=36).map(|k| 0.8 + 0.05 * k as f64).collect();
    for scheme in ["classical", "rdivu"] {
        let mut fronts = Vec::new();
        for dx in [0.04, 0.02, 0.01] {
            let (kind, dx_key) = (format!("scheme.kind={scheme}"), format!("dx={dx}"));
            let front = computed_front(&[&kind, &dx_key]);
            let (dt, rms) = best_shift(&front);
            println!(
                "{scheme}, a/dx = {:.0}: best shift dT = {dt:.3}, RMS after it {:.2} %, Z at the measured T: {:?}",
                1.0 / dx,
                100.0 * rms,
                fitted_data()
                    .iter()
                    .map(|p| (1e3 * common::interp(&front, p.0)).round() / 1e3)
                    .collect::<Vec<_>>()
            );
            assert!((0.0..=0.45).contains(&dt), "{scheme}, dx {dx}: shift {dt}");
            assert!(rms < 0.03 + dx, "{scheme}, dx {dx}: RMS after shift {rms}");
            fronts.push(front);
        }
        let diff = |a: &[(f64, f64)], b: &[(f64, f64)]| {
            (times
                .iter()
                .map(|&t| (common::interp(a, t) - common::interp(b, t)).powi(2))
                .sum::<f64>()
                / times.len() as f64)
                .sqrt()
        };
        let (d1, d2) = (diff(&fronts[0], &fronts[1]), diff(&fronts[1], &fronts[2]));
        println!(
            "{scheme}: RMS change of Z, a/dx 25 -> 50 {d1:.4}, 50 -> 100 {d2:.4}, observed order {:.2}",
            (d1 / d2).log2()
        );
        assert!(
            d2 < d1,
            "{scheme}: the front does not converge ({d1} then {d2})"
        );
    }
}

/// The 3-D dam break in a channel as wide as the column (free-slip side walls) is the 2-D
/// flow extruded: its front must follow the same measured curve, with the same allowed
/// lead as the 2-D run (at a coarse `a/dx = 12`, hence one common bound of 0-25 %).
#[test]
fn dam_break_3d_front_follows_the_2d_physics() {
    let case = common::case("dambreak3d.toml", &[]);
    let a: f64 = 0.3;
    let tscale = (2.0 * 9.81 / a).sqrt();
    let mut sim = Simulation::<3, WendlandC2<3>>::new(&case, "dambreak3d.toml").unwrap();
    let n0 = sim.fluid().len();
    for p in martin_moyce().into_iter().filter(|p| p.0 < 2.6) {
        sim.advance_to(p.0 / tscale).unwrap();
        let z = sim.fluid().x.iter().map(|x| x[0]).fold(f64::MIN, f64::max) / a;
        let lead = z / p.1 - 1.0;
        println!(
            "3-D: T = {:.3}: measured Z = {:.3}, computed Z = {z:.3}, lead {:.1} %",
            p.0,
            p.1,
            100.0 * lead
        );
        assert!((0.0..0.25).contains(&lead), "front {z} vs measured {}", p.1);
        assert!(z <= 1.0 + 2.0 * p.0);
        for x in &sim.fluid().x {
            assert!(
                x[1] > 0.0 && x[1] < 0.3 && x[2] > 0.0,
                "particle crossed a wall: {:?}",
                x.0
            );
        }
    }
    assert_eq!(sim.fluid().len(), n0);
}
