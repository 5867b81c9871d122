//! The flags of annotated maps (shared by `map` and the explorer's requests), their value
//! parsers, and their conversion into the library's [`MapFigureStyle`] (figures::map draws
//! the figure).

use clap::Args;

use crate::figures::map::MapFigureStyle;
use crate::model::Objective;

/// Contour levels (`0.3,0.5,0.6`).
#[derive(Debug, Clone, PartialEq)]
pub struct Levels(pub Vec<f64>);

/// Parses comma-separated finite numbers.
pub fn levels(s: &str) -> Result<Levels, String> {
    let mut v = Vec::new();
    for part in s.split(',') {
        let x: f64 = part
            .trim()
            .parse()
            .map_err(|_| format!("'{part}' is not a number (expected V1,V2,...)"))?;
        if !x.is_finite() {
            return Err(format!("'{part}' is not finite"));
        }
        v.push(x);
    }
    if v.len() > 32 {
        return Err("at most 32 levels".into());
    }
    Ok(Levels(v))
}

/// Colour limits `LO:HI`.
pub fn color_range(s: &str) -> Result<(f64, f64), String> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| "expected LO:HI".to_string())?;
    let num = |t: &str| -> Result<f64, String> {
        match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(format!("'{t}' is not finite")),
            Err(_) => Err(format!("'{t}' is not a number (expected LO:HI)")),
        }
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if hi <= lo {
        return Err("HI must be above LO".into());
    }
    Ok((lo, hi))
}

/// How an annotated map is drawn.
#[derive(Debug, Clone, Args)]
pub struct MapStyle {
    /// Write the plain grid (PNG, one pixel per case) without axes or annotations.
    #[arg(long)]
    pub bare: bool,
    /// Contour levels, comma-separated (e.g. 0.3,0.5,0.6).
    #[arg(long, value_parser = levels, value_name = "V1,V2,...")]
    pub contours: Option<Levels>,
    /// Fixed colour limits (same colours across maps); default: the map's min and max.
    #[arg(long, value_parser = color_range, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Logarithmic colour scale (needs positive values; non-positive ones take the lowest colour).
    #[arg(long)]
    pub log_color: bool,
    /// Leave out the optimum ridge kappa*(lambda) (drawn for one-pass models; a bit's multiple
    /// reflections or a swept pulse draw none).
    #[arg(long)]
    pub no_ridge: bool,
    /// The objective whose optimum ridge is drawn (docs/model.md §6).
    #[arg(long, value_enum, default_value = "eta")]
    pub objective: Objective,
    /// Title of the figure (default: the quantity's name).
    #[arg(long)]
    pub title: Option<String>,
}

impl From<&MapStyle> for MapFigureStyle {
    fn from(s: &MapStyle) -> MapFigureStyle {
        MapFigureStyle {
            bare: s.bare,
            contours: s.contours.as_ref().map(|l| l.0.clone()),
            range: s.range,
            log_color: s.log_color,
            ridge: (!s.no_ridge).then_some(s.objective),
            title: s.title.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    #[command(no_binary_name = true, allow_negative_numbers = true)]
    struct Flags {
        #[command(flatten)]
        style: MapStyle,
    }

    fn style(args: &[&str]) -> MapFigureStyle {
        MapFigureStyle::from(&Flags::try_parse_from(args).expect("flags parse").style)
    }

    #[test]
    fn no_flags_are_the_library_default_style() {
        assert_eq!(style(&[]), MapFigureStyle::default());
    }

    #[test]
    fn each_flag_lands_in_its_field() {
        let s = style(&[
            "--bare",
            "--contours",
            "0.3,0.5",
            "--range",
            "-1:2",
            "--log-color",
            "--objective",
            "eta_frag",
            "--title",
            "T",
        ]);
        assert_eq!(
            s,
            MapFigureStyle {
                bare: true,
                contours: Some(vec![0.3, 0.5]),
                range: Some((-1.0, 2.0)),
                log_color: true,
                ridge: Some(Objective::EtaFrag),
                title: Some("T".into()),
            }
        );
        // No ridge wins over the objective.
        assert_eq!(
            style(&["--no-ridge", "--objective", "eta_frag"]).ridge,
            None
        );
        // The library's check names the same flags: a log scale from LO <= 0 is refused.
        let e = s.check().expect_err("LO = -1 with --log-color");
        assert!(e.to_string().contains("--range"), "{e}");
    }
}
