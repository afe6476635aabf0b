//! The sites of a clip: their admissibility, and the failures naming a bad site.

use crate::io;
use crate::report::Failure;
use std::path::Path;

/// Checks that every site is admissible for the exact predicates, naming the line of the
/// first that is not.
pub(crate) fn check_sites<P: Copy>(
    path: &Path,
    sites: &[P],
    check: impl Fn(P) -> Result<(), (usize, geom_predicates::InputError)>,
) -> Result<(), Failure> {
    if sites.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no sites (the file holds no point)",
            path.display()
        )));
    }
    for (index, &p) in sites.iter().enumerate() {
        if let Err((axis, e)) = check(p) {
            return Err(Failure::Input(site_message(
                path,
                index,
                &format!("{} {e}", ["x", "y", "z"].get(axis).copied().unwrap_or("a")),
            )));
        }
    }
    Ok(())
}

/// `file:line: message` for the site `index` of a sites file (`file: site index: message`
/// when the line cannot be found).
pub(crate) fn site_message(path: &Path, index: usize, message: &str) -> String {
    match io::point_line(path, index) {
        Some(line) => format!("{}:{line}: {message}", path.display()),
        None => format!("{}: site {index}: {message}", path.display()),
    }
}

/// Where the sites of a clip come from, for its error messages.
#[derive(Copy, Clone)]
pub(crate) enum SitesFrom<'a> {
    /// A sites file: a bad site is bad input, named by its line.
    File(&'a Path),
    /// Computed (the sites of `vcvt cvt`): a bad site is a failure.
    Computed,
}

impl SitesFrom<'_> {
    /// The failure of site `index`, `message` saying what is wrong with it.
    pub(crate) fn site(self, index: usize, message: &str) -> Failure {
        match self {
            SitesFrom::File(path) => Failure::Input(site_message(path, index, message)),
            SitesFrom::Computed => Failure::Other(format!("computed site {index}: {message}")),
        }
    }

    /// The failure of the sites as a whole.
    pub(crate) fn all(self, message: &str) -> Failure {
        match self {
            SitesFrom::File(path) => Failure::Input(format!("{}: {message}", path.display())),
            SitesFrom::Computed => Failure::Other(format!("computed sites: {message}")),
        }
    }
}
