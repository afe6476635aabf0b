//! The command-line syntax of analytic shapes (thesis 5.3's test shapes), e.g.
//! `difference(box(1,1,1), sphere(1.3))`.
//!
//! Grammar (whitespace allowed between all tokens):
//!
//! ```text
//! shape  := name '(' arg (',' arg)* ')'
//! arg    := shape | number
//! sphere(r)                      ball of radius r at the origin
//! torus(R, r)                    torus about z, R > r > 0
//! box(hx, hy, hz)                box [-h, h]
//! capsule(h, r)                  segment (0,0,-h)..(0,0,h) swept by radius r (h >= 0)
//! gyroid(period, t, radius)      GyroidInSphere, 0 < t < 1.5
//! union(A, B) | intersection(A, B) | difference(A, B)
//! ```
//!
//! Numbers are Rust `f64` literals (`1`, `-0.5`, `2e-3`). Errors carry the byte column of the
//! offending token ([`SpecError`]); no input string makes the parser panic (nesting deeper than
//! [`MAX_DEPTH`] is an error, not a stack overflow).

use crate::shapes::{
    AnalyticShape, BoxShape, Capsule, Difference, GyroidInSphere, Intersection, Sphere, Torus,
    Union,
};
use glam::DVec3;
use std::fmt;

/// Deepest CSG nesting accepted.
pub const MAX_DEPTH: usize = 64;

/// A parsed shape.
pub type Shape = Box<dyn AnalyticShape>;

/// What is wrong with a spec.
#[derive(Clone, Debug, PartialEq)]
pub enum SpecProblem {
    /// The text ended where more was expected (`what`).
    UnexpectedEnd {
        /// What was expected.
        what: &'static str,
    },
    /// Another character than the one expected.
    Expected {
        /// What was expected.
        what: &'static str,
        /// What was found.
        found: char,
    },
    /// A name that is not a shape.
    UnknownShape(String),
    /// A token that is neither a name nor a number.
    BadNumber(String),
    /// Wrong number of arguments.
    ArgumentCount {
        /// The shape.
        shape: &'static str,
        /// How many it takes.
        expected: usize,
        /// How many were given.
        found: usize,
    },
    /// A number where a shape is needed, or the converse.
    ArgumentKind {
        /// The shape.
        shape: &'static str,
        /// Which argument (0-based).
        index: usize,
        /// `"a number"` or `"a shape"`.
        expected: &'static str,
    },
    /// A parameter that is NaN or infinite.
    NonFinite {
        /// The parameter.
        name: &'static str,
    },
    /// A parameter that must be positive (or non-negative) is not.
    NonPositive {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A torus with `R <= r`.
    TorusRadii {
        /// Major radius.
        big_r: f64,
        /// Minor radius.
        r: f64,
    },
    /// The gyroid threshold is not in `(0, 1.5)`.
    GyroidThickness(f64),
    /// Text after the shape.
    TrailingText,
    /// Nesting deeper than [`MAX_DEPTH`].
    TooDeep,
}

/// The most characters of a token a message shows ([`excerpt`]).
const TOKEN_CHARS: usize = 40;

/// The most characters of a whole spec a message should show ([`excerpt`]).
pub const SPEC_CHARS: usize = 80;

/// `text` for a message: whole if it has at most `max` characters (`max >= 8`), else a window
/// of about `max` characters around the byte `column` (clamped to the text; `0`: the start)
/// with `...` where it was cut and the full length, e.g. `...,1,1,1) (14086 characters)`.
/// Never splits a character.
pub fn excerpt(text: &str, column: usize, max: usize) -> String {
    let n = text.chars().count();
    let max = max.max(8);
    if n <= max {
        return text.to_string();
    }
    let at = text.char_indices().take_while(|&(b, _)| b < column).count();
    let keep = max - 6;
    let start = at.saturating_sub(keep / 2).min(n - keep);
    let window: String = text.chars().skip(start).take(keep).collect();
    let head = if start > 0 { "..." } else { "" };
    let tail = if start + keep < n { "..." } else { "" };
    format!("{head}{window}{tail} ({n} characters)")
}

/// A spec error: the problem and the byte column (0-based) where it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// Byte offset in the spec.
    pub column: usize,
    /// The problem.
    pub problem: SpecProblem,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "shape spec, column {}: ", self.column)?;
        match &self.problem {
            SpecProblem::UnexpectedEnd { what } => write!(f, "unexpected end, expected {what}"),
            SpecProblem::Expected { what, found } => write!(f, "expected {what}, found {found:?}"),
            SpecProblem::UnknownShape(s) => write!(
                f,
                "unknown shape {:?} (sphere, torus, box, capsule, gyroid, union, intersection, difference)",
                excerpt(s, 0, TOKEN_CHARS)
            ),
            SpecProblem::BadNumber(s) => {
                write!(f, "not a number: {:?}", excerpt(s, 0, TOKEN_CHARS))
            }
            SpecProblem::ArgumentCount {
                shape,
                expected,
                found,
            } => write!(f, "{shape} takes {expected} arguments, got {found}"),
            SpecProblem::ArgumentKind {
                shape,
                index,
                expected,
            } => write!(f, "{shape}: argument {} must be {expected}", index + 1),
            SpecProblem::NonFinite { name } => write!(f, "{name} is not finite"),
            SpecProblem::NonPositive { name, value } => write!(f, "{name} = {value} must be > 0"),
            SpecProblem::TorusRadii { big_r, r } => {
                write!(f, "torus needs R > r, got R = {big_r}, r = {r}")
            }
            SpecProblem::GyroidThickness(t) => {
                write!(f, "gyroid threshold {t} must be in (0, 1.5)")
            }
            SpecProblem::TrailingText => write!(f, "unexpected text after the shape"),
            SpecProblem::TooDeep => write!(f, "nesting deeper than {MAX_DEPTH}"),
        }
    }
}

