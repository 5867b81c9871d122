//! What the user gives for an impact profile: a `--pulse` value (a profile of docs/model.md §2,
//! its parameter possibly swept over an axis) and measured waves read from CSV files, with
//! the unit of their time column. The profiles themselves are model::pulse.

use std::path::{Path, PathBuf};

use super::axis::{parse_value, Axis, Domain};
use crate::error::InputError;
use crate::model::Pulse;

/// The flag every pulse error names.
pub const FLAG: &str = "--pulse";

/// Fewest samples a measured wave must have.
pub const MIN_SAMPLES: usize = 3;

/// A `--pulse` value: the profile, and the axis of its parameter when it is swept
/// (`rect:0.5:8:64`: the profile holds the first value).
#[derive(Debug, Clone, PartialEq)]
pub struct PulseSpec {
    pub pulse: Pulse,
    pub sweep: Option<Axis>,
}

/// Units of the time column of a measured wave.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum TimeUnit {
    /// Units of T* (dimensionless).
    #[value(name = "t*", alias = "tstar")]
    TStar,
    /// Seconds: divided by T* (from the SI inputs or --time-scale).
    #[value(name = "s")]
    Seconds,
}

impl PulseSpec {
    /// Parses `exp`, `rect:D`, `texp`, `halfsine:D`, `stepped:R`, `csv:FILE`, or a sweep of
    /// the parameter `rect:LO:HI:N[:log]`. A `csv:` file's time column is in T*, or in seconds
    /// with `time_unit = Seconds` and `time_scale = Some(T*)`.
    pub fn parse(
        text: &str,
        time_unit: TimeUnit,
        time_scale: Option<f64>,
    ) -> Result<PulseSpec, InputError> {
        let err = |reason: String| InputError::new(FLAG, text, reason);
        let (name, rest) = match text.split_once(':') {
            Some((n, r)) => (n.trim(), Some(r)),
            None => (text.trim(), None),
        };
        let one = |p: Pulse| PulseSpec {
            pulse: p,
            sweep: None,
        };
        match name {
            "exp" | "texp" => {
                if rest.is_some() {
                    return Err(err(format!("'{name}' takes no parameter")));
                }
                Ok(one(if name == "exp" { Pulse::Exp } else { Pulse::Texp }))
            }
            "rect" | "halfsine" | "stepped" => {
                let what = if name == "stepped" {
                    "the area ratio R"
                } else {
                    "the duration D"
                };
                let Some(rest) = rest else {
                    return Err(err(format!("'{name}' needs {what}, e.g. {name}:2")));
                };
                let build = |v: f64| match name {
                    "rect" => Pulse::Rect { duration: v },
                    "halfsine" => Pulse::HalfSine { duration: v },
                    _ => Pulse::Stepped { ratio: v },
                };
                if rest.contains(':') {
                    let axis = Axis::parse(FLAG, rest, Domain::Positive)
                        .map_err(|e| err(format!("{what}: {}", e.reason)))?;
                    check_parameter(name, axis.lo).map_err(&err)?;
                    check_parameter(name, axis.hi).map_err(&err)?;
                    Ok(PulseSpec {
                        pulse: build(axis.lo),
                        sweep: Some(axis),
                    })
                } else {
                    let v = parse_value(FLAG, rest, Domain::Positive)
                        .map_err(|e| err(format!("{what} {}", e.reason)))?;
                    check_parameter(name, v).map_err(&err)?;
                    Ok(one(build(v)))
                }
            }
            "csv" => {
                let Some(path) = rest.filter(|p| !p.trim().is_empty()) else {
                    return Err(err("'csv' needs a file, e.g. csv:incident.csv".into()));
                };
                let scale = match time_unit {
                    TimeUnit::TStar => 1.0,
                    TimeUnit::Seconds => match time_scale {
                        Some(s) => s,
                        None => {
                            return Err(err("--time-unit s needs the time scale T*: give --time-scale SECONDS or the SI inputs".into()))
                        }
                    },
                };
                let (t, f) = read_wave(Path::new(path), scale).map_err(err)?;
                Ok(one(Pulse::Sampled {
                    source: PathBuf::from(path),
                    t,
                    f,
                }))
            }
            "" => Err(err("empty pulse (one of exp, rect:D, texp, halfsine:D, stepped:R, csv:FILE)".into())),
            other => Err(err(format!(
                "unknown profile '{other}' (one of exp, rect:D, texp, halfsine:D, stepped:R, csv:FILE)"
            ))),
        }
    }

