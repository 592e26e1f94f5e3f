//! [`SourceError`], the located error of every loader, and RON parsing that produces it.

use super::locate::{check_nesting, locate, Position};

/// An error at a place in a source file: what every loader of RON files reports.
///
/// Displayed as `file:line:col: field `path`: message`, the form editors and terminals link.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{}: {}{message}", pos.map(|p| p.to_string()).unwrap_or_else(|| "?".into()), field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
pub struct SourceError {
    /// The file (as given by the caller).
    pub file: String,
    /// Where in the file, when known.
    pub pos: Option<Position>,
    /// The field path (`joints[2].low_deg`) or field name, when known.
    pub field: Option<String>,
    /// What is wrong, lowercase.
    pub message: String,
}

impl SourceError {
    /// An error about the field at `path` in `text`, located by [`locate`]. A field the file
    /// leaves out (its value a default) is placed at the nearest enclosing field the file has
    /// (`arms[0].plant` for `arms[0].plant.noise_deg`).
    pub fn at_field(file: &str, text: &str, path: &str, message: impl Into<String>) -> Self {
        let mut pos = locate(text, path);
        let mut rest = path;
        while pos.is_none() {
            let Some(cut) = rest.rfind(['.', '[']) else {
                break;
            };
            rest = &rest[..cut];
            pos = locate(text, rest);
        }
        Self {
            file: file.to_string(),
            pos,
            field: Some(path.to_string()),
            message: message.into(),
        }
    }
}

/// The RON options every rst loader uses: `UNWRAP_VARIANT_NEWTYPES` (flat module configs) and
/// `IMPLICIT_SOME` (optional fields written without `Some(...)`).
pub fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES
            | ron::extensions::Extensions::IMPLICIT_SOME,
    )
}

/// Deserialize `text` (the contents of `file`) with [`ron_options`], after
/// [`check_nesting`], turning a RON error into a
/// [`SourceError`] with line, column and, where RON names it, the field and the valid choices.
pub fn from_ron_str<T: serde::de::DeserializeOwned>(
    file: &str,
    text: &str,
) -> Result<T, SourceError> {
    check_nesting(file, text)?;
    ron_options()
        .from_str(text)
        .map_err(|e| ron_error(file, &e))
}

/// Convert a RON error into a [`SourceError`].
pub fn ron_error(file: &str, e: &ron::error::SpannedError) -> SourceError {
    use ron::Error as E;
    let pos = Some(Position {
        line: e.span.start.line,
        col: e.span.start.col,
    });
    let list = |xs: &[&str]| {
        xs.iter()
            .map(|x| format!("`{x}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let (field, message) = match &e.code {
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => (
            Some(found.clone()),
            format!(
                "unknown field `{found}`{}; expected one of {}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default(),
                list(expected)
            ),
        ),
        E::MissingStructField { field, outer } => (
            Some(field.to_string()),
            format!(
                "missing field `{field}`{}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default()
            ),
        ),
        E::DuplicateStructField { field, outer } => (
            Some(field.to_string()),
            format!(
                "duplicate field `{field}`{}",
                outer
                    .as_ref()
                    .map(|o| format!(" in `{o}`"))
                    .unwrap_or_default()
            ),
        ),
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => (
            outer.clone(),
            format!(
                "unknown variant `{found}`; expected one of {}",
                list(expected)
            ),
        ),
        other => (None, lowercase_first(&other.to_string())),
    };
    SourceError {
        file: file.to_string(),
        pos,
        field,
        message,
    }
}

fn lowercase_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
