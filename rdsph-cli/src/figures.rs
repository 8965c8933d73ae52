//! `rdsph figures CASE`: the paper's figures with one command. Each figure set runs its
//! case with R-div(u) and with classical SPH and draws them side by side on one colour
//! scale, writing the CSV data behind every figure.

use crate::plot::{self, Panel, Series};
use crate::{panel, snapshot_at};
use anyhow::{anyhow, Context, Result};
use rdsph::io::read_csv;
use rdsph::{Observer, Progress, RunOptions};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The built-in patch case, compiled in so the command works from any folder.
pub const PATCH_CASE: &str = include_str!("../../cases/patch.toml");

/// The built-in free-falling wedge case (Zhao, Faltinsen & Aarsnes 1996 drop test).
pub const WEDGE_CASE: &str = include_str!("../../cases/wedge.toml");

/// The built-in Taylor-Green vortex (2-D, periodic, Re = 100).
pub const TAYLOR_GREEN_CASE: &str = include_str!("../../cases/taylor_green.toml");

/// The built-in Poiseuille flow started from rest (Morris, Fox & Zhu 1997).
pub const POISEUILLE_CASE: &str = include_str!("../../cases/poiseuille.toml");

/// The built-in dam break against a wall (Buchner 2002) and its measured wall pressures.
pub const DAMBREAK_IMPACT_CASE: &str = include_str!("../../cases/dambreak_impact.toml");
const BUCHNER_2002: &str = include_str!("../../data/buchner_2002_dambreak_pressure.csv");

/// The built-in small-amplitude sloshing case (first standing mode, linear theory).
pub const SLOSHING_CASE: &str = include_str!("../../cases/sloshing.toml");

/// The built-in elliptical drop (Monaghan 1994), 5,000 particles.
pub const ELLIPTICAL_DROP_CASE: &str = include_str!("../../cases/elliptical_drop.toml");

/// The built-in dam break on a dry bed and Martin & Moyce's surge-front measurements.
pub const DAMBREAK_CASE: &str = include_str!("../../cases/dambreak.toml");
const MARTIN_MOYCE_1952: &str = include_str!("../../data/martin_moyce_1952.csv");

/// The built-in still-water tank.
pub const HYDROSTATIC_CASE: &str = include_str!("../../cases/hydrostatic.toml");

/// The schemes compared in every figure, R-div(u) first.
pub const SCHEMES: [&str; 2] = ["rdivu", "classical"];

/// Prints one line per second of simulated progress.
struct Quiet {
    label: String,
    last: std::time::Instant,
}
impl Observer for Quiet {
    fn progress(&mut self, p: &Progress) {
        if self.last.elapsed().as_secs_f64() > 5.0 {
            self.last = std::time::Instant::now();
            eprintln!(
                "  {}: t = {:.3} / {:.3} s, {} steps",
                self.label, p.time, p.end_time, p.steps
            );
        }
    }
}

/// Runs `case_text` with each scheme into `out/<scheme>`; returns the run folders.
fn run_schemes(
    case_text: &str,
    file: &str,
    stem: &str,
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<Vec<PathBuf>> {
    let mut dirs = Vec::new();
    for scheme in SCHEMES {
        let mut s = set.to_vec();
        s.push(format!("scheme.kind={scheme}"));
        let case = rdsph::case::parse(case_text, file, stem, &s)?;
        let dir = out.join(scheme);
        eprintln!("running {} with {scheme} into {}", case.name, dir.display());
        let opts = RunOptions {
            out_dir: dir.clone(),
            stop: None,
            end_time: None,
            threads,
            overwrite,
        };
        let mut obs = Quiet {
            label: scheme.to_string(),
            last: std::time::Instant::now(),
        };
        let summary = rdsph::run_case(&case, file, &opts, &mut obs)?;
        eprintln!(
            "  {scheme}: {} in {:.1} s, {} steps, {} particles",
            summary.status, summary.wall_seconds, summary.steps, summary.particles
        );
        if summary.status != "completed" {
            return Err(anyhow!("{scheme} run did not complete: {}", summary.status));
        }
        dirs.push(dir);
    }
    Ok(dirs)
}

/// A time in s with at most 4 decimals and no trailing zeros: `0.75`, `0.021`.
fn fmt_time(t: f64) -> String {
    let s = format!("{t:.4}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.').unwrap_or(s).to_string()
}

/// Writes `scheme,x,y,value` rows of the panels.
fn write_field_csv(path: &Path, name: &str, panels: &[(&str, &Panel)]) -> Result<()> {
    let mut s = format!("scheme,x,y,{name}\n");
    for (scheme, p) in panels {
        for (&(x, y), &v) in p.xy.iter().zip(&p.value) {
            if v.is_finite() {
                let _ = writeln!(s, "{scheme},{x},{y},{v}");
            }
        }
    }
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(s.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

/// Side-by-side field figure of every scheme at time `t`, `base.png`, with its data in
/// `base.csv`; the colour scale holds the fraction `quantile` of the particles' values.
/// Returns the panels' values.
fn field_pair(
    dirs: &[PathBuf],
    field: &str,
    t: f64,
    symmetric: bool,
    quantile: f64,
    base: &Path,
    title: &str,
) -> Result<Vec<Panel>> {
    let mut panels = Vec::new();
    let mut label = String::new();
    let mut dx = 0.01;
    for (dir, scheme) in dirs.iter().zip(SCHEMES) {
        let (ts, snap) = snapshot_at(dir, Some(t))?;
        if (ts - t).abs() > 1e-6 {
            return Err(anyhow!(
                "{}: no snapshot at t = {t} (nearest {ts})",
                dir.display()
            ));
        }
        let (l, p) = panel(
            &snap,
            field,
            (0, 1),
            format!("{scheme}, t = {} s", fmt_time(ts)),
        )?;
        label = l;
        dx = crate::run_dx(dir).unwrap_or(dx);
        panels.push(p);
    }
    // `quantile` (99.5 % for the patch) of the particles inside the colour scale: isolated
    // droplets at the jet tips would otherwise set it
    let range = plot::robust_range(&panels, quantile, symmetric);
    plot::field_figure(
        &base.with_extension("png"),
        &panels,
        plot::all_window(&panels),
        range,
        &label,
        title,
        dx,
    )?;
    let named: Vec<(&str, &Panel)> = SCHEMES.iter().copied().zip(panels.iter()).collect();
    write_field_csv(&base.with_extension("csv"), field, &named)?;
    Ok(panels)
}

/// Statistics of a stagnation-pressure history, for the summary.
pub fn window_mean(points: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let sel: Vec<f64> = points
        .iter()
        .filter(|p| p.0 >= t0 && p.0 <= t1)
        .map(|p| p.1)
        .collect();
    sel.iter().sum::<f64>() / sel.len().max(1) as f64
}

/// The patch-test figures (paper figures 1-3).
pub fn patch(out: &Path, set: &[String], threads: Option<usize>, overwrite: bool) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let dirs = run_schemes(
        PATCH_CASE,
        "cases/patch.toml",
        "patch",
        out,
        set,
        threads,
        overwrite,
    )?;
    let case = rdsph::case::parse(PATCH_CASE, "cases/patch.toml", "patch", set)?;
    let (rho0, u) = (case.rho0, case.u_ref);
    let res = case.reference_length.unwrap_or(2.0) / case.dx();
    let t = 0.75;
    field_pair(
        &dirs,
        "pressure",
        t,
        false,
        0.995,
        &out.join("fig1_pressure"),
        &format!("Patch test, L/dx = {res:.0}: pressure at t = {t} s"),
    )?;
    field_pair(
        &dirs,
        "div_u",
        t,
        true,
        0.995,
        &out.join("fig3_div_u"),
        &format!("Patch test, L/dx = {res:.0}: div(u) at t = {t} s"),
    )?;
    // stagnation pressure history
    let mut series = Vec::new();
    let mut csv = String::from("scheme,time,p_over_rho0_U2\n");
    for (dir, scheme) in dirs.iter().zip(SCHEMES) {
        let path = dir.join("probes.csv");
        let (header, rows) = read_csv(&path).map_err(|e| anyhow!(e))?;
        let col = header
            .iter()
            .position(|h| h == "stagnation")
            .ok_or_else(|| anyhow!("{}: no `stagnation` probe", path.display()))?;
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| (r[0], r[col] / (rho0 * u * u)))
            .collect();
        for (a, b) in &pts {
            let _ = writeln!(csv, "{scheme},{a},{b}");
        }
        series.push(Series {
            name: scheme.to_string(),
            points: pts,
        });
    }
    std::fs::write(out.join("fig2_stagnation_pressure.csv"), csv)?;
    plot::line_figure(
        &out.join("fig2_stagnation_pressure.png"),
        &series,
        &[(0.5, "steady-jet Bernoulli p = rho0 U^2/2".to_string())],
        "t (s)",
        "p / (rho0 U^2)",
        &format!("Patch test, L/dx = {res:.0}: pressure at the stagnation point"),
    )?;
    // a short summary of what the figures show
    let mut s = format!("patch test, L/dx = {res:.0}\n");
    for (k, scheme) in SCHEMES.iter().enumerate() {
        let pts = &series[k].points;
        let mean = window_mean(pts, 0.5, 1.0);
        let peak = pts
            .iter()
            .filter(|p| p.0 < 0.05)
            .map(|p| p.1)
            .fold(f64::MIN, f64::max);
        let rms_osc = {
            let sel: Vec<f64> = pts
                .iter()
                .filter(|p| p.0 >= 0.5 && p.0 <= 1.0)
                .map(|p| p.1 - mean)
                .collect();
            (sel.iter().map(|v| v * v).sum::<f64>() / sel.len().max(1) as f64).sqrt()
        };
        // RMS div u over the interior of the fluid, as run.csv reports it
        let run = dirs[k].join("run.csv");
        let (header, rows) = read_csv(&run).map_err(|e| anyhow!(e))?;
        let col = header
            .iter()
            .position(|h| h == "div_u_l2")
            .ok_or_else(|| anyhow!("{}: no div_u_l2 column", run.display()))?;
        let l2 = rows
            .iter()
            .min_by(|a, b| (a[0] - t).abs().total_cmp(&(b[0] - t).abs()))
            .map(|r| r[col])
            .unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "{scheme}: peak p/(rho0 U^2) in t < 0.05 s = {peak:.3}; mean over [0.5, 1.0] s = {mean:.4}; RMS oscillation about it = {rms_osc:.4}; RMS div(u) over the interior at t = 0.75 s = {l2:.4} 1/s"
        );
    }
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}

/// Least-squares slope of `y` against `x`.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |s, p| {
        (s.0 + (p.0 - mx) * (p.1 - my), s.1 + (p.0 - mx).powi(2))
    });
    sxy / sxx
}

