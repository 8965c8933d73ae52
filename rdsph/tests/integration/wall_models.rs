//! The wall model's departures from SCHEME.md section 6, each an option of the case file,
//! and the tests that justify their defaults:
//!
//! - `wall_balance = "hydrostatic"`: still water next to a wall stays at rest with
//!   R-div(u); with the plain solver (`"none"`) the wall pairs' `u*` points into the bed
//!   and the water near it compresses;
//! - `wall_psi = "mirror"`: a uniform `psi` next to a wall exerts no force, as inside the
//!   fluid; with `"zero"` it pushes the first rows off the wall;
//! - `wall_no_slip`: with `"viscous"` a lid whose velocity jumps to zero at fixed corner
//!   columns is no mass source for water at rest, and the corner layout runs; with the
//!   default `"full"` (SCHEME.md) the lid's tangential velocity enters continuity at its
//!   ends;
//! - `wall_guard = true`: a particle driven into the bed is put back; without the guard it
//!   stays behind the wall surface. When it is put back from a body, the body takes the
//!   momentum it lost.

use crate::common;
use rdsph::math::{Real, Vector};
use rdsph::{kernel::WendlandC2, Simulation};

type Sim = Simulation<2, WendlandC2<2>>;

/// The still-water tank (1 m wide, 0.5 m deep) with R-div(u) at `dx = 0.025 m`.
fn tank(set: &[&str]) -> Sim {
    let mut s = vec!["scheme.kind=rdivu", "dx=0.025"];
    s.extend_from_slice(set);
    let case = common::case("hydrostatic.toml", &s);
    Sim::new(&case, "hydrostatic.toml").unwrap()
}

/// Largest `|rho/rho_hydrostatic - 1|` over the fluid, and the largest speed (m/s).
fn departure(sim: &Sim) -> (Real, Real) {
    let f = sim.fluid();
    let eos = sim.phys().eos;
    let g = 9.81;
    let mut d: Real = 0.0;
    let mut v: Real = 0.0;
    for i in 0..f.len() {
        let p = sim.case().rho0 * g * (0.5 - f.x[i][1]).max(0.0);
        d = d.max((f.rho[i] / eos.density(p) - 1.0).abs());
        v = v.max(f.v[i].norm());
    }
    (d, v)
}

/// Density departure from hydrostatic at 0.4 and 0.8 s of the R-div(u) tank.
fn tank_drift(balance: &str) -> (Real, Real) {
    let mut sim = tank(&[&format!("wall_balance={balance}")]);
    sim.advance_to(0.4).unwrap();
    let (d1, _) = departure(&sim);
    sim.advance_to(0.8).unwrap();
    let (d2, v) = departure(&sim);
    println!(
        "wall_balance = {balance}: density off hydrostatic by {d1:.3e} at 0.4 s, {d2:.3e} at \
         0.8 s; max speed {v:.3e} m/s"
    );
    (d1, d2)
}

/// With the balanced wall state the tank's density stays within `2e-4` of hydrostatic
/// (1e-4 measured: the start from a lattice settling, `Ma^2 / 100`), and does not grow
/// from 0.4 to 0.8 s. With the plain solver the wall pairs' `u* = -g dz / (2 c0)` feeds
/// the continuity equation a steady compression near the bed: the departure grows about
/// linearly (1.2e-3 to 2.2e-3 measured), to more than ten times the balanced one.
#[test]
fn rdivu_still_water_needs_the_balanced_wall_state() {
    let (b1, b2) = tank_drift("hydrostatic");
    assert!(
        b2 < 2e-4 && b2 < 1.25 * b1,
        "balanced: {b1:.3e} -> {b2:.3e}"
    );
    let (n1, n2) = tank_drift("none");
    assert!(
        n2 > 1.5 * n1,
        "plain solver: no growth, {n1:.3e} -> {n2:.3e}"
    );
    assert!(
        n2 > 10.0 * b2,
        "plain solver {n2:.3e} against balanced {b2:.3e}"
    );
}

