//! [`Shift`]: how the world a plan is executed in differs from the one that trained the model,
//! as the user writes it (`noise=0.0045`, or several pairs `noise=0.0045,friction=0.6`).
//!
//! It is parsed once, where the user's text arrives, and then travels as this value: it keeps
//! the text exactly as written (reports show and record that text, so `report.json` keeps its
//! bytes) beside the parsed `(key, value)` pairs a domain applies. What the keys mean is each
//! domain's business (its registry entry's shift hook in `adl-commands`); this type only checks
//! the form: `key=value` pairs separated by commas, each value a finite number >= 0.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A shifted world: `key=value[,key=value...]`, each value a finite number >= 0 (its unit is
/// the key's: a noise in metres, a friction coefficient). Displays and serializes as the text
/// it was parsed from; equal when that text is equal.
#[derive(Clone, Debug, PartialEq)]
pub struct Shift {
    /// The text as written.
    text: String,
    /// The parsed pairs, in the order written.
    pairs: Vec<(String, f64)>,
}

/// Why a text is not a [`Shift`] (one line, quoting the offending part).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShiftError(String);

impl fmt::Display for ShiftError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ShiftError {}

impl Shift {
    /// The text as the user wrote it.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The `(key, value)` pairs in the order written (keys trimmed; at least one pair).
    pub fn pairs(&self) -> &[(String, f64)] {
        &self.pairs
    }
}

impl FromStr for Shift {
    type Err = ShiftError;

    /// Parse `key=value[,key=value...]`; an error quotes the part that is not `key=value` or the
    /// value that is not a finite number >= 0 (controls escaped, so the message stays one line).
    fn from_str(text: &str) -> Result<Self, ShiftError> {
        let pairs = text
            .split(',')
            .map(|part| {
                let (key, value) = part.split_once('=').ok_or_else(|| {
                    ShiftError(format!("{part:?} is not key=value (e.g. noise=0.0045)"))
                })?;
                let v: f64 = value
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                    .ok_or_else(|| ShiftError(format!("{value:?} is not a finite number >= 0")))?;
                Ok((key.trim().to_string(), v))
            })
            .collect::<Result<Vec<_>, ShiftError>>()?;
        Ok(Shift {
            text: text.to_string(),
            pairs,
        })
    }
}

impl fmt::Display for Shift {
    /// The text as written.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl Serialize for Shift {
    /// The text as written (a JSON string).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.text)
    }
}

impl<'de> Deserialize<'de> for Shift {
    /// A string, parsed as the user's text is (`str::parse`).
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shift_keeps_its_text_and_exposes_its_pairs() {
        let s: Shift = "noise=0.0045, friction = 0.6".parse().unwrap();
        assert_eq!(s.to_string(), "noise=0.0045, friction = 0.6");
        assert_eq!(s.as_str(), "noise=0.0045, friction = 0.6");
        assert_eq!(
            s.pairs(),
            [("noise".to_string(), 0.0045), ("friction".to_string(), 0.6)]
        );
        let one: Shift = "noise=0".parse().unwrap();
        assert_eq!(one.pairs(), [("noise".to_string(), 0.0)]);
    }

    #[test]
    fn a_bad_shift_is_a_one_line_error_quoting_the_bad_part() {
        let err = |t: &str| t.parse::<Shift>().unwrap_err().to_string();
        assert_eq!(
            err("noise"),
            r#""noise" is not key=value (e.g. noise=0.0045)"#
        );
        assert_eq!(err(""), r#""" is not key=value (e.g. noise=0.0045)"#);
        assert_eq!(err("noise=-1"), r#""-1" is not a finite number >= 0"#);
        assert_eq!(err("noise=nan"), r#""nan" is not a finite number >= 0"#);
        assert_eq!(err("noise=inf"), r#""inf" is not a finite number >= 0"#);
        assert_eq!(
            err("noise=1,x"),
            r#""x" is not key=value (e.g. noise=0.0045)"#
        );
        assert_eq!(
            err("a\nb"),
            r#""a\nb" is not key=value (e.g. noise=0.0045)"#
        );
    }

    #[test]
    fn a_shift_serializes_as_its_text_and_reads_back_checked() {
        let s: Shift = "friction=0.6".parse().unwrap();
        assert_eq!(serde_json::to_string(&s).unwrap(), r#""friction=0.6""#);
        let back: Shift = serde_json::from_str(r#""friction=0.6""#).unwrap();
        assert_eq!(back, s);
        let bad = serde_json::from_str::<Shift>(r#""friction""#).unwrap_err();
        assert_eq!(
            bad.to_string(),
            r#""friction" is not key=value (e.g. noise=0.0045)"#
        );
        assert!(
            serde_json::from_str::<Shift>("0.6").is_err(),
            "not a string"
        );
    }
}
