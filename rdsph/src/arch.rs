//! The arithmetic path: which instructions the pair loops run on, chosen at run time.
//!
//! Two paths, with the same bits:
//!
//! - `avx2+fma`, on an x86-64 CPU with AVX2 and FMA (the x86-64-v3 feature set; Intel
//!   since 2013, AMD since 2015): the pair loops run their SIMD lane forms
//!   ([`crate::math::Lanes`], four `f64` pairs per AVX instruction, and
//!   [`crate::math::Lanes32`], eight `f32`), compiled for those features inside
//!   [`dispatch_lanes`];
//! - `portable`, everywhere else on x86-64 (and forced by `RDSPH_SIMD=portable`): the pair
//!   loops run the one-pair forms of the same pair functions, compiled for the baseline
//!   (SSE2). On other targets (aarch64, ...) there is only this path, and the lane forms
//!   run there as plain loops over the lanes.
//!
//! No AVX instruction executes unless the CPU reported the features
//! (`std::is_x86_feature_detected!`): every build, whatever its `RUSTFLAGS`, runs on any
//! CPU of its target. The lane operations are AVX intrinsics, which only the `avx2+fma`
//! path reaches: the driver ([`crate::pairloop`]) hands lanes to the
//! interactions only inside [`dispatch_lanes`]'s first closure (debug builds check every
//! lane operation, [`check_lanes`]).
//!
//! Why the bits are the same: the lane forms give, lane by lane, bitwise what the one-pair
//! forms give (the contract of [`crate::pairloop::Interaction::fluid_lanes`], tested for
//! every sweep by `scheme::lanes_check`): every lane operation is the correctly rounded
//! IEEE-754 operation of each lane (add, subtract, multiply, divide, square root), a
//! comparison (`min`, `max`, the select: `a < b ? a : b`), a sign-bit operation (`neg`,
//! `abs`) or a rounding conversion (`f64` to `f32`, to nearest), all exactly specified,
//! and the partial sums take the same terms in the same order. [`crate::math::Scalar::mul_add`]
//! is always the fused multiply-add, one rounding: an FMA instruction on `avx2+fma`,
//! the `fma` routine the toolchain links (hardware where the CPU has it, else a correctly
//! rounded software routine, slow but exact) on the portable path. Rust never fuses or
//! reorders floating-point operations by itself, and the instruction set changes no
//! result of an exactly specified operation. Mixed precision's portable form evaluates
//! the pair function in `f32` one pair at a time
//! ([`crate::pairloop::Interaction::fluid32`]), lane for lane the `f32` lanes. A run, a
//! checkpoint and a resumed run therefore have the same bits on either path
//! (`docs/reliability.md`, "Arithmetic paths and bits"; tested by `tests/simd_paths.rs` of
//! `rdsph-cli`).
//!
//! `RDSPH_SIMD=NAME` in the environment asks for a path by name (`portable`, `avx2+fma`):
//! the fastest path the CPU has that is not faster than that one. It is read once, at the
//! first sweep.
//!
//! (An `avx512` path, the same code compiled for x86-64-v4 and its 32 vector registers,
//! was measured on an AVX-512 host (Zen 5) and ran no faster than `avx2+fma`, within the
//! host's noise, for 20 % more build time; it was left out.)

use std::sync::atomic::{AtomicU8, Ordering};

/// The environment variable that chooses a path by name, e.g. `RDSPH_SIMD=portable`.
pub const ENV: &str = "RDSPH_SIMD";

/// What every path's results are, bit for bit, as a checkpoint records it
/// ([`crate::io::checkpoint`]): IEEE-754 operations lane by lane, each `mul_add` fused.
/// A path that gave other bits would have another tag here, and a checkpoint written on
/// it would be refused on these.
pub const BITS: &str = "ieee754+fma";

/// An arithmetic path of the pair loops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// The one-pair forms, compiled for the target's baseline (on x86-64: SSE2, `fma` a
    /// library call); on other targets the lane forms as plain loops.
    Portable,
    /// x86-64 with AVX, AVX2 and FMA: the lane forms, compiled for the x86-64-v3 feature
    /// set (those and BMI1, BMI2, LZCNT, MOVBE, F16C, POPCNT, SSE3 to SSE4.2), which every
    /// CPU with AVX2 and FMA has.
    Avx2Fma,
}

