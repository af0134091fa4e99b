//! Scene errors: one line naming the file, the JSON path of the key and the
//! offending value.

use std::fmt;

/// What went wrong with a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// The file could not be read.
    Io,
    /// Not valid JSON.
    Syntax,
    /// A value of the wrong JSON type.
    Type,
    /// A required key is absent.
    Missing,
    /// A value out of its valid range (or not finite).
    Invalid,
    /// A feature this project does not support.
    Unsupported,
    /// The scene would need too much memory.
    TooLarge,
    /// A dynamic particle starts inside or too close to a boundary.
    Placement,
    /// The scene has no dynamic particles.
    Empty,
}

/// An error in a scene file. Displays as one line:
/// `origin: path = value: message` (path and value where known).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    pub kind: SceneErrorKind,
    /// The file (or other origin) of the scene.
    pub origin: String,
    /// JSON path of the key, e.g. `Materials[1].PIISPH.porosity` (may be empty).
    pub path: String,
    /// The offending value as written (may be absent).
    pub value: Option<String>,
    pub message: String,
}

/// Longest value echoed in a message.
const MAX_VALUE_CHARS: usize = 80;

impl SceneError {
    pub(crate) fn new(kind: SceneErrorKind, path: &str, message: impl Into<String>) -> Self {
        Self {
            kind,
            origin: String::new(),
            path: path.to_string(),
            value: None,
            message: one_line(&message.into()),
        }
    }

    /// Attach the offending value (shortened to one line of at most 80 characters).
    pub(crate) fn with_value(mut self, value: impl fmt::Display) -> Self {
        let mut text = one_line(&value.to_string());
        if text.chars().count() > MAX_VALUE_CHARS {
            text = text.chars().take(MAX_VALUE_CHARS - 1).collect::<String>() + "…";
        }
        self.value = Some(text);
        self
    }

    /// Name the file the error belongs to.
    pub(crate) fn in_origin(mut self, origin: &str) -> Self {
        self.origin = origin.to_string();
        self
    }

    pub(crate) fn invalid(path: &str, value: impl fmt::Display, message: &str) -> Self {
        Self::new(SceneErrorKind::Invalid, path, message).with_value(value)
    }

    pub(crate) fn unsupported(path: &str, value: impl fmt::Display, message: &str) -> Self {
        Self::new(SceneErrorKind::Unsupported, path, message).with_value(value)
    }

    pub(crate) fn missing(path: &str) -> Self {
        Self::new(SceneErrorKind::Missing, path, "missing required key")
    }
}

/// `text` on one line: runs of whitespace (line breaks included) become one
/// space, other control characters are escaped (`\u{1b}`), so that nothing
/// a scene file holds can break the line or drive a terminal.
pub(crate) fn one_line(text: &str) -> String {
    escape_controls(&text.split_whitespace().collect::<Vec<_>>().join(" "))
}

/// `text` with control characters and line or paragraph separators escaped.
pub(crate) fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}') {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A string as a JSON string literal (quoted, escaped), for messages.
pub(crate) fn quoted(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let origin = if self.origin.is_empty() {
            "<scene>".to_string()
        } else {
            escape_controls(&self.origin)
        };
        write!(f, "{origin}: ")?;
        if !self.path.is_empty() {
            write!(f, "{}", self.path)?;
            if let Some(v) = &self.value {
                write!(f, " = {v}")?;
            }
            write!(f, ": ")?;
        } else if let Some(v) = &self.value {
            write!(f, "{v}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displays_as_one_line_with_path_and_value() {
        let e = SceneError::invalid(
            "Materials[1].PIISPH.porosity",
            1.2,
            "porosity must be in [0, 1)",
        )
        .in_origin("a.json");
        assert_eq!(
            e.to_string(),
            "a.json: Materials[1].PIISPH.porosity = 1.2: porosity must be in [0, 1)"
        );
        let e = SceneError::new(SceneErrorKind::Type, "x", "two\nlines");
        assert!(!e.to_string().contains('\n'));
        // Nothing in a file name, value or message breaks the line.
        let e = SceneError::invalid("Materials[0].id", quoted("a\nb\u{1b}[2J"), "bad\u{2028}id")
            .in_origin("dir\nname/a.json");
        let text = e.to_string();
        assert_eq!(text.lines().count(), 1, "{text}");
        assert!(!text.contains('\u{1b}'), "{text}");
        assert!(text.starts_with("dir\\nname/a.json: "), "{text}");
        assert!(text.contains("\"a\\nb\\u001b[2J\""), "{text}");
    }
}
