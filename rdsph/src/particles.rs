//! Particle storage: structs of arrays, one for the fluid and one for the boundary.
//!
//! Fluid particles carry the state the integrator advances (`x`, `v`, `rho`, `psi`).
//! Boundary particles (walls and, later, rigid bodies; SCHEME.md section 6) carry geometry
//! and motion only: the state a fluid particle sees there is mirrored from the fluid
//! particle itself, pair by pair.

use crate::math::{Real, Vector};

/// Fluid particles, struct of arrays. All arrays have the same length.
#[derive(Clone, Debug, Default)]
pub struct Fluid<const D: usize> {
    /// Position (m).
    pub x: Vec<Vector<D>>,
    /// Velocity (m/s).
    pub v: Vec<Vector<D>>,
    /// Density (kg/m^3).
    pub rho: Vec<Real>,
    /// Pressure (Pa), from the EOS at the last rate evaluation.
    pub p: Vec<Real>,
    /// Mass (kg, or kg/m in 2-D).
    pub mass: Vec<Real>,
    /// Divergence-cleaning scalar `psi` (Pa), SCHEME.md section 4; zero without cleaning.
    pub psi: Vec<Real>,
    /// Stable identity of the particle, its index at creation; kept through reordering.
    pub id: Vec<u32>,
}

impl<const D: usize> Fluid<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Adds one particle at rest in its own state.
    pub fn push(&mut self, x: Vector<D>, v: Vector<D>, rho: Real, p: Real, mass: Real) {
        self.id.push(self.x.len() as u32);
        self.x.push(x);
        self.v.push(v);
        self.rho.push(rho);
        self.p.push(p);
        self.mass.push(mass);
        self.psi.push(0.0);
    }
    /// Reorders every array by `perm` (new index `k` takes old index `perm[k]`).
    pub fn permute(&mut self, perm: &[u32]) {
        permute(&mut self.x, perm);
        permute(&mut self.v, perm);
        permute(&mut self.rho, perm);
        permute(&mut self.p, perm);
        permute(&mut self.mass, perm);
        permute(&mut self.psi, perm);
        permute(&mut self.id, perm);
    }
    /// Drops the arrays' growth slack (up to half of each after the pushes of a setup);
    /// the arrays are reordered in place from then on, so the slack would stay for the run.
    pub fn shrink_to_fit(&mut self) {
        self.x.shrink_to_fit();
        self.v.shrink_to_fit();
        self.rho.shrink_to_fit();
        self.p.shrink_to_fit();
        self.mass.shrink_to_fit();
        self.psi.shrink_to_fit();
        self.id.shrink_to_fit();
    }
    /// Keeps only the particles for which `keep[k]` is true (order preserved).
    pub fn retain(&mut self, keep: &[bool]) {
        retain(&mut self.x, keep);
        retain(&mut self.v, keep);
        retain(&mut self.rho, keep);
        retain(&mut self.p, keep);
        retain(&mut self.mass, keep);
        retain(&mut self.psi, keep);
        retain(&mut self.id, keep);
    }
}

/// How the fluid slides along a wall (SCHEME.md section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Slip {
    /// Mirror only the normal velocity: no penetration, no friction (the paper's choice).
    #[default]
    Free,
    /// Mirror the whole relative velocity: `u_w = 2 v_w - u_i`.
    NoSlip,
}

/// Boundary particles, struct of arrays.
#[derive(Clone, Debug, Default)]
pub struct Boundary<const D: usize> {
    /// Position (m).
    pub x: Vec<Vector<D>>,
    /// Unit normal pointing out of the solid, into the fluid.
    pub normal: Vec<Vector<D>>,
    /// Distance from the particle to the wall surface along `normal` (m): `(k + 1/2) dx` in
    /// layer `k` of a flat wall. The surface point `x + depth normal` is where fluid
    /// particles are kept out from ([`crate::boundary::penetration`]).
    pub depth: Vec<Real>,
    /// Wall velocity `v_w` (m/s).
    pub v: Vec<Vector<D>>,
    /// Wall acceleration `a_w` (m/s^2).
    pub a: Vec<Vector<D>>,
    /// Volume `V_w = dx^D` (m^D).
    pub volume: Vec<Real>,
    /// Index of the wall or body this particle belongs to.
    pub group: Vec<u16>,
    /// Slip condition of the particle's group.
    pub slip: Vec<Slip>,
}

impl<const D: usize> Boundary<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Reorders every array by `perm` (new index `k` takes old index `perm[k]`).
    pub fn permute(&mut self, perm: &[u32]) {
        permute(&mut self.x, perm);
        permute(&mut self.normal, perm);
        permute(&mut self.depth, perm);
        permute(&mut self.v, perm);
        permute(&mut self.a, perm);
        permute(&mut self.volume, perm);
        permute(&mut self.group, perm);
        permute(&mut self.slip, perm);
    }
}

/// `a[k] = old_a[perm[k]]`, in place: each cycle of `perm` is walked once, with one
/// element held aside, so the reordering inside every rate evaluation allocates nothing
/// but a bit per element (no second copy of the array at the memory peak). An empty array
/// (a state not held yet, or not evolved) stays empty.
pub fn permute<T: Copy>(a: &mut [T], perm: &[u32]) {
    if a.is_empty() {
        return;
    }
    assert_eq!(
        a.len(),
        perm.len(),
        "permutation and array differ in length"
    );
    let mut done = vec![0u64; a.len().div_ceil(64)];
    for start in 0..a.len() {
        if done[start / 64] >> (start % 64) & 1 == 1 {
            continue;
        }
        let held = a[start];
        let mut k = start;
        loop {
            done[k / 64] |= 1 << (k % 64);
            let from = perm[k] as usize;
            if from == start {
                a[k] = held;
                break;
            }
            a[k] = a[from];
            k = from;
        }
    }
}

/// Keeps the elements `k` with `keep[k]` (order preserved); an empty array (a state the
/// scheme does not evolve) stays empty.
pub fn retain<T>(a: &mut Vec<T>, keep: &[bool]) {
    if a.is_empty() {
        return;
    }
    debug_assert_eq!(a.len(), keep.len());
    let mut k = 0;
    a.retain(|_| {
        let r = keep[k];
        k += 1;
        r
    });
}

#[cfg(test)]
mod tests {
    use super::permute;
    use proptest::prelude::*;

    proptest! {
        /// The in-place cycle walk gives the gather `a[k] = old_a[perm[k]]`.
        #[test]
        fn permute_in_place_is_the_gather(n in 0usize..300, seed in any::<u64>()) {
            // a random permutation of 0..n (Fisher-Yates on a small LCG)
            let mut perm: Vec<u32> = (0..n as u32).collect();
            let mut r = seed | 1;
            for k in (1..n).rev() {
                r = r.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                perm.swap(k, (r >> 33) as usize % (k + 1));
            }
            let old: Vec<u64> = (0..n as u64).map(|k| k * 7 + 3).collect();
            let mut a = old.clone();
            permute(&mut a, &perm);
            for k in 0..n {
                prop_assert_eq!(a[k], old[perm[k] as usize]);
            }
        }
    }
}
