//! Lid-driven cavity at Re = 100 (cases/cavity.toml) against Ghia, Ghia & Shin (1982),
//! J. Comput. Phys. 48, 387-411, Table I (u on the vertical centreline x = 0.5) and
//! Table II (v on the horizontal centreline y = 0.5), in data/ghia_1982_re100.csv.
//!
//! Unit square, lid at y = 1 moving at U = 1 m/s, no-slip walls, rho0 = 1, mu = 0.01 Pa s,
//! Mach 0.1, both schemes (classical SPH, the case default, and R-div(u)). Each run goes to
//! t = 15 s; the kinetic energy has levelled off by t = 8-10 s (at L/dx = 30, 60 and 90),
//! and the test requires its means over `(5, 10]` and `(10, 15]` s to agree within 5 %
//! (they differ by 0.3-2 %, the particle noise of the steady state). The profiles are
//! averaged over `(10, 15]` s, sampled every 0.5 s, by a linear moving-least-squares fit of
//! the particle velocities ([`velocity_at`]).
//!
//! Errors are taken at Ghia's 15 interior points of each profile (the wall points carry the
//! boundary condition), relative to U. The SPH profiles have Ghia's shape but are too weak
//! everywhere (the vortex's stream function is 17 % short at L/dx = 30, 10 % at 60), and
//! the error shrinks slowly with the resolution: classical u RMS 0.037, 0.023, 0.018 and
//! v RMS 0.039, 0.029, 0.023 at L/dx = 30, 60, 90 (about dx^0.6). Tolerances:
//! - RMS error below 0.05 U at L/dx = 30 and 0.04 U at 60, no point off by more than 0.1 U
//!   (0.07 U at 60). The worst measured values are 0.041 and 0.073 at 30 (R-div(u), v),
//!   0.031 and 0.054 at 60: the bounds leave 25-40 % for changes of the particle noise
//!   (different end times or averaging windows move the RMS by up to 10 %). The flow of the
//!   start-up, averaged over its first 3 s, is off by 0.06-0.07 U RMS.
//! - the primary vortex centre (minimum of the stream function) within 0.05 L of Ghia's
//!   (0.6172, 0.7344) at 30 and 0.03 L at 60: measured 0.022 and 0.020 L away (0.018 at 90),
//!   the centre about 0.02 L too high. The Stokes-flow centre (0.5, 0.765) is 0.12 L from
//!   Ghia's, so the bound checks the downstream shift of the vortex by inertia at Re = 100;
//!   0.05 L is 1.5 dx at L/dx = 30.
//! - `psi_min` within 0.7 to 1.1 times Ghia's -0.1034 (measured 0.83-0.92 times): a sanity
//!   bound on the vortex strength, which depends little on Re (Stokes flow: -0.100).
//! - no particle centre more than `dx/2` outside the cavity, i.e. beyond the first wall
//!   layer (measured at most 0.14 dx at L/dx = 30, 0.27 dx for classical at 90). With
//!   R-div(u) at L/dx = 60 the lid drags one particle in the top-right corner into the
//!   right wall, and the wall guard holds it a quarter spacing behind the wall surface
//!   (docs/validation.md, "The wall guard").
//!
//! `L/dx = 30` runs in CI (about 12 s for classical and 45 s for R-div(u) on 2 cores);
//! `L/dx = 60` is `#[ignore]`d (`cargo test -p rdsph --test integration -- cavity:: --ignored
//! --nocapture`, about 80 s for classical and 320 s for R-div(u) on 2 cores).

// index loops over vector components and matrix rows read better here, as in the library
#![allow(clippy::needless_range_loop)]

use crate::common;

use rdsph::kernel::{Kernel, WendlandC2};
use rdsph::math::{Real, Vector};
use rdsph::Simulation;
use std::time::Instant;

type Sim = Simulation<2, WendlandC2<2>>;

/// Ghia's vortex centre and stream-function minimum at Re = 100.
const GHIA_CENTRE: (Real, Real) = (0.6172, 0.7344);
const GHIA_PSI_MIN: Real = -0.103423;

