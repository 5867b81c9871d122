//! A measured wave record: incident and reflected force at the same section of the bit, the
//! reflected one already shifted to the interface (docs/model.md §12). Read from a CSV with the
//! header `t,f_i,f_r`, made dimensionless with T* and F* (docs/model.md §1), and prepared for the
//! fit: baseline removal, a time window, a uniform time step.

use std::path::Path;

/// Fewest samples a record must have (after the window): the brute force compares waves on
/// a resampled record, and the refinement fits up to four parameters.
pub const MIN_SAMPLES: usize = 16;

/// Relative spread of the time steps under which a record counts as uniformly sampled (its
/// nodes are then put exactly on `t_0 + k h`: a shift of at most 1e-6 h).
const UNIFORM_RTOL: f64 = 1e-6;

/// Incident and reflected force (units of F*) at times in units of T*.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub t: Vec<f64>,
    pub fi: Vec<f64>,
    pub fr: Vec<f64>,
}

impl Record {
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Reads `t,f_i,f_r` (header required, columns in any order, extra columns ignored,
    /// blank lines and `#` comments skipped); time divided by `time_scale`, forces by
    /// `force_scale`. The error names the line and the problem.
    pub fn read(path: &Path, time_scale: f64, force_scale: f64) -> Result<Record, String> {
        let text = crate::inputs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
        Record::parse(&text, time_scale, force_scale)
    }

    /// [`Record::read`] on the text of a file.
    pub fn parse(text: &str, time_scale: f64, force_scale: f64) -> Result<Record, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, header)) = lines.next() else {
            return Err("empty file (expected a header t,f_i,f_r)".into());
        };
        let cols: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
        let find = |name: &str| cols.iter().position(|c| c == name);
        let mut idx = [0usize; 3];
        for (slot, name) in idx.iter_mut().zip(["t", "f_i", "f_r"]) {
            *slot = find(name).ok_or_else(|| {
                format!(
                    "header '{}' has no column {name} (needs t,f_i,f_r)",
                    header.trim()
                )
            })?;
        }
        let mut r = Record {
            t: Vec::new(),
            fi: Vec::new(),
            fr: Vec::new(),
        };
        for (no, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let get =
                |j: usize, what: &str| crate::sample::pulse_spec::csv_number(&fields, j, what, no);
            let t = get(idx[0], "t")? / time_scale;
            let fi = get(idx[1], "f_i")? / force_scale;
            let fr = get(idx[2], "f_r")? / force_scale;
            if let Some(&prev) = r.t.last() {
                if t <= prev {
                    return Err(format!(
                        "line {}: time {} does not increase (previous {})",
                        no + 1,
                        fields[idx[0]],
                        prev * time_scale
                    ));
                }
            }
            r.t.push(t);
            r.fi.push(fi);
            r.fr.push(fr);
        }
        r.check("")?;
        Ok(r)
    }

    /// A record from its columns (time in units of T*, forces in F*), checked as a file is:
    /// equal lengths, finite values, time increasing, enough samples, an incident wave.
    pub fn from_columns(t: Vec<f64>, fi: Vec<f64>, fr: Vec<f64>) -> Result<Record, String> {
        if fi.len() != t.len() || fr.len() != t.len() {
            return Err(format!(
                "t, f_i and f_r have {}, {} and {} samples: they must be equal",
                t.len(),
                fi.len(),
                fr.len()
            ));
        }
        for (k, ((&tk, &a), &b)) in t.iter().zip(&fi).zip(&fr).enumerate() {
            if !(tk.is_finite() && a.is_finite() && b.is_finite()) {
                return Err(format!("sample {k}: t, f_i and f_r must be finite"));
            }
            if k > 0 && tk <= t[k - 1] {
                return Err(format!(
                    "sample {k}: time {tk} does not increase (previous {})",
                    t[k - 1]
                ));
            }
        }
        let r = Record { t, fi, fr };
        r.check("")?;
        Ok(r)
    }

    /// Enough samples and a nonzero incident wave; `what` says after which step.
    fn check(&self, what: &str) -> Result<(), String> {
        if self.len() < MIN_SAMPLES {
            return Err(format!(
                "{} samples{what}: at least {MIN_SAMPLES} are needed",
                self.len()
            ));
        }
        if self.fi.iter().all(|&v| v == 0.0) {
            return Err(format!("the incident wave f_i is zero everywhere{what}"));
        }
        Ok(())
    }

    /// Subtracts from each force its mean over the samples with `t <= t_0 + until` (the
    /// pre-trigger part of the record, where the waves should read zero).
    pub fn remove_baseline(&mut self, until: f64) -> Result<(), String> {
        let end = self.t[0] + until;
        let n = self.t.iter().take_while(|&&t| t <= end).count();
        if n < 2 {
            return Err(format!(
                "only {n} sample(s) before t = {until} after the start: need at least 2"
            ));
        }
        let mi = self.fi[..n].iter().sum::<f64>() / n as f64;
        let mr = self.fr[..n].iter().sum::<f64>() / n as f64;
        self.fi.iter_mut().for_each(|v| *v -= mi);
        self.fr.iter_mut().for_each(|v| *v -= mr);
        Ok(())
    }

    /// Keeps the samples with `lo <= t <= hi`.
    pub fn window(&mut self, lo: f64, hi: f64) -> Result<(), String> {
        let keep: Vec<usize> = (0..self.len())
            .filter(|&k| self.t[k] >= lo && self.t[k] <= hi)
            .collect();
        let pick = |v: &[f64]| keep.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        *self = Record {
            t: pick(&self.t),
            fi: pick(&self.fi),
            fr: pick(&self.fr),
        };
        self.check(" in the window")
    }

    /// The record on a uniform grid `t_0 + k h` with the same number of samples: exactly its
    /// own nodes when it is uniformly sampled already (to 1e-6 of a step), else resampled by
    /// linear interpolation (the model reads the waves as linear between samples anyway).
    /// Returns the step and whether resampling was needed.
    pub fn uniform(&self) -> (Record, f64, bool) {
        let n = self.len();
        let (t0, t1) = (self.t[0], self.t[n - 1]);
        let h = (t1 - t0) / (n - 1) as f64;
        let t: Vec<f64> = (0..n).map(|k| t0 + k as f64 * h).collect();
        let worst = self
            .t
            .iter()
            .zip(&t)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if worst <= UNIFORM_RTOL * h {
            return (
                Record {
                    t,
                    fi: self.fi.clone(),
                    fr: self.fr.clone(),
                },
                h,
                false,
            );
        }
        let fi = t.iter().map(|&x| interp(&self.t, &self.fi, x)).collect();
        let fr = t.iter().map(|&x| interp(&self.t, &self.fr, x)).collect();
        (Record { t, fi, fr }, h, true)
    }

    /// Largest |f_i|.
    pub fn incident_peak(&self) -> f64 {
        self.fi.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// What in the record the model cannot represent (errors) or points to a mistake in the
    /// data (warnings), checked before a fit: see [`RecordCheck`].
    pub fn check_amplitudes(&self) -> RecordCheck {
        let peak_of = |f: &[f64]| {
            f.iter().copied().fold((0.0f64, 0.0f64), |(m, s), v| {
                if v.abs() > m {
                    (v.abs(), v)
                } else {
                    (m, s)
                }
            })
        };
        let (pi, si) = peak_of(&self.fi);
        let (pr, _) = peak_of(&self.fr);
        let mut c = RecordCheck::default();
        if pi == 0.0 {
            c.errors
                .push("the incident wave f_i is zero throughout".into());
        } else if !(AMPLITUDE.0..=AMPLITUDE.1).contains(&pi) {
            c.errors.push(format!(
                "the incident peak is {} F*, outside {:e}..{:e} F* where the fit holds (squared residuals in f32 and f64): give the force scale (--force-unit N --force-scale NEWTONS)",
                crate::error::num(pi),
                AMPLITUDE.0,
                AMPLITUDE.1
            ));
        }
        if pr > AMPLITUDE.1 || pr.is_nan() {
            c.errors.push(format!(
                "the reflected peak is {} F*, above {:e} F* where the fit holds (squared residuals in f32 and f64): give the force scale (--force-unit N --force-scale NEWTONS)",
                crate::error::num(pr),
                AMPLITUDE.1
            ));
        }
        if si > 0.0 {
            c.warnings.push(format!(
                "the incident peak is positive (+{} F*): compression is negative here, so the sign looks flipped (the fit expects f_i < 0 in compression)",
                crate::error::num(pi)
            ));
        }
        if pi > 0.0 && pr > 1.05 * pi {
            c.warnings.push(format!(
                "the reflected peak {} exceeds the incident peak {}: no passive interface reflects more than it receives (channels swapped, or different gains?)",
                crate::error::num(pr),
                crate::error::num(pi)
            ));
        }
        c
    }
}

