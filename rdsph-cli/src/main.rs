//! `rdsph`: the command-line front end of the rdsph SPH solver.

mod bench;
mod figures;
mod host;
mod plot;

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rdsph::io::vtk::{read_vtu, Snapshot};
use rdsph::io::{list_snapshots, read_csv};
use rdsph::{Observer, Progress, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "rdsph",
    version,
    about = "R-div(u) SPH: Riemann-based weakly-compressible SPH with divergence cleaning",
    long_about = "rdsph simulates free-surface and impact flows with smoothed particle \
hydrodynamics. Cases are TOML files (see docs/cases.md); outputs are ParaView files, CSV \
time histories and a JSON summary (see docs/output.md)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case file and write its outputs to a folder.
    Run(RunArgs),
    /// Draw a PNG of a particle field at a time, or of a probe's time history.
    Plot(PlotArgs),
    /// Check a case file (and overrides), laying its particles, without running it; print
    /// the resolved case.
    Check(CheckArgs),
    /// Reproduce the paper's figures: runs R-div(u) and classical SPH side by side.
    Figures(FiguresArgs),
    /// Time fixed workloads: throughput, pair rate, time per phase, peak memory; writes
    /// bench.json.
    #[command(
        long_about = "Time fixed workloads, built in so that the command works from \
any folder: dambreak_classical and dambreak_rdivu (cases/bench_dambreak.toml, 80,000 \
particles, to t = 0.02 s) and each in mixed precision (dambreak_classical_mixed, \
dambreak_rdivu_mixed), patch_rdivu (cases/patch.toml at resolution 200, 200 steps), \
sweep_1e4 ... sweep_1e6 (the 2-D dam break at 1e4 to 1e6 particles, 20 steps each; \
sweep_4e6 with --full), dambreak3d (cases/dambreak3d.toml at dx = 8 mm, 20 steps) and \
sweep_rdivu_1e6 (the 2-D dam break with rdivu at 1e6 particles, 20 steps). \
Each runs once per thread count, without output files. Prints a table (wall time, \
particle-steps and pair interactions per second, share of each phase, peak memory per \
particle) and the speed-up of 2 threads over 1, and writes every figure to bench.json. \
See docs/performance.md."
    )]
    Bench(bench::BenchArgs),
}

#[derive(Args)]
struct FiguresArgs {
    /// Which figure set: `patch` (paper figures 1-3), `wedge` (the free-falling wedge:
    /// figures 4-5, force, velocity and pressure coefficient on the wedge) or
    /// `taylor_green` (the Taylor-Green vortex's kinetic energy and effective viscosity) or
    /// `poiseuille` (the Poiseuille flow's velocity profiles against the series) or
    /// `dambreak_impact` (the wall pressure of a dam break against Buchner's measurements) or
    /// `sloshing` (a standing wave's wall pressure against linear theory) or
    /// `elliptical_drop` (the semi-axes against the exact ODE, and the pressure) or
    /// `dambreak` (the surge front against Martin & Moyce) or `hydrostatic` (still water's
    /// probe pressures and kinetic energy).
    which: String,
    /// Output folder (created if needed); the runs go to its subfolders `rdivu` and
    /// `classical`.
    #[arg(long)]
    out: PathBuf,
    /// Replace the outputs of earlier runs in `OUT/rdivu` and `OUT/classical` (without it,
    /// such a folder is refused and nothing is deleted).
    #[arg(long)]
    overwrite: bool,
    /// Override a case key for both runs, e.g. `--set resolution=100`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Number of threads, at least 1 (default: all cores).
    #[arg(long, value_parser = thread_count)]
    threads: Option<usize>,
}

#[derive(Args)]
struct CaseArgs {
    /// Case file (TOML).
    case: PathBuf,
    /// Override a case key, e.g. `--set dx=0.01 --set scheme.kind=classical`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Scheme, a shorthand for `--set scheme.kind=KIND`.
    #[arg(long)]
    scheme: Option<String>,
}

