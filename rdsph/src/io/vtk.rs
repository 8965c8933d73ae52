//! XML VTK output (`.vtu` unstructured grids with raw binary appended data, `.pvd`
//! collections) that ParaView opens, and a reader for the files this module writes.
//!
//! Each particle is a `VTK_VERTEX` cell. Point data are `Float32` (scalars and 3-component
//! vectors; 2-D vectors get `z = 0`) or `UInt8`/`Int32` for integer fields. The header type
//! is `UInt64`: every appended block starts with its byte count as a little-endian `u64`.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

/// Values of one point-data array.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Scalars or vectors of `f32` with `components` per point.
    F32 {
        /// Components per point (1 or 3).
        components: usize,
        /// `components * npoints` values.
        data: Vec<f32>,
    },
    /// One byte per point.
    U8(Vec<u8>),
    /// One `i32` per point.
    I32(Vec<i32>),
}

/// Element type and components per point of a point-data array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `f32` with this many components per point (1 or 3).
    F32(usize),
    /// One byte per point.
    U8,
    /// One `i32` per point.
    I32,
}

impl Kind {
    fn vtk_type(self) -> &'static str {
        match self {
            Kind::F32(_) => "Float32",
            Kind::U8 => "UInt8",
            Kind::I32 => "Int32",
        }
    }
    fn components(self) -> usize {
        match self {
            Kind::F32(c) => c,
            _ => 1,
        }
    }
    /// Bytes per point.
    fn bytes(self) -> usize {
        match self {
            Kind::F32(c) => 4 * c,
            Kind::U8 => 1,
            Kind::I32 => 4,
        }
    }
}

impl Values {
    /// Element type and components per point.
    pub fn kind(&self) -> Kind {
        match self {
            Values::F32 { components, .. } => Kind::F32(*components),
            Values::U8(_) => Kind::U8,
            Values::I32(_) => Kind::I32,
        }
    }
    /// The value of component `c` at point `k`, as `f64`.
    pub fn get(&self, k: usize, c: usize) -> f64 {
        match self {
            Values::F32 { components, data } => data[k * components + c] as f64,
            Values::U8(d) => d[k] as f64,
            Values::I32(d) => d[k] as f64,
        }
    }
}

/// One snapshot: points (3 components each) and named point data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// Point coordinates, 3 per point.
    pub points: Vec<f32>,
    /// Named point-data arrays.
    pub fields: Vec<(String, Values)>,
}

