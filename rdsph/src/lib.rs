//! # rdsph
//!
//! Smoothed particle hydrodynamics for violent free-surface and impact flows, built around
//! the **R-div(u)** scheme (Fourtakas & Vacondio): weakly-compressible SPH in which every
//! particle pair solves a low-dissipation Riemann problem with MUSCL reconstruction, plus a
//! hyperbolic/parabolic divergence-cleaning field `psi`. The classical weakly-compressible
//! scheme (artificial viscosity + delta-SPH) is the baseline every case can also run.
//!
//! The equations, with every sign and unit, are in `SCHEME.md` (shared with the project);
//! doc comments cite its section numbers.
//!
//! Layout, from the bottom up:
//! - [`math`]: fixed-size vectors and matrices, the only dimension-aware code; [`arch`]:
//!   the arithmetic path (AVX2 and FMA where the CPU has them, chosen at run time);
//! - [`kernel`], [`eos`]: smoothing kernels and the Tait equation of state;
//! - [`particles`]: structs of arrays for fluid and boundary particles;
//! - [`neighbours`]: the cell-linked list; [`periodic`]: periodic sides;
//!   [`pairloop`]: the one pair-loop driver;
//! - [`boundary`]: mirrored wall states shared by all schemes; [`body`]: rigid bodies;
//!   [`open`]: damping zones that make sides of the domain non-reflecting;
//! - [`scheme`]: the schemes, as interactions run by the driver;
//! - [`integrate`]: the time integrator and time-step control;
//! - [`case`]: case files and geometry; [`io`]: outputs; [`simulation`]: the run loop.
//!
//! Everything is generic over the dimension `D` (2 or 3) and the kernel; the pair loops
//! gather (each particle writes only itself), so results are bitwise identical for any
//! number of threads.
#![warn(missing_docs)]
// Index loops over several parallel arrays (struct of arrays, vector components) read
// better than zipped iterators in numerical code.
#![allow(clippy::needless_range_loop)]

pub mod analytic;
pub mod arch;
pub mod body;
pub mod boundary;
pub mod case;
pub mod decomposition;
pub mod eos;
pub mod integrate;
pub mod io;
pub mod kernel;
pub mod math;
pub mod neighbours;
pub mod open;
pub mod pairloop;
pub mod particles;
pub mod periodic;
pub mod scheme;
pub mod simulation;

pub use case::{load as load_case, Case, CaseError};
pub use simulation::{resume_case, run_case, Observer, Progress, RunError, RunOptions, Simulation};