impl CaseArgs {
    /// Loads the case with `--set`, `--scheme` and then the `extra` overrides applied.
    fn load(&self, extra: &[String]) -> Result<rdsph::Case, rdsph::CaseError> {
        let mut set = self.set.clone();
        if let Some(s) = &self.scheme {
            set.push(format!("scheme.kind={s}"));
        }
        set.extend_from_slice(extra);
        rdsph::load_case(&self.case, &set)
    }
}

#[derive(Args)]
struct RunArgs {
    /// Case file (TOML); not with `--resume`.
    #[arg(required_unless_present = "resume")]
    case: Option<PathBuf>,
    /// Override a case key, e.g. `--set dx=0.01 --set scheme.kind=classical`.
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "resume")]
    set: Vec<String>,
    /// Scheme, a shorthand for `--set scheme.kind=KIND`.
    #[arg(long, conflicts_with = "resume")]
    scheme: Option<String>,
    /// Continue the run in this output folder from its checkpoint (`checkpoint.bin`), to
    /// the case's end time or to `--end-time`; outputs written after the checkpoint are
    /// dropped, and the results are bitwise those of an uninterrupted run.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    resume: Option<PathBuf>,
    /// Output folder (created if needed). Default `out/<case name>`. A folder that holds
    /// the outputs of an earlier run is refused, unless `--overwrite` is given.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace the outputs of an earlier run in the output folder (its snapshots, CSV
    /// files, summary, resolved case and checkpoint; other files stay). Without it, such
    /// a folder is refused and nothing is deleted.
    #[arg(long, conflicts_with = "resume")]
    overwrite: bool,
    /// End time (s), a shorthand for `--set end_time=T` (applied last).
    #[arg(long)]
    end_time: Option<f64>,
    /// Number of threads, at least 1 (default: all cores).
    #[arg(long, value_parser = thread_count)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct CheckArgs {
    #[command(flatten)]
    case: CaseArgs,
}

#[derive(Args)]
struct PlotArgs {
    /// Output folder of a run.
    dir: PathBuf,
    /// Field to colour by: pressure (p), density (rho), speed, vx, vy, vz, div_u, psi.
    #[arg(long, default_value = "pressure")]
    field: String,
    /// Time (s) of the snapshot; the nearest one is used. Default: the last.
    #[arg(long)]
    time: Option<f64>,
    /// Plot this probe's pressure history instead of a field.
    #[arg(long)]
    probe: Option<String>,
    /// Colour range `MIN MAX` (default: the data's range).
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], allow_negative_numbers = true)]
    range: Option<Vec<f64>>,
    /// Plot plane for 3-D runs: xy, xz or yz. Default xy in 2-D, xz in 3-D.
    #[arg(long)]
    plane: Option<String>,
    /// Region shown, in metres in the plot plane: `XMIN,XMAX,YMIN,YMAX` (e.g. `--window
    /// -0.1,4.1,-0.1,3`), `fluid` (the default: the fluid particles' bounding box with a
    /// margin of 5 % of its larger side plus 3 particle spacings, so that the walls next
    /// to the fluid show) or `all` (every particle, walls included).
    #[arg(
        long,
        value_name = "XMIN,XMAX,YMIN,YMAX",
        allow_hyphen_values = true,
        conflicts_with = "probe"
    )]
    window: Option<String>,
    /// Output PNG. Default: inside DIR.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// Parses a `--threads` value: a whole number of at least 1 (0 would silently mean "all
/// cores" to the thread pool). A bad value is a usage error: clap prints it and exits with
/// status 2, as for any other bad input.
fn thread_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1 (leave --threads out to use all cores)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("not a whole number of threads: {e}")),
    }
}

/// Makes glibc's allocator return every large buffer (128 KiB or more) to the system when
/// it is freed. By default its threshold for that rises to the size of the largest buffer
/// freed so far, and buffers below it then stay in the heap after they are freed: a run
/// that frees and allocates again the MUSCL slopes and the grid's order at each list
/// rebuild (see `rdsph::neighbours::CellGrid::sort_points`) could then hold a second copy
/// of them for the rest of the run (1.6 MB in the 80,000-particle dam break).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn return_large_buffers() {
    extern "C" {
        fn mallopt(param: std::ffi::c_int, value: std::ffi::c_int) -> std::ffi::c_int;
    }
    /// glibc's `M_MMAP_THRESHOLD`; setting it also fixes it (no dynamic threshold).
    const M_MMAP_THRESHOLD: std::ffi::c_int = -3;
    // SAFETY: mallopt only changes the allocator's tuning; it takes no pointers, and no
    // other thread allocates yet.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 128 * 1024);
    }
}

