//! Checkpoints and restart, end to end with the `rdsph` binary:
//!
//! - a run killed with SIGKILL at a random moment (during output or not), then resumed
//!   with `rdsph run --resume DIR`, ends with every output file bitwise equal to those of an
//!   uninterrupted run;
//! - SIGINT and SIGTERM write a checkpoint, `summary.json` says `"interrupted"`, and the
//!   resumed run again matches the uninterrupted one bit for bit;
//! - a corrupted checkpoint is refused with a clear message;
//! - `--resume DIR --end-time T` extends a completed run;
//! - a run with periodic sides (the Taylor-Green vortex) resumes bitwise too.
//!
//! `summary.json` (wall times) and `checkpoint.bin` (it stores the wall-clock timings) are
//! the only files allowed to differ.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_rdsph");
const DAMBREAK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/dambreak.toml");
const TAYLOR_GREEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/taylor_green.toml");

/// The Taylor-Green vortex (periodic along both axes) at L/dx = 60, 21 snapshots.
const TG_ARGS: [&str; 10] = [
    "--set",
    "resolution=60",
    "--set",
    "output_interval=0.02",
    "--set",
    "checkpoint_interval=0.05",
    "--end-time",
    "0.4",
    "--quiet",
    "--threads=2",
];

/// A small dam break with many snapshots and checkpoints.
const ARGS: [&str; 10] = [
    "--set",
    "dx=0.025",
    "--set",
    "output_interval=0.01",
    "--set",
    "checkpoint_interval=0.02",
    "--end-time",
    "0.25",
    "--quiet",
    "--threads=2",
];

mod common;
use common::TempDir;

fn start(out: &Path) -> Child {
    Command::new(BIN)
        .args(["run", DAMBREAK, "--out", out.to_str().unwrap()])
        .args(ARGS)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the rdsph binary runs")
}

fn resume(dir: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args(["run", "--resume", dir.to_str().unwrap(), "--quiet"])
        .args(extra)
        .output()
        .unwrap()
}

/// The uninterrupted run, computed once per test binary. It lives in cargo's scratch
/// folder for integration tests (under `target/`, replaced by the next run), so that no
/// run leaves a folder behind in the system's temporary directory.
fn reference() -> &'static Path {
    static REF: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    REF.get_or_init(|| {
        let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join("resume_reference");
        let _ = std::fs::remove_dir_all(&p);
        let status = start(&p).wait().unwrap();
        assert!(status.success(), "reference run failed");
        p
    })
}

/// Every output file of `a` is in `b` with the same bytes, and `b` has no other.
fn assert_same_outputs(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "summary.json" && n != "checkpoint.bin")
            .collect();
        v.sort();
        v
    };
    let (na, nb) = (names(a), names(b));
    assert_eq!(na, nb, "different files");
    assert!(na.iter().filter(|n| n.ends_with(".vtu")).count() >= 20);
    for n in &na {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(x == y, "{n} differs");
    }
}