impl Snapshot {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len() / 3
    }
    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
    /// The array called `name`.
    pub fn field(&self, name: &str) -> Option<&Values> {
        self.fields.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

/// What [`write_vtu`] writes: the names and kinds of the point-data arrays up front (their
/// offsets in the file follow from them), then each array, and the points, only when it
/// is written. A source that makes its arrays on demand ([`crate::simulation::SnapshotView`])
/// so holds one array at a time instead of a whole [`Snapshot`].
pub trait PointData {
    /// Number of points.
    fn len(&self) -> usize;
    /// True when there are no points.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Name and kind of each point-data array, in file order.
    fn layout(&self) -> Vec<(String, Kind)>;
    /// Calls `f` with point-data array `k` (of the kind [`PointData::layout`] gives).
    fn with_array(&self, k: usize, f: &mut dyn FnMut(&Values) -> io::Result<()>) -> io::Result<()>;
    /// Calls `f` with the point coordinates, 3 per point.
    fn with_points(&self, f: &mut dyn FnMut(&[f32]) -> io::Result<()>) -> io::Result<()>;
}

impl PointData for Snapshot {
    fn len(&self) -> usize {
        Snapshot::len(self)
    }
    fn layout(&self) -> Vec<(String, Kind)> {
        self.fields
            .iter()
            .map(|(n, v)| (n.clone(), v.kind()))
            .collect()
    }
    fn with_array(&self, k: usize, f: &mut dyn FnMut(&Values) -> io::Result<()>) -> io::Result<()> {
        f(&self.fields[k].1)
    }
    fn with_points(&self, f: &mut dyn FnMut(&[f32]) -> io::Result<()>) -> io::Result<()> {
        f(&self.points)
    }
}

/// One appended block of a `.vtu` file: its bytes are written straight from the arrays.
enum Block<'a> {
    /// Little-endian `f32`s.
    F32(&'a [f32]),
    /// Little-endian `i32`s.
    I32(&'a [i32]),
    /// Bytes.
    U8(&'a [u8]),
    /// `from, from + 1, ..., from + n - 1` as `Int32` (the cells' connectivity and
    /// offsets).
    Count { from: i32, n: usize },
    /// `n` bytes of `byte` (the cell types).
    Repeat { byte: u8, n: usize },
}

impl<'a> Block<'a> {
    /// The block of a point-data array.
    fn of(v: &'a Values) -> Self {
        match v {
            Values::F32 { data, .. } => Block::F32(data),
            Values::I32(d) => Block::I32(d),
            Values::U8(d) => Block::U8(d),
        }
    }

    fn len(&self) -> usize {
        match self {
            Block::F32(d) => 4 * d.len(),
            Block::I32(d) => 4 * d.len(),
            Block::U8(d) => d.len(),
            Block::Count { n, .. } => 4 * n,
            Block::Repeat { n, .. } => *n,
        }
    }

    fn write_to(&self, w: &mut impl io::Write) -> io::Result<()> {
        w.write_all(&(self.len() as u64).to_le_bytes())?;
        match self {
            Block::F32(d) => d.iter().try_for_each(|v| w.write_all(&v.to_le_bytes())),
            Block::I32(d) => d.iter().try_for_each(|v| w.write_all(&v.to_le_bytes())),
            Block::U8(d) => w.write_all(d),
            Block::Count { from, n } => {
                (0..*n as i32).try_for_each(|k| w.write_all(&(from + k).to_le_bytes()))
            }
            Block::Repeat { byte, n } => w.write_all(&vec![*byte; *n]),
        }
    }
}

/// Writes a snapshot as a `.vtu` file to `w`, each array straight from `d` as it comes (no
/// copy of the snapshot in memory). An array whose length is not the layout's for
/// [`PointData::len`] points is an `InvalidData` error, not a corrupt file.
pub fn write_vtu(w: &mut impl io::Write, d: &(impl PointData + ?Sized)) -> io::Result<()> {
    let n = d.len();
    let layout = d.layout();
    // the appended blocks in file order: point data, points, cells (connectivity,
    // offsets, types)
    let cells = [4 * n, 4 * n, n];
    let lengths = layout.iter().map(|(_, k)| n * k.bytes());
    let offsets: Vec<usize> = lengths
        .chain([12 * n])
        .chain(cells)
        .scan(0, |off, len| {
            let at = *off;
            *off += 8 + len;
            Some(at)
        })
        .collect();
    let mut xml = String::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    xml.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    xml.push_str("      <PointData>\n");
    for ((name, kind), off) in layout.iter().zip(&offsets) {
        let _ = writeln!(
            xml,
            "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>",
            kind.vtk_type(),
            name,
            kind.components(),
            off
        );
    }
    let k = layout.len();
    xml.push_str("      </PointData>\n      <Points>\n");
    let _ = writeln!(xml, "        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/>", offsets[k]);
    xml.push_str("      </Points>\n      <Cells>\n");
    for (c, (name, ty)) in [
        ("connectivity", "Int32"),
        ("offsets", "Int32"),
        ("types", "UInt8"),
    ]
    .into_iter()
    .enumerate()
    {
        let _ = writeln!(
            xml,
            "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"appended\" offset=\"{}\"/>",
            offsets[k + 1 + c]
        );
    }
    xml.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    xml.push_str("  <AppendedData encoding=\"raw\">\n_");
    w.write_all(xml.as_bytes())?;
    let mut write = |b: Block, expected: usize, name: &str| {
        if b.len() != expected {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "array {name}: {} bytes where {n} points take {expected}",
                    b.len()
                ),
            ));
        }
        b.write_to(w)
    };
    for (a, (name, kind)) in layout.iter().enumerate() {
        d.with_array(a, &mut |v| {
            if v.kind() != *kind {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!(
                        "array {name}: {:?} where the layout says {kind:?}",
                        v.kind()
                    ),
                ));
            }
            write(Block::of(v), n * kind.bytes(), name)
        })?;
    }
    d.with_points(&mut |p| write(Block::F32(p), 12 * n, "Points"))?;
    Block::Count { from: 0, n }.write_to(w)?; // connectivity
    Block::Count { from: 1, n }.write_to(w)?; // offsets
    Block::Repeat { byte: 1, n }.write_to(w)?; // types: VTK_VERTEX
    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
}

