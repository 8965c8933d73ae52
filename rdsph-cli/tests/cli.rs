//! The `rdsph` binary end to end: help, a short run and its outputs, plots, a bad case, and
//! `check`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rdsph");
const HYDROSTATIC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/hydrostatic.toml");
const DAMBREAK: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/dambreak.toml");
const PNG_MAGIC: &[u8] = b"\x89PNG\r\n\x1a\n";

mod common;
use common::TempDir;

fn rdsph(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("the rdsph binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[track_caller]
fn assert_success(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        text(&o.stdout),
        text(&o.stderr)
    );
}

/// The path printed after `wrote ` by `rdsph plot`.
fn wrote(o: &Output) -> PathBuf {
    let out = text(&o.stdout);
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("wrote "))
        .unwrap_or_else(|| panic!("no `wrote` line in {out:?}"));
    PathBuf::from(line.trim())
}

#[track_caller]
fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > PNG_MAGIC.len(), "{} is empty", path.display());
    assert_eq!(&bytes[..8], PNG_MAGIC, "{} is not a PNG", path.display());
}

#[test]
fn help() {
    for args in [
        &["--help"][..],
        &["run", "--help"],
        &["plot", "--help"],
        &["check", "--help"],
    ] {
        let o = rdsph(args);
        assert_success(&o, &format!("rdsph {}", args.join(" ")));
        assert!(text(&o.stdout).contains("Usage"), "{}", text(&o.stdout));
    }
    let o = rdsph(&["run", "--help"]);
    let help = text(&o.stdout);
    for flag in [
        "--out",
        "--end-time",
        "--set",
        "--quiet",
        "--threads",
        "--scheme",
    ] {
        assert!(help.contains(flag), "`run --help` lacks {flag}:\n{help}");
    }
    let o = rdsph(&["plot", "--help"]);
    let help = text(&o.stdout);
    for flag in ["--window", "XMIN,XMAX,YMIN,YMAX", "fluid", "all"] {
        assert!(help.contains(flag), "`plot --help` lacks {flag}:\n{help}");
    }
}

