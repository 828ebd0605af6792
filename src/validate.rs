//! Range and finiteness checks for user-supplied values, and the one error they return; the words
//! a user names a choice by ([`Named`]); and whose fault an error is ([`ErrorKind`]).
//!
//! The ground floor of the crate: it imports nothing of it, so every stage (camera files, the
//! scenario, the CLI's flags) reports a bad value the same way: the key, the value as written, and
//! what would have been accepted.
//!
//! # Example
//!
//! ```
//! use heliotwist::validate::{check_positive, check_range};
//! assert!(check_positive("blade.chord_m", 0.75).is_ok());
//! let e = check_positive("blade.chord_m", -1.0).unwrap_err();
//! assert_eq!(e.to_string(), "invalid value for blade.chord_m: -1 (allowed: a finite number > 0)");
//! assert!(check_range("camera.tilt_deg", 50.0, -45.0, 45.0, "deg").is_err());
//! ```

use std::fmt::Display;

/// A value outside what is allowed. Every check in the crate returns this.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid value for {key}: {value} (allowed: {allowed})")]
pub struct InvalidValue {
    /// The dotted key or flag, e.g. `blade.chord_m` or `--count`.
    pub key: String,
    /// The value found, as written.
    pub value: String,
    /// What would have been accepted.
    pub allowed: String,
}

/// Whose fault an error is, as a program calling the library reports it: the user's input (a
/// value, a scenario or camera file, a frame: exit status 2 in the CLI), or the run itself (I/O,
/// a computation that failed). Each of the crate's error types says which of its cases is which
/// (its `kind()`), so no caller keeps a list of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Something the user gave and can fix.
    UserInput,
    /// Anything else.
    Run,
}

/// A choice a user names by a word (a command-line flag's value, a report's label): every value
/// with its word. The words are the ones the scenario's TOML uses where the type is also a key's.
pub trait Named: Copy + PartialEq + 'static {
    /// Every value with its word, in the order a listing shows them.
    const NAMES: &'static [(&'static str, Self)];

    /// The value's word.
    fn word(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, v)| *v == self)
            .map_or("?", |(w, _)| w)
    }

    /// The value a word names; an error naming `key` and the words allowed otherwise.
    fn from_word(key: &str, word: &str) -> Result<Self, InvalidValue> {
        Self::NAMES
            .iter()
            .find(|(w, _)| *w == word)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let words: Vec<&str> = Self::NAMES.iter().map(|(w, _)| *w).collect();
                InvalidValue::new(key, word, format!("one of {}", words.join(", ")))
            })
    }
}

impl InvalidValue {
    /// An invalid value is always the user's to fix.
    pub fn kind(&self) -> ErrorKind {
        ErrorKind::UserInput
    }

    /// Build the error for `key` holding `value`.
    pub fn new(key: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// A value that must be finite and strictly positive.
pub fn check_positive(key: &str, value: f64) -> Result<(), InvalidValue> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(InvalidValue::new(key, value, "a finite number > 0"))
    }
}

/// A value that must be finite and zero or positive.
pub fn check_non_negative(key: &str, value: f64) -> Result<(), InvalidValue> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(InvalidValue::new(key, value, "a finite number >= 0"))
    }
}

/// A value that must be finite (any sign).
pub fn check_finite(key: &str, value: f64) -> Result<(), InvalidValue> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InvalidValue::new(key, value, "a finite number"))
    }
}

/// A finite value in `[lo, hi]`, with its unit for the message (`"deg"`, `""` for none).
pub fn check_range(
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), InvalidValue> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(InvalidValue::new(key, value, format!("{lo} to {hi}{unit}")))
    }
}

/// An integer in `[lo, hi]`.
pub fn check_count(key: &str, value: usize, lo: usize, hi: usize) -> Result<(), InvalidValue> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(InvalidValue::new(
            key,
            value,
            format!("an integer from {lo} to {hi}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundaries() {
        assert!(check_positive("k", 0.0).is_err());
        assert!(check_positive("k", f64::NAN).is_err());
        assert!(check_non_negative("k", 0.0).is_ok());
        assert!(check_non_negative("k", -1e-300).is_err());
        assert!(check_finite("k", f64::NEG_INFINITY).is_err());
        assert!(check_range("k", 45.0, -45.0, 45.0, "deg").is_ok());
        assert!(check_range("k", f64::NAN, -45.0, 45.0, "deg").is_err());
        assert!(check_count("k", 5001, 2, 5000).is_err());
        let e = check_count("blade.elements", 1, 2, 5000).expect_err("too few");
        assert_eq!(e.key, "blade.elements");
        assert_eq!(e.allowed, "an integer from 2 to 5000");
    }
}
