//! The error of a value the user gave (`InputError`), and how numbers are written in messages:
//! a leaf below every layer. What a command fails with, and its exit code, is `cli::error`.

use thiserror::Error;

/// A value the user gave that cannot be used: the flag (or key) and the value are named.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{flag} {value}: {reason}")]
pub struct InputError {
    pub flag: String,
    pub value: String,
    pub reason: String,
}

impl InputError {
    /// The value is shown short: a number as [`num`] writes it, any text cut to 60
    /// characters.
    pub fn new(flag: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        InputError {
            flag: flag.into(),
            value: short(&value.to_string()),
            reason: reason.into(),
        }
    }
}

/// A number for a message: plain where that is short (0.25, 12000), else in exponent form
/// with the fewest digits that give it back (1e-320, 1.7e308); never hundreds of digits.
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A number for a summary line: six decimals where that is short and exact enough, else six
/// significant digits in exponent form (1.234568e-200, not 0.000000).
pub fn sig(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&a) {
        format!("{v:.6}")
    } else {
        format!("{v:.6e}")
    }
}

/// A value for a message: a long number rewritten by [`num`], a long text cut.
pub fn short(text: &str) -> String {
    const MAX: usize = 60;
    if text.len() > 12 {
        if let Ok(v) = text.trim().parse::<f64>() {
            return num(v);
        }
    }
    if text.chars().count() > MAX {
        let cut: String = text.chars().take(MAX - 3).collect();
        return format!("{cut}...");
    }
    text.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short_and_give_the_value_back() {
        for v in [
            1e-320, 1.7e308, -2.5e-9, 0.25, 12000.0, 0.0, 1e7, 123456.789,
        ] {
            let s = num(v);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap(), v);
        }
        let e = InputError::new("--kappa", 1e-320, "x");
        assert_eq!(e.value, "1e-320");
        let long = "a".repeat(500);
        assert!(InputError::new("--title", &long, "x").value.len() <= 60);
        assert_eq!(InputError::new("--lambda", "0:1:5", "x").value, "0:1:5");
    }
}
