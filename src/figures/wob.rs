//! The figure of `wob`: ROP against WOB with the sweet spot, and with a Monte Carlo its band
//! and the histogram of the sweet-spot WOB.

use crate::analysis::stats::Histogram;
use crate::analysis::sweetspot::{Bound, SpotSample, Window, SPOT_PERCENTILES, WINDOWS};
use crate::model::WobPoint;
use crate::render::plot::{auto_range, Band, Bins, Layers, LinePlot, PlotAxis, RefLine, Series};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;

/// WOB in kN on the figures.
const KN: f64 = 1e3;

/// The figure: ROP against WOB in kN (log axis when the range is, or spans more than a factor
/// 20), the sweet spot marked and labelled; with a Monte Carlo, the P10-P90 band and the P50
/// curve, and below, the histogram of the sweet-spot WOB with its statistics.
pub fn wob_scene(
    file: &str,
    axis: &crate::sample::Axis,
    rows: &[WobPoint],
    (spot, interior): (&WobPoint, bool),
    windows: &[Window],
    mc: Option<(&Vec<[f64; 3]>, &SpotSample)>,
) -> Scene {
    let name = std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let log = axis.log || axis.hi / axis.lo > 20.0;
    let x = PlotAxis {
        label: "weight on bit WOB (kN)".into(),
        lo: axis.lo / KN,
        hi: axis.hi / KN,
        log,
    };
    let xs: Vec<f64> = rows.iter().map(|r| r.wob / KN).collect();
    let nominal: Vec<(f64, f64)> = rows.iter().map(|r| (r.wob / KN, r.rop)).collect();
    let mut all: Vec<f64> = rows.iter().map(|r| r.rop).collect();
    all.push(spot.rop);
    if let Some((b, _)) = mc {
        all.extend(b.iter().flat_map(|q| q.iter().copied()));
    }
    let (ylo, yhi) = auto_range(all.into_iter(), false, Some(0.0));
    let spot_label = format!(
        "sweet spot {} kN{}",
        format_number(spot.wob / KN, 3),
        if interior { "" } else { " (end of range)" }
    );
    let mut series = vec![Series {
        label: if mc.is_some() {
            "ROP, inputs at their means".into()
        } else {
            "ROP".into()
        },
        points: nominal,
        marker: Some((spot.wob / KN, spot.rop)),
    }];
    let mut layers = Layers::default();
    // The windows as vertical bands over the plot's height, the wider one paler and behind.
    let kn = |w: f64| format_number(w / KN, 3);
    for (((frac, _), w), alpha) in WINDOWS.iter().zip(windows).zip([64, 32]).rev() {
        let edge = |v: f64, at_end: bool, sign: &str| {
            if at_end {
                format!("{sign}{}", kn(v))
            } else {
                kn(v)
            }
        };
        layers.bands.push(Band {
            label: format!(
                "within {}% of the largest ROP: {} to {} kN",
                frac * 100.0,
                edge(w.lo, w.at_low, "≤ "),
                edge(w.hi, w.at_high, "≥ ")
            ),
            xs: vec![w.lo / KN, w.hi / KN],
            lo: vec![ylo; 2],
            hi: vec![yhi; 2],
            color: Rgba::rgb(90, 90, 90).with_alpha(alpha),
        });
    }
    let p50 = Rgba::rgb(255, 127, 14);
    if let Some((b, _)) = mc {
        series.push(Series {
            label: "P50 of ROP".into(),
            points: xs.iter().zip(b).map(|(&x, q)| (x, q[1])).collect(),
            marker: None,
        });
        layers.bands.push(Band {
            label: "P10 to P90 of ROP".into(),
            xs: xs.clone(),
            lo: b.iter().map(|q| q[0]).collect(),
            hi: b.iter().map(|q| q[2]).collect(),
            color: p50.with_alpha(64),
        });
        layers.colors = vec![Rgba::rgb(31, 119, 180), p50];
    }
    let top = LinePlot {
        title: format!("Rate of penetration against weight on bit ({name})"),
        x: x.clone(),
        y: PlotAxis {
            label: "rate of penetration ROP (m/h)".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series,
        refs: vec![RefLine {
            vertical: true,
            value: spot.wob / KN,
            label: spot_label,
        }],
        marker_label: Some(format!("sweet spot: {} m/h", format_number(spot.rop, 4))),
        width: 720,
        height: 400,
    };
    let Some((_, spots)) = mc else {
        return crate::figures::mc::stacked(vec![(top, layers)]);
    };
    // The sweet-spot WOB in 40 bins over the range, even in log WOB on a log axis.
    let bins = 40;
    let to = |w: f64| if log { w.ln() } else { w };
    let mut h = Histogram::new(to(axis.lo), to(axis.hi), bins);
    for &s in spots.interior() {
        let i = h.bin(to(s));
        h.counts[i] += 1;
    }
    // Censored samples on top of the end bins, in their own colour.
    let mut all = h.counts.clone();
    all[0] += spots.censored_low as u64;
    all[bins - 1] += spots.censored_high as u64;
    let edges: Vec<f64> = h
        .edges()
        .into_iter()
        .map(|e| if log { e.exp() } else { e } / KN)
        .collect();
    let mean = spots.interior_mean().unwrap_or(f64::NAN);
    let q = SPOT_PERCENTILES.map(|(p, _)| spots.quantile(p).0 / KN);
    let censored = spots.censored_low + spots.censored_high;
    let (hist, mut hl) = crate::figures::mc::histogram_plot(
        if censored > 0 {
            format!(
                "Sweet-spot WOB over {} samples ({} censored: optimum beyond the range)",
                spots.sorted.len(),
                censored
            )
        } else {
            format!("Sweet-spot WOB over {} samples", spots.sorted.len())
        },
        "sweet-spot weight on bit (kN)",
        &Histogram {
            lo: x.lo,
            hi: x.hi,
            counts: all.clone(),
        },
        Rgba::rgb(174, 199, 232),
        crate::figures::mc::stat_marks(mean / KN, q, " kN"),
    );
    hl.bins[0].edges = edges.clone();
    if censored > 0 {
        // Drawn first (behind): the end bins' full height in the censored colour; the
        // interior samples over them.
        hl.bins[0].heights = h.counts.iter().map(|&c| c as f64).collect();
        hl.bins[0].label = Some("interior optimum".into());
        hl.bins.insert(
            0,
            Bins {
                label: Some(format!(
                    "censored: {} at the low end, {} at the high end",
                    spots.censored_low, spots.censored_high
                )),
                edges,
                heights: all.iter().map(|&c| c as f64).collect(),
                color: Rgba::rgb(214, 39, 40).with_alpha(150),
            },
        );
        // The mean is of the interior optima; percentiles using censored samples are bounds.
        for m in hl.marks.iter_mut() {
            if m.label.starts_with("mean") {
                m.label = m.label.replacen("mean", "mean of interior", 1);
            }
        }
        let marks = SPOT_PERCENTILES.map(|(p, _)| spots.quantile(p).1);
        for m in hl.marks.iter_mut() {
            for ((_, name), b) in SPOT_PERCENTILES.iter().zip(marks) {
                let tag = name.to_uppercase();
                if m.label.starts_with(&tag) {
                    let say = match b {
                        Bound::Exact => "",
                        Bound::Upper => " (upper bound)",
                        Bound::Lower => " (lower bound)",
                        Bound::None => " (unbounded)",
                    };
                    m.label.push_str(say);
                }
            }
        }
    }
    let hist = LinePlot {
        x: PlotAxis {
            label: hist.x.label.clone(),
            ..x
        },
        height: 260,
        ..hist
    };
    crate::figures::mc::stacked(vec![(top, layers), (hist, hl)])
}
