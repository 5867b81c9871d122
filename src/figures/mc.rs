//! The figures of `mc`: histograms of the efficiency and the ROP with their statistics
//! marked, and the stacking of plots that other figures share.

use crate::analysis::report::McMeta as Meta;
use crate::analysis::stats::{sketch_value, Histogram};
use crate::engine::mc::McSummary;
use crate::model::{Objective, Quantity};
use crate::render::plot::{auto_range, line_plot_with, plot_left, Bins, Layers, LinePlot};
use crate::render::plot::{Mark, PlotAxis};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;

/// Linear bins over [lo, hi] filled from the sketch's buckets. Each bucket's count is spread
/// over the bins its value interval overlaps (uniform inside the bucket, the interval clipped
/// to the samples' [min, max], where all samples lie), with cumulative rounding so that every
/// count is kept; what lies outside [lo, hi] goes to the end bins. Putting a whole bucket in
/// the bin of its midpoint instead aliases: bins of unequal bucket counts, a comb-like histogram.
fn rebin(
    s: &crate::analysis::stats::Sketch,
    (min, max): (f64, f64),
    lo: f64,
    hi: f64,
    bins: usize,
) -> Histogram {
    use crate::analysis::stats::{sketch_lower_edge, SKETCH_BUCKETS};
    let mut h = Histogram::new(lo, if hi > lo { hi } else { lo + 1.0 }, bins);
    let (hlo, hhi) = (h.lo, h.hi);
    let width = (hhi - hlo) / bins as f64;
    for (b, &c) in s.counts.iter().enumerate() {
        if c == 0 {
            continue;
        }
        // The bucket's values, clipped to where the samples are.
        let (a, z) = if b == 0 || b >= SKETCH_BUCKETS - 1 {
            let v = sketch_value(b).max(min).min(max);
            (v, v)
        } else {
            (
                sketch_lower_edge(b).max(min).min(max),
                sketch_lower_edge(b + 1).max(min).min(max),
            )
        };
        // A point mass (or a degenerate histogram, or NaN edges): one bin.
        let spread = z > a && width > 0.0;
        if !spread {
            let i = h.bin(a.max(hlo).min(hhi));
            h.counts[i] += c;
            continue;
        }
        // Bins first..=last overlap [a, z] (clamped into the histogram: the ends take the rest).
        let (first, last) = (h.bin(a.max(hlo).min(hhi)), h.bin(z.max(hlo).min(hhi)));
        let mut given = 0u64;
        for i in first..=last {
            // The count up to the right edge of bin i: the share of [a, z] left of that edge
            // (the last bin takes the rest, so the count is kept exactly).
            let upto = if i == last {
                c
            } else {
                let edge = hlo + (i + 1) as f64 * width;
                let cum = ((edge.min(z) - a) / (z - a)).clamp(0.0, 1.0);
                ((c as f64 * cum).round() as u64).min(c)
            };
            if upto > given {
                h.counts[i] += upto - given;
                given = upto;
            }
        }
    }
    h
}

/// What a figure's title adds for samples left out of the statistics: `" (3 non-finite left
/// out)"`, nothing when every sample was finite.
pub fn nonfinite_note(nonfinite: u64) -> String {
    if nonfinite == 0 {
        String::new()
    } else {
        format!(" ({nonfinite} non-finite left out)")
    }
}

/// Mean, P10, P50 and P90 of a quantity as legend-named vertical lines (`unit` after the
/// numbers), the non-finite ones left out.
pub fn stat_marks(mean: f64, p: [f64; 3], unit: &str) -> Vec<Mark> {
    let grey = Rgba::rgb(110, 110, 110);
    [
        ("mean", mean, Rgba::rgb(214, 39, 40), false),
        ("P10", p[0], grey, true),
        ("P50", p[1], Rgba::BLACK, true),
        ("P90", p[2], grey, true),
    ]
    .into_iter()
    .filter(|m| m.1.is_finite())
    .map(|(name, v, color, dashed)| Mark {
        label: format!("{name} {}{unit}", format_number(v, 4)),
        value: v,
        color,
        dashed,
    })
    .collect()
}