#[test]
fn run_writes_every_output_and_plots() {
    let tmp = TempDir::new("run");
    let out = tmp.0.join("out");
    let out_s = out.to_str().unwrap();
    let o = rdsph(&[
        "run",
        HYDROSTATIC,
        "--out",
        out_s,
        "--end-time",
        "0.02",
        "--quiet",
        "--set",
        "dx=0.05",
    ]);
    assert_success(&o, "rdsph run");
    assert!(text(&o.stdout).contains("completed"), "{}", text(&o.stdout));

    // particles
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert!(pvd.contains("<VTKFile type=\"Collection\""), "{pvd}");
    let vtus: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "vtu"))
        .collect();
    assert!(!vtus.is_empty(), "no .vtu in {}", out.display());
    assert!(out.join("particles_000000.vtu").is_file());
    for v in &vtus {
        let name = v.file_name().unwrap().to_str().unwrap();
        assert!(pvd.contains(name), "{name} not listed in particles.pvd");
        let head = std::fs::read(v).unwrap();
        let head = text(&head[..200.min(head.len())]);
        assert!(head.contains("UnstructuredGrid"), "{head}");
    }
    // no temporary file is left behind
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        assert!(
            p.extension().is_none_or(|x| x != "tmp"),
            "left over {}",
            p.display()
        );
    }

    // probes.csv
    let probes = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    let mut lines = probes.lines();
    assert_eq!(lines.next(), Some("time,bottom,middle,near_wall,bed,side"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|s| s.parse().unwrap()).collect())
        .collect();
    assert!(!rows.is_empty(), "probes.csv has no rows");
    assert!(rows.iter().all(|r| r.len() == 6));
    assert_eq!(rows[0][0], 0.0);
    // still water: bottom (depth 0.4 m) well above zero at the start
    assert!(rows[0][1] > 1000.0, "bottom pressure {}", rows[0][1]);
    // the sensor flush in the bed (depth 0.5 m) reads rho0 g d from the start
    assert!(
        (rows[0][4] / 4905.0 - 1.0).abs() < 0.02,
        "bed pressure {}",
        rows[0][4]
    );

    // run.csv
    let run = std::fs::read_to_string(out.join("run.csv")).unwrap();
    let header = run.lines().next().unwrap();
    assert_eq!(
        header,
        "time,step,dt,kinetic_energy,mass,max_speed,particles,lost,div_u_l2,div_u_max"
    );
    assert!(run.lines().count() >= 2, "run.csv has no rows:\n{run}");

    // summary.json
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"status\": \"completed\""),
        "summary.json: {summary}"
    );
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(s["case"], "hydrostatic");
    assert_eq!(s["scheme"], "classical");
    assert_eq!(s["dimension"], 2);
    assert!(
        (s["final_time"].as_f64().unwrap() - 0.02).abs() < 1e-9,
        "{summary}"
    );
    assert!(s["steps"].as_u64().unwrap() > 0);

    // case.resolved.toml
    let resolved = std::fs::read_to_string(out.join("case.resolved.toml")).unwrap();
    let t: toml::Table = resolved.parse().unwrap();
    assert_eq!(t["dx"].as_float(), Some(0.05));
    // and it can be checked (and so re-run) as it is
    let o = rdsph(&["check", out.join("case.resolved.toml").to_str().unwrap()]);
    assert_success(&o, "rdsph check case.resolved.toml");

    // plots
    let o = rdsph(&["plot", out_s, "--field", "p"]);
    assert_success(&o, "rdsph plot --field p");
    let png = wrote(&o);
    assert!(png.starts_with(&out), "{}", png.display());
    assert_png(&png);
    let o = rdsph(&["plot", out_s, "--probe", "bottom"]);
    assert_success(&o, "rdsph plot --probe bottom");
    let png = wrote(&o);
    assert_eq!(png, out.join("probe_bottom.png"));
    assert_png(&png);
    let explicit = tmp.0.join("speed.png");
    let o = rdsph(&[
        "plot",
        out_s,
        "--field",
        "speed",
        "--time",
        "0",
        "-o",
        explicit.to_str().unwrap(),
    ]);
    assert_success(&o, "rdsph plot --field speed -o");
    assert_png(&explicit);
    // a window of the user's, and `all`
    for window in [
        "--window=-0.1,1.1,-0.1,0.6",
        "--window=all",
        "--window=fluid",
    ] {
        let png = tmp.0.join("window.png");
        let o = rdsph(&["plot", out_s, window, "-o", png.to_str().unwrap()]);
        assert_success(&o, &format!("rdsph plot {window}"));
        assert_png(&png);
    }
    // a bad window: exit 2, one line naming the option and the form it takes
    for (window, why) in [
        ("1,0,0,1", "xmin 1 is not below xmax 0"),
        ("0,1,0", "3 numbers, not 4"),
    ] {
        let o = rdsph(&["plot", out_s, "--window", window]);
        assert_eq!(o.status.code(), Some(2), "{window}");
        let err = text(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err:?}");
        assert!(
            err.starts_with(&format!(
                "error: --window `{window}`: {why}; give xmin,xmax,ymin,ymax"
            )),
            "{err}"
        );
    }
    let o = rdsph(&["plot", out_s, "--probe", "bottom", "--window", "0,1,0,1"]);
    assert_eq!(o.status.code(), Some(2), "--window with --probe");
    // an unknown probe is an error
    let o = rdsph(&["plot", out_s, "--probe", "nowhere"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no probe `nowhere`"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn bad_case_exits_2_with_one_line() {
    let tmp = TempDir::new("bad");
    let out = tmp.0.join("out");
    let o = rdsph(&[
        "run",
        HYDROSTATIC,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "dx=-1",
    ]);
    assert_eq!(o.status.code(), Some(2), "stderr: {}", text(&o.stderr));
    let err = text(&o.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "stderr is not one line: {err:?}");
    let line = lines[0];
    assert!(line.starts_with("error:"), "{line}");
    // the value is the override's: the message says so
    assert!(
        line.ends_with("hydrostatic.toml (--set dx=-1): `dx`: must be positive, got -1"),
        "{line}"
    );
    assert!(!out.exists(), "a bad case wrote outputs");

    // a bad override and a missing file: the same shape
    let o = rdsph(&["check", HYDROSTATIC, "--set", "fluid.5.velocity=[1.0, 0.0]"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(err.starts_with("error: <command line>: `fluid.5.velocity`: index 5 out of range"));
    let missing = tmp.0.join("missing.toml");
    let o = rdsph(&["check", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(
        err.contains("missing.toml") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn check_prints_a_resolved_case_that_parses() {
    let o = rdsph(&["check", DAMBREAK]);
    assert_success(&o, "rdsph check");
    let printed = text(&o.stdout);
    let t: toml::Table = printed.parse().unwrap_or_else(|e| panic!("{e}\n{printed}"));
    assert_eq!(t["name"].as_str(), Some("dambreak"));
    assert_eq!(t["dx"].as_float(), Some(0.02));
    // defaults are filled in
    for key in [
        "output_interval",
        "probe_interval",
        "h_over_dx",
        "kernel",
        "limits",
    ] {
        assert!(
            t.contains_key(key),
            "`{key}` missing from the resolved case"
        );
    }
    // the printed case checks again, to the same text
    let tmp = TempDir::new("check");
    let file = tmp.0.join("dambreak.toml");
    std::fs::write(&file, &printed).unwrap();
    let o = rdsph(&["check", file.to_str().unwrap()]);
    assert_success(&o, "rdsph check of the resolved case");
    assert_eq!(text(&o.stdout), printed);
    // `--scheme` and `--set` apply
    let o = rdsph(&[
        "check",
        DAMBREAK,
        "--scheme",
        "classical",
        "--set",
        "scheme.classical.alpha=0.05",
    ]);
    assert_success(&o, "rdsph check --set");
    let t: toml::Table = text(&o.stdout).parse().unwrap();
    assert_eq!(t["scheme"]["classical"]["alpha"].as_float(), Some(0.05));
}

#[test]
fn end_time_is_recorded_and_sets_the_default_intervals() {
    let tmp = TempDir::new("end_time");
    // the tank without its `output_interval`: the default end_time / 50 applies
    let case = tmp.0.join("tank.toml");
    let text = std::fs::read_to_string(HYDROSTATIC).unwrap();
    assert!(text.contains("output_interval = 0.1\n"));
    std::fs::write(&case, text.replace("output_interval = 0.1\n", "")).unwrap();
    let out = tmp.0.join("out");
    let o = rdsph(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--end-time",
        "0.01",
        "--quiet",
        "--set",
        "dx=0.05",
    ]);
    assert_success(&o, "rdsph run --end-time");
    let resolved = std::fs::read_to_string(out.join("case.resolved.toml")).unwrap();
    let t: toml::Table = resolved.parse().unwrap();
    assert_eq!(t["end_time"].as_float(), Some(0.01), "{resolved}");
    assert_eq!(
        t["output_interval"].as_float(),
        Some(0.01 / 50.0),
        "{resolved}"
    );
    assert_eq!(
        t["probe_interval"].as_float(),
        Some(0.01 / 50.0 / 10.0),
        "{resolved}"
    );
    // 51 snapshots, from t = 0 to the end
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 51, "{pvd}");
    // re-running the resolved case reproduces the run
    let again = tmp.0.join("again");
    let o = rdsph(&[
        "run",
        out.join("case.resolved.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert_success(&o, "rdsph run case.resolved.toml");
    assert_eq!(
        std::fs::read_to_string(again.join("case.resolved.toml")).unwrap(),
        resolved
    );
    let runs: Vec<String> = [&out, &again]
        .iter()
        .map(|d| std::fs::read_to_string(d.join("run.csv")).unwrap())
        .collect();
    // `run.csv` holds no wall-clock time, and runs are deterministic: the same rows
    assert_eq!(runs[0], runs[1]);
}

#[test]
fn check_lays_the_particles() {
    // a wall without faces holds no particle: the run would reject it, so check does
    let o = rdsph(&["check", HYDROSTATIC, "--set", "wall.0.faces=[]"]);
    assert_eq!(o.status.code(), Some(2), "stdout: {}", text(&o.stdout));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(
        err.starts_with("error: ")
            && err.contains("hydrostatic.toml: `wall[0]`: wall holds no particle"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "printed a case: {}", text(&o.stdout));
    // a fluid region too small for any particle at this dx
    let o = rdsph(&[
        "check",
        HYDROSTATIC,
        "--set",
        "fluid.0={ polygon = [[0.0, 0.0], [0.001, 0.0], [0.0, 0.001]] }",
    ]);
    assert_eq!(o.status.code(), Some(2), "stdout: {}", text(&o.stdout));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(
        err.contains("`fluid[0]`: region holds no particle at this dx"),
        "{err}"
    );
}

/// The workloads of `rdsph bench`, in the order they run (without `--full`).
const BENCH_WORKLOADS: [&str; 13] = [
    "dambreak_classical",
    "dambreak_classical_mixed",
    "dambreak_rdivu",
    "dambreak_rdivu_mixed",
    "patch_rdivu",
    "sweep_1e4",
    "sweep_3e4",
    "sweep_1e5",
    "sweep_3e5",
    "sweep_1e6",
    "dambreak3d",
    "sweep_rdivu_1e6",
    "dambreak3d_rdivu",
];

/// Keys of every run in `bench.json`.
const BENCH_RUN_KEYS: [&str; 16] = [
    "threads",
    "steps",
    "simulated_time",
    "wall_seconds",
    "wall_seconds_each",
    "setup_seconds",
    "particle_steps_per_second",
    "fluid_fluid_pairs",
    "fluid_wall_pairs",
    "sweeps_per_step",
    "pair_interactions_per_second",
    "timings",
    "shares",
    "peak_rss_bytes",
    "peak_rss_bytes_per_particle",
    "peak_rss_scope",
];

#[track_caller]
fn assert_bench_workload(w: &serde_json::Value, name: &str, stdout: &str) {
    assert_eq!(w["name"], name, "{w}");
    for key in [
        "description",
        "scheme",
        "dimension",
        "dx",
        "particles",
        "boundary_particles",
        "length",
        "runs",
        "speedup_2_over_1",
        "speedup_2_over_1_median_of_rounds",
    ] {
        assert!(w.get(key).is_some(), "{name}: no `{key}` in {w}");
    }
    assert!(w["particles"].as_u64().unwrap() > 0, "{w}");
    let runs = w["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1, "one thread count, one run: {w}");
    let r = &runs[0];
    for key in BENCH_RUN_KEYS {
        assert!(r.get(key).is_some(), "{name}: no `runs[0].{key}` in {r}");
    }
    assert_eq!(r["threads"], 1);
    assert!(r["steps"].as_u64().unwrap() > 0, "{r}");
    assert!(r["fluid_fluid_pairs"].as_u64().unwrap() > 0, "{r}");
    for phase in ["neighbours", "gradients", "forces", "integration", "output"] {
        assert!(r["timings"][phase].is_number(), "{name}: timings.{phase}");
        assert!(r["shares"][phase].is_number(), "{name}: shares.{phase}");
    }
    let sweeps = if w["scheme"] == "classical" { 1 } else { 2 };
    assert_eq!(r["sweeps_per_step"], sweeps, "{name}");
    // one thread only: no speed-up to report
    assert!(w["speedup_2_over_1"].is_null(), "{w}");
    assert!(
        stdout.lines().any(|l| l.starts_with(&format!("{name} "))),
        "no table row for {name}:\n{stdout}"
    );
}

#[test]
fn bench_quick_prints_a_table_and_writes_every_workload() {
    let tmp = TempDir::new("bench");
    let json = tmp.0.join("bench.json");
    let json_s = json.to_str().unwrap();
    let o = rdsph(&["bench", "--quick", "--threads", "1", "--out", json_s]);
    assert_success(&o, "rdsph bench --quick");
    let stdout = text(&o.stdout);
    // the arithmetic path first, then the table
    assert!(
        stdout.starts_with("arithmetic path: "),
        "no arithmetic path:\n{stdout}"
    );
    let header = stdout.lines().nth(1).unwrap_or_default();
    for col in [
        "workload",
        "thr",
        "particles",
        "steps",
        "wall/s",
        "Mpst/s",
        "Mpair/s",
    ] {
        assert!(header.contains(col), "header lacks {col}: {header}");
    }
    assert!(stdout.contains("peak"), "no note on peak memory:\n{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["quick"], true);
    assert_eq!(v["threads"], serde_json::json!([1]));
    let simd = v["simd"].as_str().unwrap();
    assert!(rdsph::arch::Path::from_name(simd).is_some(), "{simd}");
    let ws = v["workloads"].as_array().unwrap();
    let names: Vec<&str> = ws.iter().map(|w| w["name"].as_str().unwrap()).collect();
    assert_eq!(names, BENCH_WORKLOADS);
    for (w, name) in ws.iter().zip(BENCH_WORKLOADS) {
        assert_bench_workload(w, name, &stdout);
    }
    assert_eq!(ws[10]["dimension"], 3);
    assert_eq!(
        (&ws[12]["dimension"], &ws[12]["scheme"]),
        (&3.into(), &"rdivu".into())
    );
    // the host probes, at the bench's thread counts
    assert!(stdout.contains("host: throughput of n threads"), "{stdout}");
    let host = v["host"].as_array().unwrap();
    let probes: Vec<&str> = host.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(
        probes,
        ["compute", "stream_256k", "stream_8m", "stream_64m"]
    );
    for p in host {
        let r = &p["runs"][0];
        assert_eq!(r["threads"], 1, "{p}");
        assert!(r["seconds"].as_f64().unwrap() > 0.0, "{p}");
        assert_eq!(r["throughput_over_1"], 1.0, "{p}");
    }
}

#[test]
fn bench_repeat_keeps_the_fastest_round_and_compares_the_schemes() {
    let tmp = TempDir::new("bench_repeat");
    let json = tmp.0.join("bench.json");
    let json_s = json.to_str().unwrap();
    let o = rdsph(&[
        "bench",
        "--quick",
        "--only",
        "dambreak_classical,dambreak_rdivu",
        "--threads",
        "1",
        "--repeat",
        "2",
        "--no-host",
        "--out",
        json_s,
    ]);
    assert_success(&o, "rdsph bench --repeat 2");
    let stdout = text(&o.stdout);
    assert!(stdout.contains("fastest of 2 rounds"), "{stdout}");
    assert!(
        stdout.contains("dambreak_rdivu over dambreak_classical, 1 thread(s)"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["repeat"], 2);
    assert_eq!(v["host"], serde_json::json!([]), "--no-host");
    let ws = v["workloads"].as_array().unwrap();
    assert_eq!(ws.len(), 2, "one entry per workload, not per round");
    let walls = |w: &serde_json::Value| -> (f64, Vec<f64>) {
        let r = &w["runs"][0];
        let each = r["wall_seconds_each"].as_array().unwrap();
        let each = each.iter().map(|x| x.as_f64().unwrap()).collect();
        (r["wall_seconds"].as_f64().unwrap(), each)
    };
    for w in ws {
        assert_eq!(w["runs"].as_array().unwrap().len(), 1, "{w}");
        let (fastest, each) = walls(w);
        assert_eq!(each.len(), 2, "{w}");
        assert_eq!(fastest, each[0].min(each[1]), "{w}");
    }
    let c = &v["comparisons"].as_array().unwrap()[..];
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(c[0]["workload"], "dambreak_rdivu");
    assert_eq!(c[0]["against"], "dambreak_classical");
    let ((rdivu, _), (classical, _)) = (walls(&ws[1]), walls(&ws[0]));
    assert_eq!(c[0]["ratio"].as_f64().unwrap(), rdivu / classical);
    assert!(c[0]["ratio_median_of_rounds"].as_f64().unwrap() > 0.0);
    let o = rdsph(&["bench", "--quick", "--repeat", "0"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--repeat"), "{}", text(&o.stderr));
}

#[test]
fn bench_rejects_an_unknown_workload_and_documents_itself() {
    let o = rdsph(&["bench", "--only", "nope", "--quick"]);
    assert_eq!(o.status.code(), Some(2), "stdout: {}", text(&o.stdout));
    let err = text(&o.stderr);
    assert!(
        err.contains("unknown workload `nope`") && err.contains("dambreak_classical"),
        "{err}"
    );
    let o = rdsph(&["bench", "--help"]);
    assert_success(&o, "rdsph bench --help");
    let help = text(&o.stdout);
    for flag in [
        "--only",
        "--quick",
        "--full",
        "--threads",
        "--out",
        "--list",
        "--repeat",
    ] {
        assert!(help.contains(flag), "`bench --help` lacks {flag}:\n{help}");
    }
    let o = rdsph(&["bench", "--list"]);
    assert_success(&o, "rdsph bench --list");
    let list = text(&o.stdout);
    for name in BENCH_WORKLOADS.iter().chain(&["sweep_4e6"]) {
        assert!(list.contains(name), "--list lacks {name}:\n{list}");
    }
}

/// Numeric rows of a figure CSV: the header starts with `header`, and every row has as many
/// fields as the header, the first `text_cols` of them free text and the rest finite numbers.
#[track_caller]
fn assert_numeric_csv(path: &Path, header: &str, text_cols: usize) -> usize {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = s.lines();
    let head = lines.next().unwrap_or_default();
    assert_eq!(head, header, "{}", path.display());
    let n = head.split(',').count();
    let mut rows = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), n, "{}: row {l:?}", path.display());
        for v in &f[text_cols..] {
            let x: f64 = v
                .parse()
                .unwrap_or_else(|_| panic!("{}: `{v}` in {l:?}", path.display()));
            assert!(x.is_finite(), "{}: {l:?}", path.display());
        }
        rows += 1;
    }
    assert!(rows > 0, "{} has no rows", path.display());
    rows
}

/// `rdsph figures taylor_green` at L/dx = 20 to t = 0.3 s (a second per scheme): the energy
/// figure, its data, and an effective viscosity per scheme in the summary, within a factor
/// of 10 of the physical one at this resolution.
#[test]
fn figures_taylor_green_writes_the_energy_figure_and_effective_viscosities() {
    let tmp = TempDir::new("figtg");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "taylor_green",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "resolution=20",
        "--set",
        "end_time=0.3",
    ]);
    assert_success(&o, "rdsph figures taylor_green");
    assert_png(&out.join("kinetic_energy.png"));
    assert_numeric_csv(
        &out.join("kinetic_energy.csv"),
        "scheme,time,kinetic_energy_over_initial",
        1,
    );
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{scheme}: effective viscosity")))
            .unwrap_or_else(|| panic!("no {scheme} line:\n{summary}"));
        let ratio: f64 = line
            .split(" = ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|r| r.parse().ok())
            .unwrap_or_else(|| panic!("{line}"));
        assert!(ratio > 0.1 && ratio < 10.0, "{line}");
        // the energy falls between 0.1 s and the end as the printed viscosity says,
        // exp(-16 pi^2 nu_eff dt), within the 10 % that a straight-line fit of a slightly
        // curved ln E leaves between a chord and a slope
        let csv = std::fs::read_to_string(out.join("kinetic_energy.csv")).unwrap();
        let e: Vec<(f64, f64)> = csv
            .lines()
            .skip(1)
            .filter(|l| l.starts_with(&format!("{scheme},")))
            .map(|l| {
                let v: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
                (v[0], v[1])
            })
            .filter(|p| p.0 >= 0.1 - 1e-9)
            .collect();
        let ((t0, e0), (t1, e1)) = (e[0], e[e.len() - 1]);
        let chord = -(e1 / e0).ln() / (t1 - t0) / (16.0 * std::f64::consts::PI.powi(2) * 0.01);
        assert!((ratio / chord - 1.0).abs() < 0.1, "{line}: chord {chord}");
    }
}

/// `rdsph figures elliptical_drop` at `dx = 0.05 m` (1,250 particles, some 800 steps a
/// scheme): the semi-axes figure and its data from `t = 0` (both semi-axes 1 there, as
/// they are normalised) to the end, both runs' semi-axes at the end within one and a half
/// spacings of the exact ones (the bound of `elliptical_drop::elliptical_drop_follows_the_exact_semi_axes`),
/// the pressure figure, and a summary line per scheme.
#[test]
fn figures_elliptical_drop_writes_the_semi_axes_and_the_pressure() {
    let tmp = TempDir::new("figdrop");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "elliptical_drop",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "dx=0.05",
    ]);
    assert_success(&o, "rdsph figures elliptical_drop");
    assert_png(&out.join("semi_axes.png"));
    assert_png(&out.join("fig_pressure.png"));
    let csv = out.join("semi_axes.csv");
    assert_numeric_csv(&csv, "scheme,time,a,b,a_exact,b_exact", 1);
    let rows: Vec<Vec<String>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let mine: Vec<Vec<f64>> = rows
            .iter()
            .filter(|r| r[0] == scheme)
            .map(|r| r[1..].iter().map(|v| v.parse().unwrap()).collect())
            .collect();
        let (first, last) = (&mine[0], &mine[mine.len() - 1]);
        assert_eq!((first[0], first[1], first[2]), (0.0, 1.0, 1.0), "{scheme}");
        assert!(
            (last[0] - 0.0076).abs() < 1e-9,
            "{scheme}: ends at {}",
            last[0]
        );
        for (got, exact) in [(last[1], last[3]), (last[2], last[4])] {
            assert!(
                (got - exact).abs() < 1.5 * 0.05,
                "{scheme}: {got} against {exact}"
            );
        }
        assert!(
            summary
                .lines()
                .any(|l| l.starts_with(&format!("{scheme}: t = 0.0076 s: a = "))),
            "no {scheme} line:\n{summary}"
        );
    }
}

/// `rdsph figures poiseuille` at the case's L/dx = 20 (7,000 steps of 200 particles a
/// scheme): a profile figure per scheme, the row means beside the series in the CSV, and
/// each scheme's RMS error at every time, within the 3 % of `u_max` that
/// `poiseuille::poiseuille_flow_follows_the_series_solution` asserts at this resolution.
#[test]
fn figures_poiseuille_writes_the_profiles_and_their_errors() {
    let tmp = TempDir::new("figpoiseuille");
    let out = tmp.0.join("fig");
    let o = rdsph(&["figures", "poiseuille", "--out", out.to_str().unwrap()]);
    assert_success(&o, "rdsph figures poiseuille");
    for scheme in ["rdivu", "classical"] {
        assert_png(&out.join(format!("velocity_{scheme}.png")));
    }
    assert_numeric_csv(
        &out.join("velocity.csv"),
        "scheme,time,y_over_l,u_over_umax,series",
        1,
    );
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{scheme}: t = ")))
            .unwrap_or_else(|| panic!("no {scheme} line:\n{summary}"));
        let errors: Vec<f64> = line
            .split(": ")
            .skip(2)
            .filter_map(|e| e.split(',').next().and_then(|v| v.parse().ok()))
            .collect();
        assert_eq!(errors.len(), 5, "{line}");
        assert!(errors.iter().all(|e| *e < 0.03), "{line}");
    }
}

/// `rdsph figures dambreak_impact` at H/dx = 20 (800 particles, some 10,000 steps a
/// scheme): both sensors' figures, their data, and a summary line per scheme with an RMS
/// deviation from the measured P1 and a plateau mean that are numbers.
#[test]
fn figures_dambreak_impact_writes_the_sensor_histories() {
    let tmp = TempDir::new("figdambreak");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "dambreak_impact",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "resolution=20",
    ]);
    assert_success(&o, "rdsph figures dambreak_impact");
    for sensor in ["P1", "P2"] {
        assert_png(&out.join(format!("pressure_{sensor}.png")));
    }
    assert_numeric_csv(
        &out.join("pressure.csv"),
        "scheme,t_star,p1_star,p2_star",
        1,
    );
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{scheme}: RMS")))
            .unwrap_or_else(|| panic!("no {scheme} line:\n{summary}"));
        let numbers: Vec<f64> = line
            .split([' ', ','])
            .filter_map(|w| w.trim_matches(['[', ']', '(', ')']).parse().ok())
            .collect();
        // 2.4, 5.3, the RMS, 3, 5.3, the mean, the measured mean
        assert_eq!(numbers.len(), 7, "{line}");
        assert!(numbers[2] > 0.0 && numbers[2] < 1.0, "{line}");
        assert!(numbers[5] > 0.2 && numbers[5] < 1.0, "{line}");
    }
}

/// `rdsph figures dambreak` at a/dx = 25 (1,250 particles): the front figure and its data,
/// and for each scheme a time shift in the test's range `[0, 0.45]` and an RMS deviation
/// after it below 5 % (the 3 % of `dambreak::surge_front_matches_martin_moyce` at a/dx = 50
/// plus the 2 % that a front position known to `dx/a = 0.04` adds at `Z = 2`).
#[test]
fn figures_dambreak_writes_the_surge_front_against_martin_moyce() {
    let tmp = TempDir::new("figdambreakfront");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "dambreak",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "dx=0.04",
    ]);
    assert_success(&o, "rdsph figures dambreak");
    assert_png(&out.join("front.png"));
    assert_numeric_csv(&out.join("front.csv"), "scheme,t_star,z", 1);
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{scheme}: best time shift")))
            .unwrap_or_else(|| panic!("no {scheme} line:\n{summary}"));
        let numbers: Vec<f64> = line
            .split([' ', ','])
            .filter_map(|w| w.trim_matches(['(', ')']).parse().ok())
            .collect();
        // dT, the RMS after the shift, the unshifted RMS
        assert_eq!(numbers.len(), 3, "{line}");
        assert!((0.0..=0.45).contains(&numbers[0]), "{line}");
        assert!(numbers[1] < 5.0, "{line}");
    }
}

