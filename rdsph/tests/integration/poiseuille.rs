//! Poiseuille flow started from rest (cases/poiseuille.toml; Morris, Fox & Zhu 1997): a
//! channel `0 < y < L` periodic along `x` between fixed no-slip plates, driven by a body
//! force `F` along `x`. The velocity follows the series
//! `u = F y (L - y)/(2 nu) - sum_{n odd} 4 F L^2/(nu pi^3 n^3) sin(n pi y/L) exp(-n^2 pi^2 nu t/L^2)`
//! to the parabola of centre speed `u_max = F L^2/(8 nu)`.
//!
//! Measured per run: the RMS over the particles of `u - u_exact(y, t)` in units of `u_max`
//! at Morris et al.'s times `t = 0.0225, 0.045, 0.1125, 0.225 s` and at `t = 0.9 s`
//! (steady within 1.4e-4), the largest `|v| / u_max` (the flow is parallel) and the largest
//! density departure.
//!
//! Physics checked (CI, `L/dx = 20` and 40, R-div(u) and classical SPH): the profile within
//! 3 % of `u_max` at every time at `L/dx = 20` and 1.5 % at 40 (the no-slip mirror gives
//! every wall layer the same velocity, `2 v_w - u_i`, a first-order wall condition, so the
//! error falls as `dx`); the cross-flow below 1 % of `u_max`. The long suite adds
//! `L/dx = 80` and checks that the steady error falls at each refinement (orders printed).

use crate::common;

use rdsph::kernel::WendlandC2;
use rdsph::math::Real;
use rdsph::Simulation;
use std::f64::consts::PI;

const L: Real = 1.0e-3;
const NU: Real = 1.0e-6;
const F: Real = 2.0e-4;
const U_MAX: Real = F * L * L / (8.0 * NU);
/// Morris et al.'s (1997) times, then the near-steady end.
const TIMES: [Real; 5] = [0.0225, 0.045, 0.1125, 0.225, 0.9];

/// The series solution at height `y` and time `t`.
fn exact(y: Real, t: Real) -> Real {
    let steady = F * y * (L - y) / (2.0 * NU);
    let transient: Real = (0..200)
        .map(|k| {
            let n = (2 * k + 1) as Real;
            4.0 * F * L * L / (NU * PI.powi(3) * n.powi(3))
                * (n * PI * y / L).sin()
                * (-n * n * PI * PI * NU * t / (L * L)).exp()
        })
        .sum();
    steady - transient
}

/// What one run gives.
struct PoiseuilleRun {
    /// RMS of `(u - u_exact)/u_max` over the particles at each of [`TIMES`].
    errors: Vec<Real>,
    /// Largest `|v| / u_max` seen.
    cross_flow: Real,
    /// Largest `|rho/rho0 - 1|` seen.
    density: Real,
}

fn run(scheme: &str, resolution: u32, extra: &[&str]) -> PoiseuilleRun {
    let res = format!("resolution={resolution}");
    let kind = format!("scheme.kind={scheme}");
    let mut set = vec![res.as_str(), kind.as_str()];
    set.extend_from_slice(extra);
    let case = common::case("poiseuille.toml", &set);
    let mut sim = Simulation::<2, WendlandC2<2>>::new(&case, "poiseuille.toml").unwrap();
    let (mut errors, mut cross_flow, mut density) = (Vec::new(), 0.0 as Real, 0.0 as Real);
    for &t in &TIMES {
        sim.advance_to(t)
            .unwrap_or_else(|e| panic!("{scheme}, L/dx = {resolution}: {e}"));
        let f = sim.fluid();
        let n = f.len() as Real;
        let err2: Real = (0..f.len())
            .map(|i| ((f.v[i][0] - exact(f.x[i][1], sim.time())) / U_MAX).powi(2))
            .sum::<Real>()
            / n;
        errors.push(err2.sqrt());
        for i in 0..f.len() {
            cross_flow = cross_flow.max(f.v[i][1].abs() / U_MAX);
            density = density.max((f.rho[i] / case.rho0 - 1.0).abs());
        }
    }
    println!(
        "{scheme}, L/dx = {resolution}: RMS (u - u_exact)/u_max at t = {TIMES:?} s: {}; \
         |v|/u_max <= {cross_flow:.1e}, |rho/rho0 - 1| <= {density:.1e}",
        errors
            .iter()
            .map(|e| format!("{e:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    PoiseuilleRun {
        errors,
        cross_flow,
        density,
    }
}

#[test]
fn poiseuille_flow_follows_the_series_solution() {
    for scheme in ["rdivu", "classical"] {
        for (res, tol) in [(20, 0.03), (40, 0.015)] {
            let r = run(scheme, res, &[]);
            for (e, t) in r.errors.iter().zip(TIMES) {
                assert!(
                    *e < tol,
                    "{scheme}, L/dx = {res}: error {e:.4} u_max at t = {t} s"
                );
            }
            assert!(r.cross_flow < 0.01, "{scheme}: |v| {:.1e}", r.cross_flow);
            assert!(r.density < 0.01, "{scheme}: density {:.1e}", r.density);
        }
    }
}

#[test]
#[ignore = "long: Poiseuille convergence, L/dx = 20, 40, 80"]
fn poiseuille_flow_converges() {
    let _g = common::long_test();
    for scheme in ["rdivu", "classical"] {
        let runs: Vec<(u32, PoiseuilleRun)> = [20, 40, 80]
            .iter()
            .map(|&r| (r, run(scheme, r, &[])))
            .collect();
        for w in runs.windows(2) {
            let (a, b) = (w[0].1.errors[4], w[1].1.errors[4]);
            println!(
                "{scheme}: steady error order {:.2} between L/dx = {} and {}",
                (a / b).ln() / 2f64.ln(),
                w[0].0,
                w[1].0
            );
            assert!(b < a, "{scheme}: the steady error does not fall");
        }
    }
}

/// How the no-slip mirror's variants do here: the velocity in every term (SCHEME.md
/// section 6 literally) against the viscous term only (the default).
#[test]
#[ignore = "report: the no-slip mirror variants on the Poiseuille flow"]
fn poiseuille_with_each_no_slip_mirror() {
    for scheme in ["rdivu", "classical"] {
        for mode in ["viscous", "full"] {
            let m = format!("wall_no_slip={mode}");
            println!("wall_no_slip = {mode}:");
            run(scheme, 40, &[m.as_str()]);
        }
    }
}