/// `rdsph figures taylor_green`: the kinetic energy of the Taylor-Green vortex against the
/// exact decay `exp(-16 pi^2 nu t)`, R-div(u) and classical SPH, and each scheme's
/// effective viscosity (the fitted decay rate over `[0.1, 0.5] s`, the window of
/// `taylor_green::taylor_green_decays_at_the_physical_rate`, over `16 pi^2`).
pub fn taylor_green(
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    const FILE: &str = "cases/taylor_green.toml";
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(TAYLOR_GREEN_CASE, FILE, "taylor_green", set)?;
    let nu = case.viscosity / case.rho0;
    let res = case.reference_length.unwrap_or(1.0) / case.dx();
    let length = case.domain.max[0] - case.domain.min[0];
    // |k|^2 of the vortex array, (2 pi/L)^2 along each axis: the velocity decays as
    // exp(-nu |k|^2 t), the kinetic energy as exp(-2 nu |k|^2 t) = exp(-16 pi^2 nu t)
    let k2 = 2.0 * (2.0 * std::f64::consts::PI / length).powi(2);
    let dirs = run_schemes(
        TAYLOR_GREEN_CASE,
        FILE,
        "taylor_green",
        out,
        set,
        threads,
        overwrite,
    )?;
    let mut series = Vec::new();
    let mut csv = String::from("scheme,time,kinetic_energy_over_initial\n");
    let mut s = format!("Taylor-Green vortex, L/dx = {res:.0}, nu = {nu} m^2/s\n");
    for (dir, scheme) in dirs.iter().zip(SCHEMES) {
        let path = dir.join("run.csv");
        let (header, rows) = read_table(&path, "the run's diagnostics")?;
        let (tc, ec) = (
            column(&header, "time", &path)?,
            column(&header, "kinetic_energy", &path)?,
        );
        let e0 = rows.first().map(|r| r[ec]).unwrap_or(f64::NAN);
        let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r[tc], r[ec] / e0)).collect();
        for (a, b) in &pts {
            let _ = writeln!(csv, "{scheme},{a},{b}");
        }
        let logs: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.0 >= 0.1 && p.0 <= 0.5 + 1e-9 && p.1 > 0.0)
            .map(|p| (p.0, p.1.ln()))
            .collect();
        let nu_eff = -slope(&logs) / (2.0 * k2);
        let _ = writeln!(
            s,
            "{scheme}: effective viscosity {nu_eff:.5} m^2/s = {:.3} nu (fit of ln E over t in [0.1, 0.5] s)",
            nu_eff / nu
        );
        series.push(Series {
            name: scheme.to_string(),
            points: pts,
        });
    }
    let end = series
        .iter()
        .flat_map(|s| s.points.last().map(|p| p.0))
        .fold(0.0, f64::max);
    series.push(Series {
        name: "exact".to_string(),
        points: (0..=100)
            .map(|k| {
                let t = end * k as f64 / 100.0;
                (t, (-2.0 * k2 * nu * t).exp())
            })
            .collect(),
    });
    std::fs::write(out.join("kinetic_energy.csv"), csv)?;
    plot::line_figure(
        &out.join("kinetic_energy.png"),
        &series,
        &[],
        "t (s)",
        "E / E(0)",
        &format!("Taylor-Green vortex, Re = 100, L/dx = {res:.0}: kinetic energy"),
    )?;
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}

/// The Poiseuille series: the velocity at height `y` (m) and time `t` (s) of a channel of
/// width `l` (m) driven from rest by the body force `f` (m/s^2), kinematic viscosity `nu`.
fn poiseuille_series(y: f64, t: f64, l: f64, f: f64, nu: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let transient: f64 = (0..200)
        .map(|k| {
            let n = (2 * k + 1) as f64;
            4.0 * f * l * l / (nu * pi.powi(3) * n.powi(3))
                * (n * pi * y / l).sin()
                * (-n * n * pi * pi * nu * t / (l * l)).exp()
        })
        .sum();
    f * y * (l - y) / (2.0 * nu) - transient
}

