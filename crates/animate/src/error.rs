//! The errors of the animation pipeline.

use std::fmt;

/// Why an animation step failed.
#[derive(Debug)]
pub enum AnimateError {
    /// The skinned sequence (file, skin, animation).
    Skin(crate::skin::SkinError),
    /// A frame's CVT.
    Decompose(crate::decompose::DecomposeError),
    /// The template's patches.
    Patches(crate::patches::PatchError),
    /// The tracking.
    Track(crate::track::TrackError),
    /// A surface query (sampling, closest point).
    Surface(geometry::surface::SurfaceError),
    /// A bad parameter (named in the message).
    Config(String),
}

impl AnimateError {
    /// Whether the error is the input's (a file, a parameter): exit status 2 on the command
    /// line.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            AnimateError::Skin(_) | AnimateError::Config(_) | AnimateError::Patches(_)
        )
    }
}

impl fmt::Display for AnimateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnimateError::Skin(e) => write!(f, "{e}"),
            AnimateError::Decompose(e) => write!(f, "frame CVT: {e}"),
            AnimateError::Patches(e) => write!(f, "patches: {e}"),
            AnimateError::Track(e) => write!(f, "tracking: {e}"),
            AnimateError::Surface(e) => write!(f, "surface: {e}"),
            AnimateError::Config(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for AnimateError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            AnimateError::Skin(e) => Some(e),
            AnimateError::Decompose(e) => Some(e),
            AnimateError::Patches(e) => Some(e),
            AnimateError::Track(e) => Some(e),
            AnimateError::Surface(e) => Some(e),
            AnimateError::Config(_) => None,
        }
    }
}

macro_rules! from {
    ($($t:ty => $v:ident),* $(,)?) => {$(
        impl From<$t> for AnimateError {
            fn from(e: $t) -> AnimateError {
                AnimateError::$v(e)
            }
        }
    )*};
}

from!(
    crate::skin::SkinError => Skin,
    crate::decompose::DecomposeError => Decompose,
    crate::patches::PatchError => Patches,
    crate::track::TrackError => Track,
    geometry::surface::SurfaceError => Surface,
);
