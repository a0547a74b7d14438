//! adl-text: the one way every adl parser turns a message that may quote a user's text into one
//! line.
//!
//! A parser's message often quotes what it read: serde names an unknown key, toml a bad value,
//! csv a header. Those bytes are the user's and may hold a newline or a carriage return (a JSON
//! key `"\rob"`, a quoted TOML key, a quoted CSV header), which would make the error two lines.
//! Every error that can carry such text goes through [`escape_controls`] (quoted text: each
//! control character becomes its Rust escape, so nothing is lost), [`collapse`] (a library's
//! own multi-line message: runs of whitespace become one space) or [`parse_error`] (a parser's
//! message with the line of the byte offset it points at).
//!
//! The domains' TOML files (block-insertion scenes, Lego parts) share one error type,
//! [`TomlError`]: malformed text or an invalid field, a line naming the file's kind and name.
//! The domains may not depend on each other, so it lives here.

/// `text` with its control characters (newline, carriage return, tab, NUL, DEL, ...) escaped
/// as in a Rust string (`\n`, `\r`, `\t`, `\u{0}`), so that a message quoting it stays one
/// line and shows what the file holds.
pub fn escape_controls(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A library's multi-line message (a snippet, a debug dump) as one line: every run of
/// whitespace, line breaks among them, becomes one space; other control characters are escaped.
pub fn collapse(text: &str) -> String {
    escape_controls(&text.split_whitespace().collect::<Vec<_>>().join(" "))
}

/// A parser's error as one line: `message` without its trailing period and with its control
/// characters escaped ([`escape_controls`]), plus ` (line L)` when the byte `offset` of the
/// error in `text` is known. The domains' TOML parsers (scenes, parts) and the own-data schema
/// share it, so their errors read alike.
pub fn parse_error(message: &str, offset: Option<usize>, text: &str) -> String {
    let message = escape_controls(message.trim().trim_end_matches('.'));
    match offset {
        Some(at) => {
            let line = text.get(..at).unwrap_or(text).matches('\n').count() + 1;
            format!("{message} (line {line})")
        }
        None => message,
    }
}

/// An error of a domain's TOML file (a block-insertion scene, a Lego part), one line naming
/// what the file describes (`kind`, e.g. `scene`), its name and the field or the parser's
/// message: `scene env9: malformed TOML: invalid type: ... (line 2)`, `part l-6x6: field
/// bricks[0].w: 0 is outside 1..=24 studs`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TomlError {
    /// The text is not valid TOML or does not match the schema (unknown or missing field, ...).
    Malformed {
        /// What the file describes (`scene`, `part`).
        kind: &'static str,
        /// Its name (the file stem).
        name: String,
        /// The parser's message, one line ([`parse_error`]).
        message: String,
    },
    /// A field has an invalid value.
    Invalid {
        /// What the file describes (`scene`, `part`).
        kind: &'static str,
        /// Its name (the file stem).
        name: String,
        /// The offending field, e.g. `walls[2].size`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl TomlError {
    /// The parser's error on `text`: its `message` and the byte `offset` it points at, made one
    /// line by [`parse_error`] (with ` (line L)` when the offset is known).
    pub fn malformed(
        kind: &'static str,
        name: &str,
        message: &str,
        offset: Option<usize>,
        text: &str,
    ) -> TomlError {
        TomlError::Malformed {
            kind,
            name: name.to_string(),
            message: parse_error(message, offset, text),
        }
    }

    /// An invalid value of `field`; `message` says what is wrong.
    pub fn invalid(
        kind: &'static str,
        name: &str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> TomlError {
        TomlError::Invalid {
            kind,
            name: name.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for TomlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TomlError::Malformed {
                kind,
                name,
                message,
            } => write!(f, "{kind} {name}: malformed TOML: {message}"),
            TomlError::Invalid {
                kind,
                name,
                field,
                message,
            } => write!(f, "{kind} {name}: field {field}: {message}"),
        }
    }
}

impl std::error::Error for TomlError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_other_text_kept() {
        assert_eq!(escape_controls("plain `ü` text"), "plain `ü` text");
        assert_eq!(
            escape_controls("unknown field `\rob\n\t\u{0}\u{7f}`"),
            "unknown field `\\rob\\n\\t\\u{0}\\u{7f}`"
        );
    }

    #[test]
    fn a_multi_line_message_collapses_to_one_line() {
        assert_eq!(
            collapse("  first\n  second\r\n\tthird \u{1b} "),
            "first second third \\u{1b}"
        );
    }

    #[test]
    fn a_parse_error_is_one_line_with_the_line_of_its_offset() {
        let text = "a = 1\nb = 2\n\"c\\nd\" = 3\n";
        let at = text.find("\"c").unwrap();
        assert_eq!(
            parse_error("unknown field `c\nd`, expected `a` or `b`.", Some(at), text),
            "unknown field `c\\nd`, expected `a` or `b` (line 3)"
        );
        assert_eq!(parse_error("bad.", None, text), "bad");
        // An offset past the end counts the lines of the whole text.
        assert_eq!(parse_error("x", Some(999), text), "x (line 4)");
    }

    #[test]
    fn a_toml_error_names_the_file_and_the_field_or_the_line() {
        let text = "# a scene\nwalls = 3\n";
        let at = text.find('3').unwrap();
        let malformed = TomlError::malformed("scene", "env9", "invalid type.", Some(at), text);
        assert_eq!(
            malformed.to_string(),
            "scene env9: malformed TOML: invalid type (line 2)"
        );
        assert_eq!(
            TomlError::invalid("part", "l-6x6", "bricks[0].w", "0 is outside 1..=24 studs")
                .to_string(),
            "part l-6x6: field bricks[0].w: 0 is outside 1..=24 studs"
        );
    }
}