/// `rdsph figures hydrostatic` over 1 s: both figures and their data, and every probe of
/// both schemes within 2 % of `rho0 g d` (the bound of `hydrostatic::still_water_stays_hydrostatic`).
#[test]
fn figures_hydrostatic_writes_the_probes_and_the_kinetic_energy() {
    let tmp = TempDir::new("fighydrostatic");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "hydrostatic",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "end_time=1",
    ]);
    assert_success(&o, "rdsph figures hydrostatic");
    assert_png(&out.join("pressure.png"));
    assert_png(&out.join("kinetic_energy.png"));
    assert_numeric_csv(
        &out.join("pressure.csv"),
        "scheme,time,bottom,middle,near_wall,bed,side",
        1,
    );
    assert_numeric_csv(
        &out.join("kinetic_energy.csv"),
        "scheme,time,log10_kinetic_energy",
        1,
    );
    let summary = text(&o.stdout);
    for scheme in ["rdivu", "classical"] {
        let line = summary
            .lines()
            .find(|l| l.starts_with(&format!("{scheme}:")))
            .unwrap_or_else(|| panic!("no {scheme} line:\n{summary}"));
        let means: Vec<f64> = line
            .split(" % ")
            .filter_map(|w| w.rsplit(' ').next().and_then(|v| v.parse().ok()))
            .collect();
        assert_eq!(means.len(), 5, "{line}");
        assert!(means.iter().all(|m: &f64| m.abs() < 2.0), "{line}");
    }
}

