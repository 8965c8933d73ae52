//! Checkpoint files: the complete state of a run, to continue it bit for bit.
//!
//! Layout of `checkpoint.bin` (little endian):
//!
//! ```text
//! b"RDSPHCK1"
//! u64 n, then n bytes of JSON: the [`Meta`] (case, counters, file names, sizes) and,
//!                                from version 4, `"arithmetic"`: the [`Arithmetic`]
//!                                the file was written with
//! f64 x scalars: the [`Scalars`] (times, time step, loop state, body states)
//! f64 arrays: fluid x, v (D each), rho, p, mass, psi; u32 id; rates acc (D), drho, dpsi;
//!             boundary x, normal, v, a (D each);
//!             where `lists`, the positions the neighbour lists were built from:
//!             version 2: fluid and boundary positions (D f64 each); from version 3
//!             ([`BuiltAt`]): fluid offsets (D f32 each), boundary positions (D f64
//!             each), then the offsets' origin (D f64), the grid's cells (D u64) and
//!             the slack (f64)
//! u64 FNV-1a hash of every byte before it
//! ```
//!
//! Every floating-point number is stored as its bits, so a restored state is the saved one
//! exactly. The file is streamed to a temporary name as it is encoded, from the running
//! simulation's own arrays (writing one costs no memory), and renamed into place; the hash
//! catches a file cut short or corrupted: a checkpoint is either complete or rejected.
//!
//! The arithmetic path ([`crate::arch`]) of the process that wrote a checkpoint is
//! recorded in it, with the bits that path gives. [`decode`] refuses a checkpoint whose
//! bits differ from the ones of the process reading it, naming both paths: the resumed
//! run would not be the uninterrupted one bit for bit. Every path of this version gives
//! the same bits ([`crate::arch::BITS`]), so a checkpoint of one path resumes on any
//! other. Checkpoints of versions 1 to 3 carry no record and are read as before: they
//! were written by builds whose `mul_add` was fused where the build had FMA (the
//! workspace's default `target-cpu=native` build on any x86-64 CPU since 2013), the
//! bits of this version; one written by an older build without FMA resumes here with
//! fused `mul_add`, and drifts from the run it continues at round-off.

use crate::arch;
use crate::math::{Real, Vector};
use crate::neighbours::BuiltAt;
use crate::particles::Fluid;
use crate::scheme::Rate;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 8] = b"RDSPHCK1";

/// Format version this build writes (and the newest it reads). Version 4 has the same
/// layout as version 3, and the [`Arithmetic`] in the metadata: a build that reads
/// version 3 at most refuses it, rather than resuming it on arithmetic it cannot check.
pub const VERSION: u32 = 4;

/// The arithmetic a checkpoint was written with (from version 4).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct Arithmetic {
    /// The arithmetic path's name ([`crate::arch::Path::name`]), e.g. `"avx2+fma"`.
    pub simd: String,
    /// What its results are, bit for bit ([`crate::arch::Path::bits`]).
    pub bits: String,
}

impl Arithmetic {
    /// The arithmetic of this process ([`crate::arch::active`]).
    pub fn current() -> Self {
        let p = arch::active();
        Arithmetic {
            simd: p.name().into(),
            bits: p.bits().into(),
        }
    }

    /// Whether a run written with `self` continues bit for bit on `now`: an error naming
    /// both paths where their bits differ.
    pub fn check_resume_on(&self, now: &Arithmetic) -> Result<(), String> {
        if self.bits == now.bits {
            return Ok(());
        }
        Err(format!(
            "the checkpoint was written on the arithmetic path `{}` (bits `{}`), and this \
             process runs `{}` (bits `{}`): the resumed run would not continue it bit for \
             bit. Resume it with a build and CPU that run `{}`{}",
            self.simd,
            self.bits,
            now.simd,
            now.bits,
            self.simd,
            if self.simd == arch::Path::Portable.name() {
                format!(" (`{}=portable` forces it)", arch::ENV)
            } else {
                String::new()
            }
        ))
    }
}

/// The metadata as a file holds it: [`Meta`] and, from version 4, the [`Arithmetic`].
#[derive(Serialize)]
struct MetaOut<'a> {
    #[serde(flatten)]
    meta: &'a Meta,
    #[serde(skip_serializing_if = "Option::is_none")]
    arithmetic: Option<&'a Arithmetic>,
}