fn wait_for_checkpoint(dir: &Path) {
    let t = Instant::now();
    while !dir.join("checkpoint.bin").exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no checkpoint written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Waits for `child`'s first checkpoint in `dir`, lets it run `ms` more milliseconds, then
/// sends it `sig` (`-INT`, `-TERM`) and waits for it to exit; returns its exit status.
fn signal_after_checkpoint(
    child: &mut Child,
    dir: &Path,
    ms: u64,
    sig: &str,
) -> std::process::ExitStatus {
    wait_for_checkpoint(dir);
    std::thread::sleep(Duration::from_millis(ms));
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    child.wait().unwrap()
}

/// A pseudo-random delay in `[0, max_ms)` ms from the clock (printed, to rerun a failure).
fn random_ms(max_ms: u64) -> u64 {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    (nanos.wrapping_mul(6364136223846793005) >> 33) % max_ms
}

#[test]
fn sigkill_at_random_moments_then_resume_is_bitwise_identical() {
    let reference = reference();
    for round in 0..3 {
        let dir = TempDir::new(&format!("kill{round}"));
        let mut child = start(&dir.0);
        wait_for_checkpoint(&dir.0);
        let ms = random_ms(1500);
        std::thread::sleep(Duration::from_millis(ms));
        let finished = child.try_wait().unwrap().is_some();
        child.kill().ok(); // SIGKILL
        child.wait().unwrap();
        println!("round {round}: killed {ms} ms after the first checkpoint (finished: {finished})");
        let o = resume(&dir.0, &[]);
        assert!(
            o.status.success(),
            "resume failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_same_outputs(reference, &dir.0);
    }
}

#[test]
fn sigint_and_sigterm_checkpoint_then_resume_is_bitwise_identical() {
    let reference = reference();
    for sig in ["-INT", "-TERM"] {
        let dir = TempDir::new(&format!("sig{sig}"));
        let mut child = start(&dir.0);
        let status = signal_after_checkpoint(&mut child, &dir.0, 200, sig);
        let summary = std::fs::read_to_string(dir.0.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        if v["status"] == "completed" {
            // the run ended before the signal landed: nothing to resume
            println!("{sig}: the run had finished");
            continue;
        }
        assert_eq!(v["status"], "interrupted", "{sig}: {summary}");
        assert_eq!(status.code(), Some(3), "{sig}: exit status");
        let o = resume(&dir.0, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_same_outputs(reference, &dir.0);
    }
}

#[test]
fn corrupted_checkpoint_is_refused_and_end_time_extends_a_run() {
    let dir = TempDir::new("corrupt");
    let status = Command::new(BIN)
        .args(["run", DAMBREAK, "--out", dir.0.to_str().unwrap()])
        .args(["--set", "dx=0.025", "--end-time", "0.05", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());
    // extend the completed run
    let o = resume(&dir.0, &["--end-time", "0.08"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(dir.0.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert!(
        (v["final_time"].as_f64().unwrap() - 0.08).abs() < 1e-12,
        "{summary}"
    );
    let case = std::fs::read_to_string(dir.0.join("case.resolved.toml")).unwrap();
    assert!(case.contains("end_time = 0.08"), "{case}");
    // flip one byte: refused, naming the file and the reason
    let ck = dir.0.join("checkpoint.bin");
    let mut b = std::fs::read(&ck).unwrap();
    let k = b.len() / 2;
    b[k] ^= 0xff;
    std::fs::write(&ck, &b).unwrap();
    let o = resume(&dir.0, &["--end-time", "0.1"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("checkpoint.bin") && err.contains("checksum"),
        "{err}"
    );
    // no checkpoint at all
    std::fs::remove_file(&ck).unwrap();
    let o = resume(&dir.0, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("checkpoint.bin"));
}

#[test]
fn unwritable_output_folder_is_a_clear_error() {
    let dir = TempDir::new("unwritable");
    // a folder path below a regular file cannot be created, even by root
    let file = dir.0.join("plain_file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("out");
    let o = Command::new(BIN)
        .args(["run", DAMBREAK, "--out", out.to_str().unwrap()])
        .args(["--set", "dx=0.05", "--end-time", "0.01", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot write output") && err.contains("plain_file"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// A run checkpointed on the portable path (`RDSPH_SIMD=portable`) resumes on the path
/// this CPU chooses, and the outputs are bitwise those of the uninterrupted run on that
/// path: every path gives the same bits (docs/reliability.md, "Arithmetic paths and
/// bits"), which the checkpoint records.
#[test]
fn checkpoint_of_the_portable_path_resumes_on_the_chosen_one() {
    let reference = reference();
    let dir = TempDir::new("portable");
    let mut child = Command::new(BIN)
        .args(["run", DAMBREAK, "--out", dir.0.to_str().unwrap()])
        .args(ARGS)
        .env("RDSPH_SIMD", "portable")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the rdsph binary runs");
    signal_after_checkpoint(&mut child, &dir.0, 200, "-TERM");
    let bytes = std::fs::read(dir.0.join("checkpoint.bin")).unwrap();
    let written = rdsph::io::checkpoint::decode_arithmetic(&bytes).unwrap();
    assert_eq!(written.map(|a| a.simd), Some("portable".to_string()));
    let o = Command::new(BIN)
        .args(["run", "--resume", dir.0.to_str().unwrap(), "--quiet"])
        .env_remove("RDSPH_SIMD")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_outputs(reference, &dir.0);
}

#[test]
fn a_periodic_run_resumes_bitwise_identical() {
    let run = |out: &Path| {
        Command::new(BIN)
            .args(["run", TAYLOR_GREEN, "--out", out.to_str().unwrap()])
            .args(TG_ARGS)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the rdsph binary runs")
    };
    let reference = TempDir::new("tg_reference");
    assert!(
        run(&reference.0).wait().unwrap().success(),
        "reference run failed"
    );
    let dir = TempDir::new("tg_resumed");
    let mut child = run(&dir.0);
    signal_after_checkpoint(&mut child, &dir.0, 100, "-TERM");
    let summary = std::fs::read_to_string(dir.0.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    if v["status"] == "completed" {
        println!("the run had finished before the signal");
        return;
    }
    assert_eq!(v["status"], "interrupted", "{summary}");
    let o = resume(&dir.0, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_outputs(&reference.0, &dir.0);
}
