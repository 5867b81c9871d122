//! The figure of `mc --sobol`: first-order and total Sobol indices per uncertain input.

use crate::analysis::sobol::SobolIndex;
use crate::render::bar_chart::{bar_chart, BarChart, BarGroup};
use crate::render::plot::{auto_range, PlotAxis};
use crate::render::scene::{Rgba, Scene};

/// How an output is named on a figure.
pub fn quantity_label(name: &str) -> &'static str {
    match name {
        "eta" => "η",
        "eta_frag" => "η_frag",
        "energy" => "energy per blow",
        "rop" => "ROP",
        _ => "sweet-spot WOB",
    }
}

/// The figure: first-order and total indices per input as bars, their bootstrap intervals as
/// whiskers, the inputs named under the axis.
pub fn sobol_scene(
    keys: &[String],
    idx: &[SobolIndex],
    quantity: &str,
    place: &str,
    n: u64,
    bootstrap: u32,
) -> Scene {
    let (lo, hi) = auto_range(
        idx.iter().flat_map(|i| {
            [i.first, i.total]
                .into_iter()
                .chain(i.first_ci)
                .chain(i.total_ci)
        }),
        false,
        Some(0.0),
    );
    bar_chart(&BarChart {
        title: format!(
            "Sobol indices of {quantity} at {place} (n = {n}, {bootstrap} bootstrap resamples)"
        ),
        x_label: "uncertain input".into(),
        categories: keys.to_vec(),
        groups: vec![
            BarGroup {
                label: "first order S_{i}".into(),
                values: idx.iter().map(|i| i.first).collect(),
                intervals: Some(idx.iter().map(|i| i.first_ci).collect()),
                color: Rgba::rgb(31, 119, 180),
            },
            BarGroup {
                label: "total S_{T,i}".into(),
                values: idx.iter().map(|i| i.total).collect(),
                intervals: Some(idx.iter().map(|i| i.total_ci).collect()),
                color: Rgba::rgb(255, 127, 14),
            },
        ],
        y: PlotAxis {
            label: format!("Sobol index of {quantity}"),
            lo,
            hi,
            log: false,
        },
        interval_label: Some("95 % bootstrap interval".into()),
        width: 160 * keys.len().clamp(3, 8) as u32,
        height: 360,
    })
}
