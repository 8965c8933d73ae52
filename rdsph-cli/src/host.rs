//! How this machine's throughput grows with threads, measured by `rdsph bench` after the
//! workloads: the context that a 2-thread speed-up needs.
//!
//! A solver's speed-up from 1 to `n` threads is bounded by what the machine gives `n`
//! threads at once. Each probe does the same work on every thread of a pool of `n`
//! (`ThreadPool::broadcast`), so that `n t_1 / t_n` is the machine's throughput on `n`
//! threads over its throughput on 1 for that kind of work: `n` where the threads do not
//! share what the probe uses, less where they do. The probes are arithmetic in registers,
//! and streaming reads of a buffer per thread sized for a core's L2 cache, for a shared
//! last-level cache, and for main memory. A solver step reads its particle arrays
//! (tens of MB at 10^5 particles) from the shared cache or memory once per sweep.

use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// Independent multiply-add chains of the compute probe: more than the 8 in flight that two
/// FMA units of four-cycle latency need, so that the probe is bound by the units.
const CHAINS: usize = 32;
/// Rounds of every measurement; the fastest is kept (the machines this runs on are
/// shared, and a round can be slowed by a neighbour).
const ROUNDS: usize = 5;

/// One probe's measurements.
#[derive(Clone, Debug, Serialize)]
pub struct Probe {
    /// Short name.
    pub name: &'static str,
    /// What it does.
    pub description: &'static str,
    /// Buffer each thread reads (bytes; 0 for the compute probe).
    pub bytes_per_thread: usize,
    /// One entry per thread count.
    pub runs: Vec<ProbeRun>,
}

/// One probe at one thread count.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeRun {
    /// Threads, each doing the same work.
    pub threads: usize,
    /// Wall time of the fastest round (s).
    pub seconds: f64,
    /// `threads t_1 / t_threads`: throughput over that of 1 thread (`None` where 1 thread
    /// was not measured).
    pub throughput_over_1: Option<f64>,
}

/// The kinds of work probed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Work {
    /// `CHAINS` fused multiply-add chains in registers, `iterations` steps each.
    Compute { iterations: usize },
    /// `passes` sums over a buffer of `words` 64-bit integers per thread.
    Stream { words: usize, passes: usize },
}

/// The probes, their work scaled by `scale` (1 for the bench, smaller with `--quick`).
fn probes(scale: usize) -> [(&'static str, &'static str, Work); 4] {
    let stream = |bytes: usize, passes: usize| Work::Stream {
        words: bytes / 8,
        passes: (passes / scale).max(1),
    };
    [
        (
            "compute",
            "32 multiply-add chains in registers, no memory traffic",
            Work::Compute {
                iterations: 10_000_000 / scale,
            },
        ),
        (
            "stream_256k",
            "sums over 256 KB per thread: within a core's L2 cache",
            stream(256 << 10, 65_536), // 16 GB
        ),
        (
            "stream_8m",
            "sums over 8 MB per thread: beyond a core's L2 cache, within a shared L3",
            stream(8 << 20, 512), // 4 GB
        ),
        (
            "stream_64m",
            "sums over 64 MB per thread: main memory",
            stream(64 << 20, 32), // 2 GB
        ),
    ]
}

/// Runs every probe on a pool of each of `threads` sizes; `quick` shrinks the work 256
/// times (CI).
pub fn measure(threads: &[usize], quick: bool) -> anyhow::Result<Vec<Probe>> {
    let scale = if quick { 256 } else { 1 };
    let pools = threads
        .iter()
        .map(|&n| rayon::ThreadPoolBuilder::new().num_threads(n).build())
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::new();
    for (name, description, work) in probes(scale) {
        let buffers: Vec<Vec<Vec<u64>>> = pools.iter().map(|p| fill(p, work)).collect();
        // the rounds go through every thread count in turn, so that a slow spell of the
        // host falls on all of them alike, and each keeps its fastest
        let mut best = vec![f64::INFINITY; pools.len()];
        for _ in 0..ROUNDS {
            for (k, pool) in pools.iter().enumerate() {
                best[k] = best[k].min(time_once(pool, work, &buffers[k]));
            }
        }
        let mut runs: Vec<ProbeRun> = threads
            .iter()
            .zip(best)
            .map(|(&threads, seconds)| ProbeRun {
                threads,
                seconds,
                throughput_over_1: None,
            })
            .collect();
        set_ratios(&mut runs);
        let bytes_per_thread = match work {
            Work::Compute { .. } => 0,
            Work::Stream { words, .. } => words * 8,
        };
        out.push(Probe {
            name,
            description,
            bytes_per_thread,
            runs,
        });
    }
    Ok(out)
}