impl Path {
    /// Every path, the fastest first.
    pub const ALL: [Path; 2] = [Path::Avx2Fma, Path::Portable];

    /// The name `summary.json`, `bench.json`, checkpoints and messages give it.
    pub fn name(self) -> &'static str {
        match self {
            Path::Portable => "portable",
            Path::Avx2Fma => "avx2+fma",
        }
    }

    /// The path of a name.
    pub fn from_name(name: &str) -> Option<Path> {
        Path::ALL.into_iter().find(|p| p.name() == name)
    }

    /// What its results are, bit for bit: [`BITS`] for every path.
    pub fn bits(self) -> &'static str {
        BITS
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Path::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2Fma => {
                use std::is_x86_feature_detected as has;
                has!("avx")
                    && has!("avx2")
                    && has!("fma")
                    && has!("bmi1")
                    && has!("bmi2")
                    && has!("lzcnt")
                    && has!("movbe")
                    && has!("f16c")
                    && has!("popcnt")
                    && has!("sse3")
                    && has!("ssse3")
                    && has!("sse4.1")
                    && has!("sse4.2")
            }
            #[cfg(not(target_arch = "x86_64"))]
            Path::Avx2Fma => false,
        }
    }
}

impl std::fmt::Display for Path {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The chosen path: 0 before the first [`active`], else 1 + its index in [`Path::ALL`].
static ACTIVE: AtomicU8 = AtomicU8::new(0);

/// The path this process runs on: the fastest the CPU has, or, with `RDSPH_SIMD=NAME`,
/// the fastest it has that is not faster than that one. Chosen at the first call and
/// fixed from then on.
#[inline]
pub fn active() -> Path {
    match ACTIVE.load(Ordering::Relaxed) {
        0 => choose(),
        k => Path::ALL[k as usize - 1],
    }
}

#[cold]
fn choose() -> Path {
    let asked = std::env::var(ENV)
        .ok()
        .and_then(|v| Path::from_name(v.trim()))
        .unwrap_or(Path::ALL[0]);
    let from = Path::ALL.iter().position(|&p| p == asked).expect("a path");
    let k = (from..Path::ALL.len())
        .find(|&k| Path::ALL[k].available())
        .expect("the portable path runs anywhere");
    // two threads choosing at once choose the same
    ACTIVE.store(k as u8 + 1, Ordering::Relaxed);
    Path::ALL[k]
}

/// Runs `f` on the [`active`] path: compiled for its features where it is `avx2+fma`.
/// For code that is the same on every path (no lanes), which gains from the encoding
/// alone: `mul_add` an instruction rather than a call. `f` should be an
/// `#[inline(always)]` closure whose hot calls are inlined too: only code inlined into
/// the path's function is compiled for its features.
#[inline(always)]
pub fn dispatch<R>(f: impl FnOnce() -> R) -> R {
    match active() {
        // SAFETY: `avx2_fma` needs the features `Path::available` tests, and `active` is
        // `Avx2Fma` only where the CPU has them (`choose`)
        #[cfg(target_arch = "x86_64")]
        Path::Avx2Fma => unsafe { avx2_fma(f) },
        _ => f(),
    }
}

/// Proof that the lane forms may run here: on x86-64, the `avx2+fma` path on a CPU that
/// has it (made only by [`dispatch_lanes`] and [`with_lanes`], which hand it to the code
/// they run on that path); elsewhere anywhere.
#[derive(Clone, Copy, Debug)]
pub struct LaneForms {
    path: Path,
}

impl LaneForms {
    /// The path: [`Path::Avx2Fma`] on x86-64, [`Path::Portable`] elsewhere.
    #[inline(always)]
    pub fn path(self) -> Path {
        self.path
    }
}

/// Runs `lanes(arg, proof)` (code that may use the lane types' operations) on the
/// [`active`] path, compiled for its features, where that path is `avx2+fma`; else
/// `one_pair(arg)` (code without them, the same bits). On targets other than x86-64, where
/// the lane operations are plain loops, always `lanes`. (`arg`: what both would borrow
/// mutably.)
#[inline(always)]
pub fn dispatch_lanes<A, R>(
    arg: A,
    lanes: impl FnOnce(A, LaneForms) -> R,
    one_pair: impl FnOnce(A) -> R,
) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        let path = active();
        match path {
            // SAFETY: as in `dispatch`
            Path::Avx2Fma => unsafe {
                avx2_fma(
                    #[inline(always)]
                    move || lanes(arg, LaneForms { path }),
                )
            },
            Path::Portable => one_pair(arg),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = one_pair;
        lanes(
            arg,
            LaneForms {
                path: Path::Portable,
            },
        )
    }
}

