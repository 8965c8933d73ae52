//! `rdsph bench`: fixed workloads timed in this process, one rayon pool per thread count.
//!
//! Each workload is a built-in case (compiled in, so the command works from any folder)
//! with overrides and a run length. It is driven through [`Simulation`] directly, without
//! output files, and reported as a table row per thread count and in `bench.json`: wall
//! time, particle-steps and pair interactions per second, the share of each phase (from
//! [`Simulation::timings`]) and the peak resident memory per particle. The host probes
//! ([`crate::host`]) follow, so that a speed-up on more threads can be read against the
//! machine's own. See `docs/performance.md`.

use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use rdsph::case::Case;
use rdsph::kernel::{Kernel, KernelKind, WendlandC2};
use rdsph::neighbours::CellGrid;
use rdsph::pairloop::{Interaction, Neighbourhood, Pair};
use rdsph::scheme::SchemeKind;
use rdsph::simulation::Timings;
use rdsph::Simulation;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// The reference 2-D dam break (80,000 particles), compiled in.
pub const BENCH_DAMBREAK_CASE: &str = include_str!("../../cases/bench_dambreak.toml");
/// The 3-D dam break, compiled in.
pub const DAMBREAK3D_CASE: &str = include_str!("../../cases/dambreak3d.toml");

/// Nominal particle counts of the 2-D size sweep; the last one runs only with `--full`.
const SWEEP_SIZES: [(&str, f64); 6] = [
    ("1e4", 1e4),
    ("3e4", 3e4),
    ("1e5", 1e5),
    ("3e5", 3e5),
    ("1e6", 1e6),
    ("4e6", 4e6),
];
/// Steps of every size-sweep workload (`--quick`: [`QUICK_STEPS`]).
const SWEEP_STEPS: u64 = 20;
/// Steps of the patch workload.
const PATCH_STEPS: u64 = 200;
/// Steps of the 3-D workload.
const DAMBREAK3D_STEPS: u64 = 20;
/// Steps of the fixed-step workloads with `--quick`.
const QUICK_STEPS: u64 = 5;
/// Simulated time of the dam-break workloads (s), the reference case's end time.
const DAMBREAK_END: f64 = 0.02;
/// Simulated time of the dam-break workloads with `--quick` (s).
const QUICK_DAMBREAK_END: f64 = 0.002;

/// Options of `rdsph bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Run only these workloads (comma-separated; `--list` names them). Naming `sweep_4e6`
    /// here runs it without `--full`.
    #[arg(long, value_delimiter = ',', value_name = "NAME")]
    pub only: Vec<String>,
    /// Shrink every workload so that the whole bench runs in seconds (CI and tests).
    #[arg(long)]
    pub quick: bool,
    /// Include the 4-million-particle size-sweep workload (`sweep_4e6`).
    #[arg(long)]
    pub full: bool,
    /// Thread counts (each at least 1), comma-separated: every workload runs once for each.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1,2",
        value_name = "N,...",
        value_parser = crate::thread_count
    )]
    pub threads: Vec<usize>,
    /// Where to write every figure as JSON.
    #[arg(long, default_value = "bench.json")]
    pub out: PathBuf,
    /// Print the workloads (with `--quick`: their quick form) and exit.
    #[arg(long)]
    pub list: bool,
    /// Skip the host probes (how this machine's throughput grows with threads for
    /// arithmetic and for reading memory, measured after the workloads, about 8 s).
    #[arg(long)]
    pub no_host: bool,
    /// Rounds: every selected workload runs at every thread count once per round, and each
    /// row reports the fastest of its runs. The ratios (2 threads over 1, R-div(u) over
    /// classical) are also given as the median over the rounds of the ratio within a
    /// round, whose runs are minutes apart, for hosts whose speed drifts.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub repeat: usize,
}

/// How long a workload runs.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Length {
    /// To this simulated time (s), the last step shortened to land on it.
    EndTime(f64),
    /// This many steps.
    Steps(u64),
}

/// A fixed workload: a built-in case, overrides, a run length.
#[derive(Clone, Debug)]
pub struct Workload {
    /// Name, as `--only` selects it.
    pub name: String,
    /// What it is, in a few words.
    pub description: String,
    /// The case text.
    text: &'static str,
    /// Where the case text comes from (for error messages).
    file: &'static str,
    /// `KEY=VALUE` overrides.
    set: Vec<String>,
    /// Run length.
    pub length: Length,
    /// Run only with `--full` (or when named by `--only`).
    pub full_only: bool,
}

impl Workload {
    fn new(name: &str, description: String, text: &'static str, file: &'static str) -> Self {
        Self {
            name: name.into(),
            description,
            text,
            file,
            set: Vec::new(),
            length: Length::Steps(0),
            full_only: false,
        }
    }

    fn set(mut self, kv: impl Into<String>) -> Self {
        self.set.push(kv.into());
        self
    }

    fn length(mut self, length: Length) -> Self {
        self.length = length;
        self
    }