impl std::error::Error for SpecError {}

enum Arg {
    Num(f64, usize),
    Shape(Shape, usize),
}

struct Parser<'a> {
    s: &'a str,
    pos: usize,
}

fn err<T>(column: usize, problem: SpecProblem) -> Result<T, SpecError> {
    Err(SpecError { column, problem })
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while let Some(c) = self.peek() {
            if c.is_whitespace() {
                self.pos += c.len_utf8();
            } else {
                break;
            }
        }
    }
    fn peek(&self) -> Option<char> {
        self.s.get(self.pos..).and_then(|r| r.chars().next())
    }
    fn expect(&mut self, ch: char, what: &'static str) -> Result<(), SpecError> {
        self.skip_ws();
        match self.peek() {
            Some(c) if c == ch => {
                self.pos += c.len_utf8();
                Ok(())
            }
            Some(c) => err(self.pos, SpecProblem::Expected { what, found: c }),
            None => err(self.pos, SpecProblem::UnexpectedEnd { what }),
        }
    }
    /// A maximal run of characters that may form a name or a number.
    fn token(&mut self) -> &str {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '+' | '-') {
                self.pos += 1;
            } else {
                break;
            }
        }
        &self.s[start..self.pos]
    }
    fn arg(&mut self, depth: usize) -> Result<Arg, SpecError> {
        self.skip_ws();
        let start = self.pos;
        let tok = self.token().to_string();
        if tok.is_empty() {
            return match self.peek() {
                Some(c) => err(
                    start,
                    SpecProblem::Expected {
                        what: "a shape or a number",
                        found: c,
                    },
                ),
                None => err(
                    start,
                    SpecProblem::UnexpectedEnd {
                        what: "a shape or a number",
                    },
                ),
            };
        }
        let save = self.pos;
        self.skip_ws();
        if self.peek() == Some('(') {
            return Ok(Arg::Shape(self.shape_args(&tok, start, depth)?, start));
        }
        self.pos = save;
        match tok.parse::<f64>() {
            Ok(x) => Ok(Arg::Num(x, start)),
            Err(_) if tok.starts_with(|c: char| c.is_ascii_alphabetic()) => {
                err(start, SpecProblem::UnknownShape(tok))
            }
            Err(_) => err(start, SpecProblem::BadNumber(tok)),
        }
    }
    fn shape(&mut self, depth: usize) -> Result<Shape, SpecError> {
        match self.arg(depth)? {
            Arg::Shape(s, _) => Ok(s),
            Arg::Num(_, at) => err(
                at,
                SpecProblem::Expected {
                    what: "a shape name",
                    found: self.s[at..].chars().next().unwrap_or(' '),
                },
            ),
        }
    }
    /// After the name `name` (at `at`), with the parser before `(`.
    fn shape_args(&mut self, name: &str, at: usize, depth: usize) -> Result<Shape, SpecError> {
        if depth >= MAX_DEPTH {
            return err(at, SpecProblem::TooDeep);
        }
        let known: &'static str = match name {
            "sphere" => "sphere",
            "torus" => "torus",
            "box" => "box",
            "capsule" => "capsule",
            "gyroid" => "gyroid",
            "union" => "union",
            "intersection" => "intersection",
            "difference" => "difference",
            _ => return err(at, SpecProblem::UnknownShape(name.to_string())),
        };
        self.expect('(', "'('")?;
        let mut args = vec![self.arg(depth + 1)?];
        loop {
            self.skip_ws();
            match self.peek() {
                Some(',') => {
                    self.pos += 1;
                    args.push(self.arg(depth + 1)?);
                }
                Some(')') => {
                    self.pos += 1;
                    break;
                }
                Some(c) => {
                    return err(
                        self.pos,
                        SpecProblem::Expected {
                            what: "',' or ')'",
                            found: c,
                        },
                    )
                }
                None => return err(self.pos, SpecProblem::UnexpectedEnd { what: "',' or ')'" }),
            }
        }
        build(known, at, args)
    }
}

