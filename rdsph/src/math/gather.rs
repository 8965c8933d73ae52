//! Gathering the neighbours' records into lanes, two fields at a time.
//!
//! A pair loop's lane form needs, for each field of a per-particle record (a velocity, a
//! position, the MUSCL slopes), one lane per neighbour: a transpose of the neighbours'
//! records. Lane by lane ([`Lane::from_fn`]) that is one scalar load and one insertion per
//! field and neighbour. Here two adjacent fields of four records are read as four 16-byte
//! loads and interleaved into two registers (`pair_of_four`): about half the
//! instructions, and bitwise the same lanes. Records of an odd number of fields read their
//! last field lane by lane.

use super::{Lane, Lanes, Real, Vector, LANES};

/// A record of [`Record::LEN`] values of type `E` laid out one after the other, with
/// nothing else in it, so that a slice of records is a slice of `E` ([`fields`]).
///
/// # Safety
/// The type must be `LEN` values of `E` in a row: `repr(C)` or `repr(transparent)` over
/// fields that are all `E` or arrays of `E`, of size `LEN * size_of::<E>()`.
pub unsafe trait Record<E>: Copy {
    /// Number of fields.
    const LEN: usize;
}

// SAFETY: `Vector` is `repr(transparent)` over `[E; D]`.
unsafe impl<const D: usize, E: Copy> Record<E> for Vector<D, E> {
    const LEN: usize = D;
}

/// The records `rows` as one slice of their fields, record after record.
#[inline(always)]
pub fn fields<E, R: Record<E>>(rows: &[R]) -> &[E] {
    assert_eq!(std::mem::size_of::<R>(), R::LEN * std::mem::size_of::<E>());
    // SAFETY: `R` is `LEN` values of `E` in a row (the `Record` contract, its size checked
    // above), so `rows` is `rows.len() * LEN` of them, with `E`'s alignment or more.
    unsafe { std::slice::from_raw_parts(rows.as_ptr().cast::<E>(), rows.len() * R::LEN) }
}

/// The fields of one record, in order, to write.
#[inline(always)]
pub fn fields_mut<E, R: Record<E>>(record: &mut R) -> &mut [E] {
    assert_eq!(std::mem::size_of::<R>(), R::LEN * std::mem::size_of::<E>());
    // SAFETY: as in `fields`, for one record borrowed mutably.
    unsafe { std::slice::from_raw_parts_mut((record as *mut R).cast::<E>(), R::LEN) }
}

/// Fields `c` and `c + 1` of the records `js` of `len` fields each in `flat`, one lane
/// per record: `(lane k = flat[js[k] len + c], lane k = flat[js[k] len + c + 1])`. On
/// x86-64 four 16-byte loads interleaved into two registers with AVX, which runs only on
/// the `avx2+fma` arithmetic path ([`crate::arch`], as every lane operation).
///
/// # Safety
/// `c + 1 < len` and `(js[k] + 1) len <= flat.len()` for every `k`.
#[inline(always)]
unsafe fn pair_of_four(flat: &[Real], len: usize, js: &[usize; LANES], c: usize) -> (Lanes, Lanes) {
    debug_assert!(c + 1 < len && js.iter().all(|&j| (j + 1) * len <= flat.len()));
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        crate::arch::check_lanes();
        let p = flat.as_ptr();
        // SAFETY: every read is of fields c and c + 1 of a record inside `flat` (the
        // function's contract); the intrinsics need AVX, and this runs only on the
        // `avx2+fma` path, on a CPU that has it (checked in debug builds above)
        let (lo, hi) = unsafe {
            let load = |k: usize| _mm_loadu_pd(p.add(js[k] * len + c));
            (
                // [a0 b0 | a2 b2] and [a1 b1 | a3 b3]
                _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(load(0)), load(2)),
                _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(load(1)), load(3)),
            )
        };
        // SAFETY: AVX, as above
        let (a, b) = unsafe { (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi)) };
        (Lanes(bytemuck::must_cast(a)), Lanes(bytemuck::must_cast(b)))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        // the same reads, bounds-checked
        let at = |k: usize, q: usize| flat[js[k] * len + q];
        (
            Lanes::from_fn(|k| at(k, c)),
            Lanes::from_fn(|k| at(k, c + 1)),
        )
    }
}

/// The records `js` of `rows` in lanes of `T` (`W` its width, [`super::Scalar::WIDTH`]):
/// `out[q]`, lane `k`, is field `q` of record `js[k]`, rounded to `T`. The same lanes as
/// `T::from_fn(|k| field q of record js[k])`.
#[inline(always)]
pub fn records<R: Record<Real>, T: Lane, const W: usize>(
    rows: &[R],
    js: &[usize; W],
    out: &mut [T],
) {
    flat_records(fields(rows), R::LEN, js, out)
}

/// [`records`] of records of `len` values each, stored one after the other in `flat`. A
/// group narrower than [`LANES`] (one `f32` pair, mixed precision's portable form) is
/// read value by value.
#[inline(always)]
pub fn flat_records<T: Lane, const W: usize>(
    flat: &[Real],
    len: usize,
    js: &[usize; W],
    out: &mut [T],
) {
    if W < LANES {
        assert!(out.len() == len && W == T::WIDTH);
        let recs: [&[Real]; W] = js.map(|j| &flat[j * len..(j + 1) * len]);
        for (q, o) in out.iter_mut().enumerate() {
            *o = T::from_fn(|k| recs[k][q]);
        }
    } else {
        flat_records_map(flat, len, js, out, |_, x| x)
    }
}

