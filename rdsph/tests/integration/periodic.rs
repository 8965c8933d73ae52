//! Periodic sides (`[domain] periodic`), for every scheme:
//! - momentum is conserved to round-off across the faces (the pair forces stay
//!   antisymmetric, the separation of each pair its nearest image);
//! - the faces are invisible: the Taylor-Green vortex computed in a domain shifted by a
//!   whole number of spacings, so that the faces cut the flow elsewhere, gives the same
//!   velocities at the same particles to round-off;
//! - a uniform stream crosses the faces: every particle keeps its velocity, none is lost,
//!   and positions stay in the domain (within half the neighbour skin);
//! - walls on the other axes: a channel periodic along `x` with no-slip walls and a body
//!   force stays invariant along `x` (every particle of a row has the same velocity);
//! - one and two threads give the same bits.

use crate::common;

use rdsph::case::Case;
use rdsph::kernel::WendlandC2;
use rdsph::math::{Real, Vector};
use rdsph::Simulation;

type Sim2 = Simulation<2, WendlandC2<2>>;

fn tg(scheme: &str, set: &[&str]) -> Case {
    let kind = format!("scheme.kind={scheme}");
    let mut all = vec!["resolution=40", kind.as_str()];
    all.extend_from_slice(set);
    common::case("taylor_green.toml", &all)
}

const SCHEMES: [&str; 3] = ["classical", "riemann", "rdivu"];

#[test]
fn momentum_is_conserved_across_periodic_faces_for_every_scheme() {
    for scheme in SCHEMES {
        let case = tg(scheme, &[]);
        let mut sim = Sim2::new(&case, "taylor_green.toml").unwrap();
        let mass: Real = sim.fluid().mass.iter().sum();
        let mut worst: Real = 0.0;
        for _ in 0..100 {
            sim.step();
            worst = worst.max(common::momentum(&sim).norm() / mass);
        }
        // U = 1 m/s: round-off of sums of some 1e3 terms of order U
        assert!(worst < 1e-13, "{scheme}: momentum {worst:.2e} of M U");
    }
}

/// Velocities after `steps` steps of the Taylor-Green case in the domain shifted by
/// `(sx, sy)` spacings, by particle, keyed by the initial position modulo the period.
fn shifted_velocities(
    scheme: &str,
    sx: u32,
    sy: u32,
    steps: usize,
) -> Vec<((i64, i64), Vector<2>)> {
    let dx = 1.0 / 40.0;
    let (ox, oy) = (sx as Real * dx, sy as Real * dx);
    let min = format!("domain.min=[{ox}, {oy}]");
    let max = format!("domain.max=[{}, {}]", ox + 1.0, oy + 1.0);
    let bmin = format!("fluid.0.box.min=[{ox}, {oy}]");
    let bmax = format!("fluid.0.box.max=[{}, {}]", ox + 1.0, oy + 1.0);
    let case = tg(scheme, &[&min, &max, &bmin, &bmax]);
    let mut sim = Sim2::new(&case, "taylor_green.toml").unwrap();
    let key = |x: &Vector<2>| {
        let k = |v: Real| ((v / dx - 0.5).round() as i64).rem_euclid(40);
        (k(x[0]), k(x[1]))
    };
    let start: Vec<(i64, i64)> = sim.fluid().x.iter().map(key).collect();
    let ids = sim.fluid().id.clone();
    let mut by_id = vec![(0, 0); ids.len()];
    for (k, &id) in ids.iter().enumerate() {
        by_id[id as usize] = start[k];
    }
    for _ in 0..steps {
        sim.step();
    }
    let f = sim.fluid();
    let mut out: Vec<((i64, i64), Vector<2>)> = (0..f.len())
        .map(|i| (by_id[f.id[i] as usize], f.v[i]))
        .collect();
    out.sort_by_key(|p| p.0);
    out
}

#[test]
fn periodic_faces_are_invisible_to_the_flow() {
    for scheme in ["classical", "rdivu"] {
        let a = shifted_velocities(scheme, 0, 0, 60);
        let b = shifted_velocities(scheme, 13, 22, 60);
        assert_eq!(a.len(), 1600);
        let mut worst: Real = 0.0;
        for (p, q) in a.iter().zip(&b) {
            assert_eq!(p.0, q.0);
            worst = worst.max((p.1 - q.1).norm());
        }
        // the two runs differ only in the rounding of positions (1e-16 m) and the order
        // of the sums: a face that lost or doubled a neighbour would give O(1e-2 U)
        assert!(
            worst < 1e-9,
            "{scheme}: velocities differ by {worst:.2e} m/s"
        );
    }
}