/// The numbers of `args` (all must be numbers, `names.len()` of them).
fn numbers(
    shape: &'static str,
    at: usize,
    args: &[Arg],
    names: &[&'static str],
) -> Result<Vec<f64>, SpecError> {
    if args.len() != names.len() {
        return err(
            at,
            SpecProblem::ArgumentCount {
                shape,
                expected: names.len(),
                found: args.len(),
            },
        );
    }
    let mut out = Vec::with_capacity(args.len());
    for (index, (a, &name)) in args.iter().zip(names).enumerate() {
        match a {
            Arg::Num(x, p) => {
                if !x.is_finite() {
                    return err(*p, SpecProblem::NonFinite { name });
                }
                out.push(*x);
            }
            Arg::Shape(_, p) => {
                return err(
                    *p,
                    SpecProblem::ArgumentKind {
                        shape,
                        index,
                        expected: "a number",
                    },
                )
            }
        }
    }
    Ok(out)
}

fn positive(x: f64, name: &'static str, at: usize) -> Result<f64, SpecError> {
    if x > 0.0 {
        Ok(x)
    } else {
        err(at, SpecProblem::NonPositive { name, value: x })
    }
}

fn arg_pos(a: &Arg) -> usize {
    match a {
        Arg::Num(_, p) | Arg::Shape(_, p) => *p,
    }
}

fn build(shape: &'static str, at: usize, args: Vec<Arg>) -> Result<Shape, SpecError> {
    let p = |i: usize| args.get(i).map_or(at, arg_pos);
    Ok(match shape {
        "sphere" => {
            let v = numbers(shape, at, &args, &["r"])?;
            Box::new(Sphere {
                center: DVec3::ZERO,
                r: positive(v[0], "r", p(0))?,
            })
        }
        "torus" => {
            let v = numbers(shape, at, &args, &["R", "r"])?;
            let big_r = positive(v[0], "R", p(0))?;
            let r = positive(v[1], "r", p(1))?;
            if big_r <= r {
                return err(p(0), SpecProblem::TorusRadii { big_r, r });
            }
            Box::new(Torus { big_r, r })
        }
        "box" => {
            let v = numbers(shape, at, &args, &["hx", "hy", "hz"])?;
            Box::new(BoxShape {
                half: DVec3::new(
                    positive(v[0], "hx", p(0))?,
                    positive(v[1], "hy", p(1))?,
                    positive(v[2], "hz", p(2))?,
                ),
            })
        }
        "capsule" => {
            let v = numbers(shape, at, &args, &["h", "r"])?;
            if v[0] < 0.0 {
                return err(
                    p(0),
                    SpecProblem::NonPositive {
                        name: "h",
                        value: v[0],
                    },
                );
            }
            Box::new(Capsule {
                a: DVec3::new(0.0, 0.0, -v[0]),
                b: DVec3::new(0.0, 0.0, v[0]),
                r: positive(v[1], "r", p(1))?,
            })
        }
        "gyroid" => {
            let v = numbers(shape, at, &args, &["period", "t", "radius"])?;
            let period = positive(v[0], "period", p(0))?;
            if !(v[1] > 0.0 && v[1] < 1.5) {
                return err(p(1), SpecProblem::GyroidThickness(v[1]));
            }
            Box::new(GyroidInSphere {
                period,
                thickness: v[1],
                radius: positive(v[2], "radius", p(2))?,
            })
        }
        _ => {
            if args.len() != 2 {
                return err(
                    at,
                    SpecProblem::ArgumentCount {
                        shape,
                        expected: 2,
                        found: args.len(),
                    },
                );
            }
            let mut it = args.into_iter();
            let mut next = |index: usize| -> Result<Shape, SpecError> {
                match it.next() {
                    Some(Arg::Shape(s, _)) => Ok(s),
                    Some(Arg::Num(_, p)) => err(
                        p,
                        SpecProblem::ArgumentKind {
                            shape,
                            index,
                            expected: "a shape",
                        },
                    ),
                    None => err(
                        at,
                        SpecProblem::ArgumentCount {
                            shape,
                            expected: 2,
                            found: index,
                        },
                    ),
                }
            };
            let a = next(0)?;
            let b = next(1)?;
            match shape {
                "union" => Box::new(Union(a, b)),
                "intersection" => Box::new(Intersection(a, b)),
                _ => Box::new(Difference(a, b)),
            }
        }
    })
}

/// Parses a shape spec (see the module docs).
pub fn parse(spec: &str) -> Result<Shape, SpecError> {
    let mut p = Parser { s: spec, pos: 0 };
    let s = p.shape(0)?;
    p.skip_ws();
    if p.pos < spec.len() {
        return err(p.pos, SpecProblem::TrailingText);
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_shapes() {
        let s = parse(" difference( box(1, 1,1) ,sphere( 1.3 ) ) ").expect("parse");
        assert!(s.value(DVec3::ZERO) > 0.0);
        assert!(s.value(DVec3::splat(0.95)) < 0.0);
        let t = parse("torus(1, 0.25)").expect("torus");
        assert_eq!(
            t.exact_volume(),
            Some(2.0 * std::f64::consts::PI.powi(2) / 16.0)
        );
        assert!(parse("capsule(0.5,0.2)").is_ok());
        assert!(parse("gyroid(1,0.3,1.5)").is_ok());
        assert!(parse("union(sphere(1),intersection(box(1,2,3),sphere(2e0)))").is_ok());
    }

    #[test]
    fn excerpts_are_short() {
        assert_eq!(excerpt("sphere(1)", 3, SPEC_CHARS), "sphere(1)");
        let long = format!("sphere({})", vec!["1"; 7000].join(","));
        let x = excerpt(&long, 0, SPEC_CHARS);
        assert!(x.starts_with("sphere(1,1"), "{x}");
        let total = format!(" ({} characters)", long.len());
        assert!(x.ends_with(&format!("...{total}")), "{x}");
        assert!(x.chars().count() < SPEC_CHARS + 30, "{x}");
        let x = excerpt(&long, long.len(), SPEC_CHARS);
        assert!(
            x.starts_with("...") && x.ends_with(&format!("1,1){total}")),
            "{x}"
        );
        let x = excerpt(&long, 7000, SPEC_CHARS);
        assert!(
            x.starts_with("...") && x.ends_with(&format!("...{total}")),
            "{x}"
        );
        // multi-byte characters are never split
        let wide = "é".repeat(500);
        assert!(excerpt(&wide, 301, 40).starts_with("...é"));
        for bad in [
            format!("{}(1)", "x".repeat(10_000)),
            format!("sphere({}x)", "1".repeat(10_000)),
        ] {
            let e = parse(&bad).err().expect("refused").to_string();
            assert!(e.len() < 200 && e.contains("(10"), "{e}");
        }
    }

    #[test]
    fn errors_name_the_column() {
        let e = |s: &str| match parse(s) {
            Ok(_) => panic!("{s} parsed"),
            Err(e) => e,
        };
        assert_eq!(e("sphere(1) x").column, 10);
        assert_eq!(e("sphere(1) x").problem, SpecProblem::TrailingText);
        assert_eq!(
            e("sphear(1)").problem,
            SpecProblem::UnknownShape("sphear".into())
        );
        assert!(matches!(
            e("box(1,2)").problem,
            SpecProblem::ArgumentCount {
                expected: 3,
                found: 2,
                ..
            }
        ));
        let t = e("torus(1, 2)");
        assert_eq!(t.column, 6);
        assert!(matches!(t.problem, SpecProblem::TorusRadii { .. }));
        let r = e("sphere( -1)");
        assert_eq!(r.column, 8);
        assert!(matches!(
            r.problem,
            SpecProblem::NonPositive { name: "r", .. }
        ));
        assert!(matches!(
            e("sphere(inf)").problem,
            SpecProblem::NonFinite { .. }
        ));
        assert!(matches!(
            e("sphere(NaN)").problem,
            SpecProblem::NonFinite { .. }
        ));
        assert!(matches!(
            e("sphere(1").problem,
            SpecProblem::UnexpectedEnd { .. }
        ));
        assert!(matches!(
            e("union(sphere(1), 2)").problem,
            SpecProblem::ArgumentKind { .. }
        ));
        assert!(matches!(
            e("sphere(box(1,1,1))").problem,
            SpecProblem::ArgumentKind { .. }
        ));
        let deep = "union(".repeat(100);
        assert!(matches!(e(&deep).problem, SpecProblem::TooDeep));
        assert!(matches!(e("").problem, SpecProblem::UnexpectedEnd { .. }));
    }

    proptest! {
        #[test]
        fn random_strings_never_panic(s in "\\PC{0,40}") {
            let _ = parse(&s);
        }
        #[test]
        fn random_spec_like_strings_never_panic(s in "[a-z(),0-9.e+ -]{0,60}") {
            let _ = parse(&s);
        }
    }
}
