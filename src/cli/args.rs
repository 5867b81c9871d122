//! Value parsers shared by the subcommands: each error names what is wrong with the value;
//! clap adds the flag.

use crate::error::num;
use crate::sample::axis::{check_value, parse_value, Axis, Domain};

fn reason(e: crate::InputError) -> String {
    e.reason
}

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    parse_value("", s, Domain::Positive).map_err(reason)
}

/// A finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    parse_value("", s, Domain::NonNegative).map_err(reason)
}

/// An axis of positive values (`LO:HI:N[:log]`).
pub fn positive_axis(s: &str) -> Result<Axis, String> {
    Axis::parse("", s, Domain::Positive).map_err(reason)
}

/// An axis of non-negative values.
pub fn non_negative_axis(s: &str) -> Result<Axis, String> {
    Axis::parse("", s, Domain::NonNegative).map_err(reason)
}

/// The model's range: kappa in [1e-6, 1e6] is where accuracy is guaranteed and tested;
/// values outside it are accepted but warned about by the caller.
pub const KAPPA_RANGE: (f64, f64) = (1e-6, 1e6);
/// lambda in [0, 100].
pub const LAMBDA_MAX: f64 = 100.0;

/// Warns on stderr when an axis leaves the tested range.
pub fn warn_range(flag: &str, lo: f64, hi: f64, range: (f64, f64)) {
    if lo < range.0 || hi > range.1 {
        errln!(
            "warning: {flag} {}:{} leaves the tested range {}..{}",
            num(lo),
            num(hi),
            num(range.0),
            num(range.1)
        );
    }
}

/// Checks a single value again (used for values computed from SI inputs).
pub fn check(flag: &str, v: f64, domain: Domain) -> Result<f64, crate::InputError> {
    check_value(flag, v, domain)
}

/// A sample count: a whole number >= 1 (`1000000` or `1e6`), at most 1e12.
pub fn count(s: &str) -> Result<u64, String> {
    crate::sample::axis::parse_count(s)
}

/// `I/N`: shard I (1-based) of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

pub fn shard(s: &str) -> Result<Shard, String> {
    let (i, n) = s
        .split_once('/')
        .ok_or("expected I/N (shard I of N, 1-based)")?;
    let i: u64 = i.trim().parse().map_err(|_| "I must be a whole number")?;
    let n: u64 = n.trim().parse().map_err(|_| "N must be a whole number")?;
    if n == 0 || i == 0 || i > n {
        return Err("needs 1 <= I <= N".into());
    }
    Ok(Shard { index: i, count: n })
}

/// gamma in JSON, the same in every output (a number, or "inf").
pub use crate::analysis::report::gamma_json;