    /// The profiles of the sweep (one when not swept).
    pub fn pulses(&self) -> Vec<Pulse> {
        match &self.sweep {
            Some(a) => a
                .values()
                .iter()
                .map(|&v| self.pulse.with_parameter(v))
                .collect(),
            None => vec![self.pulse.clone()],
        }
    }
}

/// A profile's parameter within `model::pulse::PARAMETER_RANGE`.
fn check_parameter(name: &str, v: f64) -> Result<(), String> {
    if !crate::model::pulse::PARAMETER_RANGE.contains(&v) {
        let what = if name == "stepped" { "R" } else { "D" };
        return Err(format!("{what} = {v} is outside 1e-3..1e3"));
    }
    Ok(())
}

/// Reads a `t,f` CSV (header required, columns in any order, extra columns ignored),
/// time divided by `time_scale` and shifted to start at 0. Errors name the line.
pub fn read_wave(path: &Path, time_scale: f64) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = crate::inputs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err("empty file (expected a header t,f)".into());
    };
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
    let find = |name: &str| cols.iter().position(|c| c == name);
    let (Some(it), Some(jf)) = (find("t"), find("f")) else {
        return Err(format!(
            "header '{}' must name the columns t and f",
            header.trim()
        ));
    };
    let (mut t, mut f) = (Vec::new(), Vec::new());
    for (no, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |j: usize, what: &str| csv_number(&fields, j, what, no);
        let tv = get(it, "t")? / time_scale;
        let fv = get(jf, "f")?;
        if let Some(&prev) = t.last() {
            if tv <= prev {
                return Err(format!(
                    "line {}: time {} does not increase (previous {})",
                    no + 1,
                    fields[it],
                    prev * time_scale
                ));
            }
        }
        t.push(tv);
        f.push(fv);
    }
    if t.len() < MIN_SAMPLES {
        return Err(format!(
            "{} samples: at least {MIN_SAMPLES} are needed",
            t.len()
        ));
    }
    if f.iter().all(|&v| v == 0.0) {
        return Err("the force is zero everywhere".into());
    }
    // The profile is scaled to its energy; what it cannot carry is a sign flipped or a size
    // whose squares leave f64 (the energy integral).
    let peak = f
        .iter()
        .copied()
        .fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m });
    if peak > 0.0 {
        return Err(format!(
            "the largest force is +{peak:e}: compression is negative here (f_i < 0), so the sign looks flipped; negate the f column"
        ));
    }
    if !(1e-150..=1e150).contains(&peak.abs()) {
        return Err(format!(
            "the largest force is {peak:e}: outside 1e-150..1e150 in magnitude, where its energy (sum of squares) stays finite; rescale the column"
        ));
    }
    let t0 = t[0];
    for v in &mut t {
        *v -= t0;
    }
    Ok((t, f))
}