    /// The case with the workload's overrides applied.
    pub fn case(&self) -> Result<Case> {
        let stem = self.name.as_str();
        Ok(rdsph::case::parse(self.text, self.file, stem, &self.set)?)
    }
}

/// Every workload, in the order they run; `quick` shrinks each (same names).
pub fn workloads(quick: bool) -> Vec<Workload> {
    let mut w = dambreak_workloads(quick);
    w.push(patch_workload(quick));
    w.extend(sweep_workloads(quick));
    w.push(dambreak3d_workload(quick, SchemeKind::Classical));
    w.push(sweep_rdivu_workload(quick));
    w.push(dambreak3d_workload(quick, SchemeKind::Rdivu));
    w
}

/// R-div(u) on the 2-D dam break at 1e6 particles: its cost and memory per particle at a
/// size where the process's fixed resident memory (binary, libraries: about 5 MB) is 5 B
/// per particle, against 58 B in `dambreak_rdivu`.
fn sweep_rdivu_workload(quick: bool) -> Workload {
    let steps = if quick { QUICK_STEPS } else { SWEEP_STEPS };
    let n: f64 = if quick { 1e5 } else { 1e6 };
    let dx = (2.0 / n).sqrt();
    let what = format!(
        "cases/bench_dambreak.toml (rdivu) at ~{n:.0} particles (dx = {dx:.3e} m), {steps} steps"
    );
    Workload::new(
        "sweep_rdivu_1e6",
        what,
        BENCH_DAMBREAK_CASE,
        "cases/bench_dambreak.toml",
    )
    .set(format!("dx={dx:?}"))
    .set("scheme.kind=rdivu")
    .length(Length::Steps(steps))
}

fn dambreak_workloads(quick: bool) -> Vec<Workload> {
    let (end, dx) = if quick {
        (QUICK_DAMBREAK_END, Some("dx=0.02"))
    } else {
        (DAMBREAK_END, None)
    };
    let file = "cases/bench_dambreak.toml";
    // (name, scheme, what else is set): each scheme also in mixed precision
    [
        ("classical", "classical", None),
        (
            "classical_mixed",
            "classical",
            Some("scheme.classical.precision=mixed"),
        ),
        ("rdivu", "rdivu", None),
        (
            "rdivu_mixed",
            "rdivu",
            Some("scheme.riemann.precision=mixed"),
        ),
    ]
    .iter()
    .map(|&(name, scheme, extra)| {
        let mixed = if extra.is_some() {
            ", mixed precision"
        } else {
            ""
        };
        let what = format!("cases/bench_dambreak.toml with {scheme}{mixed}, to t = {end} s");
        let mut w = Workload::new(&format!("dambreak_{name}"), what, BENCH_DAMBREAK_CASE, file)
            .set(format!("scheme.kind={scheme}"))
            .length(Length::EndTime(end));
        if let Some(extra) = extra {
            w = w.set(extra);
        }
        if let Some(dx) = dx {
            w = w.set(dx);
            w.description += " (quick: dx = 0.02 m)";
        }
        w
    })
    .collect()
}

fn patch_workload(quick: bool) -> Workload {
    let (resolution, steps) = if quick {
        (50, QUICK_STEPS)
    } else {
        (200, PATCH_STEPS)
    };
    let what = format!("cases/patch.toml at resolution = {resolution} with rdivu, {steps} steps");
    Workload::new(
        "patch_rdivu",
        what,
        crate::figures::PATCH_CASE,
        "cases/patch.toml",
    )
    .set(format!("resolution={resolution}"))
    .set("scheme.kind=rdivu")
    .length(Length::Steps(steps))
}

/// The 2-D dam break at `n` particles: the column is 1 m x 2 m, so `dx = sqrt(2 / n)`.
fn sweep_workloads(quick: bool) -> Vec<Workload> {
    let steps = if quick { QUICK_STEPS } else { SWEEP_STEPS };
    SWEEP_SIZES
        .iter()
        .enumerate()
        .map(|(k, &(label, n))| {
            let n = if quick { n / 10.0 } else { n };
            let dx = (2.0 / n).sqrt();
            let what = format!(
                "cases/bench_dambreak.toml (classical) at ~{n:.0} particles (dx = {dx:.3e} m), {steps} steps"
            );
            let mut w = Workload::new(
                &format!("sweep_{label}"),
                what,
                BENCH_DAMBREAK_CASE,
                "cases/bench_dambreak.toml",
            )
            .set(format!("dx={dx:?}"))
            .set("scheme.kind=classical")
            .length(Length::Steps(steps));
            w.full_only = k + 1 == SWEEP_SIZES.len();
            w
        })
        .collect()
}

/// The 3-D dam break with `scheme` (`dambreak3d` for classical SPH, `dambreak3d_rdivu`).
fn dambreak3d_workload(quick: bool, scheme: SchemeKind) -> Workload {
    let (dx, steps) = if quick {
        (0.025, QUICK_STEPS)
    } else {
        (0.008, DAMBREAK3D_STEPS)
    };
    let kind = scheme.name();
    let name = if scheme == SchemeKind::Classical {
        "dambreak3d".to_string()
    } else {
        format!("dambreak3d_{kind}")
    };
    let what = format!("cases/dambreak3d.toml ({kind}) at dx = {dx} m, {steps} steps");
    Workload::new(&name, what, DAMBREAK3D_CASE, "cases/dambreak3d.toml")
        .set(format!("dx={dx:?}"))
        .set(format!("scheme.kind={kind}"))
        .length(Length::Steps(steps))
}