/// `rdsph figures poiseuille`: the velocity profiles of the Poiseuille flow started from
/// rest at Morris et al.'s (1997) times and at the end, R-div(u) and classical SPH (the
/// mean of each row of particles) against the series solution, one figure per scheme, and
/// the RMS error of the particles' velocities over `u_max` at each time.
pub fn poiseuille(
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    const FILE: &str = "cases/poiseuille.toml";
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(POISEUILLE_CASE, FILE, "poiseuille", set)?;
    let nu = case.viscosity / case.rho0;
    let l = case.reference_length.unwrap_or(1e-3);
    let force = case.gravity_vec()[0];
    let u_max = force * l * l / (8.0 * nu);
    let dx = case.dx();
    let rows = (l / dx).round() as usize;
    let times = [0.0225, 0.045, 0.1125, 0.225, case.end_time];
    let dirs = run_schemes(
        POISEUILLE_CASE,
        FILE,
        "poiseuille",
        out,
        set,
        threads,
        overwrite,
    )?;
    let mut csv = String::from("scheme,time,y_over_l,u_over_umax,series\n");
    let mut s = format!(
        "Poiseuille flow, L/dx = {rows}, u_max = {u_max:.3e} m/s; RMS (u - u_series)/u_max\n"
    );
    for (dir, scheme) in dirs.iter().zip(SCHEMES) {
        let mut curves = Vec::new();
        let mut errors = Vec::new();
        for (k, &t) in times.iter().enumerate() {
            let (ts, snap) = snapshot_at(dir, Some(t))?;
            if (ts - t).abs() > 1e-6 {
                return Err(anyhow!(
                    "{}: no snapshot at t = {t} (nearest {ts})",
                    dir.display()
                ));
            }
            let (_, vx) = crate::field_values(&snap, "vx")?;
            let kind = snap.field("kind");
            let (mut sum, mut count, mut err2, mut n) =
                (vec![0.0; rows], vec![0usize; rows], 0.0, 0usize);
            for (p, &u) in vx.iter().enumerate() {
                if kind.is_some_and(|kd| kd.get(p, 0) != 0.0) {
                    continue;
                }
                let y = snap.points[3 * p + 1] as f64;
                err2 += ((u - poiseuille_series(y, ts, l, force, nu)) / u_max).powi(2);
                n += 1;
                let row = ((y / dx).floor().max(0.0) as usize).min(rows - 1);
                sum[row] += u;
                count[row] += 1;
            }
            errors.push((err2 / n.max(1) as f64).sqrt());
            let mut points = Vec::new();
            for r in 0..rows {
                if count[r] > 0 {
                    let y = (r as f64 + 0.5) * dx;
                    let u = sum[r] / count[r] as f64;
                    let series = poiseuille_series(y, ts, l, force, nu);
                    let _ = writeln!(
                        csv,
                        "{scheme},{ts},{},{},{}",
                        y / l,
                        u / u_max,
                        series / u_max
                    );
                    points.push((y / l, u / u_max));
                }
            }
            let tl = fmt_time(ts);
            curves.push(plot::Curve {
                name: format!("{scheme}, t = {tl} s"),
                points,
                colour: k,
                stroke: plot::Stroke::Points,
            });
            curves.push(plot::Curve {
                name: format!("series, t = {tl} s"),
                points: (0..=100)
                    .map(|j| {
                        let y = l * j as f64 / 100.0;
                        (y / l, poiseuille_series(y, ts, l, force, nu) / u_max)
                    })
                    .collect(),
                colour: k,
                stroke: plot::Stroke::Solid,
            });
        }
        let _ = writeln!(
            s,
            "{scheme}: {}",
            times
                .iter()
                .zip(&errors)
                .map(|(t, e)| format!("t = {} s: {e:.4}", fmt_time(*t)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        plot::curve_figure(
            &out.join(format!("velocity_{scheme}.png")),
            &curves,
            &[],
            "y / L",
            "u / u_max",
            &format!("Poiseuille flow from rest, {scheme}, L/dx = {rows}"),
        )?;
    }
    std::fs::write(out.join("velocity.csv"), csv)?;
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}

/// `rdsph figures dambreak_impact`: the pressure histories of the wall sensors P1 and P2 of
/// the dam break against a wall, R-div(u) and classical SPH against Buchner's (2002)
/// measurements, in `t sqrt(g/H)` and `p/(rho g H)`, and for each scheme the RMS deviation
/// of P1 from the measurement over the impact and run-up (`t* in [2.4, 5.3]`) and its mean
/// over `[3, 5.3]`, as `dambreak_impact::impact_pressure_matches_buchner` computes them.
pub fn dambreak_impact(
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    const FILE: &str = "cases/dambreak_impact.toml";
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(DAMBREAK_IMPACT_CASE, FILE, "dambreak_impact", set)?;
    let height = case.reference_length.unwrap_or(0.6);
    let g = case.gravity_vec().iter().map(|v| v * v).sum::<f64>().sqrt();
    let (ts, ps) = ((g / height).sqrt(), case.rho0 * g * height);
    let measured = |sensor: &str| -> Vec<(f64, f64)> {
        BUCHNER_2002
            .lines()
            .filter_map(|l| {
                let mut it = l.split(',');
                (it.next() == Some(sensor)).then(|| {
                    let t = it.next().and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
                    let p = it.next().and_then(|v| v.parse().ok()).unwrap_or(f64::NAN);
                    (t, p)
                })
            })
            .collect()
    };
    let dirs = run_schemes(
        DAMBREAK_IMPACT_CASE,
        FILE,
        "dambreak_impact",
        out,
        set,
        threads,
        overwrite,
    )?;
    let mut csv = String::from("scheme,t_star,p1_star,p2_star\n");
    let mut s = format!(
        "dam break against a wall, H/dx = {:.0}; P1 against Buchner (2002)\n",
        height / case.dx()
    );
    let mut curves: [Vec<plot::Curve>; 2] = [Vec::new(), Vec::new()];
    for (k, sensor) in ["P1", "P2"].iter().enumerate() {
        curves[k].push(plot::Curve {
            name: format!("Buchner (2002), {sensor}"),
            points: measured(sensor),
            colour: 0,
            stroke: plot::Stroke::Points,
        });
    }
    let m1 = measured("P1");
    for (c, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let path = dir.join("probes.csv");
        let (header, rows) = read_table(&path, "the wall sensors' pressures")?;
        let (tc, c1, c2) = (
            column(&header, "time", &path)?,
            column(&header, "P1", &path)?,
            column(&header, "P2", &path)?,
        );
        let mut p1 = Vec::with_capacity(rows.len());
        let mut p2 = Vec::with_capacity(rows.len());
        for r in &rows {
            let t = r[tc] * ts;
            let _ = writeln!(csv, "{scheme},{t},{},{}", r[c1] / ps, r[c2] / ps);
            p1.push((t, r[c1] / ps));
            p2.push((t, r[c2] / ps));
        }
        let window: Vec<&(f64, f64)> = m1.iter().filter(|p| p.0 >= 2.4 && p.0 <= 5.3).collect();
        let rms = (window
            .iter()
            .map(|p| (interpolate(&rows, tc, c1, p.0 / ts) / ps - p.1).powi(2))
            .sum::<f64>()
            / window.len().max(1) as f64)
            .sqrt();
        let _ = writeln!(
            s,
            "{scheme}: RMS(P1 - measured) over t* in [2.4, 5.3] {rms:.3}, mean P1 over [3, 5.3] \
             {:.3} (measured {:.3})",
            window_mean(&p1, 3.0, 5.3),
            window_mean(&m1, 3.0, 5.3)
        );
        for (k, points) in [p1, p2].into_iter().enumerate() {
            curves[k].push(plot::Curve {
                name: scheme.to_string(),
                points,
                colour: c + 1,
                stroke: plot::Stroke::Solid,
            });
        }
    }
    for (k, sensor) in ["P1", "P2"].iter().enumerate() {
        plot::curve_figure(
            &out.join(format!("pressure_{sensor}.png")),
            &curves[k],
            &[],
            "t sqrt(g/H)",
            "p / (rho g H)",
            &format!("Dam break against a wall: sensor {sensor}"),
        )?;
    }
    std::fs::write(out.join("pressure.csv"), csv)?;
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}

/// `rdsph figures sloshing`: the pressure of the sensor in the left wall of the sloshing
/// tank, 0.1 m below the still surface, for R-div(u) and classical SPH against linear
/// theory, `p = rho g (0.1 m) + rho g a cosh(k y)/cosh(k d) sin(omega t)`, as the wave's
/// part `(p - rho g 0.1)/(rho g a)` against `t/T`.
pub fn sloshing(out: &Path, set: &[String], threads: Option<usize>, overwrite: bool) -> Result<()> {
    const FILE: &str = "cases/sloshing.toml";
    // the tank and the wave of cases/sloshing.toml
    const L: f64 = 1.0;
    const A: f64 = 0.01;
    const Y_SENSOR: f64 = 0.4;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(SLOSHING_CASE, FILE, "sloshing", set)?;
    let depth = case.reference_length.unwrap_or(0.5);
    let g = case.gravity_vec().iter().map(|v| v * v).sum::<f64>().sqrt();
    let k = std::f64::consts::PI / L;
    let omega = (g * k * (k * depth).tanh()).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let gain = (k * Y_SENSOR).cosh() / (k * depth).cosh();
    let (static_p, scale) = (case.rho0 * g * (depth - Y_SENSOR), case.rho0 * g * A);
    let dirs = run_schemes(
        SLOSHING_CASE,
        FILE,
        "sloshing",
        out,
        set,
        threads,
        overwrite,
    )?;
    let mut csv = String::from("scheme,t_over_period,wave_pressure,linear_theory\n");
    let mut curves = vec![plot::Curve {
        name: "linear theory".into(),
        points: (0..=2000)
            .map(|j| {
                let t = case.end_time * j as f64 / 2000.0;
                (t / period, gain * (omega * t).sin())
            })
            .collect(),
        colour: 0,
        stroke: plot::Stroke::Dashed,
    }];
    for (c, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let path = dir.join("probes.csv");
        let (header, rows) = read_table(&path, "the wall sensor's pressure")?;
        let (tc, pc) = (
            column(&header, "time", &path)?,
            column(&header, "left_wall", &path)?,
        );
        let mut points = Vec::with_capacity(rows.len());
        for r in &rows {
            let (t, p) = (r[tc], (r[pc] - static_p) / scale);
            let _ = writeln!(
                csv,
                "{scheme},{},{p},{}",
                t / period,
                gain * (omega * t).sin()
            );
            points.push((t / period, p));
        }
        curves.push(plot::Curve {
            name: scheme.to_string(),
            points,
            colour: c + 1,
            stroke: plot::Stroke::Solid,
        });
    }
    plot::curve_figure(
        &out.join("pressure_left_wall.png"),
        &curves,
        &[],
        "t / T",
        "(p - rho g 0.1 m) / (rho g a)",
        &format!(
            "Sloshing, first mode, d/dx = {:.0}: left-wall sensor",
            depth / case.dx()
        ),
    )?;
    std::fs::write(out.join("pressure.csv"), csv)?;
    println!(
        "sloshing, d/dx = {:.0}: linear theory period {period:.4} s, sensor amplitude {gain:.4} rho g a",
        depth / case.dx()
    );
    println!("figures in {}", out.display());
    Ok(())
}

/// `rdsph figures dambreak`: the surge front of the dam break on a dry bed
/// (`cases/dambreak.toml`, column `a = 1 m` wide and `2a` high) with R-div(u) and classical
/// SPH against Martin & Moyce (1952), up to `T = t sqrt(2g/a) = 3`, into `out`:
///
/// - `front.png` / `front.csv` (`scheme,t_star,z`): `Z = x_front/a` of every snapshot (the
///   largest `x` of the fluid particles, snapshots every 0.01 s unless `--set` says
///   otherwise), the measurements and Ritter's shallow-water front `Z = 1 + 2T`;
/// - `summary.txt`: for each scheme the time shift `dT` that best fits the measurements with
///   `T in [0.8, 2.6]` and the RMS relative deviation after it, as
///   `dambreak::surge_front_matches_martin_moyce` computes them (also printed).
pub fn dambreak(out: &Path, set: &[String], threads: Option<usize>, overwrite: bool) -> Result<()> {
    const FILE: &str = "cases/dambreak.toml";
    const A: f64 = 1.0;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(DAMBREAK_CASE, FILE, "dambreak", set)?;
    let g = case.gravity_vec().iter().map(|v| v * v).sum::<f64>().sqrt();
    let ts = (2.0 * g / A).sqrt();
    // to T = 3, before the front reaches the far wall (Z = 4); the user's --set comes last
    let mut s = vec![
        format!("end_time={}", 3.0 / ts),
        "output_interval=0.01".to_string(),
    ];
    s.extend_from_slice(set);
    let case = rdsph::case::parse(DAMBREAK_CASE, FILE, "dambreak", &s)?;
    let dirs = run_schemes(DAMBREAK_CASE, FILE, "dambreak", out, &s, threads, overwrite)?;
    let measured: Vec<(f64, f64)> = MARTIN_MOYCE_1952
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .filter_map(|l| {
            let mut it = l.split(',').map(|v| v.trim().parse::<f64>());
            Some((it.next()?.ok()?, it.next()?.ok()?))
        })
        .collect();
    let fit: Vec<(f64, f64)> = measured
        .iter()
        .copied()
        .filter(|p| p.0 >= 0.8 && p.0 <= 2.6)
        .collect();
    let mut curves = vec![
        plot::Curve {
            name: "Martin & Moyce (1952)".into(),
            points: measured
                .iter()
                .copied()
                .filter(|p| p.0 <= case.end_time * ts + 0.5)
                .collect(),
            colour: 0,
            stroke: plot::Stroke::Points,
        },
        plot::Curve {
            name: "shallow water, Z = 1 + 2T".into(),
            points: vec![(0.0, 1.0), (1.5, 4.0)],
            colour: 0,
            stroke: plot::Stroke::Dashed,
        },
    ];
    let mut csv = String::from("scheme,t_star,z\n");
    let mut summary = format!(
        "dam break on a dry bed, a/dx = {:.0}; surge front against Martin & Moyce (1952)\n",
        A / case.dx()
    );
    for (c, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let mut front = Vec::new();
        for (t, path) in rdsph::io::list_snapshots(dir).map_err(|e| anyhow!(e))? {
            let snap = rdsph::io::vtk::read_vtu(&path).map_err(|e| anyhow!(e))?;
            let z = fluid_xy(&snap).iter().map(|p| p.0).fold(f64::MIN, f64::max) / A;
            let _ = writeln!(csv, "{scheme},{},{z}", t * ts);
            front.push(vec![t * ts, z]);
        }
        // Z_sim(T - dT) ~ Z_exp(T): the gate of the experiment delays its time origin
        let rms = |dt: f64| {
            (fit.iter()
                .map(|p| ((interpolate(&front, 0, 1, p.0 - dt) - p.1) / p.1).powi(2))
                .sum::<f64>()
                / fit.len().max(1) as f64)
                .sqrt()
        };
        let (dt, best) = (-100..=100)
            .map(|k| k as f64 * 0.005)
            .map(|dt| (dt, rms(dt)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0.0, f64::NAN));
        let _ = writeln!(
            summary,
            "{scheme}: best time shift dT = {dt:.3}, RMS deviation after it {:.2} % (unshifted {:.1} %)",
            100.0 * best,
            100.0 * rms(0.0)
        );
        curves.push(plot::Curve {
            name: scheme.to_string(),
            points: front.iter().map(|r| (r[0], r[1])).collect(),
            colour: c + 1,
            stroke: plot::Stroke::Solid,
        });
    }
    plot::curve_figure(
        &out.join("front.png"),
        &curves,
        &[],
        "T = t sqrt(2g/a)",
        "Z = x_front / a",
        &format!("Dam break, a/dx = {:.0}: surge front", A / case.dx()),
    )?;
    std::fs::write(out.join("front.csv"), csv)?;
    std::fs::write(out.join("summary.txt"), &summary)?;
    print!("{summary}");
    println!("figures in {}", out.display());
    Ok(())
}

/// `rdsph figures hydrostatic`: still water in the tank of `cases/hydrostatic.toml` (0.5 m
/// deep) with R-div(u) and classical SPH, into `out`:
///
/// - `pressure.png` / `pressure.csv` (`scheme,time,<probe>...`): every probe's pressure as
///   `p/(rho0 g d) - 1` in %, `d` the probe's depth below the still surface (the figure
///   draws the bottom probe and the sensor flush in the bed);
/// - `kinetic_energy.png` / `.csv`: `log10` of the kinetic energy (J/m) from `run.csv`;
/// - `summary.txt`: each probe's mean over the last fifth of the run, the change of that
///   mean from the fifth before (a steady state has none), and the mean kinetic energy of
///   the last fifth (also printed). `--set end_time=20` gives the long-time state.
pub fn hydrostatic(
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    const FILE: &str = "cases/hydrostatic.toml";
    const SURFACE: f64 = 0.5;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(HYDROSTATIC_CASE, FILE, "hydrostatic", set)?;
    let g = case.gravity_vec().iter().map(|v| v * v).sum::<f64>().sqrt();
    let dirs = run_schemes(
        HYDROSTATIC_CASE,
        FILE,
        "hydrostatic",
        out,
        set,
        threads,
        overwrite,
    )?;
    let names: Vec<&str> = case.probe.iter().map(|p| p.name.as_str()).collect();
    let scale: Vec<f64> = case
        .probe
        .iter()
        .map(|p| case.rho0 * g * (SURFACE - p.position[1]))
        .collect();
    let mut csv = format!("scheme,time,{}\n", names.join(","));
    let mut ke_csv = String::from("scheme,time,log10_kinetic_energy\n");
    let (mut pressure, mut energy) = (Vec::new(), Vec::new());
    let t_end = case.end_time;
    let (w0, w1) = (0.6 * t_end, 0.8 * t_end);
    let mut summary = format!(
        "still water 0.5 m deep, dx = {} m, {} s: each probe's mean p/(rho0 g d) - 1 over \
         [{}, {}] s, and its change from [{}, {}] s\n",
        case.dx(),
        fmt_time(t_end),
        fmt_time(w1),
        fmt_time(t_end),
        fmt_time(w0),
        fmt_time(w1)
    );
    for (c, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let path = dir.join("probes.csv");
        let (header, rows) = read_table(&path, "the probes' pressures")?;
        let tc = column(&header, "time", &path)?;
        let cols = names
            .iter()
            .map(|n| column(&header, n, &path))
            .collect::<Result<Vec<_>>>()?;
        let mut series = vec![Vec::with_capacity(rows.len()); names.len()];
        for r in &rows {
            let _ = write!(csv, "{scheme},{}", r[tc]);
            for (k, &pc) in cols.iter().enumerate() {
                let e = 100.0 * (r[pc] / scale[k] - 1.0);
                let _ = write!(csv, ",{e}");
                series[k].push((r[tc], e));
            }
            csv.push('\n');
        }
        let _ = write!(summary, "{scheme}:");
        for (k, name) in names.iter().enumerate() {
            let last = window_mean(&series[k], w1, t_end);
            let _ = write!(
                summary,
                " {name} {last:+.2} % ({:+.2})",
                last - window_mean(&series[k], w0, w1)
            );
        }
        let path = dir.join("run.csv");
        let (header, rows) = read_table(&path, "the run's diagnostics")?;
        let (tc, kc) = (
            column(&header, "time", &path)?,
            column(&header, "kinetic_energy", &path)?,
        );
        let ke: Vec<(f64, f64)> = rows.iter().map(|r| (r[tc], r[kc])).collect();
        let _ = writeln!(
            summary,
            "; kinetic energy {:.2e} J/m",
            window_mean(&ke, w1, t_end)
        );
        let log: Vec<(f64, f64)> = ke
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|p| (p.0, p.1.log10()))
            .collect();
        for p in &log {
            let _ = writeln!(ke_csv, "{scheme},{},{}", p.0, p.1);
        }
        for (k, probe) in names.iter().enumerate() {
            if *probe == "bottom" || *probe == "bed" {
                pressure.push(plot::Curve {
                    name: format!("{scheme}, {probe}"),
                    points: series[k].clone(),
                    colour: c + 1,
                    stroke: if *probe == "bed" {
                        plot::Stroke::Dashed
                    } else {
                        plot::Stroke::Solid
                    },
                });
            }
        }
        energy.push(plot::Curve {
            name: scheme.to_string(),
            points: log,
            colour: c + 1,
            stroke: plot::Stroke::Solid,
        });
    }
    plot::curve_figure(
        &out.join("pressure.png"),
        &pressure,
        &[(0.0, "rho0 g d".to_string())],
        "t (s)",
        "p / (rho0 g d) - 1 (%)",
        &format!("Still water, dx = {} m: probe pressures", case.dx()),
    )?;
    plot::curve_figure(
        &out.join("kinetic_energy.png"),
        &energy,
        &[],
        "t (s)",
        "log10 kinetic energy (J/m)",
        &format!("Still water, dx = {} m: kinetic energy", case.dx()),
    )?;
    std::fs::write(out.join("pressure.csv"), csv)?;
    std::fs::write(out.join("kinetic_energy.csv"), ke_csv)?;
    std::fs::write(out.join("summary.txt"), &summary)?;
    print!("{summary}");
    println!("figures in {}", out.display());
    Ok(())
}

/// `(2 sqrt(<x^2>), 2 sqrt(<y^2>))` of a snapshot's fluid particles: the semi-axes of a
/// uniform ellipse centred on the origin.
fn moment_semi_axes(s: &rdsph::io::vtk::Snapshot) -> Result<(f64, f64)> {
    let xy = fluid_xy(s);
    if xy.is_empty() {
        return Err(anyhow!("a snapshot without fluid particles"));
    }
    let n = xy.len() as f64;
    let (sx, sy) = xy
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 * p.0, a.1 + p.1 * p.1));
    Ok((2.0 * (sx / n).sqrt(), 2.0 * (sy / n).sqrt()))
}

