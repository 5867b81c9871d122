//! Axis ticks: decades (with minor ticks at 2..9) on log axes, 1-2-5 steps on linear ones.

use super::text::format_number;

#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    pub value: f64,
    /// Markup of the label; None for a minor tick.
    pub label: Option<String>,
}

/// Linear ticks of step 1, 2 or 5 times a power of ten, about `target` of them in [lo, hi].
pub fn linear(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![Tick {
            value: lo,
            label: Some(format_number(lo, 4)),
        }];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    // Decimals the step needs, so that labels of one axis share a format.
    let dec = (-(step.log10().floor()) as i32).max(0) as usize;
    (first..=last)
        .map(|i| {
            let v = i as f64 * step;
            let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
            let label = if (1e-3..1e5).contains(&v.abs()) || v == 0.0 {
                format!("{v:.dec$}").replace('-', "\u{2212}")
            } else {
                format_number(v, 3)
            };
            Tick {
                value: v,
                label: Some(label),
            }
        })
        .collect()
}

/// Log ticks: labelled decades `10^n`, every `stride`-th decade labelled, minor ticks at
/// 2..9 times each decade when the axis spans at most `minor_decades`. With less than one
/// decade inside [lo, hi], labelled 1-2-5 ticks instead.
pub fn log(lo: f64, hi: f64, stride: usize, minor_decades: f64) -> Vec<Tick> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || lo <= 0.0 {
        return vec![Tick {
            value: lo,
            label: Some(format_number(lo, 4)),
        }];
    }
    let (a, b) = (lo.log10(), hi.log10());
    let (d0, d1) = ((a - 1e-9).ceil() as i32, (b + 1e-9).floor() as i32);
    let mut ticks = Vec::new();
    if d1 - d0 < 1 {
        // Less than two decades inside: label 1, 2 and 5 times each power of ten.
        for d in (a.floor() as i32)..=(b.ceil() as i32) {
            for m in [1.0, 2.0, 5.0] {
                let v = m * 10f64.powi(d);
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    ticks.push(Tick {
                        value: v,
                        label: Some(format_number(v, 2)),
                    });
                }
            }
        }
        return ticks;
    }
    let stride = stride.max(1) as i32;
    for d in (a.floor() as i32)..=(b.ceil() as i32) {
        let v = 10f64.powi(d);
        if d >= d0 && d <= d1 {
            ticks.push(Tick {
                value: v,
                label: (d.rem_euclid(stride) == 0)
                    .then(|| format!("10^{{{d}}}").replace('-', "\u{2212}")),
            });
        }
        if b - a <= minor_decades {
            for m in 2..10 {
                let w = m as f64 * v;
                if w > lo && w < hi {
                    ticks.push(Tick {
                        value: w,
                        label: None,
                    });
                }
            }
        }
    }
    ticks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_steps_are_one_two_five() {
        let t = linear(0.0, 1.0, 5);
        let v: Vec<f64> = t.iter().map(|t| t.value).collect();
        assert_eq!(v.len(), 6);
        assert!((v[1] - 0.2).abs() < 1e-12);
        assert_eq!(t[1].label.as_deref(), Some("0.2"));
        assert_eq!(t[0].label.as_deref(), Some("0.0"));
        let t = linear(-3.0, 7.0, 5);
        assert_eq!(t[0].label.as_deref(), Some("\u{2212}2"));
    }

    #[test]
    fn log_ticks_label_decades() {
        let t = log(1e-2, 1e2, 1, 6.0);
        let labels: Vec<&str> = t.iter().filter_map(|t| t.label.as_deref()).collect();
        assert_eq!(
            labels,
            [
                "10^{\u{2212}2}",
                "10^{\u{2212}1}",
                "10^{0}",
                "10^{1}",
                "10^{2}"
            ]
        );
        // 8 minor ticks in each of the 4 decades.
        assert_eq!(t.iter().filter(|t| t.label.is_none()).count(), 32);
        let t = log(1e-6, 1e6, 3, 6.0);
        assert_eq!(t.iter().filter(|t| t.label.is_some()).count(), 5);
        assert!(t
            .iter()
            .all(|t| t.label.is_some() || t.value.log10().fract() == 0.0));
        let t = log(0.3, 4.0, 1, 6.0);
        let labels: Vec<&str> = t.iter().filter_map(|t| t.label.as_deref()).collect();
        assert_eq!(labels, ["0.5", "1", "2"]);
    }
}
