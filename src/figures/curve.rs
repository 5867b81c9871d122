//! The figure of `sweetspot curve`: a quantity against kappa, one line per curve, each curve's
//! optimum marked where it lies inside the range.

use crate::analysis::ridge::Optimum;
use crate::engine::Quantity;
use crate::model::Objective;
use crate::render::figure::{quantity_label, KAPPA_LABEL};
use crate::render::plot::{auto_range, LinePlot, PlotAxis, Series};
use crate::sample::Axis;

/// One curve: its label, its values at the points of the kappa axis, and its optimum.
pub struct Curve<'a> {
    pub label: &'a str,
    pub values: &'a [f32],
    pub optimum: Optimum,
}

/// The line plot of `curves` of `quantity` over `kappa`; the marker names the objective when
/// it is not the quantity drawn; `title` defaults to the quantity's name.
pub fn curve_plot(
    curves: &[Curve],
    kappa: &Axis,
    quantity: Quantity,
    objective: Option<Objective>,
    title: Option<String>,
) -> LinePlot {
    let (long, _) = quantity_label(quantity);
    let kappas = kappa.values();
    let series: Vec<Series> = curves
        .iter()
        .map(|c| Series {
            label: c.label.to_string(),
            points: kappas
                .iter()
                .zip(c.values)
                .map(|(&k, &y)| (k, y as f64))
                .collect(),
            marker: c
                .optimum
                .interior
                .then_some((c.optimum.kappa, c.optimum.value)),
        })
        .collect();
    let (ylo, yhi) = auto_range(
        curves
            .iter()
            .flat_map(|c| c.values.iter().map(|&y| y as f64)),
        false,
        Some(0.0),
    );
    LinePlot {
        title: title.unwrap_or_else(|| super::capitalise(long) + " against κ"),
        x: PlotAxis {
            label: KAPPA_LABEL.into(),
            lo: kappa.lo,
            hi: kappa.hi,
            log: kappa.log,
        },
        y: PlotAxis {
            label: long.into(),
            lo: ylo,
            hi: yhi,
            log: false,
        },
        series,
        refs: Vec::new(),
        marker_label: Some(match objective {
            Some(o) if Quantity::of_objective(o) != quantity => {
                format!("optimum of {}", quantity_label(Quantity::of_objective(o)).1)
            }
            _ => "optimum".into(),
        }),
        width: 720,
        height: 440,
    }
}