/// A histogram as a plot: bars over the bins, the statistics marked.
pub fn histogram_plot(
    title: String,
    x_label: &str,
    h: &Histogram,
    color: Rgba,
    marks: Vec<Mark>,
) -> (LinePlot, Layers) {
    let (ylo, yhi) = auto_range(
        h.counts.iter().map(|&c| c as f64).chain([0.0]),
        false,
        Some(0.0),
    );
    let plot = LinePlot {
        title,
        x: PlotAxis {
            label: x_label.into(),
            lo: h.lo,
            hi: h.hi,
            log: false,
        },
        y: PlotAxis {
            label: "samples per bin".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: Vec::new(),
        refs: Vec::new(),
        marker_label: None,
        width: 720,
        height: 300,
    };
    let layers = Layers {
        bins: vec![Bins {
            label: None,
            edges: h.edges(),
            heights: h.counts.iter().map(|&c| c as f64).collect(),
            color,
        }],
        marks,
        ..Layers::default()
    };
    (plot, layers)
}

/// Plots one above the other with their plot areas' left edges aligned.
pub fn stacked(mut plots: Vec<(LinePlot, Layers)>) -> Scene {
    let left = plots
        .iter()
        .map(|(p, l)| plot_left(p, l))
        .fold(0.0, f32::max);
    for (_, l) in plots.iter_mut() {
        l.min_left = left;
    }
    let scenes: Vec<Scene> = plots.iter().map(|(p, l)| line_plot_with(p, l)).collect();
    Scene::stack(&scenes)
}

/// The figure of a run: above, eta over its fixed bins (trimmed to the occupied range);
/// below, ROP (m/h) over its central 99.8 % (values outside counted in the end bins); mean,
/// P10, P50 and P90 marked on each.
pub fn histogram_scene(s: &McSummary, meta: &Meta) -> Scene {
    let eta = &s.quantities[0];
    let mut h = s.eta_hist.clone();
    let (first, last) = (h.bin(eta.min), h.bin(eta.max));
    let e = h.edges();
    if s.n > 0 {
        h = Histogram {
            lo: e[first],
            hi: e[last + 1],
            counts: h.counts[first..=last].to_vec(),
        };
    }
    let rop = &s.quantities[4];
    // ROP from its sketch, over the central 99.8% (long tails would squeeze the bulk).
    let (lo, hi) = (
        rop.sketch.quantile(0.001, rop.min, rop.max),
        rop.sketch.quantile(0.999, rop.min, rop.max),
    );
    // Every sample alike (nothing uncertain): a range centred on the value.
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else if !lo.is_finite() {
        (0.0, 1.0)
    } else {
        let d = (lo.abs() * 0.01).max(1e-9);
        (lo - d, lo + d)
    };
    let hr = rebin(&rop.sketch, (rop.min, rop.max), lo, hi, 60);
    let marks = |q: usize, unit: &str| {
        let st = s.stats(q);
        stat_marks(st.mean, [st.p10, st.p50, st.p90], unit)
    };
    stacked(vec![
        histogram_plot(
            format!(
                "{} over {} samples at {}{}",
                super::capitalise(objective_label(meta.objective)),
                s.n,
                match meta.spots {
                    None => format!("WOB = {} kN", format_number(meta.wob / 1e3, 4)),
                    Some(_) => "each sample's sweet spot".into(),
                },
                nonfinite_note(s.nonfinite)
            ),
            objective_label(meta.objective),
            &h,
            Rgba::rgb(174, 199, 232),
            marks(0, ""),
        ),
        histogram_plot(
            "Rate of penetration (central 99.8 %; the end bins hold the rest)".into(),
            "rate of penetration ROP (m/h)",
            &hr,
            Rgba::rgb(255, 187, 120),
            marks(4, " m/h"),
        ),
    ])
}

/// The axis label of an objective's efficiency.
pub fn objective_label(objective: Objective) -> &'static str {
    crate::render::figure::quantity_label(Quantity::of_objective(objective)).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::stats::{sketch_bucket, Sketch};

    #[test]
    fn rebinned_uniform_sample_is_flat_and_keeps_every_count() {
        // n values spread evenly over [5, 25]: every linear bin holds n/bins of them. The
        // sketch's buckets (0.4% wide, about 8 per bin here) straddle the bin edges; spread
        // in proportion they must give flat bins (the midpoint rule gave a comb of +-12%).
        let n = 1_000_000u64;
        let mut s = Sketch::default();
        for i in 0..n {
            let x = 5.0 + 20.0 * (i as f64 + 0.5) / n as f64;
            s.counts[sketch_bucket(x)] += 1;
        }
        let bins = 50;
        let h = rebin(&s, (5.0, 25.0), 5.0, 25.0, bins);
        assert_eq!(h.counts.iter().sum::<u64>(), n);
        let per = n as f64 / bins as f64;
        for (i, &c) in h.counts.iter().enumerate() {
            assert!(
                (c as f64 - per).abs() < 0.01 * per,
                "bin {i}: {c} against {per}"
            );
        }
    }
}