/// `threads t_1 / t_threads` of every run, where a 1-thread run is among them.
fn set_ratios(runs: &mut [ProbeRun]) {
    let one = runs.iter().find(|r| r.threads == 1).map(|r| r.seconds);
    for r in runs.iter_mut() {
        r.throughput_over_1 = one
            .filter(|_| r.seconds > 0.0)
            .map(|t1| r.threads as f64 * t1 / r.seconds);
    }
}

/// The buffers of a stream probe, one per thread of `pool`: each thread fills its own
/// (on the memory nearest to it) and reads it once, so that the timed rounds find it where
/// it stays. None for the compute probe.
fn fill(pool: &rayon::ThreadPool, work: Work) -> Vec<Vec<u64>> {
    match work {
        Work::Compute { .. } => Vec::new(),
        Work::Stream { words, .. } => pool.broadcast(|ctx| {
            let b: Vec<u64> = (0..words as u64).map(|k| k ^ ctx.index() as u64).collect();
            black_box(sum(&b));
            b
        }),
    }
}

/// Wall time of `work` done on every thread of `pool` at once (s).
fn time_once(pool: &rayon::ThreadPool, work: Work, buffers: &[Vec<u64>]) -> f64 {
    let t = Instant::now();
    black_box(pool.broadcast(|ctx| {
        match work {
            Work::Compute { iterations } => chains(iterations, ctx.index() as f64),
            Work::Stream { passes, .. } => (0..passes)
                .map(|_| sum(black_box(&buffers[ctx.index()])))
                .fold(0u64, u64::wrapping_add) as f64,
        }
    }));
    t.elapsed().as_secs_f64()
}

/// [`CHAINS`] independent chains `a <- a b + c`, `iterations` steps each; returns their
/// sum (so that none is optimised away). `b < 1` keeps every value bounded.
fn chains(iterations: usize, seed: f64) -> f64 {
    let mut a: [f64; CHAINS] = std::array::from_fn(|k| 1.0 + seed + k as f64 * 1e-3);
    let (b, c) = (black_box(0.999_999_9), black_box(1e-7));
    for _ in 0..iterations {
        for x in &mut a {
            *x = x.mul_add(b, c);
        }
    }
    a.iter().sum()
}

/// Wrapping sum of `xs`: integer additions, which the compiler vectorises into several
/// accumulators by itself (they are associative), so that the loop is bound by the loads.
fn sum(xs: &[u64]) -> u64 {
    xs.iter().fold(0u64, |a, x| a.wrapping_add(*x))
}

/// The probes as table rows.
pub fn print(probes: &[Probe]) {
    println!("host: throughput of n threads over 1, each thread doing the same work (fastest of {ROUNDS} rounds)");
    for p in probes {
        let runs: Vec<String> = p
            .runs
            .iter()
            .map(|r| match r.throughput_over_1 {
                Some(x) if r.threads > 1 => {
                    format!("{} thr {:.3} s ({x:.2}x)", r.threads, r.seconds)
                }
                _ => format!("{} thr {:.3} s", r.threads, r.seconds),
            })
            .collect();
        println!("  {:<12} {}: {}", p.name, p.description, runs.join(", "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sum wraps around, whatever the length.
    #[test]
    fn sum_adds_every_element() {
        for n in [0u64, 1, 7, 8, 9, 63, 1000] {
            let xs: Vec<u64> = (0..n).map(|k| u64::MAX - k).collect();
            // sum of (2^64 - 1 - k) mod 2^64 = -(n + n(n - 1)/2) mod 2^64
            let want = 0u64.wrapping_sub(n + n * n.saturating_sub(1) / 2);
            assert_eq!(sum(&xs), want, "n = {n}");
        }
    }

    /// The ratio is `n t_1 / t_n`, and absent without a 1-thread run.
    #[test]
    fn throughput_ratio() {
        let run = |threads, seconds| ProbeRun {
            threads,
            seconds,
            throughput_over_1: None,
        };
        let mut runs = vec![run(1, 2.0), run(2, 2.5)];
        set_ratios(&mut runs);
        assert_eq!(runs[0].throughput_over_1, Some(1.0));
        assert_eq!(runs[1].throughput_over_1, Some(1.6));
        let mut runs = vec![run(2, 2.5)];
        set_ratios(&mut runs);
        assert_eq!(runs[0].throughput_over_1, None);
    }

    /// Every probe measures a positive, finite time at every thread count (quick form).
    #[test]
    fn quick_probes_measure() {
        let probes = measure(&[1, 2], true).unwrap();
        assert_eq!(probes.len(), 4);
        for p in &probes {
            assert_eq!(p.runs.len(), 2);
            for r in &p.runs {
                assert!(
                    r.seconds.is_finite() && r.seconds > 0.0,
                    "{}: {r:?}",
                    p.name
                );
                assert!(r.throughput_over_1.is_some_and(|x| x > 0.0));
            }
        }
        assert_eq!(probes[3].bytes_per_thread, 64 << 20);
    }
}
