//! PLY input and output for [`PointCloud`]s: a writer (`ascii` or `binary_little_endian`, float
//! xyz + uchar rgb) that replaces files atomically, and a reader for the `vertex` element of ascii,
//! binary little-endian and binary big-endian files that keeps x, y, z and the colours and skips
//! everything else. The reader never panics and never trusts the header's counts for allocation.
//!
//! Our own code rather than a PLY crate: the subset needed is small, and its guarantees on
//! outside data (no panic, allocation bounded by the input) are what `tests/fuzz_ply.rs`
//! checks; no PLY crate was measured against it.

use std::fs::{self, File};
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use super::{Frame, PointCloud, World};

/// The most points reserved up front, whatever the header claims (it is outside data): a header
/// announcing billions of vertices must not allocate before they are read. Larger clouds grow
/// as their records arrive (doubling, so a 65k-point file reallocates four times).
const MAX_RESERVE: usize = 1 << 12;
/// The longest text line accepted, so that a file without newlines cannot exhaust memory.
const MAX_LINE: usize = 1 << 20;
/// Buffer size for file i/o and for decoding the binary body.
const CHUNK: usize = 1 << 16;
/// The colour of every point of a file without colours.
const GREY: [f32; 3] = [0.5; 3];
/// Accepted names of the colour properties, in order of preference.
const COLOURS: [[&str; 3]; 3] = [
    ["red", "green", "blue"],
    ["r", "g", "b"],
    ["diffuse_red", "diffuse_green", "diffuse_blue"],
];

/// The vertex properties [`write_ply_to`] writes.
const WRITTEN_PROPERTIES: &str = "property float x\nproperty float y\nproperty float z\n\
    property uchar red\nproperty uchar green\nproperty uchar blue\n";

/// PLY encodings that [`write_ply`] produces ([`read_ply`] also reads `binary_big_endian`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlyFormat {
    /// `format ascii 1.0`: one text line per point.
    Ascii,
    /// `format binary_little_endian 1.0`: 15-byte records (3 x f32, 3 x u8).
    BinaryLittleEndian,
}

/// What went wrong reading or writing a PLY file; every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlyError {
    /// Opening, reading, writing or renaming the file failed.
    #[error("i/o error on {}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// A bad header line (not PLY, unknown keyword, type or format, bad count, no `end_header`,
    /// no `vertex` element, a list property on `vertex` or before it, a colour of unusable
    /// type), or a line too long to be PLY.
    #[error("{}: line {line}: {what}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// The vertex element lacks one of the coordinates `x`, `y`, `z`.
    #[error("{}: line {line}: element `vertex` has no property `{property}`", path.display())]
    MissingProperty {
        /// The file.
        path: PathBuf,
        /// Line of `element vertex`.
        line: usize,
        /// The missing property.
        property: String,
    },
    /// The body ends before all records that the header announced.
    #[error("{}: file ends after {got} of {expected} `{element}` records", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// The element being read.
        element: String,
        /// Records announced in the header.
        expected: usize,
        /// Complete records found (the index of the first missing one).
        got: usize,
    },
    /// An ascii vertex record with the wrong number of values.
    #[error("{}: line {line}: vertex {index} has {got} values, expected {expected}", path.display())]
    TokenCount {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 0-based vertex index.
        index: usize,
        /// Values per vertex declared in the header.
        expected: usize,
        /// Values found.
        got: usize,
    },
    /// An ascii vertex value that is not a number.
    #[error("{}: line {line}: vertex {index}, property `{property}`: `{token}` is not a number", path.display())]
    BadNumber {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 0-based vertex index.
        index: usize,
        /// The property.
        property: String,
        /// The text found.
        token: String,
    },
}

/// Reads the vertices of the PLY file at `path`; see [`read_ply_from`] for what is supported.
pub fn read_ply(path: &Path) -> Result<PointCloud<World>, PlyError> {
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    read_ply_from(BufReader::with_capacity(CHUNK, file), path)
}