/// The workloads that `args` selects, checking the names of `--only`.
pub fn select(args: &BenchArgs) -> Result<Vec<Workload>> {
    let all = workloads(args.quick);
    for name in &args.only {
        if !all.iter().any(|w| &w.name == name) {
            let names: Vec<&str> = all.iter().map(|w| w.name.as_str()).collect();
            bail!("unknown workload `{name}`: available: {}", names.join(", "));
        }
    }
    Ok(all
        .into_iter()
        .filter(|w| {
            if args.only.is_empty() {
                args.full || !w.full_only
            } else {
                args.only.contains(&w.name)
            }
        })
        .collect())
}

/// Share of the wall time of the time loop spent in each phase (fractions, not percent).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Shares {
    /// Cell-grid builds and memory reordering.
    pub neighbours: f64,
    /// Gradient sweeps (MUSCL).
    pub gradients: f64,
    /// Force sweeps.
    pub forces: f64,
    /// Kicks, drift, EOS, time step, particle removal.
    pub integration: f64,
    /// Diagnostics and file output (none in a bench).
    pub output: f64,
    /// The rest: stability checks and whatever no phase clock covers.
    pub other: f64,
}

impl Shares {
    fn of(t: &Timings, wall: f64) -> Self {
        if wall <= 0.0 {
            return Self::default();
        }
        let known = t.neighbours + t.gradients + t.forces + t.integration + t.output;
        Self {
            neighbours: t.neighbours / wall,
            gradients: t.gradients / wall,
            forces: t.forces / wall,
            integration: t.integration / wall,
            output: t.output / wall,
            other: (1.0 - known / wall).max(0.0),
        }
    }
}

/// One workload run at one thread count.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Rayon threads.
    pub threads: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached (s).
    pub simulated_time: f64,
    /// Wall time of the time loop (s); with `--repeat`, of the fastest run, which the
    /// other figures of this run are from.
    pub wall_seconds: f64,
    /// Wall time of the time loop in every round, in order (s).
    pub wall_seconds_each: Vec<f64>,
    /// Wall time of laying the particles and the initial rates (s), not in `wall_seconds`.
    pub setup_seconds: f64,
    /// Fluid particles (at the start) times steps per wall second.
    pub particle_steps_per_second: f64,
    /// Fluid-fluid pairs inside the kernel support at the end of the run, each counted
    /// from both sides, as the gather loops evaluate them.
    pub fluid_fluid_pairs: u64,
    /// Fluid-wall pairs inside the kernel support at the end of the run.
    pub fluid_wall_pairs: u64,
    /// Pair loops per step: 1 for classical, 2 for the Riemann schemes with MUSCL.
    pub sweeps_per_step: u32,
    /// Neighbour-list builds during the time loop (Verlet lists: fewer than `steps`).
    pub neighbour_list_builds: u64,
    /// `(fluid_fluid_pairs + fluid_wall_pairs) * sweeps_per_step * steps / wall_seconds`.
    pub pair_interactions_per_second: f64,
    /// Time of each phase during the time loop (s).
    pub timings: Timings,
    /// The same as shares of `wall_seconds`.
    pub shares: Shares,
    /// `VmHWM` of `/proc/self/status` at the end of the run, before the pairs are
    /// counted (bytes); see `peak_rss_scope`. With `--repeat`, the largest of the rounds.
    pub peak_rss_bytes: Option<u64>,
    /// `peak_rss_bytes` over the fluid and boundary particles.
    pub peak_rss_bytes_per_particle: Option<f64>,
    /// `"run"` when the peak was reset just before this run (through
    /// `/proc/self/clear_refs`), `"process"` when it is the process peak so far.
    pub peak_rss_scope: Option<&'static str>,
}

/// A workload with its runs.
#[derive(Clone, Debug, Serialize)]
pub struct WorkloadResult {
    /// Name.
    pub name: String,
    /// What it is.
    pub description: String,
    /// Scheme name.
    pub scheme: String,
    /// Dimension.
    pub dimension: usize,
    /// Particle spacing (m).
    pub dx: f64,
    /// Fluid particles at the start.
    pub particles: usize,
    /// Boundary particles.
    pub boundary_particles: usize,
    /// Run length.
    pub length: Length,
    /// One per thread count.
    pub runs: Vec<RunResult>,
    /// Wall time with 1 thread over wall time with 2, when both ran (fastest runs).
    pub speedup_2_over_1: Option<f64>,
    /// Median over the rounds of the same ratio within each round.
    pub speedup_2_over_1_median_of_rounds: Option<f64>,
}