/// Other allocators return large buffers by themselves or have no such setting.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn return_large_buffers() {}

fn main() {
    return_large_buffers();
    let cli = Cli::parse();
    let code = match cli.command {
        Command::Run(a) => cmd_run(a),
        Command::Plot(a) => cmd_plot(a).map(|_| 0),
        Command::Check(a) => cmd_check(a).map(|_| 0),
        Command::Figures(a) => match a.which.as_str() {
            "patch" => figures::patch(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0),
            "wedge" => figures::wedge(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0),
            "taylor_green" => {
                figures::taylor_green(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0)
            }
            "poiseuille" => figures::poiseuille(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0),
            "dambreak_impact" => {
                figures::dambreak_impact(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0)
            }
            "sloshing" => figures::sloshing(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0),
            "dambreak" => figures::dambreak(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0),
            "hydrostatic" => {
                figures::hydrostatic(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0)
            }
            "elliptical_drop" => {
                figures::elliptical_drop(&a.out, &a.set, a.threads, a.overwrite).map(|_| 0)
            }
            other => Err(anyhow!(
                "unknown figure set `{other}`: available: patch, wedge, taylor_green, \
                 poiseuille, dambreak_impact, sloshing, elliptical_drop, dambreak, hydrostatic"
            )),
        },
        Command::Bench(a) => bench::run(&a).map(|_| 0),
    };
    match code {
        Ok(c) => std::process::exit(c),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    }
}

fn cmd_check(a: CheckArgs) -> Result<()> {
    let case = a.case.load(&[])?;
    // lay the particles too: what the run would reject there is an error of the case
    let eos = rdsph::eos::Tait::new(case.rho0, case.c0(), case.gamma);
    let file = a.case.case.display().to_string();
    match case.dimension {
        2 => rdsph::case::geometry::build::<2>(&case, &eos, &file).map(|_| ())?,
        _ => rdsph::case::geometry::build::<3>(&case, &eos, &file).map(|_| ())?,
    }
    print!("{}", case.to_toml());
    Ok(())
}

/// Progress bar: simulated time as the bar, steps and throughput as the message.
struct Bar {
    bar: ProgressBar,
    last: Instant,
}

impl Observer for Bar {
    fn progress(&mut self, p: &Progress) {
        if self.last.elapsed().as_millis() < 100 && p.time < p.end_time {
            return;
        }
        self.last = Instant::now();
        let frac = (p.time / p.end_time).clamp(0.0, 1.0);
        self.bar.set_position((frac * 1000.0) as u64);
        let rate = if p.wall_seconds > 0.0 {
            p.particles as f64 * p.steps as f64 / p.wall_seconds
        } else {
            0.0
        };
        self.bar.set_message(format!(
            "t = {:.4} / {:.4} s  step {}  dt {:.2e} s  {:.2} M particle-steps/s",
            p.time,
            p.end_time,
            p.steps,
            p.dt,
            rate / 1e6
        ));
    }
}

