//! Stanford PLY: `ascii`, `binary_little_endian`, `binary_big_endian`.
//!
//! The header declares elements in order, each with scalar properties (`property TYPE NAME`)
//! and list properties (`property list COUNT_TYPE ITEM_TYPE NAME`). Read: element `vertex`
//! (properties `x`, `y`, `z`, any numeric type) and element `face` (list `vertex_indices` or
//! `vertex_index`, any integer types), fan-triangulated; every other element and property is
//! skipped. ASCII bodies have one element a line. Errors name the line (header, ASCII body)
//! or the element (`vertex 12`, `face 7` in a binary body).

use super::text::{self, fields, lines, show};
use super::{MeshError, TriMesh};
use glam::DVec3;
use std::path::Path;

/// A PLY scalar type.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(name: &[u8]) -> Option<Ty> {
        Some(match name {
            b"char" | b"int8" => Ty::I8,
            b"uchar" | b"uint8" => Ty::U8,
            b"short" | b"int16" => Ty::I16,
            b"ushort" | b"uint16" => Ty::U16,
            b"int" | b"int32" => Ty::I32,
            b"uint" | b"uint32" => Ty::U32,
            b"float" | b"float32" => Ty::F32,
            b"double" | b"float64" => Ty::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }
    fn is_int(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }
}

/// A property: scalar, or list with its count and item types.
#[derive(Clone, Debug)]
struct Prop {
    name: Vec<u8>,
    list: Option<Ty>,
    ty: Ty,
}

