//! Where an error points: values read with the place they came from, the tables they sit in,
//! and errors that name the file and, from a span, the line and column.

use std::fmt::Display;
use std::ops::Range;
use std::path::Path;

use glam::{DVec3, Vec3};
use toml::Spanned;

use super::schema::Field;
use crate::{Error, Result};

/// Makes errors that name the file and, from a span, the line and column.
pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
    pub(super) text: &'a str,
    /// Where the mesh and texture files it names are looked for.
    pub(super) files: &'a dyn crate::assets::Files,
}

/// A value read from the file, or its default, with where to point an error about it: at the
/// value, or at its table when the file leaves it out (`given` false).
pub(super) struct At<T> {
    pub(super) value: T,
    pub(super) span: Option<Range<usize>>,
    pub(super) given: bool,
}

impl<T> At<T> {
    pub(super) fn place(&self) -> (Option<Range<usize>>, bool) {
        (self.span.clone(), self.given)
    }
}

/// Where to point an error about a relation between values: at the first of them the file
/// gives, else at the first's table.
pub(super) fn first_given(places: &[(Option<Range<usize>>, bool)]) -> Option<Range<usize>> {
    places
        .iter()
        .find(|(_, given)| *given)
        .or(places.first())
        .and_then(|(span, _)| span.clone())
}

/// A table of the file: the prefix its field names take in messages and its span.
pub(super) struct Table<'a> {
    pub(super) checker: &'a Checker<'a>,
    pub(super) prefix: String,
    pub(super) span: Option<Range<usize>>,
}

impl Checker<'_> {
    pub(super) fn error(&self, span: Option<Range<usize>>, message: impl Display) -> Error {
        // The crate's errors are one line; a toml message could, in principle, hold several.
        let message = message.to_string().replace('\n', "; ");
        match span {
            Some(span) => {
                let (line, column) = line_column(self.text, span.start);
                Error::SceneFile {
                    path: self.path.to_path_buf(),
                    line,
                    column,
                    message,
                }
            }
            None => Error::asset(self.path, message),
        }
    }

    pub(super) fn table<T>(
        &self,
        prefix: impl Into<String>,
        table: Option<&Spanned<T>>,
    ) -> Table<'_> {
        Table {
            checker: self,
            prefix: prefix.into(),
            span: table.map(Spanned::span),
        }
    }

    /// The folder relative paths are resolved against.
    pub(super) fn folder(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }
}

impl Table<'_> {
    pub(super) fn error<T>(&self, at: &At<T>, message: impl Display) -> Error {
        self.checker.error(at.span.clone(), message)
    }

    /// A field's values, or `default` where the file leaves it out; refused unless finite.
    pub(super) fn numbers<T: Number, const N: usize>(
        &self,
        field: &Field<[T; N]>,
        name: &str,
        default: [T; N],
    ) -> Result<At<[T; N]>> {
        match field {
            None => Ok(At {
                value: default,
                span: self.span.clone(),
                given: false,
            }),
            Some(field) => self.check_finite(name, *field.get_ref(), Some(field.span())),
        }
    }

    pub(super) fn check_finite<T: Number, const N: usize>(
        &self,
        name: &str,
        value: [T; N],
        span: Option<Range<usize>>,
    ) -> Result<At<[T; N]>> {
        // TOML has `inf` and `nan`, and an f64 past f32's range reads as an infinite f32.
        if value.iter().all(|x| Number::is_finite(*x)) {
            Ok(At {
                value,
                span,
                given: true,
            })
        } else {
            let shown = if N == 1 {
                format!("{}", value[0])
            } else {
                format!("{value:?}")
            };
            Err(self.checker.error(
                span,
                format!(
                    "{}{name} must be finite (and within {}'s range), got {shown}",
                    self.prefix,
                    T::NAME
                ),
            ))
        }
    }

    /// A position: f64, as the scene keeps positions.
    pub(super) fn position(
        &self,
        field: &Field<[f64; 3]>,
        name: &str,
        default: DVec3,
    ) -> Result<At<DVec3>> {
        let at = self.numbers(field, name, default.to_array())?;
        let limit = crate::scene::MAX_COORDINATE;
        if at.value.iter().any(|c| c.abs() > limit) {
            return Err(self.checker.error(
                at.span.clone(),
                format!(
                    "{}{name} must lie within {limit:e} of the origin, got {:?}",
                    self.prefix, at.value
                ),
            ));
        }
        Ok(At {
            value: DVec3::from_array(at.value),
            span: at.span,
            given: at.given,
        })
    }

    pub(super) fn vec3(
        &self,
        field: &Field<[f32; 3]>,
        name: &str,
        default: Vec3,
    ) -> Result<At<Vec3>> {
        let at = self.numbers(field, name, default.to_array())?;
        Ok(At {
            value: Vec3::from_array(at.value),
            span: at.span,
            given: at.given,
        })
    }

    pub(super) fn number(&self, field: &Field<f32>, name: &str, default: f32) -> Result<At<f32>> {
        let at = match field {
            None => At {
                value: [default],
                span: self.span.clone(),
                given: false,
            },
            Some(field) => self.check_finite(name, [*field.get_ref()], Some(field.span()))?,
        };
        Ok(At {
            value: at.value[0],
            span: at.span,
            given: at.given,
        })
    }
}

/// The 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A scene file's number: f32 for most fields, f64 for positions.
pub(super) trait Number: Copy + std::fmt::Debug + std::fmt::Display {
    const NAME: &'static str;
    fn is_finite(self) -> bool;
}

impl Number for f32 {
    const NAME: &'static str = "f32";
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

impl Number for f64 {
    const NAME: &'static str = "f64";
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}