#[test]
fn a_uniform_stream_crosses_the_faces_unchanged() {
    for scheme in SCHEMES {
        let case = tg(
            scheme,
            &[
                "fluid.0.velocity=[1.0, 0.5]",
                "fluid.0.pressure=0.0",
                "viscosity=0.0",
                "end_time=0.3",
            ],
        );
        let mut sim = Sim2::new(&case, "taylor_green.toml").unwrap();
        let n = sim.fluid().len();
        sim.advance_to(0.3).unwrap();
        let f = sim.fluid();
        assert_eq!(f.len(), n, "{scheme}: particles lost");
        assert_eq!(sim.lost(), 0);
        let slack = 0.5 * case.neighbour_skin * case.h() + 1e-12;
        for i in 0..n {
            let dv = (f.v[i] - Vector([1.0, 0.5])).norm();
            assert!(
                dv < 1e-9,
                "{scheme}: particle {i} velocity changed by {dv:.2e}"
            );
            for k in 0..2 {
                assert!(
                    f.x[i][k] >= -slack && f.x[i][k] < 1.0 + slack,
                    "{scheme}: particle {i} at {:?} outside the domain",
                    f.x[i]
                );
            }
        }
    }
}

/// A channel `0 < y < 0.2` periodic along `x` (0.3 m), no-slip walls below and above, the
/// flow driven by a body force along `x`.
fn channel(scheme: &str) -> Case {
    let text = format!(
        r#"
name = "channel"
dimension = 2
dx = 0.01
rho0 = 1000.0
u_ref = 0.1
mach = 0.1
viscosity = 1.0
gravity = [0.5, 0.0]
end_time = 0.2
[scheme]
kind = "{scheme}"
[domain]
min = [0.0, 0.0]
max = [0.3, 0.2]
periodic = ["x"]
[[fluid]]
box = {{ min = [0.0, 0.0], max = [0.3, 0.2] }}
[[wall]]
name = "plates"
box = {{ min = [0.0, 0.0], max = [0.3, 0.2] }}
faces = ["y-", "y+"]
slip = "no_slip"
"#
    );
    rdsph::case::parse(&text, "channel.toml", "channel", &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn walls_on_the_other_axes_keep_the_channel_invariant_along_the_period() {
    for scheme in SCHEMES {
        let case = channel(scheme);
        let mut sim = Sim2::new(&case, "channel.toml").unwrap();
        sim.advance_to(0.05).unwrap();
        let f = sim.fluid();
        // rows by initial height: every particle of a row has the same velocity
        let mut rows: std::collections::BTreeMap<i64, Vec<Vector<2>>> = Default::default();
        for i in 0..f.len() {
            rows.entry((f.x[i][1] * 1e4).round() as i64)
                .or_default()
                .push(f.v[i]);
        }
        let mut worst: Real = 0.0;
        let mut peak: Real = 0.0;
        for v in rows.values() {
            for w in v {
                worst = worst.max((*w - v[0]).norm());
                peak = peak.max(w[0]);
            }
        }
        // the force has moved the fluid (g t = 0.025 m/s at the centre)
        assert!(peak > 0.01, "{scheme}: peak {peak}");
        assert!(
            worst < 1e-10 * peak.max(1.0),
            "{scheme}: rows differ by {worst:.2e}"
        );
        assert_eq!(rows.len(), 20, "{scheme}: particles left their rows");
    }
}

#[test]
fn periodic_runs_give_identical_bits_for_one_and_two_threads() {
    let case = tg("rdivu", &["resolution=160"]);
    let bits = |n| {
        common::with_threads(n, || {
            let mut sim = Sim2::new(&case, "taylor_green.toml").unwrap();
            for _ in 0..40 {
                sim.step();
            }
            let f = sim.fluid();
            let mut b = Vec::new();
            for i in 0..f.len() {
                b.push(f.id[i] as u64);
                b.extend(f.x[i].0.iter().map(|v| v.to_bits()));
                b.extend(f.v[i].0.iter().map(|v| v.to_bits()));
                b.push(f.rho[i].to_bits());
                b.push(f.psi[i].to_bits());
            }
            b
        })
    };
    assert!(
        bits(1) == bits(2),
        "periodic states differ between 1 and 2 threads"
    );
}