/// Incident peaks (units of F*) within which a fit is computed.
pub const AMPLITUDE: (f64, f64) = (1e-12, 1e12);

/// The outcome of [`Record::check`].
#[derive(Debug, Default, Clone, PartialEq)]
pub struct RecordCheck {
    /// The fit cannot represent the record.
    pub errors: Vec<String>,
    /// The record can be fitted but looks wrong.
    pub warnings: Vec<String>,
}

/// Linear interpolation of `(t, f)` at `x` (`t` increasing), constant beyond the ends.
pub fn interp(t: &[f64], f: &[f64], x: f64) -> f64 {
    let n = t.len();
    if x <= t[0] {
        return f[0];
    }
    if x >= t[n - 1] {
        return f[n - 1];
    }
    let k = t.partition_point(|&v| v <= x);
    let w = (x - t[k - 1]) / (t[k] - t[k - 1]);
    f[k - 1] + w * (f[k] - f[k - 1])
}

/// Linear interpolation on the uniform grid `k h` (from 0), constant beyond the ends.
pub fn interp_uniform(f: &[f64], h: f64, x: f64) -> f64 {
    let n = f.len();
    let u = x / h;
    if u <= 0.0 {
        return f[0];
    }
    if u >= (n - 1) as f64 {
        return f[n - 1];
    }
    let k = u.floor() as usize;
    let w = u - k as f64;
    f[k] + w * (f[k + 1] - f[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(rows: usize) -> String {
        let mut s = String::from("t,f_i,f_r\n");
        for k in 0..rows {
            s += &format!("{},{},{}\n", k as f64 * 0.1, -1.0, 0.5);
        }
        s
    }

    #[test]
    fn columns_are_checked_as_a_file_is() {
        let text = body(20);
        let from_text = Record::parse(&text, 1.0, 1.0).unwrap();
        let cols = Record::from_columns(
            from_text.t.clone(),
            from_text.fi.clone(),
            from_text.fr.clone(),
        );
        assert_eq!(cols.unwrap(), from_text);
        let t: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let ones = vec![1.0; 20];
        let err =
            |t: Vec<f64>, fi: Vec<f64>, fr: Vec<f64>| Record::from_columns(t, fi, fr).unwrap_err();
        assert!(err(t.clone(), ones.clone(), vec![0.0; 19]).contains("must be equal"));
        let mut back = t.clone();
        back[5] = 4.0;
        assert!(err(back, ones.clone(), ones.clone()).contains("sample 5"));
        let mut nan = ones.clone();
        nan[3] = f64::NAN;
        assert!(err(t.clone(), nan, ones.clone()).contains("finite"));
        assert!(
            err(t[..10].to_vec(), ones[..10].to_vec(), ones[..10].to_vec()).contains("at least")
        );
        assert!(err(t, vec![0.0; 20], ones).contains("zero everywhere"));
    }

    #[test]
    fn bad_records_say_what_is_wrong() {
        let ok = body(20);
        let cases = [
            ("t,f_i\n0,1\n".to_string(), "has no column f_r"),
            (
                ok.replacen("t,f_i,f_r", "time,f_i,f_r", 1),
                "has no column t",
            ),
            (ok.replacen("\n0.5,", "\n0.4,", 1), "does not increase"),
            (
                ok.replacen("0.30000000000000004,-1,", "0.30000000000000004,NaN,", 1),
                "not finite",
            ),
            (
                ok.replacen("\n0.2,-1,0.5", "\n0.2,-1", 1),
                "missing column f_r",
            ),
            (
                ok.replacen("\n0.2,-1,", "\n0.2,x,", 1),
                "'x' is not a number",
            ),
            (body(5), "at least 16"),
            (String::new(), "empty file"),
            (body(20).replace("-1,", "0,"), "zero everywhere"),
        ];
        for (text, want) in cases {
            let e = Record::parse(&text, 1.0, 1.0).unwrap_err();
            assert!(e.contains(want), "{want}: got '{e}'");
            assert!(!e.contains('\n'));
        }
    }

    #[test]
    fn scales_columns_and_uniformity() {
        // Columns in another order, SI values: t / T*, f / F*.
        let mut s = String::from("f_r,t,f_i,extra\n");
        for k in 0..20 {
            s += &format!("{},{},{},9\n", 2e5 * k as f64, 1e-5 * k as f64, -4e5);
        }
        let r = Record::parse(&s, 2e-5, 2e5).unwrap();
        assert!((r.t[4] - 2.0).abs() < 1e-12);
        assert_eq!(r.fi[3], -2.0);
        assert_eq!(r.fr[3], 3.0);
        let (u, h, resampled) = r.uniform();
        assert!(!resampled && (h - 0.5).abs() < 1e-12 && u.t[19] == r.t[19]);
        // A record with one late sample is resampled, linearly.
        let mut r2 = r.clone();
        r2.t[10] += 0.2;
        let (u, _, resampled) = r2.uniform();
        assert!(resampled);
        // f_r = k = 2 t, linear except next to the moved node: a node far from it.
        assert!((u.fr[3] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn baseline_and_window() {
        let mut s = String::from("t,f_i,f_r\n");
        for k in 0..40 {
            let (fi, fr) = if k < 10 { (0.1, -0.2) } else { (-0.9, 0.3) };
            s += &format!("{},{fi},{fr}\n", k as f64);
        }
        let mut r = Record::parse(&s, 1.0, 1.0).unwrap();
        r.remove_baseline(9.0).unwrap();
        assert!(r.fi[0].abs() < 1e-15 && (r.fi[20] + 1.0).abs() < 1e-15);
        assert!((r.fr[20] - 0.5).abs() < 1e-15);
        assert!(r.remove_baseline(-1.0).unwrap_err().contains("at least 2"));
        let mut w = r.clone();
        w.window(5.0, 30.0).unwrap();
        assert_eq!((w.t[0], w.len()), (5.0, 26));
        assert!(r.window(5.0, 10.0).unwrap_err().contains("in the window"));
    }

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let t = [0.0, 1.0, 3.0];
        let f = [0.0, 2.0, 6.0];
        assert_eq!(interp(&t, &f, 2.0), 4.0);
        assert_eq!(interp(&t, &f, -1.0), 0.0);
        assert_eq!(interp(&t, &f, 9.0), 6.0);
        let g = [1.0, 3.0, 2.0];
        assert_eq!(interp_uniform(&g, 0.5, 0.25), 2.0);
        assert_eq!(interp_uniform(&g, 0.5, 0.75), 2.5);
        assert_eq!(interp_uniform(&g, 0.5, 5.0), 2.0);
    }

    #[test]
    fn checks_flag_flipped_swapped_and_unrepresentable_records() {
        let wave = |a: f64, b: f64| Record {
            t: (0..50).map(|k| k as f64 * 0.1).collect(),
            fi: (0..50).map(|k| -a * (-(k as f64) * 0.1).exp()).collect(),
            fr: (0..50).map(|k| b * (-(k as f64) * 0.1).exp()).collect(),
        };
        // An incident compression of -1 F* with a smaller reflection: nothing to say.
        assert_eq!(wave(1.0, 0.5).check_amplitudes(), RecordCheck::default());
        // Sign flipped (tension-positive convention).
        let c = wave(-1.0, 0.5).check_amplitudes();
        assert!(c.errors.is_empty() && c.warnings.len() == 1, "{c:?}");
        assert!(c.warnings[0].contains("flipped"));
        // Reflected larger than incident.
        let c = wave(1.0, 3.0).check_amplitudes();
        assert!(c.warnings.iter().any(|w| w.contains("exceeds")), "{c:?}");
        // Amplitudes the fit cannot hold, and a zero incident wave.
        for a in [1e15, 1e-15, 0.0] {
            assert_eq!(wave(a, 0.0).check_amplitudes().errors.len(), 1, "{a}");
        }
        // A reflected wave whose squares overflow the misfit, at a representable incident one.
        let c = wave(1.0, 1e15).check_amplitudes();
        assert!(
            c.errors.len() == 1 && c.errors[0].contains("reflected peak"),
            "{c:?}"
        );
        assert!(wave(1.0, 0.9 * AMPLITUDE.1)
            .check_amplitudes()
            .errors
            .is_empty());
    }
}