/// The part of the metadata JSON that is not [`Meta`].
#[derive(Deserialize)]
struct MetaIn {
    #[serde(default)]
    arithmetic: Option<Arithmetic>,
}

/// Everything of a checkpoint that is not a floating-point number.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Meta {
    /// Format version.
    pub version: u32,
    /// Space dimension.
    pub dimension: usize,
    /// The resolved case (TOML), as in `case.resolved.toml`.
    pub case: String,
    /// The case file's name, for messages.
    pub file: String,
    /// Steps taken.
    pub steps: u64,
    /// Fluid particles removed for leaving the domain.
    pub lost: u64,
    /// Times a fluid particle was put back from behind a wall surface (0 in older files).
    #[serde(default)]
    pub wall_returns: u64,
    /// Snapshots written.
    pub n_out: u64,
    /// File names of the snapshots listed in `particles.pvd`.
    pub pvd: Vec<String>,
    /// Size in bytes of each CSV file of the run when the checkpoint was taken.
    pub csv: Vec<(String, u64)>,
    /// Fluid particles.
    pub n_fluid: usize,
    /// Boundary particles.
    pub n_boundary: usize,
    /// Rigid bodies.
    pub n_bodies: usize,
    /// Whether the positions the neighbour lists were built from follow (from version 2): a
    /// resumed run then keeps the same lists and stays bitwise the uninterrupted one.
    #[serde(default)]
    pub lists: bool,
}

/// The floating-point scalars of a checkpoint, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scalars {
    /// Values.
    pub values: Vec<Real>,
}

/// The particle arrays of a checkpoint.
#[derive(Clone, Debug, Default)]
pub struct State<const D: usize> {
    /// Fluid particles.
    pub fluid: Fluid<D>,
    /// Rates of the last evaluation (the next step's first kick uses them).
    pub rates: Vec<Rate<D>>,
    /// Boundary positions (m).
    pub bx: Vec<Vector<D>>,
    /// Boundary normals.
    pub bnormal: Vec<Vector<D>>,
    /// Boundary velocities (m/s).
    pub bv: Vec<Vector<D>>,
    /// Boundary accelerations (m/s^2).
    pub ba: Vec<Vector<D>>,
    /// The positions the neighbour lists were built from (where `Meta::lists`).
    pub lists: Option<Lists<D>>,
}

/// The positions neighbour lists were built from, as a checkpoint holds them.
#[derive(Clone, Debug, PartialEq)]
pub enum Lists<const D: usize> {
    /// Version 2: fluid and boundary positions in `f64`.
    Exact(Vec<Vector<D>>, Vec<Vector<D>>),
    /// From version 3: what the lists keep.
    Stored(BuiltAt<D>),
}

/// The particle arrays of a checkpoint as it is written: borrowed from the running
/// simulation, so that writing one copies no array.
#[derive(Clone, Copy, Debug)]
pub struct StateRef<'a, const D: usize> {
    /// Fluid particles.
    pub fluid: &'a Fluid<D>,
    /// Rates of the last evaluation.
    pub rates: &'a [Rate<D>],
    /// Boundary positions (m).
    pub bx: &'a [Vector<D>],
    /// Boundary normals.
    pub bnormal: &'a [Vector<D>],
    /// Boundary velocities (m/s).
    pub bv: &'a [Vector<D>],
    /// Boundary accelerations (m/s^2).
    pub ba: &'a [Vector<D>],
    /// The positions the neighbour lists were built from.
    pub lists: Option<ListsRef<'a, D>>,
}

/// [`Lists`] as a checkpoint is written from them.
#[derive(Clone, Copy, Debug)]
pub enum ListsRef<'a, const D: usize> {
    /// Version 2 layout.
    Exact(&'a [Vector<D>], &'a [Vector<D>]),
    /// Version 3 layout.
    Stored(&'a BuiltAt<D>),
}

impl<const D: usize> State<D> {
    /// The state as [`encode`] reads it.
    pub fn view(&self) -> StateRef<'_, D> {
        StateRef {
            fluid: &self.fluid,
            rates: &self.rates,
            bx: &self.bx,
            bnormal: &self.bnormal,
            bv: &self.bv,
            ba: &self.ba,
            lists: self.lists.as_ref().map(|l| match l {
                Lists::Exact(x, bx) => ListsRef::Exact(x, bx),
                Lists::Stored(b) => ListsRef::Stored(b),
            }),
        }
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a of `bytes`, continued from the hash `h` of the bytes before them.
fn fnv1a_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_from(FNV_OFFSET, bytes)
}