fn cmd_run(a: RunArgs) -> Result<i32> {
    // Ctrl-C and SIGTERM raise the flag; the run loop then writes a checkpoint and stops
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("cannot install the Ctrl-C / SIGTERM handler")?;
    }
    let (case, out, file) = match (&a.resume, &a.case) {
        (Some(dir), _) => (None, dir.clone(), String::new()),
        (None, Some(path)) => {
            // an override, so that the default intervals follow it and the resolved case
            // records it
            let mut set = a.set.clone();
            if let Some(s) = &a.scheme {
                set.push(format!("scheme.kind={s}"));
            }
            set.extend(a.end_time.iter().map(|t| format!("end_time={t:?}")));
            let case = rdsph::load_case(path, &set)?;
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| PathBuf::from("out").join(&case.name));
            (Some(case), out, path.display().to_string())
        }
        (None, None) => bail!("give a case file or --resume DIR"),
    };
    let opts = RunOptions {
        out_dir: out.clone(),
        end_time: if case.is_none() { a.end_time } else { None },
        threads: a.threads,
        stop: Some(stop),
        overwrite: a.overwrite,
    };
    let bar = ProgressBar::new(1000);
    if a.quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("[{elapsed_precise}] {bar:30} ETA {eta}  {msg}")
            .expect("static template"),
    );
    let mut obs = Bar {
        bar,
        last: Instant::now(),
    };
    let s = match &case {
        Some(case) => rdsph::run_case(case, &file, &opts, &mut obs)?,
        None => rdsph::resume_case(&opts, &mut obs)?,
    };
    obs.bar.finish_and_clear();
    println!(
        "{}: {} | {} scheme, {}-D, {} fluid + {} boundary particles | {} steps to t = {:.4} s in {:.2} s ({:.3} M particle-steps/s, {} threads) | lost {} | outputs in {}",
        s.case,
        s.status,
        s.scheme,
        s.dimension,
        s.particles,
        s.boundary_particles,
        s.steps,
        s.final_time,
        s.wall_seconds,
        s.particle_steps_per_second / 1e6,
        s.threads,
        s.lost_particles,
        out.display()
    );
    Ok(if s.status == "completed" { 0 } else { 3 })
}

/// Picks the snapshot nearest `time` (or the last).
fn snapshot_at(dir: &Path, time: Option<f64>) -> Result<(f64, Snapshot)> {
    let list = list_snapshots(dir).map_err(|e| anyhow!(e))?;
    let (t, path) = match time {
        None => list.last().cloned(),
        Some(t) => list
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .cloned(),
    }
    .ok_or_else(|| anyhow!("{}: no snapshot listed in particles.pvd", dir.display()))?;
    Ok((t, read_vtu(&path).map_err(|e| anyhow!(e))?))
}

/// Values of a named field (with aliases and derived velocity components).
pub fn field_values(s: &Snapshot, field: &str) -> Result<(String, Vec<f64>)> {
    let n = s.len();
    let name = match field {
        "p" | "pressure" => "pressure",
        "rho" | "density" => "density",
        "div_u" | "divu" => "div_u",
        "psi" => "psi",
        "speed" | "vx" | "vy" | "vz" => "velocity",
        other => other,
    };
    let v = s
        .field(name)
        .ok_or_else(|| anyhow!("no field `{field}` in the snapshot"))?;
    let vals: Vec<f64> = match field {
        "speed" => (0..n)
            .map(|k| (0..3).map(|c| v.get(k, c).powi(2)).sum::<f64>().sqrt())
            .collect(),
        "vx" => (0..n).map(|k| v.get(k, 0)).collect(),
        "vy" => (0..n).map(|k| v.get(k, 1)).collect(),
        "vz" => (0..n).map(|k| v.get(k, 2)).collect(),
        _ => (0..n).map(|k| v.get(k, 0)).collect(),
    };
    let unit = match name {
        "pressure" | "psi" => "Pa",
        "density" => "kg/m^3",
        "div_u" => "1/s",
        "velocity" => "m/s",
        _ => "",
    };
    Ok((format!("{field} ({unit})"), vals))
}

/// Particle spacing recorded in the run's resolved case (for the marker size).
pub fn run_dx(dir: &Path) -> Option<f64> {
    let t = std::fs::read_to_string(dir.join("case.resolved.toml")).ok()?;
    let v: toml::Table = t.parse().ok()?;
    v.get("dx")?.as_float()
}

