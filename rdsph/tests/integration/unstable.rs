//! A run that goes unstable stops with a diagnosis in `summary.json` and keeps what it wrote.

use crate::common;

use rdsph::{run_case, RunOptions};

fn out_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rdsph-unstable-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn speed_limit_stops_the_run_and_keeps_outputs() {
    // the dam-break front exceeds 0.05 c0 = 2.2 m/s at about t = 0.1 s
    let case = common::case(
        "dambreak.toml",
        &[
            "dx=0.05",
            "limits.max_speed_over_c0=0.05",
            "output_interval=0.02",
        ],
    );
    let dir = out_dir("speed");
    let s = run_case(
        &case,
        "dambreak.toml",
        &RunOptions {
            out_dir: dir.clone(),
            end_time: Some(1.0),
            threads: Some(1),
            stop: None,
        },
        &mut (),
    )
    .unwrap();
    assert!(s.status.starts_with("unstable: particle"), "{}", s.status);
    assert!(
        s.status.contains("limits.max_speed_over_c0"),
        "{}",
        s.status
    );
    assert!(
        s.final_time > 0.02 && s.final_time < 1.0,
        "{}",
        s.final_time
    );
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"unstable: particle"));
    // snapshots written before the stop are still listed and readable, plus the final one
    let snaps = rdsph::io::list_snapshots(&dir).unwrap();
    assert!(snaps.len() >= 3, "{}", snaps.len());
    for (_, p) in &snaps {
        rdsph::io::vtk::read_vtu(p).unwrap();
    }
    let (_, rows) = rdsph::io::read_csv(&dir.join("run.csv")).unwrap();
    assert!(rows.len() > 5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn blow_up_is_caught_as_non_finite_or_too_fast() {
    // no dissipation at all and a time step ten times the acoustic limit: the run explodes
    let case = common::case(
        "dambreak.toml",
        &[
            "dx=0.05",
            "cfl=1.0",
            "scheme.classical.alpha=0.0",
            "scheme.classical.diffusion=\"none\"",
            "mach=0.02",
        ],
    );
    let case = {
        let mut c = case;
        // bypass the CFL <= 1 check through the API: a user could not do this from a case file
        c.cfl = 10.0;
        c
    };
    let dir = out_dir("blowup");
    let s = run_case(
        &case,
        "dambreak.toml",
        &RunOptions {
            out_dir: dir.clone(),
            end_time: Some(0.5),
            threads: Some(1),
            stop: None,
        },
        &mut (),
    )
    .unwrap();
    assert!(s.status.starts_with("unstable:"), "{}", s.status);
    println!("{}", s.status);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn density_band_names_the_particle_and_keeps_the_last_good_checkpoint() {
    // a 1.3 % band: the column starts within 1 % of rho0 and its corner particle leaves
    // the band as the column starts to collapse (t = 0.075 s)
    let case = common::case(
        "dambreak.toml",
        &[
            "dx=0.05",
            "limits.max_density_change=0.013",
            "checkpoint_interval=0.02",
        ],
    );
    let dir = out_dir("density");
    let s = run_case(
        &case,
        "dambreak.toml",
        &RunOptions {
            out_dir: dir.clone(),
            end_time: Some(2.0),
            threads: Some(1),
            stop: None,
        },
        &mut (),
    )
    .unwrap();
    println!("{}", s.status);
    assert!(s.status.starts_with("unstable: particle"), "{}", s.status);
    assert!(
        s.status.contains("limits.max_density_change"),
        "{}",
        s.status
    );
    assert!(
        s.status.contains(" at [") && s.status.contains("t = "),
        "{}",
        s.status
    );
    // the last checkpoint is a good state before the failure: it resumes (and fails again
    // at the same step, deterministically)
    let ck = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    let meta = rdsph::io::checkpoint::decode_meta(&ck).unwrap();
    assert!(
        meta.steps < s.steps,
        "checkpoint {} vs failure {}",
        meta.steps,
        s.steps
    );
    let again = rdsph::resume_case(
        &RunOptions {
            out_dir: dir.clone(),
            end_time: None,
            threads: Some(2),
            stop: None,
        },
        &mut (),
    )
    .unwrap();
    assert_eq!(again.status, s.status);
    assert_eq!(again.steps, s.steps);
    std::fs::remove_dir_all(&dir).unwrap();
}