/// A writer that hashes what goes through it.
struct Out<W: Write> {
    w: W,
    hash: u64,
}

impl<W: Write> Out<W> {
    fn bytes(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.hash = fnv1a_from(self.hash, b);
        self.w.write_all(b)
    }
    fn f64s(&mut self, v: impl IntoIterator<Item = Real>) -> std::io::Result<()> {
        v.into_iter()
            .try_for_each(|x| self.bytes(&x.to_bits().to_le_bytes()))
    }
    fn vecs<const D: usize>(&mut self, v: &[Vector<D>]) -> std::io::Result<()> {
        self.f64s(v.iter().flat_map(|x| x.0))
    }
}

/// Writes a checkpoint to `w` as it encodes it (no copy of the state in memory: a
/// checkpoint of a run is written at the run's own memory). From version 4, with this
/// process's [`Arithmetic::current`].
pub fn encode_to<const D: usize>(
    w: impl Write,
    meta: &Meta,
    scalars: &Scalars,
    s: &StateRef<'_, D>,
) -> std::io::Result<()> {
    let arithmetic = (meta.version >= 4).then(Arithmetic::current);
    encode_with(w, meta, arithmetic.as_ref(), scalars, s)
}

/// [`encode_to`] with the arithmetic record given (`None`: none, as before version 4).
fn encode_with<const D: usize>(
    w: impl Write,
    meta: &Meta,
    arithmetic: Option<&Arithmetic>,
    scalars: &Scalars,
    s: &StateRef<'_, D>,
) -> std::io::Result<()> {
    assert_eq!(
        meta.lists,
        s.lists.is_some(),
        "Meta::lists says whether they follow"
    );
    let json = serde_json::to_vec(&MetaOut { meta, arithmetic }).expect("metadata serialises");
    let mut o = Out {
        w,
        hash: FNV_OFFSET,
    };
    o.bytes(MAGIC)?;
    o.bytes(&(json.len() as u64).to_le_bytes())?;
    o.bytes(&json)?;
    o.bytes(&(scalars.values.len() as u64).to_le_bytes())?;
    o.f64s(scalars.values.iter().copied())?;
    let f = s.fluid;
    o.vecs(&f.x)?;
    o.vecs(&f.v)?;
    for a in [&f.rho, &f.p, &f.mass, &f.psi] {
        o.f64s(a.iter().copied())?;
    }
    for id in &f.id {
        o.bytes(&id.to_le_bytes())?;
    }
    o.f64s(s.rates.iter().flat_map(|r| r.acc.0))?;
    o.f64s(s.rates.iter().map(|r| r.drho))?;
    o.f64s(s.rates.iter().map(|r| r.dpsi))?;
    for a in [s.bx, s.bnormal, s.bv, s.ba] {
        o.vecs(a)?;
    }
    match s.lists {
        None => {}
        Some(ListsRef::Exact(x, bx)) => {
            assert!(meta.version <= 2, "the version 2 layout");
            assert_eq!((x.len(), bx.len()), (meta.n_fluid, meta.n_boundary));
            o.vecs(x)?;
            o.vecs(bx)?;
        }
        Some(ListsRef::Stored(b)) => {
            assert!(meta.version >= 3, "the version 3 layout");
            write_built_at(&mut o, b, meta)?;
        }
    }
    let h = o.hash;
    o.w.write_all(&h.to_le_bytes())?;
    o.w.flush()
}

/// The version 3 lists: fluid offsets, wall positions, origin, cells, slack.
fn write_built_at<W: Write, const D: usize>(
    o: &mut Out<W>,
    b: &BuiltAt<D>,
    meta: &Meta,
) -> std::io::Result<()> {
    {
        assert_eq!((b.x.len(), b.wall_x.len()), (meta.n_fluid, meta.n_boundary));
        for o32 in b.x.iter().flat_map(|x| x.0) {
            o.bytes(&o32.to_bits().to_le_bytes())?;
        }
        o.vecs(&b.wall_x)?;
        o.f64s(b.origin.0)?;
        for n in b.dims {
            o.bytes(&(n as u64).to_le_bytes())?;
        }
        o.f64s([b.slack])?;
    }
    Ok(())
}