/// Panel of a snapshot: fluid particles coloured by `field`, boundary particles grey.
pub fn panel(
    s: &Snapshot,
    field: &str,
    plane: (usize, usize),
    title: String,
) -> Result<(String, plot::Panel)> {
    let (label, vals) = field_values(s, field)?;
    let kind = s.field("kind");
    let xy = (0..s.len())
        .map(|k| {
            (
                s.points[3 * k + plane.0] as f64,
                s.points[3 * k + plane.1] as f64,
            )
        })
        .collect();
    let value = vals
        .iter()
        .enumerate()
        .map(|(k, &v)| match kind {
            Some(kd) if kd.get(k, 0) != 0.0 => f64::NAN,
            _ => v,
        })
        .collect();
    Ok((label, plot::Panel { title, xy, value }))
}

fn plane_axes(plane: Option<&str>, three_d: bool) -> Result<(usize, usize)> {
    Ok(match plane.unwrap_or(if three_d { "xz" } else { "xy" }) {
        "xy" => (0, 1),
        "xz" => (0, 2),
        "yz" => (1, 2),
        p => bail!("unknown plane `{p}`: use xy, xz or yz"),
    })
}

/// The window of a field plot of `s` in the plane `plane`: `spec` as `--window` gives it
/// (default `fluid`, see [`plot::fluid_window`]); `dx` is the particle spacing (m).
fn plot_window(
    s: &Snapshot,
    plane: (usize, usize),
    dx: f64,
    spec: Option<&str>,
) -> Result<plot::Window> {
    let xy = |k: usize| {
        (
            s.points[3 * k + plane.0] as f64,
            s.points[3 * k + plane.1] as f64,
        )
    };
    let all = plot::framing((0..s.len()).map(xy), 0.02, 0.0)
        .ok_or_else(|| anyhow!("the snapshot holds no particle"))?;
    match spec.map(str::trim).unwrap_or("fluid") {
        "all" => Ok(all),
        "fluid" => {
            // the `kind` array marks boundary particles (1); without it every particle is
            // taken for fluid
            let kind = s.field("kind");
            let fluid = (0..s.len())
                .filter(|&k| kind.is_none_or(|kd| kd.get(k, 0) == 0.0))
                .map(xy);
            Ok(plot::fluid_window(fluid, dx, all))
        }
        w => plot::parse_window(w),
    }
}