/// Field `j` of a CSV line (0-based line number `no`) as a finite number; the error names the
/// line, the column `what` and the text. Shared by the readers of measured waves.
pub fn csv_number(fields: &[&str], j: usize, what: &str, no: usize) -> Result<f64, String> {
    let s = fields
        .get(j)
        .ok_or_else(|| format!("line {}: missing column {what}", no + 1))?;
    let v: f64 = s
        .parse()
        .map_err(|_| format!("line {}: {what} = '{s}' is not a number", no + 1))?;
    if !v.is_finite() {
        return Err(format!("line {}: {what} = {s} is not finite", no + 1));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Steps;

    fn parse(s: &str) -> Result<PulseSpec, InputError> {
        PulseSpec::parse(s, TimeUnit::TStar, None)
    }

    #[test]
    fn sweep_spec_becomes_an_axis() {
        let s = parse("rect:0.5:8:64").unwrap();
        let a = s.sweep.unwrap();
        assert_eq!((a.lo, a.hi, a.n, a.log), (0.5, 8.0, 64, false));
        assert_eq!(s.pulse, Pulse::Rect { duration: 0.5 });
        let s = parse("stepped:0.5:4:9:log").unwrap();
        assert!(s.sweep.unwrap().log);
        assert_eq!(parse("halfsine:2").unwrap().pulse.parameter(), Some(2.0));
    }

    #[test]
    fn bad_specs_name_the_flag_and_the_value() {
        for bad in [
            "",
            "gauss",
            "rect",
            "rect:",
            "rect:-1",
            "rect:0",
            "rect:abc",
            "rect:inf",
            "rect:1e9",
            "exp:2",
            "halfsine:3:1:5",
            "stepped:1:2:0",
            "csv:",
            "csv:/nonexistent/wave.csv",
        ] {
            let e = parse(bad).unwrap_err();
            assert_eq!(e.flag, "--pulse", "{bad}");
            assert_eq!(e.value, bad);
            assert!(!e.reason.is_empty());
        }
    }

    fn csv(body: &str) -> tempfile::NamedTempFile {
        use std::io::Write;
        let mut f = tempfile::Builder::new().suffix(".csv").tempfile().unwrap();
        f.write_all(body.as_bytes()).unwrap();
        f
    }

    #[test]
    fn bad_csv_files_say_what_is_wrong() {
        let cases = [
            ("x,y\n0,1\n1,2\n2,3\n", "must name the columns"),
            ("t,f\n0,-1\n1,-2\n1,-3\n", "does not increase"),
            ("t,f\n0,-1\n1,NaN\n2,-3\n", "not finite"),
            ("t,f\n0,-1\n1,x\n2,-3\n", "not a number"),
            ("t,f\n0,-1\n1,-2\n", "at least 3"),
            ("t,f\n0,-1\n1\n2,-3\n", "missing column"),
            ("t,f\n0,0\n1,0\n2,0\n", "zero everywhere"),
            ("t,f\n0,0\n1,2\n2,0\n", "sign looks flipped"),
            ("t,f\n0,0\n1,-1e200\n2,0\n", "outside 1e-150..1e150"),
            ("", "empty file"),
        ];
        for (body, want) in cases {
            let file = csv(body);
            let spec = format!("csv:{}", file.path().display());
            let e = parse(&spec).unwrap_err();
            assert_eq!(e.flag, "--pulse");
            assert!(e.reason.contains(want), "{body:?}: {}", e.reason);
        }
        let file = csv("t,f\n0,-1\n1,-2\n2,0\n");
        let spec = format!("csv:{}", file.path().display());
        let e = PulseSpec::parse(&spec, TimeUnit::Seconds, None).unwrap_err();
        assert!(e.reason.contains("--time-scale"));
    }

    #[test]
    fn csv_in_seconds_is_scaled_by_t_star() {
        // f = -1 on the first half, linear back to 0: times in s with T* = 2e-5 s.
        let file = csv("f,t\n-1,1e-5\n-1,3e-5\n0,5e-5\n");
        let spec = format!("csv:{}", file.path().display());
        let p = PulseSpec::parse(&spec, TimeUnit::Seconds, Some(2e-5))
            .unwrap()
            .pulse;
        let inc = p.incident(Steps::default());
        assert_eq!(inc.t.len(), 3);
        assert!((inc.t[1] - 1.0).abs() < 1e-12 && (inc.t[2] - 2.0).abs() < 1e-12);
        // Energy of the raw wave: 1 (plateau) + 1/3 (ramp); normalised to 1/2.
        assert!((inc.energy() - 0.5).abs() < 1e-14);
        assert!((inc.f[0] + (0.5f64 / (4.0 / 3.0)).sqrt()).abs() < 1e-14);
    }
}