/// Encodes a checkpoint in memory ([`encode_to`] into a buffer).
pub fn encode<const D: usize>(meta: &Meta, scalars: &Scalars, s: &StateRef<'_, D>) -> Vec<u8> {
    let mut bytes = Vec::new();
    encode_to(&mut bytes, meta, scalars, s).expect("writing to memory does not fail");
    bytes
}

struct In<'a> {
    b: &'a [u8],
    at: usize,
}
impl In<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or("cut short")?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64s(&mut self, n: usize) -> Result<Vec<Real>, String> {
        let bytes = self.take(n.checked_mul(8).ok_or("size overflow")?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
            .collect())
    }
    fn vecs<const D: usize>(&mut self, n: usize) -> Result<Vec<Vector<D>>, String> {
        let flat = self.f64s(n.checked_mul(D).ok_or("size overflow")?)?;
        Ok(flat.chunks_exact(D).map(Vector::from_slice).collect())
    }
    fn built_at<const D: usize>(&mut self, nf: usize, nb: usize) -> Result<BuiltAt<D>, String> {
        let bytes = self.take(nf.checked_mul(4 * D).ok_or("size overflow")?)?;
        let x = bytes
            .chunks_exact(4 * D)
            .map(|c| {
                Vector(std::array::from_fn(|k| {
                    f32::from_bits(u32::from_le_bytes(
                        c[4 * k..4 * k + 4].try_into().expect("4 bytes"),
                    ))
                }))
            })
            .collect();
        let wall_x = self.vecs(nb)?;
        let origin = Vector::from_slice(&self.f64s(D)?);
        let mut dims = [0; D];
        for n in &mut dims {
            *n = usize::try_from(self.u64()?).map_err(|_| "grid size overflow")?;
        }
        let slack = self.f64s(1)?[0];
        Ok(BuiltAt {
            x,
            origin,
            dims,
            slack,
            wall_x,
        })
    }
}

/// Reads only the metadata (to know the dimension before decoding the rest).
pub fn decode_meta(bytes: &[u8]) -> Result<Meta, String> {
    Ok(decode_meta_and_arithmetic(bytes)?.0)
}

/// The arithmetic a checkpoint was written with (`None` before version 4).
pub fn decode_arithmetic(bytes: &[u8]) -> Result<Option<Arithmetic>, String> {
    Ok(decode_meta_and_arithmetic(bytes)?.1)
}

fn decode_meta_and_arithmetic(bytes: &[u8]) -> Result<(Meta, Option<Arithmetic>), String> {
    check_hash(bytes)?;
    let mut r = In { b: bytes, at: 8 };
    let n = r.u64()? as usize;
    let json = r.take(n)?;
    let meta: Meta = serde_json::from_slice(json).map_err(|e| format!("metadata: {e}"))?;
    let rest: MetaIn = serde_json::from_slice(json).map_err(|e| format!("metadata: {e}"))?;
    Ok((meta, rest.arithmetic))
}

fn check_hash(bytes: &[u8]) -> Result<(), String> {
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err("not an rdsph checkpoint".into());
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let h = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(body) != h {
        return Err("checksum mismatch: the file is incomplete or corrupted".into());
    }
    Ok(())
}

