//! The figure of `sweetspot calibrate`: the ROP log, the fitted curve with its confidence
//! band, the sweet spot and its windows.

use crate::analysis::calibrate::Calibration;
use crate::render::plot::{auto_range, Band, Dots, Layers, LinePlot, PlotAxis, RefLine, Series};
use crate::render::scene::{Rgba, Scene};
use crate::render::text::format_number;

const KN: f64 = 1e3;

/// The figure: ROP against WOB (kN; log axis when the range spans more than a factor 20), the
/// log's points, the fitted curve with its 95% confidence band, the 5% and 1% windows as
/// shaded spans and the sweet spot marked.
pub fn scene(file: &str, log_name: &str, c: &Calibration) -> Scene {
    let stem = |s: &str| {
        std::path::Path::new(s)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let (lo, hi) = c.range;
    let log = hi / lo > 20.0;
    let x = PlotAxis {
        label: "weight on bit WOB (kN)".into(),
        lo: lo / KN,
        hi: hi / KN,
        log,
    };
    let all = c
        .log
        .points
        .iter()
        .map(|p| p.rop)
        .chain(c.curve.iter().flat_map(|p| [p.rop, p.lo, p.hi]));
    let (ylo, yhi) = auto_range(all, false, Some(0.0));
    let xs: Vec<f64> = c.curve.iter().map(|p| p.wob / KN).collect();
    let span = |w: [f64; 2], label: String, color: Rgba| Band {
        label,
        xs: vec![w[0] / KN, w[1] / KN],
        lo: vec![ylo; 2],
        hi: vec![yhi; 2],
        color,
    };
    let pct = |w: [f64; 2]| {
        format!(
            "{}-{} kN",
            format_number(w[0] / KN, 3),
            format_number(w[1] / KN, 3)
        )
    };
    let mut bands = vec![
        span(
            c.spot.window_5pct,
            format!("ROP within 5% of its maximum: {}", pct(c.spot.window_5pct)),
            Rgba::rgb(44, 160, 44).with_alpha(28),
        ),
        span(
            c.spot.window_1pct,
            format!("within 1%: {}", pct(c.spot.window_1pct)),
            Rgba::rgb(44, 160, 44).with_alpha(56),
        ),
    ];
    if c.curve.iter().all(|p| p.lo.is_finite() && p.hi.is_finite()) {
        bands.push(Band {
            label: "95% confidence band of the fit".into(),
            xs: xs.clone(),
            lo: c.curve.iter().map(|p| p.lo).collect(),
            hi: c.curve.iter().map(|p| p.hi).collect(),
            color: Rgba::rgb(31, 119, 180).with_alpha(70),
        });
    }
    let fit_label = if c.identifiable() {
        "fitted ROP".to_string()
    } else {
        "fitted ROP (not identifiable)".to_string()
    };
    let spot_label = format!(
        "sweet spot {} kN{}",
        format_number(c.spot.wob / KN, 3),
        if c.spot.interior {
            ""
        } else {
            " (end of range)"
        }
    );
    let plot = LinePlot {
        title: format!(
            "Calibration of {} to the ROP log {}",
            stem(file),
            stem(log_name)
        ),
        x,
        y: PlotAxis {
            label: "rate of penetration ROP (m/h)".into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series: vec![Series {
            label: fit_label,
            points: c.curve.iter().map(|p| (p.wob / KN, p.rop)).collect(),
            marker: Some((c.spot.wob / KN, c.spot.rop)),
        }],
        refs: vec![RefLine {
            vertical: true,
            value: c.spot.wob / KN,
            label: spot_label,
        }],
        marker_label: Some(format!("sweet spot: {} m/h", format_number(c.spot.rop, 4))),
        width: 720,
        height: 420,
    };
    let layers = Layers {
        bands,
        dots: vec![Dots {
            label: format!("log: {} rows", c.log.rows),
            points: c.log.points.iter().map(|p| (p.wob / KN, p.rop)).collect(),
            color: Rgba::rgb(214, 39, 40),
        }],
        colors: vec![Rgba::rgb(31, 119, 180)],
        ..Layers::default()
    };
    super::mc::stacked(vec![(plot, layers)])
}