/// The positions in the plot plane of a snapshot's fluid particles (`kind` 0).
fn fluid_xy(s: &rdsph::io::vtk::Snapshot) -> Vec<(f64, f64)> {
    let kind = match s.field("kind") {
        Some(rdsph::io::vtk::Values::U8(k)) => Some(k),
        _ => None,
    };
    (0..s.len())
        .filter(|&i| kind.is_none_or(|k| k[i] == 0))
        .map(|i| (s.points[3 * i] as f64, s.points[3 * i + 1] as f64))
        .collect()
}

/// `rdsph figures elliptical_drop`: the drop of `cases/elliptical_drop.toml` (with the
/// `--set` overrides, e.g. `dx=0.0125` for 20,000 particles) with R-div(u) and classical
/// SPH, into `out`:
///
/// - `semi_axes.png` / `semi_axes.csv` (`scheme,time,a,b,a_exact,b_exact`): the semi-axes
///   from the particles' second moments of every snapshot (`2 sqrt(<x^2>)`, divided by its
///   value at `t = 0`, as the tests of `elliptical_drop.rs` take them) against the exact ODE;
/// - `fig_pressure.png` / `.csv`: the pressure of both runs at the end, side by side;
/// - `summary.txt`: the semi-axes' errors and the RMS error of the pressure against the
///   analytic field `p0(t) (1 - x^2/a^2 - y^2/b^2)`, over `p0(t)`, at the end (also printed).
pub fn elliptical_drop(
    out: &Path,
    set: &[String],
    threads: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    const FILE: &str = "cases/elliptical_drop.toml";
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(ELLIPTICAL_DROP_CASE, FILE, "elliptical_drop", set)?;
    let dirs = run_schemes(
        ELLIPTICAL_DROP_CASE,
        FILE,
        "elliptical_drop",
        out,
        set,
        threads,
        overwrite,
    )?;
    let mut csv = String::from("scheme,time,a,b,a_exact,b_exact\n");
    let mut summary = String::new();
    let mut curves = Vec::new();
    let exact_points = |axis: usize, t_end: f64| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|j| {
                let t = t_end * j as f64 / 200.0;
                let (_, a, b) = rdsph::analytic::elliptical_drop(t);
                (1e3 * t, if axis == 0 { a } else { b })
            })
            .collect()
    };
    for (axis, name) in [(0, "a"), (1, "b")] {
        curves.push(plot::Curve {
            name: format!("{name}, exact"),
            points: exact_points(axis, case.end_time),
            colour: 0,
            stroke: plot::Stroke::Dashed,
        });
    }
    for (c, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let list = rdsph::io::list_snapshots(dir).map_err(|e| anyhow!(e))?;
        let mut series = (Vec::new(), Vec::new());
        let mut first = None;
        let mut last = (0.0, 0.0, 0.0);
        for (t, path) in &list {
            let snap = rdsph::io::vtk::read_vtu(path).map_err(|e| anyhow!(e))?;
            let (a, b) = moment_semi_axes(&snap)?;
            let (a0, b0) = *first.get_or_insert((a, b));
            let (a, b) = (a / a0, b / b0);
            let (_, ae, be) = rdsph::analytic::elliptical_drop(*t);
            let _ = writeln!(csv, "{scheme},{t},{a},{b},{ae},{be}");
            series.0.push((1e3 * t, a));
            series.1.push((1e3 * t, b));
            last = (*t, a, b);
        }
        let (t, a, b) = last;
        let (rate, ae, be) = rdsph::analytic::elliptical_drop(t);
        let p0 = case.rho0 * rate * rate * ae * ae * be * be / (ae * ae + be * be);
        let (_, snap) = snapshot_at(dir, Some(t))?;
        let (_, p) = crate::field_values(&snap, "p")?;
        let kind = match snap.field("kind") {
            Some(rdsph::io::vtk::Values::U8(k)) => Some(k.clone()),
            _ => None,
        };
        let (mut e2, mut n) = (0.0, 0.0_f64);
        for (i, &pi) in p.iter().enumerate() {
            if kind.as_ref().is_some_and(|k| k[i] != 0) {
                continue;
            }
            let (x, y) = (snap.points[3 * i] as f64, snap.points[3 * i + 1] as f64);
            let exact = p0 * (1.0 - (x / ae).powi(2) - (y / be).powi(2));
            e2 += (pi - exact).powi(2);
            n += 1.0;
        }
        let _ = writeln!(
            summary,
            "{scheme}: t = {} s: a = {a:.4} m (exact {ae:.4}, {:+.2} %), b = {b:.4} m (exact {be:.4}, {:+.2} %), RMS pressure error {:.1} % of p0 = {:.3e} Pa",
            fmt_time(t),
            100.0 * (a / ae - 1.0),
            100.0 * (b / be - 1.0),
            100.0 * (e2 / n.max(1.0)).sqrt() / p0,
            p0
        );
        for (name, points) in [("a", series.0), ("b", series.1)] {
            curves.push(plot::Curve {
                name: format!("{name}, {scheme}"),
                points,
                colour: c + 1,
                stroke: plot::Stroke::Solid,
            });
        }
    }
    plot::curve_figure(
        &out.join("semi_axes.png"),
        &curves,
        &[],
        "t (ms)",
        "semi-axis (m)",
        &format!(
            "Elliptical drop, dx = {} m: semi-axes from the second moments",
            case.dx()
        ),
    )?;
    std::fs::write(out.join("semi_axes.csv"), csv)?;
    field_pair(
        &dirs,
        "p",
        case.end_time,
        false,
        1.0,
        &out.join("fig_pressure"),
        "Elliptical drop: pressure (Pa)",
    )?;
    let s = format!(
        "elliptical drop, dx = {} m; semi-axes from the snapshots' second moments\n{summary}",
        case.dx()
    );
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}