/// Runs `f` on `path` where the CPU has it, else returns `None` (for tests that run the
/// lane operations, or compare the paths, in one process).
#[inline(always)]
pub fn on<R>(path: Path, f: impl FnOnce() -> R) -> Option<R> {
    if !path.available() {
        return None;
    }
    match path {
        // SAFETY: `avx2_fma` needs the features `Path::available` tests, and the CPU has
        // them (the test above)
        #[cfg(target_arch = "x86_64")]
        Path::Avx2Fma => Some(unsafe { avx2_fma(f) }),
        _ => Some(f()),
    }
}

/// Runs `f`, which uses the lane types' operations, where they may run: on the
/// `avx2+fma` path where the CPU has it, on any other target as it is; `None` on an
/// x86-64 CPU without AVX2 and FMA (for tests).
#[inline(always)]
pub fn with_lanes<R>(f: impl FnOnce(LaneForms) -> R) -> Option<R> {
    if cfg!(target_arch = "x86_64") {
        let path = Path::Avx2Fma;
        on(path, || f(LaneForms { path }))
    } else {
        Some(f(LaneForms {
            path: Path::Portable,
        }))
    }
}

/// A function compiled for the features of [`Path::Avx2Fma`] (x86-64 only): `simd_fn! {
/// v3, fn f(..) {..} }`. Calling it is sound only on that path.
macro_rules! simd_fn {
    (v3, $(#[$m:meta])* $v:vis fn $($rest:tt)*) => {
        $(#[$m])*
        #[cfg(target_arch = "x86_64")]
        #[target_feature(
            enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,movbe,f16c,popcnt,sse3,ssse3,sse4.1,sse4.2"
        )]
        $v fn $($rest)*
    };
}
pub(crate) use simd_fn;

simd_fn! { v3,
    /// `f()` compiled for [`Path::Avx2Fma`]: the code of `f` inlined here uses its
    /// features.
    fn avx2_fma<R>(f: impl FnOnce() -> R) -> R {
        #[cfg(debug_assertions)]
        let _inside = Inside::enter();
        f()
    }
}

#[cfg(all(target_arch = "x86_64", debug_assertions))]
thread_local! {
    /// How deep this thread is in `avx2_fma` (debug builds).
    static DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// Marks this thread as on the `avx2+fma` path while it lives (debug builds).
#[cfg(all(target_arch = "x86_64", debug_assertions))]
struct Inside;

#[cfg(all(target_arch = "x86_64", debug_assertions))]
impl Inside {
    fn enter() -> Self {
        DEPTH.with(|d| d.set(d.get() + 1));
        Inside
    }
}

#[cfg(all(target_arch = "x86_64", debug_assertions))]
impl Drop for Inside {
    fn drop(&mut self) {
        DEPTH.with(|d| d.set(d.get() - 1));
    }
}

/// Debug builds: panics where a lane operation (an AVX intrinsic on x86-64) runs outside
/// the `avx2+fma` path, where a CPU without AVX would stop with "illegal instruction".
/// Release builds: nothing.
#[inline(always)]
pub(crate) fn check_lanes() {
    #[cfg(all(target_arch = "x86_64", debug_assertions))]
    assert!(
        DEPTH.with(|d| d.get()) > 0,
        "a lane operation outside the avx2+fma path (arch::dispatch_lanes, arch::with_lanes)"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_the_active_path_runs() {
        for p in Path::ALL {
            assert_eq!(Path::from_name(p.name()), Some(p));
            assert_eq!(p.bits(), BITS);
            assert_eq!(on(p, || 3).is_some(), p.available());
        }
        assert_eq!(Path::from_name("avx1024"), None);
        assert!(active().available());
        assert!(Path::Portable.available());
        assert_eq!(dispatch(|| 1 + 1), 2);
        assert_eq!(
            dispatch_lanes(1, |a, on| (a, on.path()), |a| (a + 1, Path::Portable)),
            if active() == Path::Portable {
                (2, Path::Portable)
            } else {
                (1, active())
            }
        );
    }
}