fn cmd_plot(a: PlotArgs) -> Result<()> {
    if let Some(name) = &a.probe {
        let path = a.dir.join("probes.csv");
        let (header, rows) = read_csv(&path).map_err(|e| anyhow!(e))?;
        let col = header.iter().position(|h| h == name).ok_or_else(|| {
            anyhow!(
                "{}: no probe `{name}` (columns: {})",
                path.display(),
                header[1..].join(", ")
            )
        })?;
        let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[col])).collect();
        let out = a
            .output
            .unwrap_or_else(|| a.dir.join(format!("probe_{name}.png")));
        plot::line_figure(
            &out,
            &[plot::Series {
                name: name.clone(),
                points: pts,
            }],
            &[],
            "t (s)",
            "p (Pa)",
            &format!("pressure at probe `{name}`"),
        )?;
        println!("wrote {}", out.display());
        return Ok(());
    }
    // a bad window is reported before the snapshot is read
    if let Some(w) = a
        .window
        .as_deref()
        .filter(|w| !matches!(w.trim(), "fluid" | "all"))
    {
        plot::parse_window(w)?;
    }
    let (t, snap) = snapshot_at(&a.dir, a.time)?;
    let three_d = snap.points.chunks(3).any(|p| p[2] != 0.0);
    let axes = plane_axes(a.plane.as_deref(), three_d)?;
    let dx = run_dx(&a.dir).unwrap_or(0.01);
    let window = plot_window(&snap, axes, dx, a.window.as_deref())?;
    let (label, p) = panel(&snap, &a.field, axes, format!("t = {t:.4} s"))?;
    let range = match &a.range {
        Some(r) => (r[0], r[1]),
        None => plot::value_range(std::slice::from_ref(&p), false),
    };
    let out = a
        .output
        .unwrap_or_else(|| a.dir.join(format!("{}_t{:.4}.png", a.field, t)));
    plot::field_figure(
        &out,
        &[p],
        window,
        range,
        &label,
        &format!("{} — {}", a.dir.display(), a.field),
        dx,
    )
    .with_context(|| format!("drawing {}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rdsph::io::vtk::Values;

    /// The dam break's first snapshot as `rdsph run` writes it: fluid, then boundary
    /// particles, with the `kind` array.
    fn dambreak_snapshot() -> (Snapshot, f64, usize) {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../cases/dambreak.toml"
        ));
        let case = rdsph::load_case(path, &[]).unwrap();
        let eos = rdsph::eos::Tait::new(case.rho0, case.c0(), case.gamma);
        let setup = rdsph::case::geometry::build::<2>(&case, &eos, "dambreak.toml").unwrap();
        let (f, b) = (&setup.fluid, &setup.boundary);
        let mut points = Vec::new();
        for x in f.x.iter().chain(&b.x) {
            points.extend([x[0] as f32, x[1] as f32, 0.0]);
        }
        let mut kind = vec![0u8; f.len()];
        kind.resize(f.len() + b.len(), 1);
        let snap = Snapshot {
            points,
            fields: vec![("kind".into(), Values::U8(kind))],
        };
        (snap, case.dx(), f.len())
    }

    fn contains(w: plot::Window, (x, y): (f64, f64)) -> bool {
        x >= w.0 .0 && x <= w.0 .1 && y >= w.1 .0 && y <= w.1 .1
    }

    fn area(w: plot::Window) -> f64 {
        (w.0 .1 - w.0 .0) * (w.1 .1 - w.1 .0)
    }

    #[test]
    fn the_default_plot_window_frames_the_fluid_and_the_walls_beside_it() {
        let (snap, dx, n_fluid) = dambreak_snapshot();
        let xy = |k: usize| (snap.points[3 * k] as f64, snap.points[3 * k + 1] as f64);
        let fluid = plot_window(&snap, (0, 1), dx, None).unwrap();
        let all = plot_window(&snap, (0, 1), dx, Some("all")).unwrap();
        assert_eq!(
            plot_window(&snap, (0, 1), dx, Some("fluid")).unwrap(),
            fluid
        );
        // every particle of the snapshot is in `all`: the 4 m x 10 m tank
        assert!((0..snap.len()).all(|k| contains(all, xy(k))));
        assert!(all.1 .1 - all.1 .0 > 10.0, "{all:?}");
        // the fluid (1 m x 2 m) is framed whole, with the layers of the wall on its left
        // and of the bed below it
        assert!((0..n_fluid).all(|k| contains(fluid, xy(k))), "{fluid:?}");
        let beside = (n_fluid..snap.len())
            .map(xy)
            .filter(|&(x, y)| (x < 0.0 && y < 2.0) || (y < 0.0 && x < 1.0));
        assert!(beside.clone().count() > 100);
        assert!(beside.into_iter().all(|p| contains(fluid, p)), "{fluid:?}");
        // and the window is much smaller than the wall box
        let (w, h) = (fluid.0 .1 - fluid.0 .0, fluid.1 .1 - fluid.1 .0);
        assert!(h < 2.5 && w < 1.5, "{fluid:?}");
        assert!(area(fluid) < 0.1 * area(all), "{fluid:?} in {all:?}");
        // an explicit window is taken as given
        let given = plot_window(&snap, (0, 1), dx, Some("-0.1, 4.1,-0.1,3")).unwrap();
        assert_eq!(given, ((-0.1, 4.1), (-0.1, 3.0)));
    }

    #[test]
    fn a_bad_window_is_a_clear_error() {
        for (spec, why) in [
            ("0,1,0", "3 numbers, not 4"),
            ("0,1,0,1,2", "5 numbers, not 4"),
            ("", "`` is not a number"),
            ("a,1,0,1", "`a` is not a number"),
            ("0,1,0,inf", "the bounds must be finite"),
            ("0,1,0,nan", "the bounds must be finite"),
            ("1,0,0,1", "xmin 1 is not below xmax 0"),
            ("0,1,2,2", "ymin 2 is not below ymax 2"),
            ("everything", "`everything` is not a number"),
        ] {
            let e = plot::parse_window(spec).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!(
                    "--window `{spec}`: {why}; give xmin,xmax,ymin,ymax"
                )),
                "{spec}: {e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