/// Reads a CSV file of numbers, naming the file and what it holds in the error.
fn read_table(path: &Path, what: &str) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    if !path.is_file() {
        return Err(anyhow!("{}: no such file ({what})", path.display()));
    }
    read_csv(path)
        .map_err(|e| anyhow!(e))
        .with_context(|| format!("reading {what} from {}", path.display()))
}

/// Index of the column `name`.
fn column(header: &[String], name: &str, path: &Path) -> Result<usize> {
    header.iter().position(|h| h == name).ok_or_else(|| {
        anyhow!(
            "{}: no `{name}` column (columns: {})",
            path.display(),
            header.join(", ")
        )
    })
}

/// Column `v` at time `t` (column `tc`), linear between rows; the end values outside.
fn interpolate(rows: &[Vec<f64>], tc: usize, v: usize, t: f64) -> f64 {
    let k = rows.partition_point(|r| r[tc] < t);
    if k == 0 {
        return rows.first().map_or(f64::NAN, |r| r[v]);
    }
    if k == rows.len() {
        return rows[k - 1][v];
    }
    let (a, b) = (&rows[k - 1], &rows[k]);
    let f = (t - a[tc]) / (b[tc] - a[tc]).max(1e-300);
    a[v] + f * (b[v] - a[v])
}