impl WorkloadResult {
    /// Adds the runs of another round of the same workload: each thread count's row
    /// becomes the faster of the two, its wall times and peak memory accumulate.
    fn merge(&mut self, round: WorkloadResult) {
        for run in round.runs {
            let Some(kept) = self.runs.iter_mut().find(|r| r.threads == run.threads) else {
                self.runs.push(run);
                continue;
            };
            let mut each = std::mem::take(&mut kept.wall_seconds_each);
            each.extend(&run.wall_seconds_each);
            let rss = kept.peak_rss_bytes.max(run.peak_rss_bytes);
            let per_particle = match (
                kept.peak_rss_bytes_per_particle,
                run.peak_rss_bytes_per_particle,
            ) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            };
            // "run" only if every round's peak was reset before it
            let scope = match (kept.peak_rss_scope, run.peak_rss_scope) {
                (Some("run"), Some("run")) => Some("run"),
                (None, None) => None,
                _ => Some("process"),
            };
            if run.wall_seconds < kept.wall_seconds {
                *kept = run;
            }
            kept.wall_seconds_each = each;
            kept.peak_rss_bytes = rss;
            kept.peak_rss_bytes_per_particle = per_particle;
            kept.peak_rss_scope = scope;
        }
        self.set_speedups();
    }

    /// The run with `threads` threads.
    fn run_with(&self, threads: usize) -> Option<&RunResult> {
        self.runs.iter().find(|r| r.threads == threads)
    }

    fn set_speedups(&mut self) {
        let r = match (self.run_with(1), self.run_with(2)) {
            (Some(one), Some(two)) => wall_ratios(one, two),
            _ => None,
        };
        self.speedup_2_over_1 = r.map(|r| r.0);
        self.speedup_2_over_1_median_of_rounds = r.map(|r| r.1);
    }
}

/// `a`'s wall time over `b`'s: fastest run over fastest run, and the median over the
/// rounds of the ratio within each round; `None` when `b` took no time.
fn wall_ratios(a: &RunResult, b: &RunResult) -> Option<(f64, f64)> {
    if b.wall_seconds <= 0.0 {
        return None;
    }
    let median = median_ratio(&a.wall_seconds_each, &b.wall_seconds_each)?;
    Some((a.wall_seconds / b.wall_seconds, median))
}

/// Median over the rounds of `a[k] / b[k]`; `None` without a round where both are
/// positive.
fn median_ratio(a: &[f64], b: &[f64]) -> Option<f64> {
    let mut r: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(_, &y)| y > 0.0)
        .map(|(x, y)| x / y)
        .collect();
    if r.is_empty() {
        return None;
    }
    r.sort_by(f64::total_cmp);
    let m = r.len() / 2;
    Some(if r.len() % 2 == 1 {
        r[m]
    } else {
        0.5 * (r[m - 1] + r[m])
    })
}

/// Pairs of workloads whose wall times the footer and `bench.json` compare: the same
/// case and simulated time with R-div(u) and with classical SPH.
const COMPARED: [(&str, &str); 2] = [
    ("dambreak_rdivu", "dambreak_classical"),
    ("dambreak_rdivu_mixed", "dambreak_classical_mixed"),
];

/// Wall time of one workload over another's at one thread count.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The workload timed.
    pub workload: String,
    /// The workload it is compared with.
    pub against: String,
    /// Threads of both.
    pub threads: usize,
    /// Fastest run over fastest run.
    pub ratio: f64,
    /// Median over the rounds of the ratio within each round.
    pub ratio_median_of_rounds: f64,
}

/// The [`COMPARED`] pairs that both ran, at every thread count both ran with.
fn comparisons(results: &[WorkloadResult]) -> Vec<Comparison> {
    let find = |name: &str| results.iter().find(|w| w.name == name);
    let mut out = Vec::new();
    for (a, b) in COMPARED {
        let (Some(wa), Some(wb)) = (find(a), find(b)) else {
            continue;
        };
        for ra in &wa.runs {
            let Some((ratio, median)) = wb.run_with(ra.threads).and_then(|rb| wall_ratios(ra, rb))
            else {
                continue;
            };
            out.push(Comparison {
                workload: a.into(),
                against: b.into(),
                threads: ra.threads,
                ratio,
                ratio_median_of_rounds: median,
            });
        }
    }
    out
}

/// Everything `rdsph bench` measured: the content of `bench.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// `rdsph` version.
    pub version: &'static str,
    /// The arithmetic path the pair loops ran on (`rdsph::arch`, e.g. `"avx2+fma"`).
    pub simd: &'static str,
    /// Whether the workloads were shrunk (`--quick`).
    pub quick: bool,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Cores that the machine reports.
    pub available_cores: usize,
    /// Rounds (`--repeat`).
    pub repeat: usize,
    /// The workloads, in the order they ran.
    pub workloads: Vec<WorkloadResult>,
    /// R-div(u) against classical SPH on the same case, where both ran.
    pub comparisons: Vec<Comparison>,
    /// How the machine's own throughput grows with threads, measured after the workloads
    /// ([`crate::host`]; empty with `--no-host`).
    pub host: Vec<crate::host::Probe>,
}

