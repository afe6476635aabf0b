//! Stanford PLY: `ascii`, `binary_little_endian`, `binary_big_endian`.
//!
//! The header declares elements in order, each with scalar properties (`property TYPE NAME`)
//! and list properties (`property list COUNT_TYPE ITEM_TYPE NAME`), of the scalar types
//! `char uchar short ushort int uint float double` (or `int8 ... float64`). ASCII bodies have
//! one element instance a line (empty lines skipped); binary bodies are read value by value.
//!
//! One reader serves two uses:
//! - the mesh loader ([`crate::load`]): element `vertex` (properties `x`, `y`, `z`, any numeric
//!   type) and element `face` (list `vertex_indices` or `vertex_index`, any integer types),
//!   fan-triangulated; every other element and property is skipped;
//! - [`read_vertex_properties`] and [`for_each_vertex`]: any named scalar properties of the
//!   `vertex` element (e.g. `x y z nx ny nz` of an oriented point cloud), everything else
//!   skipped; the elements after `vertex` are not read.
//!
//! Every error is a [`MeshError`] naming the file and the line (`Parse`: header, ASCII body)
//! or the element instance (`Invalid`, e.g. `vertex 12`, `face 7` in a binary body).

use crate::text::{self, fields, lines, show};
use geometry::{MeshError, TriMesh};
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
    /// Header line of its declaration.
    line: usize,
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

/// A parse error at a 1-based line.
fn perr(path: &Path, line: usize, message: String) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    }
}

/// A parsed header.
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body_start: usize,
    /// Number of header lines (up to and including `end_header`).
    lines: usize,
}

impl Header {
    /// Parses the header: text lines up to `end_header`.
    fn parse(path: &Path, bytes: &[u8]) -> Result<Header, MeshError> {
        let perr = |line: usize, message: String| perr(path, line, message);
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
                        line: number,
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
        Ok(Header {
            format,
            elements,
            body_start,
            lines: header_lines,
        })
    }

    /// The index of the `vertex` element, and for each of its properties the index in `wanted`
    /// of the scalar property it supplies (`None`: skipped).
    fn vertex_slots(
        &self,
        path: &Path,
        wanted: &[&str],
    ) -> Result<(usize, Vec<Option<usize>>), MeshError> {
        let Some(vi) = self.elements.iter().position(|e| e.name == b"vertex") else {
            return Err(perr(
                path,
                self.lines,
                "the header declares no `vertex` element".to_string(),
            ));
        };
        let vertex = &self.elements[vi];
        let mut slots = vec![None; vertex.props.len()];
        for (k, name) in wanted.iter().enumerate() {
            let Some(i) = vertex.props.iter().position(|p| p.name == name.as_bytes()) else {
                return Err(perr(
                    path,
                    vertex.line,
                    format!(
                        "the vertex element has no property {name} (needed: {})",
                        wanted.join(" ")
                    ),
                ));
            };
            if vertex.props[i].list.is_some() {
                return Err(perr(
                    path,
                    vertex.line,
                    format!("vertex property {name} is a list, a scalar is needed"),
                ));
            }
            slots[i] = Some(k);
        }
        Ok((vi, slots))
    }

