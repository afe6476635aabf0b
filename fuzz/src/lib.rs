//! Fuzz targets: every reader of the workspace and the mesh clip, each a function from bytes
//! to a [`Verdict`]. The engine (mutation, time limits, corpus, crash files) is
//! `xtask/src/fuzz.rs`, run by `cargo xtask fuzz [TARGET] --iters N`; see `fuzz/README.md`.
//!
//! A target must never panic: a reader returns its typed error for bad input (the verdict then
//! names the error's kind, a coarse feature the engine uses to keep diverse inputs), and the
//! clip target checks an oracle and returns [`Verdict::Fail`] when it does not hold.

pub mod clip;
pub mod readers;

/// What one execution of a target found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The target behaved: accepted the input or refused it with a typed error; the string
    /// is a coarse class of the outcome (the error's message with its numbers blanked).
    Pass(String),
    /// An oracle failed: the string says what was seen.
    Fail(String),
}

/// One fuzz target.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// Its name (`cargo xtask fuzz NAME`, `fuzz/corpus/NAME/`).
    pub name: &'static str,
    /// What it exercises.
    pub about: &'static str,
    /// One execution.
    pub run: fn(&[u8]) -> Verdict,
    /// Tokens the mutator may insert (keywords of the format).
    pub dict: &'static [&'static str],
    /// A readable account of an input, written beside a crash (the clip's mesh and sites).
    pub describe: Option<fn(&[u8]) -> String>,
}

/// Every target, in the order `cargo xtask fuzz` runs them.
pub fn targets() -> Vec<Target> {
    let mut t = readers::targets();
    t.push(clip::target());
    t
}

/// The outcome class of an error message: digits and quoted text blanked (`#`, `'_'`), at
/// most 60 characters.
pub fn class_of(message: &str) -> String {
    let mut s = String::new();
    let mut quote = None;
    for c in message.chars() {
        if let Some(q) = quote {
            if c == q {
                quote = None;
                s.push(q);
            }
            continue;
        }
        if c == '\'' || c == '"' || c == '`' {
            quote = Some(c);
            s.push(c);
            s.push('_');
            continue;
        }
        let c = if c.is_ascii_digit() { '#' } else { c };
        if !(c == '#' && s.ends_with('#')) {
            s.push(c);
        }
        if s.len() >= 60 {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_blank_numbers() {
        assert_eq!(class_of("f.obj:12: vertex 305"), "f.obj:#: vertex #");
        assert_eq!(class_of("bad token 'x1y' at 3"), "bad token '_' at #");
    }

    #[test]
    fn names_are_unique() {
        let t = targets();
        let mut names: Vec<_> = t.iter().map(|t| t.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), t.len());
    }
}
