//! The arithmetic paths give the same bits (`rdsph::arch`, docs/reliability.md,
//! "Arithmetic paths and bits"): short runs of every scheme, both precisions, particle
//! shifting and 3-D, on every path this CPU has (`RDSPH_SIMD=NAME`), write byte for byte
//! the same `run.csv` and snapshots as on the portable path, and `summary.json` names the
//! path each ran on. On a CPU without AVX2 and FMA there is only the portable path.

use rdsph::arch::Path as Simd;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rdsph");
const CASES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases");

mod common;
use common::TempDir;

/// Runs `case` with `args` into `out` with `RDSPH_SIMD=path`; returns the path
/// `summary.json` names.
fn run(case: &str, args: &[&str], out: &Path, path: &str) -> String {
    let o = Command::new(BIN)
        .args([
            "run",
            &format!("{CASES}/{case}"),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads=2"])
        .args(args)
        .env("RDSPH_SIMD", path)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{case} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["status"], "completed", "{summary}");
    v["simd"]
        .as_str()
        .expect("summary.json names the path")
        .to_string()
}

/// `run.csv` and every snapshot of `a` are in `b` with the same bytes.
fn assert_same_outputs(a: &Path, b: &Path, what: &str) {
    let mut names: Vec<String> = std::fs::read_dir(a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n == "run.csv" || n.ends_with(".vtu") || n == "probes.csv")
        .collect();
    names.sort();
    assert!(names.iter().filter(|n| n.ends_with(".vtu")).count() >= 2);
    for n in &names {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(x == y, "{what}: {n} differs between the paths");
    }
}

#[test]
fn every_path_writes_the_same_bits() {
    let short = ["--end-time", "0.02", "--set", "output_interval=0.01"];
    let runs: [(&str, &str, &[&str]); 7] = [
        ("classical", "dambreak.toml", &["--scheme", "classical"]),
        (
            "classical_mixed",
            "dambreak.toml",
            &[
                "--scheme",
                "classical",
                "--set",
                "scheme.classical.precision=mixed",
            ],
        ),
        ("rdivu", "dambreak.toml", &["--scheme", "rdivu"]),
        (
            "rdivu_mixed_shifting",
            "dambreak.toml",
            &[
                "--scheme",
                "rdivu",
                "--set",
                "scheme.riemann.precision=mixed",
                "--set",
                "scheme.shifting.apply_to=riemann",
            ],
        ),
        ("patch_rdivu", "patch.toml", &["--set", "resolution=30"]),
        ("dambreak3d", "dambreak3d.toml", &["--end-time", "0.003"]),
        (
            "dambreak3d_rdivu",
            "dambreak3d.toml",
            &["--end-time", "0.003", "--scheme", "rdivu"],
        ),
    ];
    let paths: Vec<&str> = Simd::ALL
        .into_iter()
        .filter(|p| p.available())
        .map(Simd::name)
        .collect();
    println!("paths on this CPU: {paths:?}");
    for (name, case, args) in runs {
        let mut all: Vec<&str> = Vec::new();
        if !args.contains(&"--end-time") {
            all.extend(short);
        } else {
            all.extend(["--set", "output_interval=0.001"]);
        }
        all.extend(args);
        let portable = TempDir::new(&format!("{name}_portable"));
        assert_eq!(run(case, &all, &portable.0, "portable"), "portable");
        for path in paths.iter().filter(|&&p| p != "portable") {
            let dir = TempDir::new(&format!("{name}_{path}"));
            assert_eq!(run(case, &all, &dir.0, path), *path, "{name}");
            assert_same_outputs(&portable.0, &dir.0, &format!("{name} on {path}"));
        }
    }
}
