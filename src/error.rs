//! Input errors: every bad world or vehicle file is reported once, with the
//! place in the file (`file:line:col`) and what to do about it.

use std::fmt;
use std::path::{Path, PathBuf};

/// A 1-based position inside an input file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceLocation {
    pub file: PathBuf,
    pub line: usize,
    pub col: usize,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.col)
    }
}

/// Bad input (exit code 2): a world or vehicle file that cannot be read,
/// parsed or validated.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// Where the problem is; `None` only when there is no file to point into
    /// (e.g. a command-line override).
    pub location: Option<SourceLocation>,
    /// Any file that could not be read (its location is meaningless then).
    pub missing_file: Option<PathBuf>,
    /// One-line cause.
    pub message: String,
    /// What the user should do.
    pub hint: Option<String>,
}

impl InputError {
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            location: None,
            missing_file: None,
            message: message.into(),
            hint: None,
        }
    }

    pub fn at(mut self, location: SourceLocation) -> Self {
        self.location = Some(location);
        self
    }

    pub fn hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// A file that could not be read.
    pub fn unreadable(path: &Path, err: &std::io::Error) -> Self {
        Self {
            location: None,
            missing_file: Some(path.to_path_buf()),
            message: format!("cannot read {}: {err}", path.display()),
            hint: Some(
                "check the path (relative paths inside a world file are relative to that file)"
                    .into(),
            ),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(loc) = &self.location {
            write!(f, "{loc}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some(h) = &self.hint {
            write!(f, "\n  help: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

/// Locates a field's value in RON source text, so that semantic errors (a
/// value that parses but is not allowed) point into the file like parse
/// errors do. `path` is a chain of field names, e.g. `["controller", "gain"]`;
/// each is searched for as `name:` after the previous one, skipping comments
/// and strings. Falls back to the last field found (or 1:1).
pub fn locate_field(file: &Path, source: &str, path: &[&str]) -> SourceLocation {
    let mut from = 0usize;
    let mut found = None;
    for name in path {
        match find_key(source, from, name) {
            Some(pos) => {
                found = Some(pos);
                from = pos + name.len();
            }
            None => break,
        }
    }
    let offset = found.unwrap_or(0);
    offset_to_location(file, source, offset)
}

/// Byte offset → 1-based line and column (columns count characters).
pub fn offset_to_location(file: &Path, source: &str, offset: usize) -> SourceLocation {
    let before = &source[..offset.min(source.len())];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    SourceLocation {
        file: file.to_path_buf(),
        line,
        col,
    }
}

/// Position of `name` used as a field key (`name` followed by optional
/// whitespace and `:`) at or after byte `from`, outside comments and strings.
fn find_key(source: &str, from: usize, name: &str) -> Option<usize> {
    let bytes = source.as_bytes();
    let mut i = from;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            _ => {
                let is_ident_start = i == 0 || !is_ident(bytes[i - 1]);
                if is_ident_start && source[i..].starts_with(name) {
                    let after = i + name.len();
                    let boundary = bytes.get(after).is_none_or(|b| !is_ident(*b));
                    let rest = source[after..].trim_start();
                    if boundary && rest.starts_with(':') && !rest.starts_with("::") {
                        return Some(i);
                    }
                }
                i += 1;
            }
        }
    }
    None
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Parses RON with the extensions dronesim allows (`implicit_some`, so
/// `max_speed: 2.0` means `Some(2.0)`), turning ron's span into a location.
pub fn parse_ron<T: serde::de::DeserializeOwned>(
    file: &Path,
    source: &str,
) -> Result<T, InputError> {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    options.from_str(source).map_err(|e| {
        let loc = SourceLocation {
            file: file.to_path_buf(),
            line: e.span.start.line,
            col: e.span.start.col,
        };
        InputError::new(e.code.to_string())
            .at(loc)
            .hint("see the world/vehicle file reference in README.md")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_field_skipping_comments() {
        let src = "(\n  // gain: 5\n  controller: (\n    gain: 1.0,\n  ),\n  gain: 2,\n)";
        let loc = locate_field(Path::new("w.ron"), src, &["controller", "gain"]);
        assert_eq!((loc.line, loc.col), (4, 5));
        let top = locate_field(Path::new("w.ron"), src, &["controller"]);
        assert_eq!((top.line, top.col), (3, 3));
    }
}