/// A uniform `psi = 1 kPa` over water at rest (no gravity): with `wall_psi = "mirror"`
/// every particle's acceleration is round-off, next to the bed as inside (the wall side
/// mirrors the `psi` the fluid side has). With `"zero"` the particles next to the bed are
/// pushed by the missing half, `0.42 psi / (rho dx)` measured.
#[test]
fn a_uniform_psi_next_to_a_wall_is_force_free_only_when_mirrored() {
    let psi = 1000.0;
    for (model, lo, hi) in [("mirror", 0.0, 1e-9), ("zero", 0.2, 1.0)] {
        let mut sim = tank(&["gravity=[0.0, 0.0]", &format!("wall_psi={model}")]);
        sim.edit_fluid(|f| f.psi.iter_mut().for_each(|p| *p = psi));
        let (f, dx) = (sim.fluid(), sim.phys().dx);
        let scale = psi / (sim.case().rho0 * dx);
        let bed = (0..f.len())
            .filter(|&i| f.x[i][1] < dx && (0.2..0.8).contains(&f.x[i][0]))
            .map(|i| sim.rates()[i].acc.norm())
            .fold(0.0, Real::max);
        println!(
            "wall_psi = {model}: max |a| next to the bed {:.3e} psi / (rho dx)",
            bed / scale
        );
        assert!(
            bed >= lo * scale && bed <= hi * scale,
            "{model}: |a| = {bed:.3e} m/s^2 next to the bed"
        );
    }
}

/// The still-water tank with a particle of the lowest row driven 0.4 `dx` behind the bed's
/// surface at 3 m/s: with the guard it is put back on the guard's line after one step;
/// without it (`wall_guard = false`, SCHEME.md) it is still behind the line.
#[test]
fn without_the_guard_a_particle_driven_into_the_bed_stays_behind_it() {
    for guard in [true, false] {
        let mut sim = tank(&["scheme.kind=classical", &format!("wall_guard={guard}")]);
        let dx = sim.phys().dx;
        let f = sim.fluid();
        let i = (0..f.len())
            .min_by(|&a, &b| {
                let key = |k: usize| (f.x[k][1], (f.x[k][0] - 0.5).abs());
                key(a).partial_cmp(&key(b)).unwrap()
            })
            .unwrap();
        let id = f.id[i];
        sim.edit_fluid(|f| {
            f.x[i][1] = -0.4 * dx;
            f.v[i] = Vector([0.0, -3.0]);
        });
        sim.step();
        let f = sim.fluid();
        let i = f.id.iter().position(|&k| k == id).unwrap();
        let line = -rdsph::boundary::KEEP_OUT_MARGIN * dx;
        println!(
            "wall_guard = {guard}: y = {:.3} dx after a step",
            f.x[i][1] / dx
        );
        if guard {
            assert_eq!(sim.wall_returns(), 1);
            assert!(
                (f.x[i][1] - line).abs() < 1e-12,
                "not on the line: {:?}",
                f.x[i].0
            );
        } else {
            assert_eq!(sim.wall_returns(), 0);
            assert!(
                f.x[i][1] < line - 0.1 * dx,
                "came back by itself: {:?}",
                f.x[i].0
            );
        }
    }
}

