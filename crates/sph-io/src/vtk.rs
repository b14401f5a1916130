//! VTK XML output: `.vtu` particle snapshots and `.pvd` time-series collections.
//!
//! Layout (docs/output.md, rust-ecosystem §4/§4a adapted to UnstructuredGrid): one
//! `VTK_VERTEX` cell per particle, every array stored as raw appended binary,
//! little-endian, `header_type="UInt64"`. Each appended block is a u64 byte count followed by
//! the bytes; a `DataArray`'s `offset` counts from the byte after the `_` marker and includes
//! the 8-byte counts of the blocks before it.

use crate::{IoError, atomic_write};
use sph_core::{Dim, Dimension, Vector};
use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

/// VTK cell type code of a single vertex (`VTK_VERTEX`).
pub const VTK_VERTEX: u8 = 1;

/// One point-data array of a snapshot: `components` (1 = scalar, 3 = vector) `f64` values
/// per particle, interleaved (`x0 y0 z0 x1 y1 z1 ...` for vectors).
#[derive(Debug, Clone, PartialEq)]
pub struct Field<'a> {
    name: Cow<'a, str>,
    components: usize,
    data: Cow<'a, [f64]>,
}

impl<'a> Field<'a> {
    /// A field from raw interleaved data. `components` must be 1 or 3 (VTK vectors are always
    /// 3-D; pad with zeros, or use [`Field::vector`]).
    pub fn new(
        name: impl Into<Cow<'a, str>>,
        components: usize,
        data: impl Into<Cow<'a, [f64]>>,
    ) -> Result<Self, IoError> {
        let name = name.into();
        if components != 1 && components != 3 {
            return Err(IoError::invalid(
                format!("field `{name}`.components"),
                format!("{components}; allowed: 1 (scalar) or 3 (vector)"),
            ));
        }
        let data = data.into();
        if data.len() % components != 0 {
            return Err(IoError::invalid(
                format!("field `{name}`.data"),
                format!(
                    "length {} is not a multiple of {components} components",
                    data.len()
                ),
            ));
        }
        Ok(Self {
            name,
            components,
            data,
        })
    }

    /// A scalar field borrowing `data` (one value per particle).
    pub fn scalar(name: impl Into<Cow<'a, str>>, data: &'a [f64]) -> Self {
        Self {
            name: name.into(),
            components: 1,
            data: Cow::Borrowed(data),
        }
    }

    /// A vector field from D-vectors, padded with zeros to 3 components (VTK vectors are 3-D).
    pub fn vector<const D: usize>(name: impl Into<Cow<'a, str>>, data: &[Vector<D>]) -> Self
    where
        Dim<D>: Dimension<D>,
    {
        Self {
            name: name.into(),
            components: 3,
            data: Cow::Owned(pad3(data)),
        }
    }

    /// A scalar field from integers (ids, material indices), converted to `f64`.
    ///
    /// Errors if a value is above 2^53, where the conversion would silently round.
    pub fn from_integers<T>(name: impl Into<Cow<'a, str>>, data: &[T]) -> Result<Self, IoError>
    where
        T: Copy + Into<u64>,
    {
        let name = name.into();
        const EXACT: u64 = 1 << 53;
        let mut out = Vec::with_capacity(data.len());
        for (i, &v) in data.iter().enumerate() {
            let v: u64 = v.into();
            if v > EXACT {
                return Err(IoError::invalid(
                    format!("field `{name}`[{i}]"),
                    format!("{v} exceeds 2^53 and cannot be stored exactly as Float64"),
                ));
            }
            out.push(v as f64);
        }
        Ok(Self {
            name,
            components: 1,
            data: Cow::Owned(out),
        })
    }

    /// The array name shown in ParaView.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Values per particle (1 or 3).
    pub fn components(&self) -> usize {
        self.components
    }

    /// The interleaved values.
    pub fn data(&self) -> &[f64] {
        &self.data
    }
}

/// Flatten D-vectors into 3 components each, padding with zeros (VTK points are 3-D).
fn pad3<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(3 * v.len());
    for p in v {
        for k in 0..3 {
            out.push(if k < D { p[k] } else { 0.0 });
        }
    }
    out
}

/// Escape the five XML special characters for use inside an attribute value.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Inverse of [`xml_escape`].
pub(crate) fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// The value of attribute `name` in one XML tag's text (`<DataSet a="1" b="x"/>`), unescaped.
pub(crate) fn xml_attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(xml_unescape(&tag[start..start + len]))
}