/// The snapshot time of `dir` nearest `t`.
fn nearest_snapshot_time(dir: &Path, t: f64) -> Result<f64> {
    let list = rdsph::io::list_snapshots(dir).map_err(|e| anyhow!(e))?;
    list.iter()
        .map(|s| s.0)
        .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()))
        .ok_or_else(|| anyhow!("{}: no snapshot listed in particles.pvd", dir.display()))
}

/// The reference drop-test data, `data/zhao_1996_drop_test.csv` in the current folder or in
/// the source tree, if there is such a file.
fn drop_test_file() -> Option<PathBuf> {
    [
        PathBuf::from("data/zhao_1996_drop_test.csv"),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/zhao_1996_drop_test.csv"),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

/// Peak of the similarity solution of Zhao & Faltinsen (1993) for 30 degrees of deadrise.
const CP_SIMILARITY_30: f64 = 6.93;

/// Width of the bins of `z / (V t)` of `fig_wedge_cp.png`.
const CP_BIN: f64 = 0.1;

/// The free-falling wedge figures (paper figures 4-5 and the body loads): runs the built-in
/// `cases/wedge.toml` (with the `--set` overrides) with R-div(u) and classical SPH into
/// `out/rdivu` and `out/classical`, then writes into `out`:
///
/// - `fig4_pressure.png` / `.csv` and `fig5_div_u.png` / `.csv`: pressure and div(u) of
///   both runs side by side on one colour scale (holding 99.5 % of the particles for the
///   pressure, 98 % for div(u): the spray saturates), at the snapshot nearest
///   t = 0.021 s (the impact's first acoustic wave at the bottom); CSV `scheme,x,y,<field>`;
/// - `fig_wedge_force.png` / `wedge_force.csv` (`scheme,time,fy_kn_per_m`): the vertical
///   fluid force on the wedge;
/// - `fig_wedge_velocity.png` / `wedge_velocity.csv` (`scheme,time,vy,y_minus_y0`): its
///   vertical velocity (and displacement);
///   both with the drop-test points of `data/zhao_1996_drop_test.csv` (columns `time` (s)
///   and `fy_kn_per_m` and/or `vy` (m/s)) when that file exists;
/// - `fig_wedge_cp.png` / `wedge_cp.csv` (`scheme,time,z_over_vt,cp`): the pressure
///   coefficient `p / (0.5 rho0 V^2)` (V the initial speed) of the pressure the hull feels
///   (`load_pressure` of `body_wedge_surface.csv`) on the right side of the wedge, keel to
///   chine, averaged in bins 0.1 wide in `z / (V t)`, at the snapshots nearest 0.006,
///   0.009 and 0.012 s (or 1/2, 3/4 and all of a shorter run), R-div(u) solid and
///   classical dashed, with the peak of the similarity solution. `z` is the height above
///   the keel of the surface point nearest each first-layer boundary particle (the
///   particles lie about dx/2 inside the surface) and `V t` is the actual penetration
///   `y(0) - y(t)`;
/// - `summary.txt`: peak force, final velocity and peak Cp of each run (also printed).
///
/// Fails if a run does not complete or an output it needs is missing.
pub fn wedge(out: &Path, set: &[String], threads: Option<usize>, overwrite: bool) -> Result<()> {
    const FILE: &str = "cases/wedge.toml";
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let case = rdsph::case::parse(WEDGE_CASE, FILE, "wedge", set)?;
    let body = case
        .body
        .iter()
        .find(|b| b.name == "wedge")
        .ok_or_else(|| anyhow!("{FILE}: no [[body]] named `wedge`"))?;
    let shape = body
        .wedge
        .clone()
        .ok_or_else(|| anyhow!("{FILE}: body `wedge` is not a wedge shape"))?;
    let v0 = body
        .velocity
        .as_ref()
        .map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
        .filter(|v| *v > 0.0)
        .unwrap_or(case.u_ref);
    let rho0 = case.rho0;
    let dx = case.dx();
    let res = case.reference_length.unwrap_or(1.5) / dx;
    let (keel, beta) = ((shape.keel[0], shape.keel[1]), shape.deadrise.to_radians());
    let half = 0.5 * shape.breadth;
    let chine = half * beta.tan();
    let dirs = run_schemes(WEDGE_CASE, FILE, "wedge", out, set, threads, overwrite)?;
    let head = format!("Free-falling wedge, L/dx = {res:.0}");

    // figures 4-5: the fields when the first acoustic wave reaches the bottom
    let t = nearest_snapshot_time(&dirs[0], 0.021)?;
    field_pair(
        &dirs,
        "pressure",
        t,
        false,
        0.995,
        &out.join("fig4_pressure"),
        &format!("{head}: pressure at t = {} s", fmt_time(t)),
    )?;
    field_pair(
        &dirs,
        "div_u",
        t,
        true,
        // the spray roots hold the largest |div u|, a few per cent of the particles: on a
        // scale of 99.5 % the acoustic waves in the bulk would barely show
        0.98,
        &out.join("fig5_div_u"),
        &format!("{head}: div(u) at t = {} s", fmt_time(t)),
    )?;

    // body histories
    let mut histories = Vec::new();
    for dir in &dirs {
        let path = dir.join("body_wedge.csv");
        let (header, rows) = read_table(&path, "the wedge's motion and loads")?;
        if rows.is_empty() {
            return Err(anyhow!("{}: no rows", path.display()));
        }
        let c = |n: &str| column(&header, n, &path);
        histories.push(((c("time")?, c("y")?, c("vy")?, c("fy")?), rows));
    }
    let drop_test = match drop_test_file() {
        Some(p) => {
            let (h, rows) = read_table(&p, "the drop-test data")?;
            let tc = column(&h, "time", &p)?;
            let get = |n: &str| {
                h.iter().position(|x| x == n).map(|k| {
                    rows.iter()
                        .map(|r| (r[tc], r[k]))
                        .collect::<Vec<(f64, f64)>>()
                })
            };
            let (f, v) = (get("fy_kn_per_m"), get("vy"));
            if f.is_none() && v.is_none() {
                return Err(anyhow!(
                    "{}: neither a `fy_kn_per_m` nor a `vy` column",
                    p.display()
                ));
            }
            Some((f, v))
        }
        None => None,
    };
    let mut force = String::from("scheme,time,fy_kn_per_m\n");
    let mut vel = String::from("scheme,time,vy,y_minus_y0\n");
    let (mut fc, mut vc) = (Vec::new(), Vec::new());
    for (k, (scheme, ((tc, yc, vyc, fyc), rows))) in SCHEMES.iter().zip(&histories).enumerate() {
        let y0 = rows[0][*yc];
        for r in rows {
            let _ = writeln!(force, "{scheme},{},{}", r[*tc], r[*fyc] / 1e3);
            let _ = writeln!(vel, "{scheme},{},{},{}", r[*tc], r[*vyc], r[*yc] - y0);
        }
        let curve = |col: usize, scale: f64| plot::Curve {
            name: scheme.to_string(),
            points: rows.iter().map(|r| (r[*tc], r[col] * scale)).collect(),
            colour: k,
            stroke: plot::Stroke::Solid,
        };
        fc.push(curve(*fyc, 1e-3));
        vc.push(curve(*vyc, 1.0));
    }
    if let Some((f, v)) = &drop_test {
        let data = |p: &Vec<(f64, f64)>| plot::Curve {
            name: "drop test, Zhao et al. (1996)".to_string(),
            points: p.clone(),
            colour: plot::PALETTE.len() - 1,
            stroke: plot::Stroke::Points,
        };
        fc.extend(f.iter().map(data));
        vc.extend(v.iter().map(data));
    }
    let write = |name: &str, text: &str| {
        let p = out.join(name);
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
    };
    write("wedge_force.csv", &force)?;
    write("wedge_velocity.csv", &vel)?;
    plot::curve_figure(
        &out.join("fig_wedge_force.png"),
        &fc,
        &[],
        "t (s)",
        "vertical force F_y (kN/m)",
        &format!("{head}: vertical fluid force on the wedge"),
    )?;
    plot::curve_figure(
        &out.join("fig_wedge_velocity.png"),
        &vc,
        &[],
        "t (s)",
        "vertical velocity v_y (m/s)",
        &format!("{head}: vertical velocity of the wedge (V0 = {v0} m/s)"),
    )?;

    // pressure coefficient along the right side of the wedge
    let list = rdsph::io::list_snapshots(&dirs[0]).map_err(|e| anyhow!(e))?;
    let last = list.iter().map(|s| s.0).fold(0.0, f64::max);
    let targets: Vec<f64> = if last >= 0.012 - 1e-9 {
        vec![0.006, 0.009, 0.012]
    } else {
        [0.5, 0.75, 1.0].iter().map(|f| f * last).collect()
    };
    let mut times: Vec<f64> = Vec::new();
    for t in targets {
        let ts = list
            .iter()
            .map(|s| s.0)
            .filter(|&s| s > 0.0)
            .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()));
        if let Some(ts) = ts {
            if !times.iter().any(|&u| (u - ts).abs() < 1e-9) {
                times.push(ts);
            }
        }
    }
    if times.is_empty() {
        return Err(anyhow!(
            "{}: no snapshot after t = 0 for the pressure coefficient",
            dirs[0].display()
        ));
    }
    let q = 0.5 * rho0 * v0 * v0;
    let (sb, cb) = (beta.sin(), beta.cos());
    let mut cp_csv = String::from("scheme,time,z_over_vt,cp\n");
    let mut cp_curves = Vec::new();
    let mut cp_peaks = Vec::new();
    for (k, (dir, scheme)) in dirs.iter().zip(SCHEMES).enumerate() {
        let path = dir.join("body_wedge_surface.csv");
        let (header, rows) = read_table(&path, "the pressure on the wedge")?;
        let c = |n: &str| column(&header, n, &path);
        let (tc, x0c, y0c, pc) = (c("time")?, c("x0")?, c("y0")?, c("load_pressure")?);
        let ((htc, hyc, _, _), hist) = &histories[k];
        let y_start = hist[0][*hyc];
        for (m, &ts) in times.iter().enumerate() {
            let pen = y_start - interpolate(hist, *htc, *hyc, ts);
            if pen <= 0.0 {
                continue;
            }
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| (r[tc] - ts).abs() <= 1e-9 * ts.max(1.0))
                .filter_map(|r| {
                    let (x, z) = (r[x0c] - keel.0, r[y0c] - keel.1);
                    // right side, keel to chine, first layer of the inclined face (not the
                    // vertical side above the chine)
                    let depth = z * cb - x * sb;
                    if x <= 0.0 || z > chine || depth > dx {
                        return None;
                    }
                    // height above the keel of the nearest surface point
                    let s = (x * cb + z * sb).clamp(0.0, half / cb);
                    Some((s * sb / pen, r[pc] / q))
                })
                .collect();
            if pts.is_empty() {
                return Err(anyhow!(
                    "{}: no row of the wedge's right side at t = {ts}",
                    path.display()
                ));
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            // bins of z/(V t) 0.1 wide: one column per particle aliases the spray root
            let mut bins: Vec<(f64, f64, usize)> = Vec::new();
            for (z, cp) in &pts {
                let centre = ((z / CP_BIN).floor() + 0.5) * CP_BIN;
                match bins.last_mut() {
                    Some(b) if (b.0 - centre).abs() < 1e-9 => {
                        b.1 += cp;
                        b.2 += 1;
                    }
                    _ => bins.push((centre, *cp, 1)),
                }
            }
            let pts: Vec<(f64, f64)> = bins.iter().map(|b| (b.0, b.1 / b.2 as f64)).collect();
            for (a, b) in &pts {
                let _ = writeln!(cp_csv, "{scheme},{ts},{a},{b}");
            }
            let peak =
                pts.iter()
                    .copied()
                    .fold((f64::NAN, f64::MIN), |m, p| if p.1 > m.1 { p } else { m });
            cp_peaks.push((scheme, ts, pen, peak));
            cp_curves.push(plot::Curve {
                name: format!("{scheme}, t = {} s", fmt_time(ts)),
                points: pts,
                colour: m,
                stroke: if k == 0 {
                    plot::Stroke::Solid
                } else {
                    plot::Stroke::Dashed
                },
            });
        }
    }
    write("wedge_cp.csv", &cp_csv)?;
    plot::curve_figure(
        &out.join("fig_wedge_cp.png"),
        &cp_curves,
        &[(
            CP_SIMILARITY_30,
            "Zhao & Faltinsen (1993) similarity solution, beta = 30 deg (peak)".to_string(),
        )],
        "z / (V t): z height above the keel, V t = y(0) - y(t) the penetration (still water level at 1)",
        "Cp = p / (0.5 rho0 V^2)",
        &format!("{head}: pressure coefficient on the wedge, V = {v0} m/s"),
    )?;

    // summary
    let mut s = format!("free-falling wedge, L/dx = {res:.0}, V0 = {v0} m/s\n");
    for (scheme, ((tc, _, vyc, fyc), rows)) in SCHEMES.iter().zip(&histories) {
        let peak = rows
            .iter()
            .max_by(|a, b| a[*fyc].total_cmp(&b[*fyc]))
            .map(|r| (r[*tc], r[*fyc] / 1e3))
            .unwrap_or((f64::NAN, f64::NAN));
        let end = rows.last().map(|r| (r[*tc], r[*vyc])).unwrap_or_default();
        let _ = writeln!(
            s,
            "{scheme}: peak F_y = {:.2} kN/m at t = {:.4} s; v_y = {:.3} m/s at t = {:.4} s",
            peak.1, peak.0, end.1, end.0
        );
    }
    for (scheme, ts, pen, (z, cp)) in &cp_peaks {
        let _ = writeln!(
            s,
            "{scheme}: t = {} s, penetration {pen:.4} m: peak Cp = {cp:.2} at z/(V t) = {z:.3} (similarity solution {CP_SIMILARITY_30})",
            fmt_time(*ts)
        );
    }
    std::fs::write(out.join("summary.txt"), &s)?;
    print!("{s}");
    println!("figures in {}", out.display());
    Ok(())
}