/// Ghia's centreline profiles: `(y, u)` on `x = 0.5` and `(x, v)` on `y = 0.5`, wall points
/// (where the value is the boundary condition) left out.
struct Ghia {
    u: Vec<(Real, Real)>,
    v: Vec<(Real, Real)>,
}

fn ghia() -> Ghia {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/ghia_1982_re100.csv");
    let text = std::fs::read_to_string(path).unwrap();
    let mut g = Ghia {
        u: Vec::new(),
        v: Vec::new(),
    };
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (c, val): (Real, Real) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        if c <= 0.0 || c >= 1.0 {
            continue;
        }
        match f[0] {
            "x=0.5" => g.u.push((c, val)),
            "y=0.5" => g.v.push((c, val)),
            other => panic!("unknown line {other}"),
        }
    }
    assert_eq!((g.u.len(), g.v.len()), (15, 15));
    g
}

/// Fluid particles bucketed on a grid of cell size `support` over the cavity, for
/// interpolation.
struct Buckets {
    cell: Real,
    n: usize,
    cells: Vec<Vec<usize>>,
}

impl Buckets {
    fn new(x: &[Vector<2>], support: Real) -> Self {
        // the cavity [0, 1]^2 and one ring of cells around it
        let n = (1.0 / support).ceil() as usize + 2;
        let mut cells = vec![Vec::new(); n * n];
        for (j, p) in x.iter().enumerate() {
            let (a, b) = Self::index(p, support, n);
            cells[a + n * b].push(j);
        }
        Self {
            cell: support,
            n,
            cells,
        }
    }
    fn index(x: &Vector<2>, cell: Real, n: usize) -> (usize, usize) {
        let c = |v: Real| ((v / cell).floor() as i64 + 1).clamp(0, n as i64 - 1) as usize;
        (c(x[0]), c(x[1]))
    }
    /// Calls `f` for every particle in the 3 x 3 cells around `x`.
    fn near(&self, x: &Vector<2>, mut f: impl FnMut(usize)) {
        let (a, b) = Self::index(x, self.cell, self.n);
        for bb in b.saturating_sub(1)..(b + 2).min(self.n) {
            for aa in a.saturating_sub(1)..(a + 2).min(self.n) {
                for &j in &self.cells[aa + self.n * bb] {
                    f(j);
                }
            }
        }
    }
}

