//! A sampled axis `LO:HI:N[:log]` and the checks on it.

use crate::error::InputError;

/// `n` points from `lo` to `hi` inclusive, evenly spaced, or evenly in log when `log`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
    pub log: bool,
}

/// What the physics allows for a parameter on an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// Strictly positive (kappa, a duration).
    Positive,
    /// Zero or positive (lambda).
    NonNegative,
}

/// Parses a finite number for `flag`, with the domain check.
pub fn parse_value(flag: &str, text: &str, domain: Domain) -> Result<f64, InputError> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| InputError::new(flag, text, "is not a number"))?;
    check_value(flag, v, domain)
}

/// Checks a number for `flag`: finite and in the domain.
pub fn check_value(flag: &str, v: f64, domain: Domain) -> Result<f64, InputError> {
    if !v.is_finite() {
        return Err(InputError::new(flag, v, "must be finite"));
    }
    match domain {
        Domain::Positive if v <= 0.0 => Err(InputError::new(flag, v, "must be greater than 0")),
        Domain::NonNegative if v < 0.0 => Err(InputError::new(flag, v, "must not be negative")),
        // -0 is 0 (so that no output prints "-0").
        _ => Ok(if v == 0.0 { 0.0 } else { v }),
    }
}

/// The largest count any option takes (the memory checks of the commands refuse most of
/// this range first, naming both sizes).
pub const MAX_COUNT: f64 = 1e12;

/// A count: a whole number >= 1 written as `1000000` or `1e6`, at most [`MAX_COUNT`]. The
/// error is the reason, for the caller to prefix with what the count is.
pub fn parse_count(text: &str) -> Result<u64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| "is not a number".to_string())?;
    if !v.is_finite() || v < 1.0 || v.fract() != 0.0 {
        return Err("must be a whole number of at least 1".into());
    }
    if v > MAX_COUNT {
        return Err(format!("must be at most {MAX_COUNT:e}"));
    }
    Ok(v as u64)
}

impl Axis {
    pub fn new(lo: f64, hi: f64, n: usize, log: bool) -> Self {
        Axis { lo, hi, n, log }
    }

    /// Parses `LO:HI:N` or `LO:HI:N:log` for `flag`; a single number is an axis of one point.
    pub fn parse(flag: &str, text: &str, domain: Domain) -> Result<Self, InputError> {
        let parts: Vec<&str> = text.split(':').collect();
        let err = |reason: &str| InputError::new(flag, text, reason);
        if parts.len() == 1 {
            let v = parse_value(flag, parts[0], domain)?;
            return Ok(Axis::new(v, v, 1, false));
        }
        if !(3..=4).contains(&parts.len()) {
            return Err(err("expected LO:HI:N or LO:HI:N:log"));
        }
        let log = match parts.get(3) {
            None => false,
            Some(&"log") => true,
            Some(_) => return Err(err("the fourth field may only be 'log'")),
        };
        let lo = parse_value(flag, parts[0], domain).map_err(|e| err(&e.reason))?;
        let hi = parse_value(flag, parts[1], domain).map_err(|e| err(&e.reason))?;
        let n = parse_count(parts[2]).map_err(|r| err(&format!("the count N {r}")))? as usize;
        if log && lo <= 0.0 {
            return Err(err("a log axis needs LO > 0"));
        }
        if hi < lo {
            return Err(err("HI is below LO (reversed range)"));
        }
        if hi == lo && n > 1 {
            return Err(err("the range is empty (LO = HI) but N > 1"));
        }
        Ok(Axis::new(lo, hi, n, log))
    }

    /// The i-th point (i < n). Endpoints are exact.
    pub fn value(&self, i: usize) -> f64 {
        if self.n <= 1 {
            return self.lo;
        }
        if i == 0 {
            return self.lo;
        }
        if i + 1 == self.n {
            return self.hi;
        }
        let t = i as f64 / (self.n - 1) as f64;
        if self.log {
            (self.lo.ln() + t * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + t * (self.hi - self.lo)
        }
    }

    pub fn values(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.value(i)).collect()
    }

    /// Fractional index of `v` on the axis (0 at lo, n-1 at hi), for drawing.
    pub fn position(&self, v: f64) -> f64 {
        if self.n <= 1 || self.hi == self.lo {
            return 0.0;
        }
        let t = if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        t * (self.n - 1) as f64
    }

    /// `LO:HI:N[:log]`, the form it was given in.
    pub fn spec(&self) -> String {
        format!(
            "{}:{}:{}{}",
            self.lo,
            self.hi,
            self.n,
            if self.log { ":log" } else { "" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_linear_and_log() {
        let a = Axis::parse("--lambda", "0:1:11", Domain::NonNegative).unwrap();
        assert_eq!(a.n, 11);
        assert!((a.value(3) - 0.3).abs() < 1e-15);
        assert_eq!(a.value(10), 1.0);
        let k = Axis::parse("--kappa", "1e-2:1e2:5:log", Domain::Positive).unwrap();
        assert!((k.value(2) - 1.0).abs() < 1e-14);
        assert!((k.position(10.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_ranges_naming_the_flag() {
        for bad in [
            "1:0:5",
            "0:1:0",
            "0:1",
            "a:1:3",
            "0:inf:3",
            "0:1:3:lin",
            "1:1:3",
            "0:1:2.5",
            "0:1:1e13",
            "0:1:-3",
        ] {
            let e = Axis::parse("--lambda", bad, Domain::NonNegative).unwrap_err();
            assert_eq!(e.flag, "--lambda");
            assert_eq!(e.value, bad);
        }
        assert!(Axis::parse("--kappa", "0:1:3:log", Domain::Positive).is_err());
        // A count may be written as -n is: 1e3 is 1000.
        assert_eq!(
            Axis::parse("--lambda", "0:1:1e3", Domain::NonNegative)
                .unwrap()
                .n,
            1000
        );
        assert!(Axis::parse("--kappa", "-1:1:3", Domain::Positive).is_err());
        assert!(Axis::parse("--lambda", "-0.1:1:3", Domain::NonNegative).is_err());
    }
}