/// A fluid particle driven into a free floating box (no gravity, no walls) is put back by
/// the guard, and the box takes the momentum it lost: fluid plus body momentum is kept to
/// round-off through the step (the particle alone loses `m 2 m/s`, some `0.8 kg m/s/m`).
#[test]
fn the_guard_gives_a_body_the_momentum_the_particle_lost() {
    let text = r#"
dimension = 2
dx = 0.02
u_ref = 1.0
mach = 0.05
end_time = 1.0
[scheme]
kind = "rdivu"
[domain]
min = [-2.0, -2.0]
max = [2.0, 2.0]
[[fluid]]
box = { min = [-0.4, -0.4], max = [0.4, 0.0] }
hydrostatic = false
[[body]]
name = "box"
box = { min = [-0.1, 0.0], max = [0.1, 0.1] }
density = 500.0
"#;
    let case = rdsph::case::parse(text, "t.toml", "t", &[]).expect("valid case");
    let mut sim = Sim::new(&case, "t.toml").unwrap();
    let dx = case.dx();
    let f = sim.fluid();
    let i = (0..f.len())
        .min_by(|&a, &b| {
            let d = |k: usize| (f.x[k] - Vector([0.01, -0.01])).norm2();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    // 0.4 dx inside the box's bottom face, moving up into it
    sim.edit_fluid(|f| {
        f.x[i] = Vector([0.01, 0.4 * dx]);
        f.v[i] = Vector([0.0, 2.0]);
    });
    let total = crate::common::momentum::<WendlandC2<2>>;
    let p0 = total(&sim);
    sim.step();
    let p1 = total(&sim);
    let err = (p1 - p0).norm();
    println!(
        "guard next to a body: momentum {:?} -> {:?}, change {err:.2e}",
        p0.0, p1.0
    );
    assert_eq!(sim.wall_returns(), 1);
    assert!(
        sim.bodies()[0].v[1] > 1e-4,
        "the box did not take the impulse"
    );
    assert!(
        err < 1e-10 * p0.norm().max(1.0),
        "momentum changed by {err}"
    );
}

/// The cavity (cases/cavity.toml, L/dx = 30) with the corner columns fixed, the lid only
/// over `0 < x < 1`, so that the wall velocity jumps from `U` to 0 at the top corners.
fn corner_cavity(set: &[&str]) -> (Sim, rdsph::case::Case) {
    let mut s = vec![
        "wall.0.box={ min = [0.0, 0.0], max = [1.0, 1.2] }",
        "wall.1.box={ min = [0.0, 0.0], max = [1.0, 1.0] }",
    ];
    s.extend_from_slice(set);
    let case = common::case("cavity.toml", &s);
    (Sim::new(&case, "cavity.toml").unwrap(), case)
}

/// Water at rest under the lid: with `wall_no_slip = "viscous"` the flux terms see only the
/// lid's normal motion, none, and every particle's `drho/dt` is zero to the last bit, for
/// both schemes. With `"full"` (default, SCHEME.md section 6) they see `2 U` along the lid,
/// which the lid's ends turn into a source of order `rho0 U / dx` at the top corners
/// (measured 0.22). With `"viscous"` the corner layout then runs to `t = 2 s` and no
/// particle centre gets beyond the first wall layer (`dx/2`), where with `"full"` both
/// schemes throw a particle out through the lid within 1.1 s (docs/validation.md).
#[test]
fn a_lid_meeting_fixed_corner_columns_is_no_mass_source() {
    for scheme in ["classical", "rdivu"] {
        let kind = format!("scheme.kind={scheme}");
        let mut source = [0.0; 2];
        for (k, mode) in ["viscous", "full"].iter().enumerate() {
            let m = format!("wall_no_slip={mode}");
            let (sim, case) = corner_cavity(&[&kind, &m]);
            let scale = case.rho0 * 1.0 / sim.phys().dx;
            source[k] = sim
                .rates()
                .iter()
                .map(|r| r.drho.abs())
                .fold(0.0, Real::max)
                / scale;
            println!(
                "{scheme}, wall_no_slip = {mode}: max |drho/dt| {:.3e} rho0 U / dx",
                source[k]
            );
        }
        assert_eq!(source[0], 0.0, "{scheme}: the lid is a mass source");
        assert!(source[1] > 0.1, "{scheme}: {:.3e}", source[1]);
        let (mut sim, _) = corner_cavity(&[&kind, "wall_no_slip=viscous"]);
        sim.advance_to(2.0)
            .unwrap_or_else(|e| panic!("{scheme}: {e}"));
        let dx = sim.phys().dx;
        let escape = sim
            .fluid()
            .x
            .iter()
            .map(|x| (0..2).map(|a| (-x[a]).max(x[a] - 1.0)).fold(0.0, Real::max))
            .fold(0.0, Real::max);
        println!(
            "{scheme}: corner layout to t = 2 s, escape {:.3} dx",
            escape / dx
        );
        assert!(
            escape < 0.5 * dx,
            "{scheme}: a particle {:.2} dx outside",
            escape / dx
        );
    }
}