/// Reads a PLY file from `reader`; `name` is only used in error messages.
///
/// Reads `ascii`, `binary_little_endian` and `binary_big_endian` 1.0. Of the `vertex` element,
/// `x`, `y`, `z` (any scalar type) are required; colours come from `red`/`green`/`blue`, `r`/`g`/`b`
/// or `diffuse_red`/`diffuse_green`/`diffuse_blue` of type uchar (/255), ushort (/65535) or
/// float/double (taken as 0..1), clamped to [0, 1] (NaN is 0). Without a full colour triple every point is
/// grey (0.5). Other vertex properties are skipped, as are scalar-only elements before `vertex`;
/// elements after it are not read. NaN/inf coordinates are kept (see `drop_non_finite`).
pub fn read_ply_from(reader: impl BufRead, name: &Path) -> Result<PointCloud<World>, PlyError> {
    let mut lines = Lines {
        r: reader,
        buf: Vec::new(),
        line: 0,
        name,
    };
    let (big_endian, before, vertex) = parse_header(&mut lines)?;
    let lay = Layout::new(&vertex, name)?;
    let mut cloud = PointCloud::with_capacity(vertex.count.min(MAX_RESERVE));
    let Some(big) = big_endian else {
        for el in before.iter().filter(|e| !e.props.is_empty()) {
            for index in 0..el.count {
                if !lines.next(true)? {
                    return Err(truncated(name, &el.name, el.count, index));
                }
            }
        }
        read_ascii(&mut lines, &lay, &vertex, &mut cloud)?;
        return Ok(cloud);
    };
    for el in &before {
        let stride = el.props.iter().map(|p| p.ty.size() as u64).sum::<u64>();
        let want = (el.count as u64).saturating_mul(stride);
        let got = io::copy(&mut (&mut lines.r).take(want), &mut io::sink());
        let got = got.map_err(|e| io_err(name, e))?;
        if got < want {
            return Err(truncated(name, &el.name, el.count, (got / stride) as usize));
        }
    }
    read_binary(&mut lines.r, &lay, big, vertex.count, &mut cloud, name)?;
    Ok(cloud)
}

/// Writes `cloud` to `path` atomically: into `<name>.tmp` beside it, synced, then renamed over
/// `path`. On error the temporary file is removed and `path` is untouched.
pub fn write_ply<F: Frame>(
    path: &Path,
    cloud: &PointCloud<F>,
    format: PlyFormat,
) -> Result<(), PlyError> {
    let not_file = || io::Error::new(io::ErrorKind::InvalidInput, "not a file path");
    let mut tmp_name = path
        .file_name()
        .ok_or_else(|| io_err(path, not_file()))?
        .to_os_string();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let written = File::create(&tmp).and_then(|mut file| {
        write_ply_to(&mut file, cloud, format)?;
        file.sync_all()
    });
    written.and_then(|()| fs::rename(&tmp, path)).map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// Writes `cloud` as PLY to `writer` (buffered here): float x/y/z, uchar red/green/blue
/// (round(clamp(c, 0, 1) * 255)), with the comments `written by tvve` and `frame <F::NAME>`.
pub fn write_ply_to<F: Frame>(
    writer: impl Write,
    cloud: &PointCloud<F>,
    format: PlyFormat,
) -> io::Result<()> {
    let mut w = BufWriter::with_capacity(CHUNK, writer);
    let encoding = match format {
        PlyFormat::Ascii => "ascii",
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
    };
    let (frame, n) = (F::NAME, cloud.len());
    write!(
        w,
        "ply\nformat {encoding} 1.0\ncomment written by tvve\ncomment frame {frame}\n"
    )?;
    write!(w, "element vertex {n}\n{WRITTEN_PROPERTIES}end_header\n")?;
    for (&[x, y, z], c) in cloud.xyz().iter().zip(cloud.rgb()) {
        // NaN colours become 0; Display of f32 is the shortest text that reads back exactly.
        let [r, g, b] = c.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        match format {
            PlyFormat::Ascii => writeln!(w, "{x} {y} {z} {r} {g} {b}")?,
            PlyFormat::BinaryLittleEndian => {
                let mut rec = [0u8; 15];
                for (dst, v) in rec.chunks_exact_mut(4).zip([x, y, z]) {
                    dst.copy_from_slice(&v.to_le_bytes());
                }
                rec[12..].copy_from_slice(&[r, g, b]);
                w.write_all(&rec)?;
            }
        }
    }
    w.flush()
}

fn io_err(path: &Path, source: io::Error) -> PlyError {
    PlyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn header_err(path: &Path, line: usize, what: impl Into<String>) -> PlyError {
    PlyError::Header {
        path: path.to_path_buf(),
        line,
        what: what.into(),
    }
}

fn truncated(path: &Path, element: &str, expected: usize, got: usize) -> PlyError {
    let (path, element) = (path.to_path_buf(), element.to_string());
    PlyError::Truncated {
        path,
        element,
        expected,
        got,
    }
}

mod body;
mod header;
#[cfg(test)]
mod tests;

use body::{Layout, read_ascii, read_binary};
use header::{Lines, parse_header};