/// Serialises a snapshot as a `.vtu` file in memory ([`write_vtu`] into a buffer).
pub fn encode_vtu(s: &Snapshot) -> Vec<u8> {
    let mut out = Vec::new();
    write_vtu(&mut out, s).expect("writing to memory does not fail");
    out
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!("{name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(&tag[start..end])
}

/// Parses a `.vtu` written by [`encode_vtu`].
pub fn decode_vtu(bytes: &[u8]) -> Result<Snapshot, String> {
    let marker = b"<AppendedData encoding=\"raw\">";
    let mpos = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or("no raw appended data")?;
    let head = std::str::from_utf8(&bytes[..mpos]).map_err(|_| "header is not UTF-8")?;
    let us = bytes[mpos..]
        .iter()
        .position(|&b| b == b'_')
        .ok_or("no '_' before the appended data")?
        + mpos
        + 1;
    let data = &bytes[us..];
    let block = |off: usize| -> Result<&[u8], String> {
        let len_bytes = data.get(off..off + 8).ok_or("truncated block header")?;
        let len = u64::from_le_bytes(len_bytes.try_into().unwrap()) as usize;
        data.get(off + 8..off + 8 + len)
            .ok_or_else(|| "truncated block".to_string())
    };
    let mut snap = Snapshot::default();
    let in_points = head.find("<Points>").ok_or("no <Points>")?;
    for (pos, _) in head.match_indices("<DataArray") {
        let end = head[pos..].find("/>").ok_or("unterminated DataArray")? + pos;
        let tag = &head[pos..end];
        let name = attr(tag, "Name").ok_or("DataArray without Name")?;
        let ty = attr(tag, "type").ok_or("DataArray without type")?;
        let off: usize = attr(tag, "offset")
            .ok_or("DataArray without offset")?
            .parse()
            .map_err(|_| "bad offset")?;
        let comps: usize = attr(tag, "NumberOfComponents")
            .unwrap_or("1")
            .parse()
            .map_err(|_| "bad NumberOfComponents")?;
        let b = block(off)?;
        if name == "Points" {
            snap.points = b
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect();
            continue;
        }
        if pos > in_points {
            continue; // cells
        }
        let v = match ty {
            "Float32" => Values::F32 {
                components: comps,
                data: b
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
            },
            "UInt8" => Values::U8(b.to_vec()),
            "Int32" => Values::I32(
                b.chunks_exact(4)
                    .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
                    .collect(),
            ),
            t => return Err(format!("unsupported type {t}")),
        };
        snap.fields.push((name.to_string(), v));
    }
    Ok(snap)
}

/// Reads a `.vtu` file written by this module.
pub fn read_vtu(path: &Path) -> Result<Snapshot, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    decode_vtu(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// A `.pvd` collection listing `(time, file name)` pairs.
pub fn encode_pvd(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:.9e}\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// Parses a `.pvd` written by [`encode_pvd`] into `(time, file)` pairs.
pub fn decode_pvd(text: &str) -> Result<Vec<(f64, String)>, String> {
    let mut out = Vec::new();
    for (pos, _) in text.match_indices("<DataSet") {
        let end = text[pos..].find("/>").ok_or("unterminated DataSet")? + pos;
        let tag = &text[pos..end];
        let t: f64 = attr(tag, "timestep")
            .ok_or("DataSet without timestep")?
            .parse()
            .map_err(|_| "bad timestep")?;
        let f = attr(tag, "file").ok_or("DataSet without file")?;
        out.push((t, f.to_string()));
    }
    Ok(out)
}

/// Writes `bytes` to `path` through a temporary file and a rename, so that a reader (or an
/// interrupted run) never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| io::Write::write_all(w, bytes))
}

/// [`write_atomic`] for a file that `write` streams into (buffered), so that it need not
/// be held in memory whole.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<std::fs::File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    let mut w = io::BufWriter::with_capacity(1 << 16, std::fs::File::create(&tmp)?);
    let written = write(&mut w).and_then(|()| io::Write::flush(&mut w));
    drop(w);
    if let Err(e) = written {
        // the file at `path`, if any, is untouched; the partial one is not left behind
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A write that fails leaves the previous file as it was and no temporary file.
    #[test]
    fn failed_atomic_write_keeps_the_previous_file() {
        let dir = std::env::temp_dir().join(format!("rdsph_atomic_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.bin");
        write_atomic(&path, b"old").unwrap();
        let e = write_atomic_with(&path, |w| {
            io::Write::write_all(w, b"partial")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert!(!dir.join("f.bin.tmp").exists());
        write_atomic_with(&path, |w| io::Write::write_all(w, b"new")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Point data made on demand (each array doubled as it is asked for), optionally with
    /// one array a point short.
    struct OnDemand {
        short: bool,
    }

    impl PointData for OnDemand {
        fn len(&self) -> usize {
            2
        }
        fn layout(&self) -> Vec<(String, Kind)> {
            vec![("a".into(), Kind::F32(1)), ("id".into(), Kind::I32)]
        }
        fn with_array(
            &self,
            k: usize,
            f: &mut dyn FnMut(&Values) -> io::Result<()>,
        ) -> io::Result<()> {
            match k {
                0 => f(&Values::F32 {
                    components: 1,
                    data: [1.0, 2.0].iter().map(|v| 2.0 * v).collect(),
                }),
                _ => f(&Values::I32(if self.short { vec![3] } else { vec![3, 4] })),
            }
        }
        fn with_points(&self, f: &mut dyn FnMut(&[f32]) -> io::Result<()>) -> io::Result<()> {
            f(&[0.0, 1.0, 0.0, 2.0, 3.0, 0.0])
        }
    }

    /// Arrays made as they are written give the file of the same arrays in memory; an
    /// array of the wrong length is an error that names it, not a corrupt file.
    #[test]
    fn on_demand_arrays_write_the_same_file() {
        let s = Snapshot {
            points: vec![0.0, 1.0, 0.0, 2.0, 3.0, 0.0],
            fields: vec![
                (
                    "a".into(),
                    Values::F32 {
                        components: 1,
                        data: vec![2.0, 4.0],
                    },
                ),
                ("id".into(), Values::I32(vec![3, 4])),
            ],
        };
        let mut streamed = Vec::new();
        write_vtu(&mut streamed, &OnDemand { short: false }).unwrap();
        assert_eq!(streamed, encode_vtu(&s));
        let e = write_vtu(&mut Vec::new(), &OnDemand { short: true }).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("array id"), "{e}");
    }

    #[test]
    fn vtu_round_trip() {
        let s = Snapshot {
            points: vec![0.0, 1.0, 0.0, 2.0, 3.0, 0.5],
            fields: vec![
                (
                    "pressure".into(),
                    Values::F32 {
                        components: 1,
                        data: vec![1.5, -2.0],
                    },
                ),
                (
                    "velocity".into(),
                    Values::F32 {
                        components: 3,
                        data: vec![1.0, 2.0, 0.0, 3.0, 4.0, 0.0],
                    },
                ),
                ("kind".into(), Values::U8(vec![0, 1])),
                ("id".into(), Values::I32(vec![7, 9])),
            ],
        };
        let back = decode_vtu(&encode_vtu(&s)).unwrap();
        assert_eq!(back, s);
        let pvd = encode_pvd(&[(0.0, "a.vtu".into()), (0.125, "b.vtu".into())]);
        assert_eq!(
            decode_pvd(&pvd).unwrap(),
            vec![(0.0, "a.vtu".into()), (0.125, "b.vtu".into())]
        );
    }
}