/// Decodes a checkpoint of dimension `D`, to resume it in this process: refused where
/// it was written with arithmetic of other bits ([`Arithmetic::check_resume_on`]).
pub fn decode<const D: usize>(bytes: &[u8]) -> Result<(Meta, Scalars, State<D>), String> {
    let (meta, arithmetic) = decode_meta_and_arithmetic(bytes)?;
    if meta.dimension != D {
        return Err(format!("a {}-D checkpoint read as {D}-D", meta.dimension));
    }
    if meta.version > VERSION {
        return Err(format!(
            "format version {} is newer than this build of rdsph reads ({VERSION})",
            meta.version
        ));
    }
    match arithmetic {
        Some(a) => a.check_resume_on(&Arithmetic::current())?,
        None if meta.version >= 4 => return Err("metadata: no arithmetic record".into()),
        None => {}
    }
    let mut r = In { b: bytes, at: 8 };
    let n = r.u64()? as usize;
    r.take(n)?;
    let ns = r.u64()? as usize;
    let scalars = Scalars {
        values: r.f64s(ns)?,
    };
    let (nf, nb) = (meta.n_fluid, meta.n_boundary);
    let mut f = Fluid::<D> {
        x: r.vecs(nf)?,
        v: r.vecs(nf)?,
        rho: r.f64s(nf)?,
        p: r.f64s(nf)?,
        mass: r.f64s(nf)?,
        psi: r.f64s(nf)?,
        id: Vec::with_capacity(nf),
    };
    let ids = r.take(nf.checked_mul(4).ok_or("size overflow")?)?;
    f.id = ids
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect();
    let acc = r.vecs::<D>(nf)?;
    let drho = r.f64s(nf)?;
    let dpsi = r.f64s(nf)?;
    let rates = (0..nf)
        .map(|i| Rate {
            acc: acc[i],
            drho: drho[i],
            dpsi: dpsi[i],
        })
        .collect();
    let state = State {
        fluid: f,
        rates,
        bx: r.vecs(nb)?,
        bnormal: r.vecs(nb)?,
        bv: r.vecs(nb)?,
        ba: r.vecs(nb)?,
        lists: match (meta.lists, meta.version) {
            (false, _) => None,
            (true, ..=2) => Some(Lists::Exact(r.vecs(nf)?, r.vecs(nb)?)),
            (true, _) => Some(Lists::Stored(r.built_at(nf, nb)?)),
        },
    };
    if r.at != bytes.len() - 8 {
        return Err("trailing bytes".into());
    }
    Ok((meta, scalars, state))
}