fn det3(m: &[[Real; 3]; 3]) -> Real {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Velocity at `x`: the constant term of a linear moving-least-squares fit of the fluid
/// velocities, weights `V_j W(|x - x_j|)`. It is exact for linear fields even where a wall
/// cuts the kernel support; a Shepard average `sum u_j V_j W / sum V_j W` is biased there
/// towards the interior, by several hundredths of U at Ghia's points next to the lid at
/// L/dx = 30, where u changes by 0.2 U over one spacing. Shepard where the fit is singular.
fn velocity_at(sim: &Sim, b: &Buckets, x: &Vector<2>) -> Vector<2> {
    let f = sim.fluid();
    let k = &sim.kernel();
    let s2 = k.support() * k.support();
    let mut a = [[0.0; 3]; 3];
    let mut rhs = [[0.0; 3]; 2];
    b.near(x, |j| {
        let d = f.x[j] - *x;
        let r2 = d.norm2();
        if r2 >= s2 {
            return;
        }
        let w = f.mass[j] / f.rho[j] * k.w(r2.sqrt());
        let p = [1.0, d[0], d[1]];
        for r in 0..3 {
            for c in 0..3 {
                a[r][c] += w * p[r] * p[c];
            }
            for comp in 0..2 {
                rhs[comp][r] += w * p[r] * f.v[j][comp];
            }
        }
    });
    assert!(a[0][0] > 0.0, "no fluid particle near {:?}", x.0);
    let det = det3(&a);
    // det scales as a00^3 h^4: compare with that to judge the conditioning
    let h2 = sim.phys().h * sim.phys().h;
    if det.abs() < 1e-6 * a[0][0].powi(3) * h2 * h2 {
        return Vector([rhs[0][0] / a[0][0], rhs[1][0] / a[0][0]]);
    }
    let mut out = Vector::<2>::zero();
    for comp in 0..2 {
        // Cramer's rule for the constant term
        let mut m = a;
        for r in 0..3 {
            m[r][0] = rhs[comp][r];
        }
        out[comp] = det3(&m) / det;
    }
    out
}

/// What one run gives.
struct CavityRun {
    scheme: String,
    resolution: u32,
    dx: Real,
    /// `(t, kinetic energy)` (s, J/m), every 0.5 s.
    ke: Vec<(Real, Real)>,
    /// Mean kinetic energy over the two windows `(T-10, T-5]`, `(T-5, T]` (J/m).
    ke_windows: (Real, Real),
    /// Time-averaged u at Ghia's `y` on `x = 0.5`, v at Ghia's `x` on `y = 0.5` (m/s).
    u: Vec<Real>,
    v: Vec<Real>,
    /// RMS and largest errors against Ghia, over U.
    u_rms: Real,
    u_max: Real,
    v_rms: Real,
    v_max: Real,
    /// Minimum of the stream function (m^2/s) and where it is (m).
    psi_min: Real,
    centre: (Real, Real),
    /// `|psi(x, 1)|` from integrating u from the bottom, largest over x (m^2/s): zero for
    /// an exactly conserved discrete flux; its half is the uncertainty of `psi`.
    psi_closure: Real,
    /// Largest distance of a fluid particle centre outside the cavity (m), 0 if none.
    escape: Real,
    /// Times the wall guard put a particle back on a wall surface it had crossed.
    wall_returns: u64,
    wall_seconds: f64,
    steps: u64,
}

impl CavityRun {
    fn centre_error(&self) -> Real {
        (self.centre.0 - GHIA_CENTRE.0).hypot(self.centre.1 - GHIA_CENTRE.1)
    }
    fn combined_rms(&self) -> Real {
        (0.5 * (self.u_rms * self.u_rms + self.v_rms * self.v_rms)).sqrt()
    }
}

/// Runs `cases/cavity.toml` with `scheme` at `L/dx = resolution` to `end_time` (s).
fn run(scheme: &str, resolution: u32, end_time: Real) -> CavityRun {
    run_with(scheme, resolution, end_time, &[])
}

/// [`run`] with further overrides `set`.
fn run_with(scheme: &str, resolution: u32, end_time: Real, set: &[&str]) -> CavityRun {
    let res = format!("resolution={resolution}");
    let kind = format!("scheme.kind={scheme}");
    let mut all = vec![res.as_str(), kind.as_str()];
    all.extend_from_slice(set);
    let case = common::case("cavity.toml", &all);
    let g = ghia();
    let start = Instant::now();
    let mut sim = Sim::new(&case, "cavity.toml").unwrap();
    let (sample_dt, window) = (0.5, 5.0);
    // u on a grid of nodes (ix, iy)/ng for the stream function
    let ng = 100;
    let node = |ix: usize, iy: usize| ix + (ng + 1) * iy;
    let mut ke = Vec::new();
    let mut u = vec![0.0; g.u.len()];
    let mut v = vec![0.0; g.v.len()];
    let mut ugrid = vec![0.0; (ng + 1) * (ng + 1)];
    let mut n_avg = 0;
    let mut escape: Real = 0.0;
    let samples = (end_time / sample_dt).round() as usize;
    for k in 1..=samples {
        let t = k as Real * sample_dt;
        sim.advance_to(t)
            .unwrap_or_else(|e| panic!("{scheme} L/dx = {resolution}: {e}"));
        let f = sim.fluid();
        ke.push((
            t,
            (0..f.len())
                .map(|i| 0.5 * f.mass[i] * f.v[i].norm2())
                .sum::<Real>(),
        ));
        for x in &f.x {
            for c in 0..2 {
                let e = (-x[c]).max(x[c] - 1.0);
                if e > escape {
                    escape = e;
                    if e > 0.25 * case.dx() {
                        println!(
                            "   {scheme} L/dx = {resolution}: particle at {:?}, {:.2} dx outside \
                             the cavity, t = {t}",
                            x.0,
                            e / case.dx()
                        );
                    }
                }
            }
        }
        if t > end_time - window + 1e-9 {
            let b = Buckets::new(&f.x, sim.kernel().support());
            for (s, (y, _)) in u.iter_mut().zip(&g.u) {
                *s += velocity_at(&sim, &b, &Vector([0.5, *y]))[0];
            }
            for (s, (x, _)) in v.iter_mut().zip(&g.v) {
                *s += velocity_at(&sim, &b, &Vector([*x, 0.5]))[1];
            }
            for iy in 1..ng {
                for ix in 1..ng {
                    let x = Vector([ix as Real, iy as Real]) / ng as Real;
                    ugrid[node(ix, iy)] += velocity_at(&sim, &b, &x)[0];
                }
            }
            n_avg += 1;
        }
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let n = n_avg as Real;
    for s in u.iter_mut().chain(v.iter_mut()).chain(ugrid.iter_mut()) {
        *s /= n;
    }
    // boundary nodes: u = 0 on the fixed walls (and at the corners), U = 1 on the lid
    for ix in 1..ng {
        ugrid[node(ix, ng)] = 1.0;
    }
    let errors = |sph: &[Real], refs: &[(Real, Real)]| {
        let d: Vec<Real> = sph.iter().zip(refs).map(|(s, (_, r))| s - r).collect();
        let rms = (d.iter().map(|e| e * e).sum::<Real>() / d.len() as Real).sqrt();
        (rms, d.iter().map(|e| e.abs()).fold(0.0, Real::max))
    };
    let (u_rms, u_max) = errors(&u, &g.u);
    let (v_rms, v_max) = errors(&v, &g.v);
    // psi = int_0^y u dy' (trapezoid) should vanish again at the lid; the discrete flux
    // does not close exactly (the last half spacing under the lid is not resolved), so psi
    // is the mean of the integrals from the bottom and from the lid
    let dy = 1.0 / ng as Real;
    let mut psi = vec![0.0; (ng + 1) * (ng + 1)];
    let mut psi_closure: Real = 0.0;
    for ix in 0..=ng {
        let mut up = vec![0.0; ng + 1];
        for iy in 1..=ng {
            up[iy] = up[iy - 1] + 0.5 * dy * (ugrid[node(ix, iy - 1)] + ugrid[node(ix, iy)]);
        }
        psi_closure = psi_closure.max(up[ng].abs());
        for iy in 0..=ng {
            psi[node(ix, iy)] = up[iy] - 0.5 * up[ng];
        }
    }
    let (mut psi_min, mut at) = (Real::INFINITY, (0, 0));
    for iy in 1..ng {
        for ix in 1..ng {
            if psi[node(ix, iy)] < psi_min {
                psi_min = psi[node(ix, iy)];
                at = (ix, iy);
            }
        }
    }
    // vertex of the parabola through the minimum and its two neighbours, per axis
    let vertex = |m: Real, c: Real, p: Real| {
        let den = m - 2.0 * c + p;
        if den > 0.0 {
            (0.5 * (m - p) / den).clamp(-1.0, 1.0)
        } else {
            0.0
        }
    };
    let (ix, iy) = at;
    let c = psi_min;
    let ox = vertex(psi[node(ix - 1, iy)], c, psi[node(ix + 1, iy)]);
    let oy = vertex(psi[node(ix, iy - 1)], c, psi[node(ix, iy + 1)]);
    let mean = |lo: Real, hi: Real| {
        let w: Vec<Real> = ke
            .iter()
            .filter(|(t, _)| *t > lo + 1e-9 && *t < hi + 1e-9)
            .map(|(_, e)| *e)
            .collect();
        w.iter().sum::<Real>() / w.len() as Real
    };
    let ke_windows = (
        mean(end_time - 2.0 * window, end_time - window),
        mean(end_time - window, end_time),
    );
    let r = CavityRun {
        scheme: scheme.to_string(),
        resolution,
        dx: case.dx(),
        ke,
        ke_windows,
        u,
        v,
        u_rms,
        u_max,
        v_rms,
        v_max,
        psi_min,
        centre: ((ix as Real + ox) * dy, (iy as Real + oy) * dy),
        psi_closure,
        escape,
        wall_returns: sim.wall_returns(),
        wall_seconds,
        steps: sim.steps(),
    };
    report(&r, &g);
    r
}

fn report(r: &CavityRun, g: &Ghia) {
    println!(
        "== {}, L/dx = {}: {:.1} s wall, {} steps",
        r.scheme, r.resolution, r.wall_seconds, r.steps
    );
    let ke: Vec<String> =
        r.ke.iter()
            .filter(|(t, _)| (t % 2.0).abs() < 1e-9)
            .map(|(t, e)| format!("{t:.0}:{e:.5}"))
            .collect();
    println!("   kinetic energy (s:J/m) {}", ke.join(" "));
    println!(
        "   window means {:.5} {:.5} J/m ({:+.2} %)",
        r.ke_windows.0,
        r.ke_windows.1,
        100.0 * (r.ke_windows.1 / r.ke_windows.0 - 1.0)
    );
    println!("   y       u_sph    u_ghia  |  x       v_sph    v_ghia");
    for k in 0..g.u.len() {
        println!(
            "   {:.4}  {:+.4}  {:+.4}  |  {:.4}  {:+.4}  {:+.4}",
            g.u[k].0, r.u[k], g.u[k].1, g.v[k].0, r.v[k], g.v[k].1
        );
    }
    println!(
        "   error/U: u RMS {:.4} max {:.4}; v RMS {:.4} max {:.4}",
        r.u_rms, r.u_max, r.v_rms, r.v_max
    );
    println!(
        "   vortex centre ({:.4}, {:.4}), {:.4} from Ghia's; psi_min {:.4} (Ghia {GHIA_PSI_MIN}), \
         flux closure {:.4}",
        r.centre.0,
        r.centre.1,
        r.centre_error(),
        r.psi_min,
        r.psi_closure
    );
    println!(
        "   largest escape outside the cavity {:.3} dx; particles put back on a wall {}",
        r.escape / r.dx,
        r.wall_returns
    );
}

/// The assertions of one run: steady state, profiles within `rms_tol` (RMS) and `max_tol`
/// (largest point error) of Ghia's, vortex centre within `centre_tol` (all over U or L), no
/// particle centre farther than `escape_tol` spacings outside the cavity.
fn check(r: &CavityRun, rms_tol: Real, max_tol: Real, centre_tol: Real, escape_tol: Real) {
    let name = format!("{} L/dx = {}", r.scheme, r.resolution);
    let (a, b) = r.ke_windows;
    assert!(
        (b - a).abs() < 0.05 * b,
        "{name}: not steady, kinetic energy {a} then {b}"
    );
    assert!(
        r.escape < escape_tol * r.dx,
        "{name}: a particle {} m outside the cavity",
        r.escape
    );
    assert!(r.u_rms < rms_tol, "{name}: u RMS error {}", r.u_rms);
    assert!(r.v_rms < rms_tol, "{name}: v RMS error {}", r.v_rms);
    assert!(r.u_max < max_tol, "{name}: u max error {}", r.u_max);
    assert!(r.v_max < max_tol, "{name}: v max error {}", r.v_max);
    assert!(
        r.centre_error() < centre_tol,
        "{name}: vortex centre {:?}",
        r.centre
    );
    let strength = r.psi_min / GHIA_PSI_MIN;
    assert!(
        (0.7..1.1).contains(&strength),
        "{name}: psi_min {}",
        r.psi_min
    );
}

/// The L/dx = 30 check of one scheme; one test per scheme, so that the test harness runs
/// the two at once.
fn ghia_at_l30(scheme: &str) {
    let r = run(scheme, 30, 15.0);
    check(&r, 0.05, 0.1, 0.05, 0.5);
    println!("combined u, v RMS error: {scheme} {:.4}", r.combined_rms());
}

#[test]
fn cavity_re100_matches_ghia_at_l30_classical() {
    ghia_at_l30("classical");
}

#[test]
fn cavity_re100_matches_ghia_at_l30_rdivu() {
    ghia_at_l30("rdivu");
}

#[test]
#[ignore]
fn cavity_re100_matches_ghia_at_l60() {
    let _one_at_a_time = common::long_test();
    let classical = run("classical", 60, 15.0);
    let rdivu = run("rdivu", 60, 15.0);
    check(&classical, 0.04, 0.07, 0.03, 0.5);
    // the lid drags a particle in the top-right corner into the right wall, where the
    // mirrored wall has no restoring force (docs/validation.md); the wall guard holds it a
    // quarter spacing behind the surface
    check(&rdivu, 0.04, 0.07, 0.03, 0.5);
    println!(
        "combined u, v RMS error: classical {:.4}, R-div(u) {:.4}",
        classical.combined_rms(),
        rdivu.combined_rms()
    );
}

/// The no-slip mirror with the moving lid and the Morris viscosity on a given velocity
/// field, one rate evaluation (classical scheme, `alpha = 0`: at `p = 0` and `rho = rho0`
/// only the viscous term acts). The plane Couette profile `u = U y` between the fixed bed
/// and the lid satisfies both walls' conditions and has no curvature: its viscous force
/// vanishes in the interior, and the walls' shear balances, so the column has no net force.
/// The parabola `u = U y^2` also meets both conditions; its net force over a column must be
/// `mu u'' L = 2 mu U`.
///
/// Next to each wall the mirror `u_w = 2 v_w - u_i` (the same for every wall layer) is not
/// the linear extension of the profile: in the Couette field the first row gets `+0.08
/// mu U/(rho0 L dx)` and the second `-0.08` (measured `+-0.0231` m/s^2 at L/dx = 30), which
/// cancel in the column. That is a first-order error of the wall condition (an effective
/// slip of order dx); it is printed here, not asserted.
#[test]
fn lid_and_bed_balance_the_couette_shear() {
    let case = common::case(
        "cavity.toml",
        &["scheme.kind=classical", "scheme.classical.alpha=0"],
    );
    let mut sim = Sim::new(&case, "cavity.toml").unwrap();
    let (mu, dx) = (case.viscosity, case.dx());
    type Profile = (&'static str, fn(Real) -> Real, Real);
    let profiles: [Profile; 2] = [("U y", |y| y, 0.0), ("U y^2", |y| y * y, 2.0 * mu)];
    for (name, u, net) in profiles {
        sim.edit_fluid(|f| {
            for i in 0..f.len() {
                f.v[i] = Vector([u(f.x[i][1]), 0.0]);
            }
        });
        // the column of particles just right of x = 0.5, away from the side walls
        let mut column: Vec<(Real, Real, Real)> = (0..sim.fluid().len())
            .filter(|&i| (sim.fluid().x[i][0] - 0.5 - 0.5 * dx).abs() < 0.25 * dx)
            .map(|i| {
                let a = sim.rates()[i].acc;
                (sim.fluid().x[i][1], a[0], a[1])
            })
            .collect();
        column.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(column.len(), case.resolution.unwrap() as usize);
        let force: Real = column.iter().map(|c| case.rho0 * dx * c.1).sum();
        println!(
            "u = {name}: column force {force:.5} N/m^2 (exact {net}); rows next to the bed \
             {:+.4} {:+.4}, to the lid {:+.4} {:+.4}, interior {:+.4} m/s^2",
            column[0].1,
            column[1].1,
            column[column.len() - 2].1,
            column[column.len() - 1].1,
            column[column.len() / 2].1,
        );
        assert!(
            (force - net).abs() < 0.05 * mu.max(net.abs()),
            "{name}: {force} vs {net}"
        );
        for (y, ax, ay) in &column[2..column.len() - 2] {
            // interior: the lattice value of the Morris Laplacian (4 % high for the
            // parabola at h/dx = 1.5), no wall influence beyond the second row
            assert!(
                (ax - net / case.rho0).abs() < 0.05 * mu.max(net.abs()) && ay.abs() < 1e-12,
                "{name}: acc ({ax}, {ay}) at y = {y}"
            );
        }
    }
}

/// The cavity with `wall_no_slip = "viscous"` (the free-slip mirror in the flux terms, the
/// linear extension in the viscous term) at L/dx = 30, for docs/validation.md: printed,
/// not asserted (`--ignored --nocapture`).
#[test]
#[ignore = "report: the cavity with wall_no_slip = viscous"]
fn cavity_with_the_viscous_no_slip_mirror() {
    for scheme in ["classical", "rdivu"] {
        run_with(scheme, 30, 15.0, &["wall_no_slip=viscous"]);
    }
}