/// `rdsph bench`.
pub fn run(args: &BenchArgs) -> Result<()> {
    if args.threads.is_empty() || args.threads.contains(&0) {
        bail!("--threads: give one or more positive thread counts, e.g. `--threads 1,2`");
    }
    if args.repeat == 0 {
        bail!("--repeat: give a positive number of rounds, e.g. `--repeat 3`");
    }
    let selected = select(args)?;
    if args.list {
        for w in workloads(args.quick) {
            let full = if w.full_only { " [--full]" } else { "" };
            println!("{:<20} {}{full}", w.name, w.description);
        }
        return Ok(());
    }
    let mut report = Report {
        version: env!("CARGO_PKG_VERSION"),
        simd: rdsph::arch::active().name(),
        quick: args.quick,
        threads: args.threads.clone(),
        available_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        repeat: args.repeat,
        workloads: Vec::new(),
        comparisons: Vec::new(),
        host: Vec::new(),
    };
    println!("arithmetic path: {}", report.simd);
    print_header();
    for round in 0..args.repeat {
        if args.repeat > 1 {
            eprintln!("bench: round {} of {}", round + 1, args.repeat);
        }
        for (k, w) in selected.iter().enumerate() {
            let result = run_workload(w, &args.threads)?;
            match report.workloads.get_mut(k) {
                Some(kept) => kept.merge(result),
                None => report.workloads.push(result),
            }
            report.comparisons = comparisons(&report.workloads);
            // written after every workload, so that a long bench keeps what it has measured
            write_report(args, &report)?;
        }
    }
    if args.repeat > 1 {
        println!("fastest of {} rounds:", args.repeat);
        print_header();
        for w in &report.workloads {
            for r in &w.runs {
                print_row(w, r);
            }
        }
    }
    print_footer(&report);
    if !args.no_host {
        eprintln!("bench: host probes ...");
        report.host = crate::host::measure(&args.threads, args.quick)?;
        crate::host::print(&report.host);
        write_report(args, &report)?;
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Writes `report` to `--out`.
fn write_report(args: &BenchArgs, report: &Report) -> Result<()> {
    rdsph::io::write_json(&args.out, report)
        .with_context(|| format!("writing {}", args.out.display()))
}

fn run_workload(w: &Workload, threads: &[usize]) -> Result<WorkloadResult> {
    let case = w.case()?;
    if case.kernel != KernelKind::WendlandC2 {
        bail!("{}: the bench runs the Wendland C2 kernel only", w.name);
    }
    let mut result = WorkloadResult {
        name: w.name.clone(),
        description: w.description.clone(),
        scheme: case.scheme.kind.name().to_string(),
        dimension: case.dimension,
        dx: case.dx(),
        particles: 0,
        boundary_particles: 0,
        length: w.length,
        runs: Vec::new(),
        speedup_2_over_1: None,
        speedup_2_over_1_median_of_rounds: None,
    };
    for &n in threads {
        eprintln!("bench: {} with {n} thread(s) ...", w.name);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build()?;
        let scoped = reset_peak_rss();
        let m = pool.install(|| measure_case(&case, w))?;
        result.particles = m.particles;
        result.boundary_particles = m.boundary_particles;
        let run = m.into_run(n, scoped);
        print_row(&result, &run);
        result.runs.push(run);
    }
    result.set_speedups();
    Ok(result)
}

/// What one timed run measured, before the rates are worked out.
struct Measured {
    particles: usize,
    boundary_particles: usize,
    steps: u64,
    time: f64,
    wall: f64,
    setup: f64,
    pairs: (u64, u64),
    sweeps: u32,
    list_builds: u64,
    timings: Timings,
    /// Peak resident set size at the end of the run (bytes).
    rss: Option<u64>,
}

impl Measured {
    fn into_run(self, threads: usize, scoped: bool) -> RunResult {
        let per_second = |x: f64| if self.wall > 0.0 { x / self.wall } else { 0.0 };
        let pairs = (self.pairs.0 + self.pairs.1) as f64;
        let rss = self.rss;
        let all = (self.particles + self.boundary_particles).max(1) as f64;
        RunResult {
            threads,
            steps: self.steps,
            simulated_time: self.time,
            wall_seconds: self.wall,
            wall_seconds_each: vec![self.wall],
            setup_seconds: self.setup,
            particle_steps_per_second: per_second(self.particles as f64 * self.steps as f64),
            fluid_fluid_pairs: self.pairs.0,
            fluid_wall_pairs: self.pairs.1,
            sweeps_per_step: self.sweeps,
            neighbour_list_builds: self.list_builds,
            pair_interactions_per_second: per_second(
                pairs * self.sweeps as f64 * self.steps as f64,
            ),
            timings: self.timings,
            shares: Shares::of(&self.timings, self.wall),
            peak_rss_bytes: rss,
            peak_rss_bytes_per_particle: rss.map(|b| b as f64 / all),
            peak_rss_scope: rss.map(|_| if scoped { "run" } else { "process" }),
        }
    }
}

fn measure_case(case: &Case, w: &Workload) -> Result<Measured> {
    match case.dimension {
        2 => measure::<2>(case, w),
        3 => measure::<3>(case, w),
        d => bail!("{}: dimension {d} is not 2 or 3", w.name),
    }
}

/// Lays the particles, runs the workload and counts the pairs at the end.
fn measure<const D: usize>(case: &Case, w: &Workload) -> Result<Measured> {
    let t0 = Instant::now();
    let mut sim = Simulation::<D, WendlandC2<D>>::new(case, w.file)?;
    let setup = t0.elapsed().as_secs_f64();
    // the initial rates are counted in the timings too: only the loop's share is wanted
    let before = sim.timings();
    let builds = sim.list_builds();
    let t1 = Instant::now();
    advance(&mut sim, w.length).map_err(|e| anyhow!("{}: unstable: {e}", w.name))?;
    let wall = t1.elapsed().as_secs_f64();
    // the run's peak, before `count_pairs` builds grids of its own (about 6 B per
    // particle of the 2-D dam break that the run itself never holds)
    let rss = peak_rss_bytes();
    Ok(Measured {
        particles: sim.fluid().len() + sim.lost() as usize,
        boundary_particles: sim.boundary().len(),
        steps: sim.steps(),
        time: sim.time(),
        wall,
        setup,
        pairs: count_pairs(&sim),
        sweeps: sweeps_per_step(case),
        list_builds: sim.list_builds() - builds,
        timings: minus(&sim.timings(), &before),
        rss,
    })
}

/// Runs `sim` for `length`, checking stability after every step as a run does.
fn advance<const D: usize, K: Kernel<D>>(
    sim: &mut Simulation<D, K>,
    length: Length,
) -> Result<(), String> {
    match length {
        Length::EndTime(t) => sim.advance_to(t),
        Length::Steps(n) => sim.advance_steps(n),
    }
}

/// Pair loops per step of the case's scheme.
fn sweeps_per_step(case: &Case) -> u32 {
    match case.scheme.kind {
        SchemeKind::Classical => 1,
        SchemeKind::Riemann | SchemeKind::Rdivu if case.scheme.riemann.muscl => 2,
        SchemeKind::Riemann | SchemeKind::Rdivu => 1,
    }
}

fn minus(a: &Timings, b: &Timings) -> Timings {
    Timings {
        neighbours: a.neighbours - b.neighbours,
        gradients: a.gradients - b.gradients,
        forces: a.forces - b.forces,
        integration: a.integration - b.integration,
        output: a.output - b.output,
    }
}

/// Counts pairs; the accumulator is `(fluid-fluid, fluid-wall)`.
struct CountPairs;

impl<const D: usize> Interaction<D> for CountPairs {
    type Acc = (u64, u64);
    type Out = (u64, u64);
    fn init(&self, _i: usize) -> Self::Acc {
        (0, 0)
    }
    fn fluid(&self, _i: usize, _j: usize, _pair: &Pair<D>, acc: &mut Self::Acc) {
        acc.0 += 1;
    }
    fn wall(&self, _i: usize, _w: usize, _pair: &Pair<D>, acc: &mut Self::Acc) {
        acc.1 += 1;
    }
    fn finish(&self, _i: usize, acc: &Self::Acc) -> Self::Out {
        *acc
    }
}

/// Fluid-fluid (from both sides) and fluid-wall pairs inside the kernel support, from the
/// current positions, with grids of their own (the simulation's are private).
fn count_pairs<const D: usize, K: Kernel<D>>(sim: &Simulation<D, K>) -> (u64, u64) {
    let support = sim.kernel().support();
    let fluid_grid = CellGrid::build(&sim.fluid().x, support);
    let wall_grid = CellGrid::build(&sim.boundary().x, support);
    let nb = Neighbourhood {
        kernel: sim.kernel(),
        fluid_x: &sim.fluid().x,
        fluid_grid: &fluid_grid,
        wall_x: &sim.boundary().x,
        wall_grid: &wall_grid,
        list: None,
    };
    (0..sim.fluid().len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| nb.one(i, &CountPairs))
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

/// Resets the peak resident set size of this process to its current size (Linux:
/// writing `5` to `/proc/self/clear_refs`); false where that is not possible. The memory
/// the allocator still holds from the previous runs is handed back first, so that a run's
/// peak is what that run needs, not what an earlier one left behind.
fn reset_peak_rss() -> bool {
    release_free_heap();
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Returns the free memory of the C allocator to the system (glibc's `malloc_trim`).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn release_free_heap() {
    extern "C" {
        fn malloc_trim(pad: usize) -> std::ffi::c_int;
    }
    // SAFETY: malloc_trim only releases free pages of glibc's heap; it takes no pointers.
    unsafe {
        malloc_trim(0);
    }
}

/// Elsewhere there is nothing to release: the peak may include earlier runs' free memory.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn release_free_heap() {}

/// Peak resident set size of this process (`VmHWM` in `/proc/self/status`), in bytes.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm(&status)
}

/// `VmHWM:   1234 kB` as bytes.
fn parse_vm_hwm(status: &str) -> Option<u64> {
    let line = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    let kb: u64 = line.trim().strip_suffix("kB")?.trim().parse().ok()?;
    Some(kb * 1024)
}

fn print_header() {
    println!(
        "{:<20} {:>3} {:<9} {:>1} {:>9} {:>6} {:>6} {:>8} {:>8} {:>9} {:>9} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>8}",
        "workload",
        "thr",
        "scheme",
        "D",
        "particles",
        "steps",
        "lists",
        "t_sim/s",
        "wall/s",
        "Mpst/s",
        "Mpair/s",
        "nb%",
        "grad%",
        "frc%",
        "int%",
        "out%",
        "oth%",
        "RSS B/p"
    );
}

fn print_row(w: &WorkloadResult, r: &RunResult) {
    let pc = |x: f64| format!("{:.1}", 100.0 * x);
    let s = &r.shares;
    let rss = r
        .peak_rss_bytes_per_particle
        .map_or("-".to_string(), |b| format!("{b:.0}"));
    println!(
        "{:<20} {:>3} {:<9} {:>1} {:>9} {:>6} {:>6} {:>8.5} {:>8.3} {:>9.3} {:>9.2} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>8}",
        w.name,
        r.threads,
        w.scheme,
        w.dimension,
        w.particles,
        r.steps,
        r.neighbour_list_builds,
        r.simulated_time,
        r.wall_seconds,
        r.particle_steps_per_second / 1e6,
        r.pair_interactions_per_second / 1e6,
        pc(s.neighbours),
        pc(s.gradients),
        pc(s.forces),
        pc(s.integration),
        pc(s.output),
        pc(s.other),
        rss
    );
}

fn print_footer(report: &Report) {
    let rounds = report.repeat > 1;
    let speedups: Vec<String> = report
        .workloads
        .iter()
        .filter_map(|w| {
            let s = w.speedup_2_over_1?;
            Some(match w.speedup_2_over_1_median_of_rounds {
                Some(m) if rounds => format!("{} {s:.2}x (median of rounds {m:.2}x)", w.name),
                _ => format!("{} {s:.2}x", w.name),
            })
        })
        .collect();
    if !speedups.is_empty() {
        println!("speed-up, 2 threads over 1: {}", speedups.join(", "));
    }
    for c in &report.comparisons {
        let median = if rounds {
            format!(" (median of rounds {:.2}x)", c.ratio_median_of_rounds)
        } else {
            String::new()
        };
        println!(
            "{} over {}, {} thread(s): {:.2}x the wall time{median}",
            c.workload, c.against, c.threads, c.ratio
        );
    }
    let scoped = report
        .workloads
        .iter()
        .flat_map(|w| &w.runs)
        .all(|r| r.peak_rss_scope == Some("run"));
    println!(
        "Mpst/s: million particle-steps per second; Mpair/s: million pair interactions per \
second (pairs counted at the end of the run, times sweeps per step); shares of the loop's \
wall time; RSS B/p: peak resident memory (VmHWM) per fluid + boundary particle, {}{}",
        if scoped {
            "the process peak during that run (reset before it)"
        } else {
            "the process peak so far"
        },
        if rounds {
            "; in the table of the fastest rounds, the largest peak of the rounds"
        } else {
            ""
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(only: &[&str], quick: bool, full: bool) -> BenchArgs {
        BenchArgs {
            only: only.iter().map(|s| s.to_string()).collect(),
            quick,
            full,
            threads: vec![1],
            out: "bench.json".into(),
            list: false,
            no_host: true,
            repeat: 1,
        }
    }

    fn names(w: &[Workload]) -> Vec<String> {
        w.iter().map(|w| w.name.clone()).collect()
    }

    #[test]
    fn every_workload_parses_in_both_forms() {
        for quick in [false, true] {
            for w in workloads(quick) {
                let case = w.case().unwrap_or_else(|e| panic!("{}: {e}", w.name));
                assert_eq!(case.kernel, KernelKind::WendlandC2, "{}", w.name);
            }
        }
    }

    #[test]
    fn quick_keeps_the_names() {
        assert_eq!(names(&workloads(false)), names(&workloads(true)));
    }

    #[test]
    fn the_largest_sweep_needs_full_or_its_name() {
        let plain = names(&select(&args(&[], false, false)).unwrap());
        assert!(!plain.contains(&"sweep_4e6".to_string()));
        assert!(plain.contains(&"sweep_1e6".to_string()));
        let full = names(&select(&args(&[], false, true)).unwrap());
        assert_eq!(full.len(), plain.len() + 1);
        let one = names(&select(&args(&["sweep_4e6"], false, false)).unwrap());
        assert_eq!(one, ["sweep_4e6"]);
        assert!(select(&args(&["nope"], false, false)).is_err());
    }

    #[test]
    fn sweep_spacing_gives_the_nominal_size() {
        let w = &workloads(false)[5];
        assert_eq!(w.name, "sweep_1e4");
        let dx = w.case().unwrap().dx();
        let n = 2.0 / (dx * dx);
        assert!((n - 1e4).abs() < 1.0, "{n}");
    }

    #[test]
    fn vm_hwm_is_read_in_bytes() {
        let s = "Name:\trdsph\nVmPeak:\t  9 kB\nVmHWM:\t    2048 kB\nVmRSS:\t 1 kB\n";
        assert_eq!(parse_vm_hwm(s), Some(2048 * 1024));
        assert_eq!(parse_vm_hwm("VmRSS: 1 kB"), None);
    }

    /// A workload result with one run per `(threads, wall, rss)`.
    fn result(name: &str, runs: &[(usize, f64, u64)]) -> WorkloadResult {
        let mut w = WorkloadResult {
            name: name.into(),
            description: String::new(),
            scheme: "rdivu".into(),
            dimension: 2,
            dx: 0.01,
            particles: 100,
            boundary_particles: 0,
            length: Length::Steps(3),
            runs: Vec::new(),
            speedup_2_over_1: None,
            speedup_2_over_1_median_of_rounds: None,
        };
        for &(threads, wall, rss) in runs {
            let m = Measured {
                particles: 100,
                boundary_particles: 0,
                steps: 3,
                time: wall * 1e-3,
                wall,
                setup: 0.0,
                pairs: (10, 0),
                sweeps: 2,
                list_builds: 1,
                timings: Timings::default(),
                rss: Some(rss),
            };
            w.runs.push(m.into_run(threads, true));
        }
        w.set_speedups();
        w
    }

    #[test]
    fn rounds_keep_the_fastest_run_every_wall_time_and_the_largest_peak() {
        let mut w = result("a", &[(1, 4.0, 500), (2, 2.5, 600)]);
        w.merge(result("a", &[(1, 3.0, 400), (2, 2.6, 700)]));
        w.merge(result("a", &[(1, 5.0, 450), (2, 2.0, 650)]));
        let (one, two) = (&w.runs[0], &w.runs[1]);
        assert_eq!(one.wall_seconds, 3.0);
        assert_eq!(one.simulated_time, 3.0e-3, "the row is the fastest run's");
        assert_eq!(one.wall_seconds_each, [4.0, 3.0, 5.0]);
        assert_eq!(one.peak_rss_bytes, Some(500));
        assert_eq!(one.peak_rss_bytes_per_particle, Some(5.0));
        assert_eq!(two.wall_seconds, 2.0);
        assert_eq!(two.wall_seconds_each, [2.5, 2.6, 2.0]);
        assert_eq!(two.peak_rss_bytes, Some(700));
        // fastest over fastest 3.0 / 2.0; per round 1.6, 3/2.6 = 1.154, 2.5: median 1.6
        assert_eq!(w.speedup_2_over_1, Some(1.5));
        assert_eq!(w.speedup_2_over_1_median_of_rounds, Some(1.6));
    }

    #[test]
    fn median_of_ratios_pairs_the_rounds() {
        assert_eq!(median_ratio(&[2.0, 9.0, 3.0], &[1.0, 3.0, 2.0]), Some(2.0));
        assert_eq!(median_ratio(&[2.0, 6.0], &[1.0, 2.0]), Some(2.5));
        assert_eq!(median_ratio(&[2.0, 5.0], &[0.0, 2.0]), Some(2.5));
        assert_eq!(median_ratio(&[1.0], &[0.0]), None);
        assert_eq!(median_ratio(&[], &[]), None);
    }

    #[test]
    fn rdivu_is_compared_with_classical_at_each_thread_count_both_ran() {
        let mut rdivu = result("dambreak_rdivu", &[(1, 9.0, 0), (2, 5.0, 0)]);
        rdivu.merge(result("dambreak_rdivu", &[(1, 8.0, 0), (2, 6.0, 0)]));
        let mut classical = result("dambreak_classical", &[(1, 2.0, 0)]);
        classical.merge(result("dambreak_classical", &[(1, 4.0, 0)]));
        let other = result("sweep_1e4", &[(1, 1.0, 0)]);
        let c = comparisons(&[classical, other, rdivu]);
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(
            (c[0].workload.as_str(), c[0].against.as_str()),
            ("dambreak_rdivu", "dambreak_classical")
        );
        assert_eq!(c[0].threads, 1);
        assert_eq!(c[0].ratio, 4.0);
        // rounds: 9/2 = 4.5 and 8/4 = 2
        assert_eq!(c[0].ratio_median_of_rounds, 3.25);
        assert!(comparisons(&[result("dambreak_rdivu", &[(1, 1.0, 0)])]).is_empty());
    }

    #[test]
    fn sweeps_follow_the_scheme() {
        let w = &workloads(true);
        assert_eq!(sweeps_per_step(&w[0].case().unwrap()), 1);
        assert_eq!(w[1].name, "dambreak_classical_mixed");
        assert_eq!(sweeps_per_step(&w[1].case().unwrap()), 1);
        assert_eq!(sweeps_per_step(&w[2].case().unwrap()), 2);
        assert_eq!(w[3].name, "dambreak_rdivu_mixed");
        assert_eq!(sweeps_per_step(&w[3].case().unwrap()), 2);
    }
}
