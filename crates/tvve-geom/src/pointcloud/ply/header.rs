//! The PLY header: scalar types, elements and their properties, and a bounded line reader.

use std::io::BufRead;
use std::path::Path;

use super::*;

/// PLY scalar types.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    pub(super) fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    pub(super) fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    /// What colour values of this type are divided by to land in [0, 1].
    pub(super) fn colour_divisor(self) -> Option<f32> {
        match self {
            Self::U8 => Some(255.0),
            Self::U16 => Some(65535.0),
            Self::F32 | Self::F64 => Some(1.0),
            _ => None,
        }
    }

    /// The value at byte `off` of `rec` (0 when out of range, which the layout rules out).
    pub(super) fn decode(self, rec: &[u8], off: usize, big: bool) -> f64 {
        fn get<const N: usize>(rec: &[u8], off: usize, big: bool) -> [u8; N] {
            let mut a = [0u8; N];
            if let Some(s) = rec.get(off..off + N) {
                a.copy_from_slice(s);
            }
            if big {
                a.reverse();
            }
            a
        }
        match self {
            Self::I8 => i8::from_le_bytes(get(rec, off, big)).into(),
            Self::U8 => u8::from_le_bytes(get(rec, off, big)).into(),
            Self::I16 => i16::from_le_bytes(get(rec, off, big)).into(),
            Self::U16 => u16::from_le_bytes(get(rec, off, big)).into(),
            Self::I32 => i32::from_le_bytes(get(rec, off, big)).into(),
            Self::U32 => u32::from_le_bytes(get(rec, off, big)).into(),
            Self::F32 => f32::from_le_bytes(get(rec, off, big)).into(),
            Self::F64 => f64::from_le_bytes(get(rec, off, big)),
        }
    }
}

pub(super) struct Prop {
    pub(super) name: String,
    pub(super) ty: Scalar,
    pub(super) line: usize,
}

pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: usize,
    pub(super) line: usize,
    pub(super) props: Vec<Prop>,
    /// Line of the first list property, if any.
    pub(super) list: Option<usize>,
}

/// Line-wise access to the reader, counting lines and capping their length.
pub(super) struct Lines<'a, R> {
    pub(super) r: R,
    pub(super) buf: Vec<u8>,
    pub(super) line: usize,
    pub(super) name: &'a Path,
}

impl<R: BufRead> Lines<'_, R> {
    /// Reads the next line (with `skip_blank`, the next non-blank one) into `buf`; false at EOF.
    pub(super) fn next(&mut self, skip_blank: bool) -> Result<bool, PlyError> {
        loop {
            self.buf.clear();
            self.line += 1;
            let mut capped = (&mut self.r).take(MAX_LINE as u64 + 1);
            if capped
                .read_until(b'\n', &mut self.buf)
                .map_err(|e| io_err(self.name, e))?
                == 0
            {
                return Ok(false);
            }
            if self.buf.len() > MAX_LINE {
                let what = format!("line longer than {MAX_LINE} bytes");
                return Err(header_err(self.name, self.line, what));
            }
            if !skip_blank || !self.buf.iter().all(u8::is_ascii_whitespace) {
                return Ok(true);
            }
        }
    }
}

/// Parses the header up to `end_header`: the encoding (`None` for ascii, else whether it is
/// big-endian), the elements before `vertex`, and `vertex`.
pub(super) fn parse_header<R: BufRead>(
    lines: &mut Lines<'_, R>,
) -> Result<(Option<bool>, Vec<Element>, Element), PlyError> {
    let name = lines.name;
    let (mut format, mut elements) = (None, Vec::<Element>::new());
    while lines.next(false)? {
        let line = lines.line;
        let err = |what: String| header_err(name, line, what);
        let text = std::str::from_utf8(&lines.buf).map_err(|_| err("not valid text".into()))?;
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        if line == 1 && words != ["ply"] {
            return Err(err("not a ply file (the first line must be `ply`)".into()));
        }
        match words.as_slice() {
            ["ply"] if line == 1 => {}
            [] | ["comment" | "obj_info", ..] => {}
            ["format", rest @ ..] => {
                format = Some(match rest {
                    ["ascii", "1.0"] => None,
                    ["binary_little_endian", "1.0"] => Some(false),
                    ["binary_big_endian", "1.0"] => Some(true),
                    _ => return Err(err(format!("unsupported format `{}`", rest.join(" ")))),
                })
            }
            ["element", el, count] => {
                let bad_count = || err(format!("element count `{count}` is not a count"));
                let count = count.parse().map_err(|_| bad_count())?;
                let (name, props) = (el.to_string(), Vec::new());
                elements.push(Element {
                    name,
                    count,
                    line,
                    props,
                    list: None,
                });
            }
            ["property", rest @ ..] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| err("`property` before `element`".into()))?;
                add_property(el, rest, line).map_err(err)?;
            }
            ["end_header"] => {
                let format = format.ok_or_else(|| err("no `format` line".into()))?;
                let vi = elements.iter().position(|e| e.name == "vertex");
                let vi = vi.ok_or_else(|| err("no `vertex` element".into()))?;
                elements.truncate(vi + 1);
                let vertex = elements.remove(vi);
                if let Some((el, line)) = elements.iter().find_map(|e| Some((e, e.list?))) {
                    let what = format!(
                        "list property on `{}` before `vertex` cannot be skipped",
                        el.name
                    );
                    return Err(header_err(name, line, what));
                }
                return Ok((format, elements, vertex));
            }
            _ => {
                return Err(err(format!(
                    "cannot parse header line `{}`",
                    words.join(" ")
                )));
            }
        }
    }
    Err(header_err(
        name,
        lines.line,
        "file ends before `end_header`",
    ))
}

pub(super) fn add_property(el: &mut Element, words: &[&str], line: usize) -> Result<(), String> {
    let ty = |t: &str| Scalar::parse(t).ok_or_else(|| format!("unknown property type `{t}`"));
    match words {
        ["list", _, _, prop] if el.name == "vertex" => Err(format!(
            "vertex property `{prop}` is a list; vertex properties must be scalars"
        )),
        ["list", count_ty, item_ty, _] => {
            ty(count_ty).and(ty(item_ty))?;
            el.list.get_or_insert(line);
            Ok(())
        }
        [t, prop] => {
            el.props.push(Prop {
                name: prop.to_string(),
                ty: ty(t)?,
                line,
            });
            Ok(())
        }
        _ => {
            Err("expected `property <type> <name>` or `property list <type> <type> <name>`".into())
        }
    }
}