/// [`flat_records`] of lane groups (`W` a multiple of [`LANES`]) with `map(q, x)` applied
/// to each group of four lanes of field `q` in `f64`, before the rounding to `T`: the same
/// lanes as `T::from_fn(|k| map(q, field q of record js[k]))` with `map` lane-wise.
#[inline(always)]
pub fn flat_records_map<T: Lane, const W: usize>(
    flat: &[Real],
    len: usize,
    js: &[usize; W],
    out: &mut [T],
    map: impl Fn(usize, Lanes) -> Lanes,
) {
    let rows = flat.len() / len;
    assert!(
        out.len() == len
            && W == T::WIDTH
            && W.is_multiple_of(LANES)
            && js.iter().all(|&j| j < rows)
    );
    let quad = |h: usize| -> [usize; LANES] { std::array::from_fn(|k| js[h * LANES + k]) };
    let mut q = 0;
    while q + 1 < len {
        (out[q], out[q + 1]) = T::from_quads(
            #[inline(always)]
            |h| {
                // SAFETY: q + 1 < len, and every record js[k] is inside `flat` (asserted above)
                let (a, b) = unsafe { pair_of_four(flat, len, &quad(h), q) };
                (map(q, a), map(q + 1, b))
            },
        );
        q += 2;
    }
    if q < len {
        // the last field of an odd number, lane by lane
        out[q] = T::from_quads(
            #[inline(always)]
            |h| {
                let x = map(q, Lanes::from_fn(|k| flat[quad(h)[k] * len + q]));
                (x, x)
            },
        )
        .0;
    }
}

/// [`records`] of vectors (velocities, positions), as one vector of lanes.
#[inline(always)]
pub fn vectors<const D: usize, T: Lane, const W: usize>(
    rows: &[Vector<D>],
    js: &[usize; W],
) -> Vector<D, T> {
    let mut out = Vector([T::ZERO; D]);
    records(rows, js, &mut out.0);
    out
}

/// [`vectors`] of lane groups with `map` applied as in [`flat_records_map`].
#[inline(always)]
pub fn vectors_map<const D: usize, T: Lane, const W: usize>(
    rows: &[Vector<D>],
    js: &[usize; W],
    map: impl Fn(usize, Lanes) -> Lanes,
) -> Vector<D, T> {
    let mut out = Vector([T::ZERO; D]);
    flat_records_map(fields(rows), D, js, &mut out.0, map);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Lanes32, Scalar, LANES32};

    /// `records` gives bit for bit the lanes of `T::from_fn` of each field, with the map
    /// applied in `f64` before the rounding: records of even and odd length (1 to 3), in
    /// `f64` and `f32` lanes, over repeated and scattered indices.
    fn lanes_of_from_fn<const D: usize, T: Lane, const W: usize>() {
        let rows: Vec<Vector<D>> = (0..37)
            .map(|i| Vector(std::array::from_fn(|c| (i * 7 + c) as Real * 0.37 + 1e-9)))
            .collect();
        let mut js: [usize; W] = std::array::from_fn(|k| (k * 11 + 3) % 37);
        js[W - 1] = js[W - 2];
        let xi = Vector::<D>(std::array::from_fn(|c| 0.1 + c as Real / 3.0));
        let out: Vector<D, T> =
            vectors_map(&rows, &js, |c, xj| <Lanes as Scalar>::splat(xi[c]) - xj);
        let plain: Vector<D, T> = vectors(&rows, &js);
        for c in 0..D {
            let want = T::from_fn(|k| xi[c] - rows[js[k]][c]);
            let got = T::from_fn(|k| rows[js[k]][c]);
            for k in 0..W {
                assert_eq!(out[c].get(k).to_bits(), want.get(k).to_bits(), "{c} {k}");
                assert_eq!(plain[c].get(k).to_bits(), got.get(k).to_bits(), "{c} {k}");
            }
        }
    }

    #[test]
    fn records_are_the_lanes_of_from_fn() {
        crate::arch::with_lanes(|_| {
            lanes_of_from_fn::<1, Lanes, LANES>();
            lanes_of_from_fn::<2, Lanes, LANES>();
            lanes_of_from_fn::<3, Lanes, LANES>();
            lanes_of_from_fn::<1, Lanes32, LANES32>();
            lanes_of_from_fn::<2, Lanes32, LANES32>();
            lanes_of_from_fn::<3, Lanes32, LANES32>();
        });
    }

    /// One `f32` pair (mixed precision's portable form) is read value by value, with the
    /// values of lane `k` of the `f32` lanes: no lane operation, so on either path.
    #[test]
    fn one_f32_record_is_its_fields_rounded() {
        let rows: Vec<Vector<3>> = (0..5)
            .map(|i| Vector(std::array::from_fn(|c| (i * 3 + c) as Real / 7.0)))
            .collect();
        let v: Vector<3, f32> = vectors(&rows, &[3]);
        assert_eq!(v.0, rows[3].0.map(|x| x as f32));
    }

    #[test]
    #[should_panic]
    fn records_refuse_an_index_out_of_range() {
        let rows = vec![Vector([1.0, 2.0]); 3];
        let mut out = [<Lanes as Scalar>::ZERO; 2];
        records(&rows, &[0, 1, 2, 3], &mut out);
    }
}
