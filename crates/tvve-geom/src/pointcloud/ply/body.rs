//! The PLY body: vertex records in ascii or binary, decoded into a cloud.

use super::header::*;
use super::*;

/// Where x, y, z, r, g, b sit in a vertex record.
pub(super) struct Layout {
    /// Per property: which of x, y, z, r, g, b (0..6) it is.
    pub(super) slots: Vec<Option<usize>>,
    /// Type and byte offset of x, y, z, r, g, b in a binary record.
    pub(super) fields: [(Scalar, usize); 6],
    /// Bytes per binary record.
    pub(super) stride: usize,
    /// Divisors that map the colour values to [0, 1]; `None` without colours.
    pub(super) colour_div: Option<[f32; 3]>,
}

/// Why an ascii record could not be parsed: the count of values, or a value that is not a number.
pub(super) enum RecordError {
    Count(usize),
    Token(usize, String),
}

impl Layout {
    pub(super) fn new(el: &Element, path: &Path) -> Result<Self, PlyError> {
        let find = |n: &str| el.props.iter().position(|p| p.name == n);
        let offsets: Vec<usize> = el
            .props
            .iter()
            .scan(0, |o, p| Some(std::mem::replace(o, *o + p.ty.size())))
            .collect();
        let stride = el.props.iter().map(|p| p.ty.size()).sum();
        let fields = [(Scalar::F32, 0); 6];
        let mut lay = Layout {
            slots: vec![None; el.props.len()],
            fields,
            stride,
            colour_div: None,
        };
        let mut assign = |slot: usize, i: usize| {
            lay.slots[i] = Some(slot);
            lay.fields[slot] = (el.props[i].ty, offsets[i]);
        };
        for (slot, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let (line, property) = (el.line, axis.to_string());
            let missing = || PlyError::MissingProperty {
                path: path.to_path_buf(),
                line,
                property,
            };
            assign(slot, find(axis).ok_or_else(missing)?);
        }
        let Some(colour) = COLOURS
            .iter()
            .find_map(|n| Some([find(n[0])?, find(n[1])?, find(n[2])?]))
        else {
            return Ok(lay);
        };
        let mut div = [1.0; 3];
        for (k, i) in colour.into_iter().enumerate() {
            let p = &el.props[i];
            let what = format!(
                "colour property `{}` must be uchar, ushort, float or double",
                p.name
            );
            div[k] =
                p.ty.colour_divisor()
                    .ok_or_else(|| header_err(path, p.line, what))?;
            assign(3 + k, i);
        }
        lay.colour_div = Some(div);
        Ok(lay)
    }

    /// The point and colour from the raw values of x, y, z, r, g, b (a NaN colour is 0, as the
    /// writer writes it; `clamp` would keep it NaN).
    pub(super) fn point(&self, v: [f32; 6]) -> ([f32; 3], [f32; 3]) {
        let unit = |c: f32| if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
        let rgb = match self.colour_div {
            Some(d) => std::array::from_fn(|k| unit(v[3 + k] / d[k])),
            None => GREY,
        };
        ([v[0], v[1], v[2]], rgb)
    }

    pub(super) fn parse_ascii(&self, line: &[u8]) -> Result<[f32; 6], RecordError> {
        let (mut v, mut n) = ([0.0; 6], 0);
        for (i, tok) in line
            .split(u8::is_ascii_whitespace)
            .filter(|t| !t.is_empty())
            .enumerate()
        {
            if let Some(&Some(slot)) = self.slots.get(i) {
                let x = std::str::from_utf8(tok).ok().and_then(|s| s.parse().ok());
                v[slot] =
                    x.ok_or_else(|| RecordError::Token(i, String::from_utf8_lossy(tok).into()))?;
            }
            n += 1;
        }
        if n == self.slots.len() {
            Ok(v)
        } else {
            Err(RecordError::Count(n))
        }
    }
}

pub(super) fn read_ascii<R: BufRead>(
    lines: &mut Lines<'_, R>,
    lay: &Layout,
    vertex: &Element,
    cloud: &mut PointCloud<World>,
) -> Result<(), PlyError> {
    for index in 0..vertex.count {
        if !lines.next(true)? {
            return Err(truncated(lines.name, "vertex", vertex.count, index));
        }
        let (path, line) = (lines.name.to_path_buf(), lines.line);
        let (p, c) = lay.point(lay.parse_ascii(&lines.buf).map_err(|e| match e {
            RecordError::Count(got) => PlyError::TokenCount {
                path,
                line,
                index,
                expected: lay.slots.len(),
                got,
            },
            RecordError::Token(i, token) => {
                let property = vertex
                    .props
                    .get(i)
                    .map(|p| p.name.clone())
                    .unwrap_or_default();
                PlyError::BadNumber {
                    path,
                    line,
                    index,
                    property,
                    token,
                }
            }
        })?);
        cloud.push(p, c);
    }
    Ok(())
}

/// Reads `count` binary vertices into `cloud`, a buffer of whole records at a time.
pub(super) fn read_binary(
    r: &mut impl Read,
    lay: &Layout,
    big: bool,
    count: usize,
    cloud: &mut PointCloud<World>,
    name: &Path,
) -> Result<(), PlyError> {
    let per_read = (CHUNK / lay.stride).max(1);
    let mut buf = Vec::with_capacity(per_read * lay.stride);
    let mut done = 0;
    while done < count {
        let want = per_read.min(count - done) * lay.stride;
        buf.clear();
        r.take(want as u64)
            .read_to_end(&mut buf)
            .map_err(|e| io_err(name, e))?;
        for rec in buf.chunks_exact(lay.stride) {
            let (p, c) = lay.point(lay.fields.map(|(ty, off)| ty.decode(rec, off, big) as f32));
            cloud.push(p, c);
        }
        done += buf.len() / lay.stride;
        if buf.len() < want {
            return Err(truncated(name, "vertex", count, done));
        }
    }
    Ok(())
}