#[derive(Clone, Debug)]
struct Element {
    name: Vec<u8>,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

/// Where the values of one element instance come from.
enum Body<'a> {
    Ascii {
        lines: Box<dyn Iterator<Item = (usize, &'a [u8])> + 'a>,
        last: usize,
    },
    Binary {
        data: &'a [u8],
        pos: usize,
        big: bool,
    },
}

/// A value read from the body (integers kept exact).
#[derive(Copy, Clone, Debug)]
enum Val {
    Int(i64),
    Float(f64),
}

impl Val {
    fn as_f64(self) -> f64 {
        match self {
            Val::Int(i) => i as f64,
            Val::Float(x) => x,
        }
    }
}

/// The failure of one element instance: a message, located by the caller.
type Fail = String;

/// Reads the values of one record: the ASCII fields of one line, or binary values in turn.
struct Record<'r, 'a> {
    body: &'r mut Body<'a>,
    fields: Vec<&'a [u8]>,
    next: usize,
}

impl<'a> Record<'_, 'a> {
    fn value(&mut self, ty: Ty) -> Result<Val, Fail> {
        match self.body {
            Body::Ascii { .. } => {
                let f = *self
                    .fields
                    .get(self.next)
                    .ok_or_else(|| format!("too few values: expected more than {}", self.next))?;
                self.next += 1;
                if ty.is_int() {
                    text::parse_i64(f).map(Val::Int)
                } else {
                    text::parse_f64(f).map(Val::Float)
                }
            }
            Body::Binary { data, pos, big } => {
                let n = ty.size();
                let bytes = data
                    .get(*pos..*pos + n)
                    .ok_or_else(|| "the file ends inside this element (truncated?)".to_string())?;
                *pos += n;
                let mut b = [0u8; 8];
                b[..n].copy_from_slice(bytes);
                if *big {
                    b[..n].reverse();
                }
                Ok(match ty {
                    Ty::I8 => Val::Int(i64::from(b[0] as i8)),
                    Ty::U8 => Val::Int(i64::from(b[0])),
                    Ty::I16 => Val::Int(i64::from(i16::from_le_bytes([b[0], b[1]]))),
                    Ty::U16 => Val::Int(i64::from(u16::from_le_bytes([b[0], b[1]]))),
                    Ty::I32 => Val::Int(i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
                    Ty::U32 => Val::Int(i64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
                    Ty::F32 => Val::Float(f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
                    Ty::F64 => Val::Float(f64::from_le_bytes(b)),
                })
            }
        }
    }

    /// In ASCII: the line must hold exactly the values read.
    fn finish(&self) -> Result<(), Fail> {
        if matches!(self.body, Body::Ascii { .. }) && self.next != self.fields.len() {
            return Err(format!(
                "expected {} values, found {}",
                self.next,
                self.fields.len()
            ));
        }
        Ok(())
    }
}

impl<'a> Body<'a> {
    /// Starts the next record; for ASCII the 1-based line, for binary `None`.
    fn record(&mut self) -> Result<(Record<'_, 'a>, Option<usize>), Fail> {
        let (fields, line) = match self {
            Body::Ascii { lines, last } => loop {
                let Some((n, l)) = lines.next() else {
                    return Err("the file ends before this element".to_string());
                };
                *last = n;
                let f: Vec<&'a [u8]> = fields(l).collect();
                if !f.is_empty() {
                    break (f, Some(n));
                }
            },
            Body::Binary { .. } => (Vec::new(), None),
        };
        Ok((
            Record {
                body: self,
                fields,
                next: 0,
            },
            line,
        ))
    }
}

/// Parses a PLY file (see [`super::load`]).
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<TriMesh, MeshError> {
    let perr = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    // Header: text lines up to `end_header`.
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut body_start = None;
    let mut header_lines = 0;
    let mut offset = 0usize;
    for (number, raw) in bytes.split_inclusive(|&b| b == b'\n').enumerate() {
        let number = number + 1;
        header_lines = number;
        offset += raw.len();
        let line = raw.strip_suffix(b"\n").unwrap_or(raw);
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let f: Vec<&[u8]> = fields(line).collect();
        if number == 1 {
            let magic = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
            if magic.trim_ascii() != b"ply" {
                return Err(perr(
                    1,
                    "not a PLY file: the first line must be `ply`".to_string(),
                ));
            }
            continue;
        }
        let Some(&keyword) = f.first() else { continue };
        match keyword {
            b"format" => {
                format = Some(match f.get(1).copied() {
                    Some(b"ascii") => Format::Ascii,
                    Some(b"binary_little_endian") => Format::Little,
                    Some(b"binary_big_endian") => Format::Big,
                    other => {
                        return Err(perr(
                            number,
                            format!(
                                "unknown format '{}' (expected ascii, binary_little_endian or binary_big_endian)",
                                show(other.unwrap_or(b""))
                            ),
                        ))
                    }
                });
            }
            b"comment" | b"obj_info" => {}
            b"element" => {
                if f.len() != 3 {
                    return Err(perr(number, "expected `element NAME COUNT`".to_string()));
                }
                let count = text::parse_i64(f[2])
                    .ok()
                    .and_then(|c| usize::try_from(c).ok())
                    .ok_or_else(|| {
                        perr(
                            number,
                            format!("element count '{}' is not a count", show(f[2])),
                        )
                    })?;
                elements.push(Element {
                    name: f[1].to_vec(),
                    count,
                    props: Vec::new(),
                });
            }
            b"property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(perr(number, "a property before any element".to_string()));
                };
                let ty_err =
                    |t: &[u8]| perr(number, format!("unknown property type '{}'", show(t)));
                let prop = if f.get(1) == Some(&&b"list"[..]) {
                    if f.len() != 5 {
                        return Err(perr(
                            number,
                            "expected `property list COUNT_TYPE ITEM_TYPE NAME`".to_string(),
                        ));
                    }
                    let ct = Ty::parse(f[2]).ok_or_else(|| ty_err(f[2]))?;
                    if !ct.is_int() {
                        return Err(perr(
                            number,
                            format!("list count type '{}' is not an integer type", show(f[2])),
                        ));
                    }
                    Prop {
                        name: f[4].to_vec(),
                        list: Some(ct),
                        ty: Ty::parse(f[3]).ok_or_else(|| ty_err(f[3]))?,
                    }
                } else {
                    if f.len() != 3 {
                        return Err(perr(number, "expected `property TYPE NAME`".to_string()));
                    }
                    Prop {
                        name: f[2].to_vec(),
                        list: None,
                        ty: Ty::parse(f[1]).ok_or_else(|| ty_err(f[1]))?,
                    }
                };
                el.props.push(prop);
            }
            b"end_header" => {
                body_start = Some(offset);
                break;
            }
            other => {
                return Err(perr(
                    number,
                    format!("unknown header keyword '{}'", show(other)),
                ))
            }
        }
    }
    let Some(body_start) = body_start else {
        return Err(perr(
            header_lines.max(1),
            "the header has no `end_header` line".to_string(),
        ));
    };
    let Some(format) = format else {
        return Err(perr(2, "the header has no `format` line".to_string()));
    };

    // Which properties carry the mesh.
    let Some(vi) = elements.iter().position(|e| e.name == b"vertex") else {
        return Err(perr(
            header_lines,
            "the header declares no `vertex` element".to_string(),
        ));
    };
    let xyz: [usize; 3] = {
        let find = |n: &[u8]| {
            elements[vi]
                .props
                .iter()
                .position(|p| p.name == n && p.list.is_none())
        };
        match (find(b"x"), find(b"y"), find(b"z")) {
            (Some(x), Some(y), Some(z)) => [x, y, z],
            _ => {
                return Err(perr(
                    header_lines,
                    "the vertex element lacks one of the scalar properties x, y, z".to_string(),
                ))
            }
        }
    };
    let fi = elements.iter().position(|e| e.name == b"face");
    let face_list = match fi {
        Some(fi) => {
            let k = elements[fi]
                .props
                .iter()
                .position(|p| {
                    p.list.is_some() && (p.name == b"vertex_indices" || p.name == b"vertex_index")
                })
                .ok_or_else(|| {
                    perr(
                        header_lines,
                        "the face element has no list property vertex_indices".to_string(),
                    )
                })?;
            if !elements[fi].props[k].ty.is_int() {
                return Err(MeshError::Unsupported {
                    path: path.to_path_buf(),
                    what: "face vertex indices of a floating-point type".to_string(),
                });
            }
            Some(k)
        }
        None => None,
    };
    let nv = elements[vi].count;
    if nv > u32::MAX as usize {
        return Err(MeshError::Unsupported {
            path: path.to_path_buf(),
            what: format!("{nv} vertices (at most 2^32 - 1)"),
        });
    }

    let data = &bytes[body_start..];
    let mut body = match format {
        Format::Ascii => Body::Ascii {
            lines: Box::new(lines(data).map(move |(n, l)| (n + header_lines, l))),
            last: header_lines,
        },
        Format::Little | Format::Big => Body::Binary {
            data,
            pos: 0,
            big: format == Format::Big,
        },
    };
    // Locates a failure: the line (ASCII) or the element (binary).
    let locate = |name: &[u8], index: usize, line: Option<usize>, last: usize, m: Fail| match line {
        Some(line) => perr(line, format!("{} {index}: {m}", show(name))),
        None if matches!(format, Format::Ascii) => {
            perr(last, format!("{} {index}: {m}", show(name)))
        }
        None => MeshError::Invalid {
            path: path.to_path_buf(),
            element: format!("{} {index}", show(name)),
            message: m,
        },
    };
    let last_line = |b: &Body<'_>| match b {
        Body::Ascii { last, .. } => *last,
        Body::Binary { .. } => 0,
    };