/// Reads `path`, with the path in the error.
pub fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes a checkpoint to `path` atomically (temporary file, then rename), streamed.
pub fn write<const D: usize>(
    path: &Path,
    meta: &Meta,
    scalars: &Scalars,
    s: &StateRef<'_, D>,
) -> std::io::Result<()> {
    super::vtk::write_atomic_with(path, |w| encode_to(w, meta, scalars, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Meta, Scalars, State<2>) {
        let mut fluid = Fluid::default();
        for k in 0..5 {
            let x = k as Real * 0.1 + 1.0 / 3.0;
            fluid.push(
                Vector([x, -x]),
                Vector([x * 1e-3, 7.0]),
                1000.0 + x,
                x,
                0.01,
            );
            fluid.psi[k] = -x / 7.0;
        }
        let rates = (0..5)
            .map(|k| Rate {
                acc: Vector([k as Real, Real::MIN_POSITIVE]),
                drho: -(k as Real) / 3.0,
                dpsi: 1e300,
            })
            .collect();
        let meta = Meta {
            version: VERSION,
            dimension: 2,
            case: "name = \"x\"\n".into(),
            file: "x.toml".into(),
            steps: 42,
            lost: 1,
            wall_returns: 7,
            n_out: 3,
            pvd: vec!["particles_000000.vtu".into()],
            csv: vec![("probes.csv".into(), 123)],
            n_fluid: 5,
            n_boundary: 2,
            n_bodies: 0,
            lists: true,
        };
        let s = State {
            fluid,
            rates,
            bx: vec![Vector([0.1, 0.2]), Vector([0.3, 0.4])],
            bnormal: vec![Vector([0.0, 1.0]); 2],
            bv: vec![Vector::zero(); 2],
            ba: vec![Vector([-9.81, 0.1 / 3.0]); 2],
            lists: Some(Lists::Stored(BuiltAt {
                x: (0..5).map(|k| Vector([k as f32 / 3.0, 1e-38])).collect(),
                origin: Vector([-0.1, 1e-300]),
                dims: [17, 3],
                slack: 1.0 / 3.0 * 1e-8,
                wall_x: vec![Vector([0.1, 0.2 + 1e-17]), Vector([0.3, 0.4])],
            })),
        };
        (
            meta,
            Scalars {
                values: vec![0.1 / 3.0, Real::NAN, -0.0],
            },
            s,
        )
    }

    #[test]
    fn round_trip_is_bitwise() {
        let (m, sc, s) = sample();
        let bytes = encode(&m, &sc, &s.view());
        let (m2, sc2, s2) = decode::<2>(&bytes).unwrap();
        assert_eq!(m, m2);
        let bits = |v: &[Real]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&sc.values), bits(&sc2.values));
        assert_eq!(s.fluid.x, s2.fluid.x);
        assert_eq!(s.fluid.psi, s2.fluid.psi);
        assert_eq!(s.fluid.id, s2.fluid.id);
        assert_eq!(s.rates[3].drho.to_bits(), s2.rates[3].drho.to_bits());
        assert_eq!(s.ba, s2.ba);
        assert_eq!(s.lists, s2.lists);
        // the same state encodes to the same bytes
        assert_eq!(bytes, encode(&m2, &sc2, &s2.view()));
    }

    /// A version 2 checkpoint (the lists' positions in `f64`) reads back as such.
    #[test]
    fn version_2_lists_round_trip() {
        let (mut m, sc, mut s) = sample();
        m.version = 2;
        s.lists = Some(Lists::Exact(
            (0..5).map(|k| Vector([k as Real / 3.0, 1e-300])).collect(),
            vec![Vector([0.1, 0.2 + 1e-17]), Vector([0.3, 0.4])],
        ));
        let bytes = encode(&m, &sc, &s.view());
        let (m2, _, s2) = decode::<2>(&bytes).unwrap();
        assert_eq!(m, m2);
        assert_eq!(s.lists, s2.lists);
        assert_eq!(bytes, encode(&m2, &sc, &s2.view()));
    }

    /// A checkpoint without the lists' positions (version 1, before Verlet lists) reads
    /// back without them.
    #[test]
    fn checkpoint_without_lists_round_trips() {
        let (mut m, sc, mut s) = sample();
        m.version = 1;
        m.lists = false;
        s.lists = None;
        let (m2, _, s2) = decode::<2>(&encode(&m, &sc, &s.view())).unwrap();
        assert_eq!(m, m2);
        assert!(s2.lists.is_none());
        assert_eq!(s.fluid.x, s2.fluid.x);
    }

    /// A checkpoint records the arithmetic it was written with; one of other bits is
    /// refused, naming both paths; one of the same bits on another path is read.
    #[test]
    fn checkpoints_record_their_arithmetic_and_refuse_other_bits() {
        let (m, sc, s) = sample();
        let bytes = encode(&m, &sc, &s.view());
        assert_eq!(
            decode_arithmetic(&bytes).unwrap(),
            Some(Arithmetic::current())
        );
        let with = |a: &Arithmetic| {
            let mut b = Vec::new();
            encode_with(&mut b, &m, Some(a), &sc, &s.view()).unwrap();
            b
        };
        for p in arch::Path::ALL {
            let a = Arithmetic {
                simd: p.name().into(),
                bits: p.bits().into(),
            };
            let (m2, _, s2) = decode::<2>(&with(&a)).unwrap();
            assert_eq!((m2, s2.fluid.x), (m.clone(), s.fluid.x.clone()));
        }
        let other = Arithmetic {
            simd: "unfused".into(),
            bits: "ieee754".into(),
        };
        let e = decode::<2>(&with(&other)).unwrap_err();
        let now = arch::active().name();
        assert!(
            e.contains("`unfused`") && e.contains(&format!("`{now}`")) && e.contains("bit for bit"),
            "{e}"
        );
        // version 4 without the record is malformed
        let mut b = Vec::new();
        encode_with(&mut b, &m, None, &sc, &s.view()).unwrap();
        assert!(decode::<2>(&b).unwrap_err().contains("arithmetic"));
    }

    /// A version 3 checkpoint (no arithmetic record) is read, and written back as it was.
    #[test]
    fn version_3_checkpoints_without_arithmetic_are_read() {
        let (mut m, sc, s) = sample();
        m.version = 3;
        let bytes = encode(&m, &sc, &s.view());
        assert_eq!(decode_arithmetic(&bytes).unwrap(), None);
        let (m2, _, s2) = decode::<2>(&bytes).unwrap();
        assert_eq!(m, m2);
        assert_eq!(s.lists, s2.lists);
        assert_eq!(bytes, encode(&m2, &sc, &s2.view()));
    }

    #[test]
    fn truncated_or_corrupted_files_are_rejected() {
        let (m, sc, s) = sample();
        let bytes = encode(&m, &sc, &s.view());
        for cut in [0, 7, 8, 20, bytes.len() / 2, bytes.len() - 1] {
            assert!(decode::<2>(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut bad = bytes.clone();
        bad[100] ^= 1;
        let e = decode::<2>(&bad).unwrap_err();
        assert!(e.contains("checksum"), "{e}");
        assert!(decode::<3>(&bytes).unwrap_err().contains("2-D"));
    }
}