/// `rdsph figures sloshing` over one period at the case's d/dx = 25: the figure and its
/// data, the sensor's wave pressure beside linear theory's in every row.
#[test]
fn figures_sloshing_writes_the_wall_sensor_against_linear_theory() {
    let tmp = TempDir::new("figsloshing");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "sloshing",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "end_time=1.2",
    ]);
    assert_success(&o, "rdsph figures sloshing");
    assert_png(&out.join("pressure_left_wall.png"));
    assert_numeric_csv(
        &out.join("pressure.csv"),
        "scheme,t_over_period,wave_pressure,linear_theory",
        1,
    );
}

/// `rdsph figures wedge` on the coarsest useful setting (L/dx = 47, to t = 0.0045 s: about a
/// second per scheme optimised), so the figures at t = 0.021 s fall back to the last snapshot.
#[test]
fn figures_wedge_writes_every_figure_and_its_data() {
    let tmp = TempDir::new("figwedge");
    let out = tmp.0.join("fig");
    let o = rdsph(&[
        "figures",
        "wedge",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "resolution=47",
        "--set",
        "end_time=0.0045",
        "--set",
        "output_interval=0.0015",
    ]);
    assert_success(&o, "rdsph figures wedge");
    for png in [
        "fig4_pressure.png",
        "fig5_div_u.png",
        "fig_wedge_force.png",
        "fig_wedge_velocity.png",
        "fig_wedge_cp.png",
    ] {
        assert_png(&out.join(png));
    }
    assert_numeric_csv(&out.join("fig4_pressure.csv"), "scheme,x,y,pressure", 1);
    assert_numeric_csv(&out.join("fig5_div_u.csv"), "scheme,x,y,div_u", 1);
    assert_numeric_csv(&out.join("wedge_force.csv"), "scheme,time,fy_kn_per_m", 1);
    assert_numeric_csv(
        &out.join("wedge_velocity.csv"),
        "scheme,time,vy,y_minus_y0",
        1,
    );
    assert_numeric_csv(&out.join("wedge_cp.csv"), "scheme,time,z_over_vt,cp", 1);
    let cp = std::fs::read_to_string(out.join("wedge_cp.csv")).unwrap();
    for scheme in ["rdivu", "classical"] {
        assert!(
            cp.lines().any(|l| l.starts_with(&format!("{scheme},"))),
            "no {scheme} rows in wedge_cp.csv"
        );
        // the runs themselves are kept
        assert!(out.join(scheme).join("body_wedge.csv").is_file());
    }
    let summary = text(&o.stdout);
    assert!(summary.contains("peak F_y"), "{summary}");

    // the same folder again: refused without --overwrite, before anything is replaced
    let again = [
        "figures",
        "wedge",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "resolution=47",
        "--set",
        "end_time=0.0015",
    ];
    let o = rdsph(&again);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("holds the outputs of an earlier run") && err.contains("--overwrite"),
        "{err}"
    );
    assert!(out.join("rdivu").join("body_wedge.csv").is_file());

    // an unknown figure set lists the known ones
    let o = rdsph(&["figures", "nope", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("patch, wedge, taylor_green"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn zero_threads_is_refused_by_every_subcommand() {
    let tmp = TempDir::new("threads0");
    let out = tmp.0.join("out");
    let out_s = out.to_str().unwrap();
    let json = tmp.0.join("bench.json");
    for args in [
        &[
            "run",
            HYDROSTATIC,
            "--out",
            out_s,
            "--quiet",
            "--threads",
            "0",
        ][..],
        &["run", HYDROSTATIC, "--out", out_s, "--quiet", "--threads=0"],
        &["run", "--resume", out_s, "--threads", "0"],
        &["figures", "patch", "--out", out_s, "--threads", "0"],
        &[
            "bench",
            "--quick",
            "--threads",
            "1,0",
            "--out",
            json.to_str().unwrap(),
        ],
    ] {
        let o = rdsph(args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("--threads") && err.contains("must be at least 1"),
            "{args:?}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote outputs");
        assert!(!json.exists(), "{args:?} wrote bench.json");
    }
    // not a number: the same kind of error
    let o = rdsph(&["run", HYDROSTATIC, "--threads", "many"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--threads"), "{}", text(&o.stderr));
}

#[test]
fn a_used_output_folder_needs_overwrite() {
    let tmp = TempDir::new("overwrite");
    let out = tmp.0.join("out");
    let out_s = out.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            HYDROSTATIC,
            "--out",
            out_s,
            "--end-time",
            "0.02",
            "--quiet",
            "--set",
            "dx=0.05",
        ];
        args.extend_from_slice(extra);
        rdsph(&args)
    };
    // a folder of the user's own files is fine
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    assert_success(&run(&[]), "rdsph run into a folder of other files");
    let first = std::fs::read_to_string(out.join("case.resolved.toml")).unwrap();
    let n_files = std::fs::read_dir(&out).unwrap().count();
    // again: refused, one line that says how to go on; nothing deleted or rewritten
    let o = run(&["--set", "output_interval=0.01"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(
        err.starts_with(&format!(
            "error: cannot write output: {out_s}: holds the outputs of an earlier run ("
        )) && err.contains("nothing was deleted")
            && err.contains("--overwrite")
            && err.contains("--resume"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), n_files);
    assert_eq!(
        std::fs::read_to_string(out.join("case.resolved.toml")).unwrap(),
        first
    );
    // with --overwrite: replaced; the user's file stays
    let o = run(&["--set", "output_interval=0.01", "--overwrite"]);
    assert_success(&o, "rdsph run --overwrite");
    let resolved = std::fs::read_to_string(out.join("case.resolved.toml")).unwrap();
    assert!(resolved.contains("output_interval = 0.01"), "{resolved}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // --overwrite is for fresh runs: a resume reopens its folder
    let o = rdsph(&["run", "--resume", out_s, "--overwrite"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--overwrite"),
        "{}",
        text(&o.stderr)
    );
    let o = rdsph(&["run", "--help"]);
    assert!(
        text(&o.stdout).contains("--overwrite"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_runaway_output_interval_is_refused_before_the_run() {
    let tmp = TempDir::new("runaway");
    let out = tmp.0.join("out");
    let o = rdsph(&[
        "run",
        DAMBREAK,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "output_interval=1e-9",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(
        err.contains("dambreak.toml (--set output_interval=1e-9): `output_interval`:")
            && err.contains("more than limits.max_snapshots"),
        "{err}"
    );
    assert!(!out.exists(), "a refused run wrote outputs");
}

/// The README's first command (its first code block, line 1) runs the dam break with
/// R-div(u), the scheme the project is about, and works as written: here on a coarse
/// lattice and a short end time, its `--out` folder replaced by a temporary one. CI's smoke
/// run (`.ci/run`) runs the same case with the same scheme.
#[test]
fn the_readme_first_command_runs_the_dam_break_with_rdivu() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let readme = std::fs::read_to_string(format!("{root}/README.md")).unwrap();
    let line = readme
        .split("```sh\n")
        .nth(1)
        .and_then(|b| b.lines().next())
        .expect("README.md has a first sh code block");
    let tmp = TempDir::new("readme");
    let out = tmp.0.join("db");
    let mut commands = Vec::new();
    for part in line.split("&&") {
        let args = part
            .trim()
            .strip_prefix("cargo run --release -- ")
            .unwrap_or_else(|| panic!("not a `cargo run --release --` command: {part}"));
        // the folder the README writes to, `out/dambreak`, becomes the temporary one
        let args: Vec<String> = args
            .split_whitespace()
            .map(|a| match a {
                "out/dambreak" => out.to_str().unwrap().to_string(),
                "cases/dambreak.toml" => DAMBREAK.to_string(),
                a => a.to_string(),
            })
            .collect();
        commands.push(args);
    }
    assert_eq!(commands.len(), 2, "{line}");
    assert_eq!(commands[0][..2], ["run", DAMBREAK], "{line}");
    assert!(
        commands[0].windows(2).any(|w| w == ["--scheme", "rdivu"]),
        "the README's first command does not run R-div(u): {line}"
    );
    let mut run: Vec<&str> = commands[0].iter().map(String::as_str).collect();
    run.extend(["--set", "dx=0.05", "--end-time", "0.02", "--quiet"]);
    let o = rdsph(&run);
    assert_success(&o, line);
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(s["scheme"], "rdivu", "{summary}");
    assert_eq!(s["status"], "completed", "{summary}");
    let plot: Vec<&str> = commands[1].iter().map(String::as_str).collect();
    let o = rdsph(&plot);
    assert_success(&o, line);
    assert_png(&wrote(&o));
    // CI's smoke run: the same case and scheme
    let ci = std::fs::read_to_string(format!("{root}/.ci/run")).unwrap();
    let smoke = ci
        .lines()
        .find(|l| l.starts_with("./target/debug/rdsph run "))
        .expect(".ci/run has a smoke run");
    assert!(
        smoke.contains("run cases/dambreak.toml --scheme rdivu "),
        "{smoke}"
    );
}