/// Write a `.vtu` snapshot of `positions` with point-data `fields` (atomically).
///
/// Positions are padded with zeros to 3 components for D < 3. Every field must have
/// `components × positions.len()` values and a unique, non-empty name.
///
/// ```
/// use sph_core::Vector;
/// use sph_io::{Field, write_vtu};
/// let dir = std::env::temp_dir().join(format!("sph-io-doc-vtu-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let pos = vec![Vector::<2>::new(0.0, 0.0), Vector::<2>::new(1.0, 0.5)];
/// let vel = vec![Vector::<2>::new(1.0, 0.0), Vector::<2>::new(0.0, -1.0)];
/// let rho = [1.0, 1.25];
/// write_vtu(dir.join("s.vtu"), &pos, &[Field::scalar("rho", &rho), Field::vector("v", &vel)])
///     .unwrap();
/// let text = std::fs::read(dir.join("s.vtu")).unwrap();
/// assert!(text.starts_with(b"<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\""));
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_vtu<const D: usize>(
    path: impl AsRef<Path>,
    positions: &[Vector<D>],
    fields: &[Field<'_>],
) -> Result<(), IoError>
where
    Dim<D>: Dimension<D>,
{
    let n = positions.len();
    for (k, f) in fields.iter().enumerate() {
        if f.name.is_empty() {
            return Err(IoError::invalid(
                format!("fields[{k}].name"),
                "must not be empty",
            ));
        }
        if fields[..k].iter().any(|g| g.name == f.name) {
            return Err(IoError::invalid(
                format!("fields[{k}].name"),
                format!("`{}` is used twice; names must be unique", f.name),
            ));
        }
        if f.data.len() != f.components * n {
            return Err(IoError::invalid(
                format!("field `{}`.data", f.name),
                format!(
                    "length {}, expected {} ({} components × {n} particles)",
                    f.data.len(),
                    f.components * n,
                    f.components
                ),
            ));
        }
    }
    let points = pad3(positions);
    let header = vtu_header(n, fields);
    atomic_write(path, |w| {
        w.write_all(header.as_bytes())?;
        // Blocks in the order their offsets were assigned in `vtu_header`.
        write_f64_block(w, &points)?;
        write_block_len(w, 8 * n)?;
        for i in 0..n as i64 {
            w.write_all(&i.to_le_bytes())?;
        }
        write_block_len(w, 8 * n)?;
        for i in 1..=n as i64 {
            w.write_all(&i.to_le_bytes())?;
        }
        write_block_len(w, n)?;
        for _ in 0..n {
            w.write_all(&[VTK_VERTEX])?;
        }
        for f in fields {
            write_f64_block(w, &f.data)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

fn write_block_len(w: &mut impl Write, bytes: usize) -> std::io::Result<()> {
    w.write_all(&(bytes as u64).to_le_bytes())
}

fn write_f64_block(w: &mut impl Write, data: &[f64]) -> std::io::Result<()> {
    write_block_len(w, 8 * data.len())?;
    for v in data {
        w.write_all(&v.to_le_bytes())?;
    }
    Ok(())
}

/// The XML part of a `.vtu`, up to and including the `_` marker of the appended data.
fn vtu_header(n: usize, fields: &[Field<'_>]) -> String {
    use std::fmt::Write as _;
    // Offsets advance by 8 (the UInt64 byte count) + the block's bytes.
    let mut offset = 0usize;
    let mut next = |bytes: usize| {
        let o = offset;
        offset += 8 + bytes;
        o
    };
    let off_points = next(24 * n);
    let off_conn = next(8 * n);
    let off_offsets = next(8 * n);
    let off_types = next(n);
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    s.push_str("      <PointData>\n");
    for f in fields {
        let o = next(8 * f.data.len());
        let _ = writeln!(
            s,
            "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{o}\"/>",
            xml_escape(&f.name),
            f.components
        );
    }
    s.push_str("      </PointData>\n");
    s.push_str("      <Points>\n");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{off_points}\"/>"
    );
    s.push_str("      </Points>\n");
    s.push_str("      <Cells>\n");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{off_conn}\"/>"
    );
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{off_offsets}\"/>"
    );
    let _ = writeln!(
        s,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{off_types}\"/>"
    );
    s.push_str("      </Cells>\n");
    s.push_str("    </Piece>\n");
    s.push_str("  </UnstructuredGrid>\n");
    s.push_str("  <AppendedData encoding=\"raw\">\n   _");
    s
}

/// One entry of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time of the snapshot.
    pub time: f64,
    /// Snapshot file name, relative to the `.pvd`'s directory.
    pub file: String,
}

/// A `.pvd` collection (time series) that is rewritten atomically each time an entry is
/// added, so ParaView can open it at any moment during a run.
#[derive(Debug, Clone)]
pub struct PvdCollection {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl PvdCollection {
    /// An empty collection that will be written at `path` on the first [`PvdCollection::push`].
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Read a collection previously written by this type (to continue it after a restart).
    pub fn open(path: impl Into<PathBuf>) -> Result<Self, IoError> {
        let path = path.into();
        let text = std::fs::read_to_string(&path).map_err(|e| IoError::io(&path, e))?;
        if !text.contains("<VTKFile type=\"Collection\"") {
            return Err(IoError::Format {
                path,
                reason: "not a VTK Collection (.pvd) file".into(),
            });
        }
        let mut entries = Vec::new();
        for (k, chunk) in text.split("<DataSet").skip(1).enumerate() {
            let tag = chunk.split("/>").next().unwrap_or("");
            let bad = |what: &str| IoError::Format {
                path: path.clone(),
                reason: format!("DataSet {k}: {what}"),
            };
            let time = xml_attr(tag, "timestep")
                .ok_or_else(|| bad("missing timestep"))?
                .parse::<f64>()
                .map_err(|_| bad("timestep is not a number"))?;
            let file = xml_attr(tag, "file").ok_or_else(|| bad("missing file"))?;
            entries.push(PvdEntry { time, file });
        }
        Ok(Self { path, entries })
    }

    /// Where the collection is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The entries so far, in time order.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Append a snapshot and rewrite the collection atomically. `time` must be finite and not
    /// earlier than the last entry's.
    pub fn push(&mut self, time: f64, file: impl Into<String>) -> Result<(), IoError> {
        self.check_time(time)?;
        self.entries.push(PvdEntry {
            time,
            file: file.into(),
        });
        if let Err(e) = self.write() {
            self.entries.pop();
            return Err(e);
        }
        Ok(())
    }

    /// Check that `time` could be pushed next.
    fn check_time(&self, time: f64) -> Result<(), IoError> {
        if !time.is_finite() {
            return Err(IoError::invalid("time", format!("{time}; must be finite")));
        }
        if let Some(last) = self.entries.last()
            && time < last.time
        {
            return Err(IoError::invalid(
                "time",
                format!(
                    "{time} is earlier than the last entry's {}; must be ≥ it",
                    last.time
                ),
            ));
        }
        Ok(())
    }

    /// Drop entries later than `time` (after restarting from a checkpoint at `time`) and
    /// rewrite the collection.
    pub fn truncate_after(&mut self, time: f64) -> Result<(), IoError> {
        self.entries.retain(|e| e.time <= time);
        self.write()
    }

    fn write(&self) -> Result<(), IoError> {
        atomic_write(&self.path, |w| {
            w.write_all(b"<?xml version=\"1.0\"?>\n")?;
            w.write_all(
                b"<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
            )?;
            for e in &self.entries {
                // `{}` of f64 is the shortest string that parses back to the same bits.
                writeln!(
                    w,
                    "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                    e.time,
                    xml_escape(&e.file)
                )?;
            }
            w.write_all(b"  </Collection>\n</VTKFile>\n")
        })
    }
}

/// A numbered `.vtu` series in one directory with its `.pvd`: `write` stores
/// `{stem}_{index:05}.vtu` and appends it to `{stem}.pvd`.
#[derive(Debug, Clone)]
pub struct VtuSeries {
    dir: PathBuf,
    stem: String,
    pvd: PvdCollection,
}

impl VtuSeries {
    /// A new (empty) series in `dir` (which must exist) named `stem`.
    pub fn new(dir: impl Into<PathBuf>, stem: &str) -> Result<Self, IoError> {
        let dir = dir.into();
        if stem.is_empty() || stem.contains(['/', '\\']) {
            return Err(IoError::invalid(
                "stem",
                format!("`{stem}`; must be a non-empty file name without path separators"),
            ));
        }
        let pvd = PvdCollection::new(dir.join(format!("{stem}.pvd")));
        Ok(Self {
            dir,
            stem: stem.to_string(),
            pvd,
        })
    }

    /// Continue the series in `dir` from its existing `{stem}.pvd`, dropping entries after
    /// `time` (the checkpoint time of a restart).
    pub fn resume(dir: impl Into<PathBuf>, stem: &str, time: f64) -> Result<Self, IoError> {
        let mut s = Self::new(dir, stem)?;
        let path = s.pvd.path().to_path_buf();
        s.pvd = PvdCollection::open(path)?;
        s.pvd.truncate_after(time)?;
        Ok(s)
    }

    /// The collection.
    pub fn collection(&self) -> &PvdCollection {
        &self.pvd
    }

    /// Write the next snapshot at `time` and add it to the collection; returns its path.
    pub fn write<const D: usize>(
        &mut self,
        time: f64,
        positions: &[Vector<D>],
        fields: &[Field<'_>],
    ) -> Result<PathBuf, IoError>
    where
        Dim<D>: Dimension<D>,
    {
        // Check the time first so that a refused snapshot writes no file.
        self.pvd.check_time(time)?;
        let name = format!("{}_{:05}.vtu", self.stem, self.pvd.entries().len());
        let path = self.dir.join(&name);
        write_vtu(&path, positions, fields)?;
        self.pvd.push(time, name)?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::TestDir;
    use proptest::prelude::*;

    #[test]
    fn read_vtu_round_trips_what_write_vtu_wrote() {
        let d = TestDir::new("vtu-read");
        let pos: Vec<Vector<3>> = (0..5)
            .map(|k| Vector::<3>::new(k as f64, -0.5 * k as f64, 1e-300 * k as f64))
            .collect();
        let rho: Vec<f64> = (0..5).map(|k| 1.0 + k as f64 / 3.0).collect();
        let vel: Vec<Vector<3>> = (0..5)
            .map(|k| Vector::<3>::new(0.1 * k as f64, f64::MIN_POSITIVE, -2.0))
            .collect();
        let file = d.path().join("s.vtu");
        write_vtu(
            &file,
            &pos,
            &[Field::scalar("a<b>&\"c\"", &rho), Field::vector("v", &vel)],
        )
        .unwrap();
        let back = read_vtu(&file).unwrap();
        assert_eq!(back.dimension(), 3);
        let pts: Vec<[f64; 3]> = pos.iter().map(|p| [p.x, p.y, p.z]).collect();
        assert_eq!(back.points, pts);
        assert_eq!(back.array("a<b>&\"c\""), Some((1, &rho[..])));
        let flat: Vec<f64> = vel.iter().flat_map(|v| v.iter().copied()).collect();
        assert_eq!(back.array("v"), Some((3, &flat[..])));
        // Truncated data and a non-VTU file are errors naming the file, not panics.
        let bytes = std::fs::read(&file).unwrap();
        let cut = d.path().join("cut.vtu");
        std::fs::write(&cut, &bytes[..bytes.len() - 60]).unwrap();
        let e = read_vtu(&cut).unwrap_err().to_string();
        assert!(e.contains("cut.vtu") && e.contains("truncated"), "{e}");
        // Offsets and sizes come from the file: absurd ones are errors, not overflows.
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let at = text.find("offset=\"").unwrap() + "offset=\"".len();
        let end = at + text[at..].find('"').unwrap();
        let mut hostile = bytes[..at].to_vec();
        hostile.extend_from_slice(b"18446744073709551615");
        hostile.extend_from_slice(&bytes[end..]);
        let huge = d.path().join("huge.vtu");
        std::fs::write(&huge, &hostile).unwrap();
        let e = read_vtu(&huge).unwrap_err().to_string();
        assert!(e.contains("huge.vtu") && e.contains("past the end"), "{e}");
        let other = d.path().join("x.vtu");
        std::fs::write(&other, b"<?xml version=\"1.0\"?><VTKFile/>").unwrap();
        let e = read_vtu(&other).unwrap_err().to_string();
        assert!(e.contains("x.vtu") && e.contains("AppendedData"), "{e}");
    }

    /// A minimal independent reader for what `write_vtu` produces: returns the XML text,
    /// and a function to read block `offset` of the appended data as raw bytes.
    struct ParsedVtu {
        xml: String,
        appended: Vec<u8>,
    }

    impl ParsedVtu {
        fn read(path: &Path) -> Self {
            let bytes = std::fs::read(path).unwrap();
            let marker = b"<AppendedData encoding=\"raw\">";
            let at = bytes
                .windows(marker.len())
                .position(|w| w == marker)
                .expect("AppendedData");
            let underscore = at + bytes[at..].iter().position(|&b| b == b'_').unwrap();
            let xml = String::from_utf8(bytes[..underscore].to_vec()).unwrap();
            let tail = b"\n  </AppendedData>\n</VTKFile>\n";
            assert!(bytes.ends_with(tail), "file must end with the closing tags");
            let appended = bytes[underscore + 1..bytes.len() - tail.len()].to_vec();
            Self { xml, appended }
        }

        /// The DataArray tag with `Name="name"`.
        fn tag(&self, name: &str) -> String {
            let key = format!("Name=\"{name}\"");
            let at = self
                .xml
                .find(&key)
                .unwrap_or_else(|| panic!("array {name}"));
            let start = self.xml[..at].rfind('<').unwrap();
            let end = at + self.xml[at..].find("/>").unwrap();
            self.xml[start..end].to_string()
        }

        /// The raw bytes of array `name`, checking the UInt64 byte count.
        fn block(&self, name: &str) -> &[u8] {
            let tag = self.tag(name);
            assert_eq!(xml_attr(&tag, "format").as_deref(), Some("appended"));
            let off: usize = xml_attr(&tag, "offset").unwrap().parse().unwrap();
            let len = u64::from_le_bytes(self.appended[off..off + 8].try_into().unwrap()) as usize;
            &self.appended[off + 8..off + 8 + len]
        }

        fn f64s(&self, name: &str) -> Vec<f64> {
            self.block(name)
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect()
        }

        fn i64s(&self, name: &str) -> Vec<i64> {
            self.block(name)
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                .collect()
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn vtu_2d_layout_and_values_round_trip_bitwise() {
        let d = TestDir::new("vtu2");
        let p = d.path().join("a.vtu");
        let pos = vec![
            Vector::<2>::new(0.1, -0.2),
            Vector::<2>::new(1.0 / 3.0, 2e-300),
            Vector::<2>::new(-5.5, 7.25),
        ];
        let vel = vec![
            Vector::<2>::new(1.0, 2.0),
            Vector::<2>::new(-3.0, f64::MIN_POSITIVE),
            Vector::<2>::new(0.0, -0.0),
        ];
        let rho = [1.0, 2.0 + f64::EPSILON, 1e300];
        write_vtu(
            &p,
            &pos,
            &[Field::scalar("rho", &rho), Field::vector("velocity", &vel)],
        )
        .unwrap();
        let v = ParsedVtu::read(&p);
        assert!(v.xml.contains(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        ));
        assert!(
            v.xml
                .contains("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">")
        );
        // Points padded to 3 components with exact zeros.
        let pts = v.f64s("Points");
        let expect: Vec<f64> = pos.iter().flat_map(|q| [q.x, q.y, 0.0]).collect();
        assert_eq!(bits(&pts), bits(&expect));
        let vv = v.f64s("velocity");
        let expect: Vec<f64> = vel.iter().flat_map(|q| [q.x, q.y, 0.0]).collect();
        assert_eq!(bits(&vv), bits(&expect));
        assert!(v.tag("velocity").contains("NumberOfComponents=\"3\""));
        assert!(v.tag("rho").contains("NumberOfComponents=\"1\""));
        assert_eq!(bits(&v.f64s("rho")), bits(&rho));
        assert_eq!(v.i64s("connectivity"), vec![0, 1, 2]);
        assert_eq!(v.i64s("offsets"), vec![1, 2, 3]);
        assert_eq!(v.block("types"), &[VTK_VERTEX; 3]);
        // Blocks tile the appended section exactly: 6 blocks (points, connectivity, offsets,
        // types, rho, velocity), each an 8-byte count + its bytes.
        let total = 8 * 6 + 24 * 3 + 8 * 3 + 8 * 3 + 3 + 8 * 3 + 24 * 3;
        assert_eq!(v.appended.len(), total);
    }

    #[test]
    fn vtu_with_no_particles_is_valid() {
        let d = TestDir::new("vtu0");
        let p = d.path().join("e.vtu");
        write_vtu::<3>(&p, &[], &[Field::scalar("rho", &[])]).unwrap();
        let v = ParsedVtu::read(&p);
        assert!(v.f64s("Points").is_empty());
        assert!(v.f64s("rho").is_empty());
    }

    #[test]
    fn vtu_rejects_bad_fields() {
        let d = TestDir::new("vtubad");
        let p = d.path().join("b.vtu");
        let pos = vec![Vector::<1>::new(0.0); 2];
        let e = write_vtu(&p, &pos, &[Field::scalar("rho", &[1.0])]).unwrap_err();
        assert!(e.to_string().contains("field `rho`.data"), "{e}");
        let e = write_vtu(
            &p,
            &pos,
            &[
                Field::scalar("a", &[1.0, 2.0]),
                Field::scalar("a", &[1.0, 2.0]),
            ],
        )
        .unwrap_err();
        assert!(e.to_string().contains("fields[1].name"), "{e}");
        assert!(Field::new("x", 2, vec![0.0; 4]).is_err());
        assert!(Field::from_integers("id", &[(1u64 << 53) + 1]).is_err());
        assert!(!p.exists());
    }

    #[test]
    fn vtu_escapes_names() {
        let d = TestDir::new("vtuesc");
        let p = d.path().join("c.vtu");
        let pos = vec![Vector::<3>::new(1.0, 2.0, 3.0)];
        write_vtu(&p, &pos, &[Field::scalar("a<b>&\"c\"", &[4.0])]).unwrap();
        let v = ParsedVtu::read(&p);
        assert!(v.xml.contains("Name=\"a&lt;b&gt;&amp;&quot;c&quot;\""));
        assert_eq!(xml_unescape("a&lt;b&gt;&amp;&quot;c&quot;"), "a<b>&\"c\"");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Any finite values in 1-D and 3-D come back bitwise, and the integer fields
        /// convert exactly.
        #[test]
        fn vtu_round_trip_any_values(
            xs in proptest::collection::vec(proptest::num::f64::ANY, 0..40),
            ids in proptest::collection::vec(0u64..(1 << 53), 0..40),
        ) {
            let d = TestDir::new("vtuprop");
            let n = xs.len().min(ids.len());
            let pos1: Vec<Vector<1>> = xs[..n].iter().map(|&x| Vector::<1>::new(x)).collect();
            let pos3: Vec<Vector<3>> = xs[..n].iter().map(|&x| Vector::<3>::new(x, -x, 0.5 * x)).collect();
            let idf = Field::from_integers("id", &ids[..n]).unwrap();
            let p1 = d.path().join("one.vtu");
            write_vtu(&p1, &pos1, &[idf.clone(), Field::scalar("x", &xs[..n])]).unwrap();
            let v = ParsedVtu::read(&p1);
            let expect: Vec<f64> = xs[..n].iter().flat_map(|&x| [x, 0.0, 0.0]).collect();
            prop_assert_eq!(bits(&v.f64s("Points")), bits(&expect));
            prop_assert_eq!(bits(&v.f64s("x")), bits(&xs[..n]));
            let idback: Vec<u64> = v.f64s("id").iter().map(|&x| x as u64).collect();
            prop_assert_eq!(&idback[..], &ids[..n]);
            let p3 = d.path().join("three.vtu");
            write_vtu(&p3, &pos3, &[Field::vector("p", &pos3)]).unwrap();
            let v = ParsedVtu::read(&p3);
            let expect: Vec<f64> = pos3.iter().flat_map(|q| [q.x, q.y, q.z]).collect();
            prop_assert_eq!(bits(&v.f64s("Points")), bits(&expect));
            prop_assert_eq!(bits(&v.f64s("p")), bits(&expect));
        }
    }

    #[test]
    fn pvd_series_appends_and_reopens() {
        let d = TestDir::new("pvd");
        let mut s = VtuSeries::new(d.path(), "particles").unwrap();
        let pos = vec![Vector::<2>::new(0.0, 1.0)];
        for (k, t) in [0.0, 0.1, 0.30000000000000004].into_iter().enumerate() {
            let p = s.write(t, &pos, &[]).unwrap();
            assert_eq!(p, d.path().join(format!("particles_{k:05}.vtu")));
            assert!(p.exists());
        }
        let text = std::fs::read_to_string(d.path().join("particles.pvd")).unwrap();
        assert!(text.contains("<VTKFile type=\"Collection\""));
        assert_eq!(text.matches("<DataSet").count(), 3);
        let c = PvdCollection::open(d.path().join("particles.pvd")).unwrap();
        let times: Vec<u64> = c.entries().iter().map(|e| e.time.to_bits()).collect();
        assert_eq!(times, bits(&[0.0, 0.1, 0.30000000000000004]));
        assert_eq!(c.entries()[2].file, "particles_00002.vtu");
        // Restart from t = 0.1: the third entry is dropped; the next file reuses index 2.
        let mut r = VtuSeries::resume(d.path(), "particles", 0.1).unwrap();
        assert_eq!(r.collection().entries().len(), 2);
        let p = r.write(0.2, &pos, &[]).unwrap();
        assert!(p.ends_with("particles_00002.vtu"));
        // Time going backwards is refused and leaves the collection unchanged.
        assert!(r.write(0.15, &pos, &[]).is_err());
        assert_eq!(r.collection().entries().len(), 3);
        assert!(!d.path().join("particles_00003.vtu").exists());
        assert!(VtuSeries::new(d.path(), "a/b").is_err());
    }
}

/// The particles of a `.vtu` written by [`write_vtu`]: positions (always 3 components, padded
/// with zeros below 3-D) and the point-data arrays in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct VtuData {
    /// Point coordinates.
    pub points: Vec<[f64; 3]>,
    /// (name, components, values) of each `Float64` point-data array, `components × n` values.
    pub arrays: Vec<(String, usize, Vec<f64>)>,
}

impl VtuData {
    /// The spatial dimension the points span: 3 if any z ≠ 0, else 2 if any y ≠ 0, else 1
    /// ([`write_vtu`] pads lower dimensions with zeros; a 3-D state lying exactly in z = 0
    /// reads as 2-D).
    pub fn dimension(&self) -> usize {
        if self.points.iter().any(|p| p[2] != 0.0) {
            3
        } else if self.points.iter().any(|p| p[1] != 0.0) {
            2
        } else {
            1
        }
    }

    /// The array called `name`, with its component count.
    pub fn array(&self, name: &str) -> Option<(usize, &[f64])> {
        self.arrays
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, c, v)| (*c, v.as_slice()))
    }
}

/// Read a `.vtu` in the layout [`write_vtu`] produces (unstructured grid, raw appended
/// little-endian data with UInt64 block headers, `Float64` points and point data). Other
/// layouts (inline ASCII or base64 data, compression) are refused with a [`IoError::Format`]
/// naming the file and what was found.
///
/// ```
/// use sph_core::Vector;
/// use sph_io::{Field, read_vtu, write_vtu};
///
/// let dir = std::env::temp_dir().join(format!("sph_io_vtu_read_{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let pos = vec![Vector::<2>::new(0.0, 1.0), Vector::<2>::new(2.0, 3.0)];
/// let rho = vec![1.0, 2.0];
/// write_vtu(dir.join("s.vtu"), &pos, &[Field::scalar("rho", &rho)]).unwrap();
/// let back = read_vtu(dir.join("s.vtu")).unwrap();
/// assert_eq!(back.points, vec![[0.0, 1.0, 0.0], [2.0, 3.0, 0.0]]);
/// assert_eq!(back.dimension(), 2);
/// assert_eq!(back.array("rho"), Some((1, &rho[..])));
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read_vtu(path: impl AsRef<Path>) -> Result<VtuData, IoError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| IoError::io(path, e))?;
    let bad = |reason: String| IoError::Format {
        path: path.to_path_buf(),
        reason,
    };
    const MARK: &[u8] = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(MARK.len())
        .position(|w| w == MARK)
        .ok_or_else(|| bad("no raw <AppendedData> section (not written by fsisph?)".into()))?;
    let underscore = bytes[at..]
        .iter()
        .position(|&b| b == b'_')
        .ok_or_else(|| bad("no `_` marker after <AppendedData>".into()))?;
    let data = &bytes[at + underscore + 1..];
    let head =
        std::str::from_utf8(&bytes[..at]).map_err(|_| bad("the XML header is not UTF-8".into()))?;
    if !head.contains("type=\"UnstructuredGrid\"") || !head.contains("header_type=\"UInt64\"") {
        return Err(bad(
            "expected an UnstructuredGrid with header_type=\"UInt64\"".into(),
        ));
    }
    if head.contains("compressor=") {
        return Err(bad("compressed VTU data is not supported".into()));
    }
    let piece = head
        .find("<Piece ")
        .map(|k| &head[k..])
        .ok_or_else(|| bad("no <Piece>".into()))?;
    let n: usize = xml_attr(piece, "NumberOfPoints")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| bad("<Piece> has no valid NumberOfPoints".into()))?;
    let block = |name: &str, offset: usize, expect: usize| -> Result<Vec<f64>, IoError> {
        // Checked arithmetic: offsets and counts come from the file.
        let past_end = || {
            bad(format!(
                "array `{name}`: offset {offset} is past the end of the data"
            ))
        };
        let body = offset.checked_add(8).ok_or_else(past_end)?;
        let len_at = data.get(offset..body).ok_or_else(past_end)?;
        let len = u64::from_le_bytes(len_at.try_into().expect("a slice of 8 bytes"));
        let want = expect.checked_mul(8).and_then(|b| u64::try_from(b).ok());
        if want != Some(len) {
            return Err(bad(format!(
                "array `{name}`: {len} bytes, expected 8 × {expect} (Float64 values)"
            )));
        }
        let raw = body
            .checked_add(len as usize)
            .and_then(|end| data.get(body..end))
            .ok_or_else(|| bad(format!("array `{name}`: truncated")))?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8 bytes")))
            .collect())
    };
    // The byte ranges of the <Points> and <PointData> sections of the piece.
    let section = |open: &str, close: &str| -> Option<std::ops::Range<usize>> {
        let a = piece.find(open)?;
        let b = a + piece[a..].find(close)?;
        Some(a..b)
    };
    let points_at = section("<Points>", "</Points>");
    let data_at = section("<PointData>", "</PointData>");
    let mut points = None;
    let mut arrays = Vec::new();
    for (k, _) in piece.match_indices("<DataArray ") {
        let end = piece[k..].find('>').map_or(piece.len(), |e| k + e);
        let tag = &piece[k..end];
        let name = xml_attr(tag, "Name").unwrap_or_default();
        let is_points = points_at.as_ref().is_some_and(|r| r.contains(&k));
        let is_data = data_at.as_ref().is_some_and(|r| r.contains(&k));
        if !is_points && !is_data {
            continue; // cells: connectivity, offsets, types
        }
        if xml_attr(tag, "format").as_deref() != Some("appended") {
            return Err(bad(format!(
                "array `{name}`: only format=\"appended\" is supported"
            )));
        }
        let ty = xml_attr(tag, "type").unwrap_or_default();
        let offset: usize = xml_attr(tag, "offset")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| bad(format!("array `{name}`: no valid offset")))?;
        let comps: usize = match xml_attr(tag, "NumberOfComponents") {
            None => 1,
            Some(v) => v
                .parse()
                .map_err(|_| bad(format!("array `{name}`: bad NumberOfComponents `{v}`")))?,
        };
        if ty != "Float64" {
            return Err(bad(format!("array `{name}`: type {ty}, expected Float64")));
        }
        if is_points {
            if comps != 3 {
                return Err(bad(format!("Points: {comps} components, expected 3")));
            }
            let v = block("Points", offset, 3 * n)?;
            points = Some(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
        } else {
            arrays.push((name.clone(), comps, block(&name, offset, comps * n)?));
        }
    }
    Ok(VtuData {
        points: points.ok_or_else(|| bad("no <Points> array".into()))?,
        arrays,
    })
}