    let mut vertices: Vec<DVec3> = Vec::with_capacity(nv.min(1 << 24));
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    for (ei, el) in elements.iter().enumerate() {
        if el.props.is_empty() {
            continue; // nothing to read (and a huge count must not spin)
        }
        for index in 0..el.count {
            let mut line = None;
            let result = (|| -> Result<(), Fail> {
                let (mut rec, l) = body.record()?;
                line = l;
                let mut p = [0.0f64; 3];
                for (k, prop) in el.props.iter().enumerate() {
                    match prop.list {
                        None => {
                            let v = rec.value(prop.ty)?;
                            if ei == vi {
                                if let Some(axis) = xyz.iter().position(|&a| a == k) {
                                    p[axis] = v.as_f64();
                                }
                            }
                        }
                        Some(ct) => {
                            // (count types are integer types: checked in the header)
                            let n = match rec.value(ct)? {
                                Val::Int(n) => n,
                                Val::Float(x) => x as i64,
                            };
                            let n = usize::try_from(n)
                                .map_err(|_| format!("negative list length {n}"))?;
                            let is_face = Some(ei) == fi && face_list == Some(k);
                            if is_face {
                                if n < 3 {
                                    return Err(format!(
                                        "a face needs at least 3 vertices, found {n}"
                                    ));
                                }
                                poly.clear();
                            }
                            for _ in 0..n {
                                let v = rec.value(prop.ty)?;
                                if is_face {
                                    let i = match v {
                                        Val::Int(i) => i,
                                        Val::Float(x) => x as i64,
                                    };
                                    if i < 0 || i as usize >= nv {
                                        return Err(format!(
                                            "vertex index {i} is out of range: the file has {nv} vertices (0-based indices)"
                                        ));
                                    }
                                    poly.push(i as u32);
                                }
                            }
                            if is_face {
                                text::fan(&poly, &mut triangles);
                            }
                        }
                    }
                }
                rec.finish()?;
                if ei == vi {
                    vertices.push(text::point(p[0], p[1], p[2])?);
                }
                Ok(())
            })();
            if let Err(m) = result {
                return Err(locate(&el.name, index, line, last_line(&body), m));
            }
        }
    }
    Ok(TriMesh {
        vertices,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types() {
        for (name, size, int) in [
            ("char", 1, true),
            ("uint8", 1, true),
            ("short", 2, true),
            ("ushort", 2, true),
            ("int32", 4, true),
            ("uint", 4, true),
            ("float", 4, false),
            ("float64", 8, false),
        ] {
            let t = Ty::parse(name.as_bytes()).unwrap();
            assert_eq!((t.size(), t.is_int()), (size, int), "{name}");
        }
        assert!(Ty::parse(b"int64").is_none());
    }

    #[test]
    fn crlf_header_and_vertex_index_name() {
        let text = b"ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty int x\r\nproperty int y\r\nproperty int z\r\nelement face 1\r\nproperty list uchar uint vertex_index\r\nend_header\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n";
        let m = parse(Path::new("t.ply"), text).unwrap();
        assert_eq!(m.vertices[1], DVec3::X);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
    }
}
