//! Periodic boundaries: the domain repeats itself along some axes (an addition to
//! SCHEME.md, which has no periodic sides; docs/cases.md, `[domain]`).
//!
//! Along a periodic axis of length `L` a particle near one face has neighbours near the
//! other, and the separation of a pair is its nearest image: `x_i - x_j` shifted by `L` to
//! within `L/2` ([`Periodic::image`]). The neighbour search walks the cells across the
//! faces ([`crate::neighbours::CellGrid`]), every separation goes through the image, and
//! positions are wrapped into `[min, min + L)` when the lists are built (between builds a
//! particle may stand up to half the skin outside, where the image still measures it
//! right). There are no ghost particles: each pair is found once, from each side, so the
//! pair forces stay antisymmetric and momentum is conserved to round-off, and the sums
//! take their terms in a fixed order for any thread count.
//!
//! The image is exact arithmetic on the separation, the same two comparisons and at most
//! one subtraction of `L` in every path (one pair, lanes of `f64`), so every path gives the
//! same bits. It needs the support (with the skin) below `L/3`, which case validation asks
//! of the domain: three cells across, so that each cell of the walk is a different cell.

use crate::math::{Real, Scalar, Vector};

/// Which axes repeat, with their lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Periodic<const D: usize> {
    /// Lower face of each axis (m).
    min: [Real; D],
    /// Length of each axis, 0 where it does not repeat (m).
    length: [Real; D],
}

impl<const D: usize> Default for Periodic<D> {
    fn default() -> Self {
        Self::none()
    }
}

impl<const D: usize> Periodic<D> {
    /// No periodic axis.
    pub const fn none() -> Self {
        Self {
            min: [0.0; D],
            length: [0.0; D],
        }
    }

    /// The axes `axes` of the box `[min, max]` repeat.
    pub fn new(min: Vector<D>, max: Vector<D>, axes: &[usize]) -> Self {
        let mut p = Self::none();
        for &k in axes {
            assert!(
                k < D && max[k] > min[k],
                "periodic axis {k} of an empty box"
            );
            p.min[k] = min[k];
            p.length[k] = max[k] - min[k];
        }
        p
    }

    /// Whether some axis repeats.
    #[inline(always)]
    pub fn any(&self) -> bool {
        self.length.iter().any(|&l| l > 0.0)
    }

    /// Whether axis `k` repeats.
    #[inline(always)]
    pub fn on(&self, k: usize) -> bool {
        self.length[k] > 0.0
    }

    /// Length of axis `k` (0 where it does not repeat).
    pub fn length(&self, k: usize) -> Real {
        self.length[k]
    }

    /// Lower face of axis `k`.
    pub fn min(&self, k: usize) -> Real {
        self.min[k]
    }

    /// Component `k` of a separation, as its nearest image (`d` within `1.5 L`).
    #[inline(always)]
    pub fn image_of<T: Scalar>(&self, k: usize, d: T) -> T {
        let l = self.length[k];
        if l > 0.0 {
            let half = T::splat(0.5 * l);
            let d = T::select_lt(half, d, d - T::splat(l), d);
            T::select_lt(d, -half, d + T::splat(l), d)
        } else {
            d
        }
    }

    /// The nearest image of the separation `d = x_i - x_j`.
    #[inline(always)]
    pub fn image<T: Scalar>(&self, d: Vector<D, T>) -> Vector<D, T> {
        Vector(std::array::from_fn(|k| self.image_of(k, d[k])))
    }

    /// `x_i - x_j` as its nearest image.
    #[inline(always)]
    pub fn separation(&self, xi: &Vector<D>, xj: &Vector<D>) -> Vector<D> {
        self.image(*xi - *xj)
    }

    /// `x` moved by whole lengths into `[min, min + L)` along each periodic axis.
    pub fn wrap(&self, x: &Vector<D>) -> Vector<D> {
        let mut y = *x;
        for k in 0..D {
            let l = self.length[k];
            if l > 0.0 {
                let lo = self.min[k];
                while y[k] < lo {
                    y[k] += l;
                }
                while y[k] >= lo + l {
                    y[k] -= l;
                }
                // x just below `lo` plus `l` can round up to `lo + l`
                if y[k] >= lo + l {
                    y[k] = lo;
                }
            }
        }
        y
    }

    /// Wraps every position of `xs` ([`Periodic::wrap`]).
    pub fn wrap_all(&self, xs: &mut [Vector<D>]) {
        if self.any() {
            use rayon::prelude::*;
            xs.par_iter_mut()
                .with_min_len(4096)
                .for_each(|x| *x = self.wrap(x));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Lanes, LANES};

    fn strip() -> Periodic<2> {
        Periodic::new(Vector([0.0, -1.0]), Vector([2.0, 1.0]), &[0])
    }

    #[test]
    fn images_are_the_nearest_and_antisymmetric() {
        let p = strip();
        let a = Vector([0.05, 0.3]);
        let b = Vector([1.93, 0.1]);
        let d = p.separation(&a, &b);
        assert!(
            (d[0] - 0.12).abs() < 1e-12 && (d[1] - 0.2).abs() < 1e-15,
            "{d:?}"
        );
        let e = p.separation(&b, &a);
        assert_eq!(d[0], -e[0]);
        assert_eq!(d[1], -e[1]);
        // the other axis does not repeat
        let far = p.separation(&Vector([1.0, -0.9]), &Vector([1.0, 0.9]));
        assert_eq!(far[1], -1.8);
    }

    #[test]
    fn lane_images_are_the_one_pair_images() {
        let p = strip();
        let ds = [-2.9, -1.0000001, -0.3, 0.0, 0.999, 1.0, 1.7, 2.95];
        for &d in &ds {
            assert!(p.image_of(0, d).abs() <= 1.0 + 1e-15, "{d}");
        }
        // on the path where lane operations run (none on a CPU without it)
        crate::arch::with_lanes(|_| {
            for chunk in ds.chunks(LANES) {
                let lanes = Lanes::from_fn(|k| chunk[k]);
                let got = p.image_of(0, lanes);
                for (k, &d) in chunk.iter().enumerate() {
                    assert_eq!(got.get(k).to_bits(), p.image_of(0, d).to_bits(), "{d}");
                }
            }
        });
    }

    #[test]
    fn wrapped_positions_lie_in_the_box() {
        let p = strip();
        for x in [-0.0, -1e-17, -0.3, 1.9999999999999998, 2.0, 2.4, 5.1] {
            let y = p.wrap(&Vector([x, 3.0]));
            assert!((0.0..2.0).contains(&y[0]), "{x} -> {}", y[0]);
            assert_eq!(y[1], 3.0);
            // a whole number of lengths away (the image is for separations within 1.5 L)
            let turns = ((x - y[0]) / 2.0).round();
            assert!((x - y[0] - 2.0 * turns).abs() < 1e-15, "{x}");
            if x.abs() < 3.0 {
                let d = p.separation(&y, &Vector([x, 3.0]));
                assert!(d[0].abs() < 1e-15, "{x}");
            }
        }
    }
}