    /// The declared counts of the elements `0..=last` must fit in the body `data`: a binary
    /// instance takes at least the bytes of its scalars and list counts, an ASCII instance one
    /// line. Else a `Parse` error at the declaration of the first element that does not fit,
    /// naming its count (so that a huge count is reported as such, not as the garbage read
    /// where the file ran out).
    fn check_room(&self, path: &Path, data: &[u8], last: usize) -> Result<(), MeshError> {
        let ascii = self.format == Format::Ascii;
        let room = if ascii {
            data.iter().filter(|&&b| b == b'\n').count() + 1
        } else {
            data.len()
        };
        let mut used = 0usize;
        for el in self.elements.iter().take(last.saturating_add(1)) {
            let each: usize = if ascii {
                usize::from(!el.props.is_empty())
            } else {
                el.props.iter().map(|p| p.list.unwrap_or(p.ty).size()).sum()
            };
            if each == 0 {
                continue;
            }
            let left = room - used;
            match each.checked_mul(el.count) {
                Some(need) if need <= left => used += need,
                _ => {
                    let (unit, what) = if ascii {
                        ("lines", "one line")
                    } else {
                        ("bytes", "bytes")
                    };
                    let each_text = if ascii {
                        what.to_string()
                    } else {
                        format!("at least {each} {what}")
                    };
                    return Err(perr(
                        path,
                        el.line,
                        format!(
                            "element {} declares {} instances, but the body has room for at most {} ({left} {unit} left, {each_text} each): a wrong count or a truncated file",
                            show(&el.name),
                            el.count,
                            left / each
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Reads the body: every instance of the elements `0..=last`, property by property.
    /// `visit(element, instance, event)` sees the values of the elements in `interested` (the
    /// others are read and dropped, or skipped in bulk when binary with a fixed size); its
    /// error is located at the instance's line (ASCII) or as the element instance (binary).
    fn walk(
        &self,
        path: &Path,
        bytes: &[u8],
        last: usize,
        interested: &[usize],
        mut visit: impl FnMut(usize, usize, Event) -> Result<(), Fail>,
    ) -> Result<(), MeshError> {
        let format = self.format;
        let header_lines = self.lines;
        let data = &bytes[self.body_start..];
        self.check_room(path, data, last)?;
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
        let locate =
            |name: &[u8], index: usize, line: Option<usize>, last: usize, m: Fail| match line {
                Some(line) => perr(path, line, format!("{} {index}: {m}", show(name))),
                None if matches!(format, Format::Ascii) => {
                    perr(path, last, format!("{} {index}: {m}", show(name)))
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
        for (ei, el) in self
            .elements
            .iter()
            .enumerate()
            .take(last.saturating_add(1))
        {
            if el.props.is_empty() {
                continue; // nothing to read (and a huge count must not spin)
            }
            let seen = interested.contains(&ei);
            // an uninteresting binary element of fixed size: skipped at once
            if let Body::Binary { data, pos, .. } = &mut body {
                let fixed: Option<usize> = el
                    .props
                    .iter()
                    .map(|p| p.list.is_none().then_some(p.ty.size()))
                    .sum();
                if let (false, Some(size)) = (seen, fixed) {
                    let left = data.len() - *pos;
                    match size.checked_mul(el.count) {
                        Some(total) if total <= left => *pos += total,
                        _ => {
                            return Err(locate(
                                &el.name,
                                left / size,
                                None,
                                0,
                                "the file ends inside this element (truncated?)".to_string(),
                            ))
                        }
                    }
                    continue;
                }
            }
            for index in 0..el.count {
                let mut line = None;
                let result = (|| -> Result<(), Fail> {
                    let (mut rec, l) = body.record()?;
                    line = l;
                    for (k, prop) in el.props.iter().enumerate() {
                        match prop.list {
                            None => {
                                let v = rec.value(prop.ty)?;
                                if seen {
                                    visit(ei, index, Event::Scalar(k, v))?;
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
                                if seen {
                                    visit(ei, index, Event::List(k, n))?;
                                }
                                for _ in 0..n {
                                    let v = rec.value(prop.ty)?;
                                    if seen {
                                        visit(ei, index, Event::Item(k, v))?;
                                    }
                                }
                            }
                        }
                    }
                    rec.finish()?;
                    if seen {
                        visit(ei, index, Event::End(line))?;
                    }
                    Ok(())
                })();
                if let Err(m) = result {
                    return Err(locate(&el.name, index, line, last_line(&body), m));
                }
            }
        }
        Ok(())
    }
}

/// What [`Header::walk`] reports of an element instance, in the order of the file.
enum Event {
    /// The value of scalar property `k`.
    Scalar(usize, Val),
    /// List property `k` has this many items (reported next as [`Event::Item`]).
    List(usize, usize),
    /// An item of list property `k`.
    Item(usize, Val),
    /// The instance is complete; its 1-based line in an ASCII body (`None`: binary).
    End(Option<usize>),
}

/// Scalar properties of the `vertex` element of a PLY file, as read by
/// [`read_vertex_properties`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlyVertices {
    /// The property names, in the order asked.
    pub names: Vec<String>,
    /// The values, vertex after vertex, each vertex's in the order of `names` (as read,
    /// converted to `f64`; not checked to be finite).
    pub values: Vec<f64>,
}

impl PlyVertices {
    /// Number of vertices (`0` if no property was asked).
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.names.len()).unwrap_or(0)
    }

    /// No vertices?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Vertex `i`'s values, in the order of [`names`](Self::names).
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn row(&self, i: usize) -> &[f64] {
        let k = self.names.len();
        &self.values[i * k..(i + 1) * k]
    }

    /// The vertices' values, vertex by vertex.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.values.chunks_exact(self.names.len().max(1))
    }
}

/// Reads the scalar properties `wanted` (by name, any order, any scalar type) of the `vertex`
/// element of a PLY file's `bytes` (`path` names it in errors): `ascii`,
/// `binary_little_endian` or `binary_big_endian`. Other vertex properties (lists included) and
/// other elements are skipped; the elements after `vertex` are not read.
///
/// Errors ([`MeshError`], naming `path`): a malformed header or body (`Parse` with the 1-based
/// line in the header or an ASCII body; `Invalid` naming the element instance, e.g.
/// `vertex 17`, in a binary body), no `vertex` element, or a `wanted` property missing or a
/// list (`Parse` at the line declaring the element, naming the property).
///
/// ```
/// use std::path::Path;
/// use mesh_io::ply::read_vertex_properties;
/// let text = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty uchar red\n\
///              property float y\nend_header\n1 255 2\n3 0 4\n";
/// let v = read_vertex_properties(Path::new("a.ply"), text, &["y", "x"]).unwrap();
/// assert_eq!(v.len(), 2);
/// assert_eq!(v.row(1), &[4.0, 3.0]);
/// ```
pub fn read_vertex_properties(
    path: &Path,
    bytes: &[u8],
    wanted: &[&str],
) -> Result<PlyVertices, MeshError> {
    let mut values = Vec::new();
    for_each_vertex(path, bytes, wanted, |_, row| {
        values.extend_from_slice(row);
        Ok(())
    })?;
    Ok(PlyVertices {
        names: wanted.iter().map(|s| s.to_string()).collect(),
        values,
    })
}

/// Like [`read_vertex_properties`], but hands each vertex's values (in the order of `wanted`)
/// to `each(index, values)` as it is read, and returns the number of vertices. An `Err(message)`
/// of `each` stops the reading and is returned located like the reader's own errors: a
/// `Parse` error at the vertex's line (ASCII), or an `Invalid` error for element
/// `vertex INDEX` (binary), the message prefixed by `vertex INDEX: ` in the ASCII case.
pub fn for_each_vertex(
    path: &Path,
    bytes: &[u8],
    wanted: &[&str],
    mut each: impl FnMut(usize, &[f64]) -> Result<(), String>,
) -> Result<usize, MeshError> {
    let header = Header::parse(path, bytes)?;
    let (vi, slots) = header.vertex_slots(path, wanted)?;
    let mut row = vec![0.0f64; wanted.len()];
    header.walk(path, bytes, vi, &[vi], |_, index, event| match event {
        Event::Scalar(k, v) => {
            if let Some(j) = slots[k] {
                row[j] = v.as_f64();
            }
            Ok(())
        }
        Event::List(..) | Event::Item(..) => Ok(()),
        Event::End(_) => each(index, &row),
    })?;
    Ok(header.elements[vi].count)
}

/// Parses a PLY file into a mesh (see [`crate::load`]): the mesh and, for an ASCII body, the
/// 1-based line of each triangle's face (empty for a binary body).
pub(crate) fn parse(path: &Path, bytes: &[u8]) -> Result<(TriMesh, Vec<u32>), MeshError> {
    let header = Header::parse(path, bytes)?;
    let (vi, slots) = header.vertex_slots(path, &["x", "y", "z"])?;
    let elements = &header.elements;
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
                        path,
                        header.lines,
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

    let mut vertices: Vec<DVec3> = Vec::with_capacity(nv.min(1 << 24));
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // The line of each triangle's face (ASCII only; stays empty for a binary body).
    let mut tri_line: Vec<u32> = Vec::new();
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    let mut in_face = false;
    let mut p = [0.0f64; 3];
    let interested: Vec<usize> = std::iter::once(vi).chain(fi).collect();
    let last = elements.len().saturating_sub(1);
    header.walk(path, bytes, last, &interested, |ei, _, event| {
        if ei == vi {
            match event {
                Event::Scalar(k, v) => {
                    if let Some(axis) = slots[k] {
                        p[axis] = v.as_f64();
                    }
                }
                Event::End(_) => vertices.push(text::point(p[0], p[1], p[2])?),
                Event::List(..) | Event::Item(..) => {}
            }
        }
        if Some(ei) == fi {
            match event {
                Event::List(k, n) if Some(k) == face_list => {
                    if n < 3 {
                        return Err(format!("a face needs at least 3 vertices, found {n}"));
                    }
                    poly.clear();
                    in_face = true;
                }
                Event::Item(k, v) if Some(k) == face_list => {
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
                Event::End(line) if in_face => {
                    text::fan(&poly, &mut triangles);
                    if let Some(l) = line {
                        tri_line.resize(triangles.len(), u32::try_from(l).unwrap_or(u32::MAX));
                    }
                    in_face = false;
                }
                _ => {}
            }
        }
        Ok(())
    })?;
    Ok((
        TriMesh {
            vertices,
            triangles,
        },
        tri_line,
    ))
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
        let (m, lines) = parse(Path::new("t.ply"), text).unwrap();
        assert_eq!(m.vertices[1], DVec3::X);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(lines, vec![13], "the face's line");
    }

    const NORMALS: [&str; 6] = ["x", "y", "z", "nx", "ny", "nz"];

    #[test]
    fn vertex_properties_ascii_any_order_lists_and_elements_skipped() {
        let text = b"ply\nformat ascii 1.0\nelement camera 1\nproperty float a\n\
            element vertex 2\nproperty double nz\nproperty float x\nproperty uchar red\n\
            property float y\nproperty list uchar int idx\nproperty float z\n\
            property float nx\nproperty short ny\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n7\n\
            1 0.5 255 0.25 2 9 9 0.125 0 0\n\n-1 1 0 2 0 3 0 1\nnot read\n";
        let v = read_vertex_properties(Path::new("a.ply"), text, &NORMALS).unwrap();
        assert_eq!(v.names, NORMALS);
        assert_eq!(v.len(), 2);
        assert_eq!(v.row(0), &[0.5, 0.25, 0.125, 0.0, 0.0, 1.0]);
        assert_eq!(v.row(1), &[1.0, 2.0, 3.0, 0.0, 1.0, -1.0]);
        assert_eq!(v.rows().count(), 2);
        // nothing asked: just the count
        let none = read_vertex_properties(Path::new("a.ply"), text, &[]).unwrap();
        assert!(none.is_empty() && none.rows().next().is_none());
        assert_eq!(
            for_each_vertex(Path::new("a.ply"), text, &[], |_, _| Ok(())),
            Ok(2)
        );
    }

    /// A binary cloud: a list element first, vertices `x y` (float) `z` (double) `conf` (int)
    /// `nx ny nz` (float), then faces.
    fn binary(big: bool) -> Vec<u8> {
        let fmt = if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut b = format!(
            "ply\r\nformat {fmt} 1.0\r\nelement junk 2\r\nproperty list uchar short l\r\n\
             element vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty double z\r\n\
             property int conf\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\n\
             element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
        )
        .into_bytes();
        let put = |b: &mut Vec<u8>, le: &[u8]| {
            let mut v = le.to_vec();
            if big {
                v.reverse();
            }
            b.extend(v);
        };
        b.extend([1u8, 0, 0, 0]); // junk: lists of 1 and 0 shorts
        for k in 0..2 {
            let k = k as f32;
            put(&mut b, &(1.0 + k).to_le_bytes());
            put(&mut b, &2.0f32.to_le_bytes());
            put(&mut b, &(3.0 + f64::from(k)).to_le_bytes());
            put(&mut b, &(-5i32).to_le_bytes());
            for n in [0.0f32, 1.0, 0.0] {
                put(&mut b, &n.to_le_bytes());
            }
        }
        b
    }

    #[test]
    fn vertex_properties_binary_both_endians() {
        for big in [false, true] {
            let v = read_vertex_properties(Path::new("b.ply"), &binary(big), &NORMALS).unwrap();
            assert_eq!(v.len(), 2, "big {big}");
            assert_eq!(v.row(0), &[1.0, 2.0, 3.0, 0.0, 1.0, 0.0]);
            assert_eq!(v.row(1), &[2.0, 2.0, 4.0, 0.0, 1.0, 0.0]);
            let v = read_vertex_properties(Path::new("b.ply"), &binary(big), &["conf"]).unwrap();
            assert_eq!(v.values, vec![-5.0, -5.0]);
        }
    }

    #[test]
    fn vertex_properties_errors_name_file_and_place() {
        let path = Path::new("c.ply");
        // a missing property: the line declaring the vertex element
        let text = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
            property float y\nproperty float z\nend_header\n0 0 0\n";
        let e = read_vertex_properties(path, text, &NORMALS).unwrap_err();
        assert_eq!(
            e,
            MeshError::Parse {
                path: path.into(),
                line: 3,
                message: "the vertex element has no property nx (needed: x y z nx ny nz)".into()
            }
        );
        assert!(e.to_string().starts_with("c.ply:3: "), "{e}");
        // a list where a scalar is wanted
        let text = b"ply\nformat ascii 1.0\ncomment c\nelement vertex 1\n\
            property list uchar float x\nend_header\n1 0\n";
        let e = read_vertex_properties(path, text, &["x"]).unwrap_err();
        assert!(matches!(e, MeshError::Parse { line: 4, .. }), "{e}");
        assert!(e.to_string().contains("x is a list"), "{e}");
        // no vertex element
        let e = read_vertex_properties(path, b"ply\nformat ascii 1.0\nend_header\n", &["x"]);
        assert!(e.unwrap_err().to_string().contains("no `vertex` element"));
        // a bad ASCII value: its line and vertex
        let text = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n\
            end_header\n1\nzz\n";
        let e = read_vertex_properties(path, text, &["x"]).unwrap_err();
        assert!(matches!(e, MeshError::Parse { line: 7, .. }), "{e}");
        assert!(
            e.to_string().contains("vertex 1: 'zz' is not a number"),
            "{e}"
        );
        // a truncated binary body: the element
        let mut b = binary(false);
        b.truncate(b.len() - 3);
        let e = read_vertex_properties(path, &b, &NORMALS).unwrap_err();
        assert!(matches!(e, MeshError::Parse { line: 5, .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains(
                "element vertex declares 2 instances, but the body has room for at most 1"
            ) && msg.contains("truncated"),
            "{msg}"
        );
        // a truncated fixed-size element skipped in bulk
        let text = b"ply\nformat binary_little_endian 1.0\nelement junk 3\nproperty int a\n\
            element vertex 1\nproperty float x\nend_header\n\x01\x00\x00\x00\x02\x00";
        let e = read_vertex_properties(path, text, &["x"]).unwrap_err();
        assert!(matches!(&e, MeshError::Parse { line: 3, .. }), "{e}");
        assert!(
            e.to_string().contains("element junk declares 3 instances"),
            "{e}"
        );
        // the callback's error, located
        let e = for_each_vertex(path, &binary(true), &["z"], |i, v| {
            if v[0] > 3.5 {
                Err(format!("z = {} too big at {i}", v[0]))
            } else {
                Ok(())
            }
        })
        .unwrap_err();
        assert_eq!(
            e,
            MeshError::Invalid {
                path: path.into(),
                element: "vertex 1".into(),
                message: "z = 4 too big at 1".into()
            }
        );
    }
}
