//! Figures: the axes are where their labels say, the colorbar carries the colours of its
//! labels, nothing is clipped or overlapping, SVG parses, and a small golden image.

use std::sync::Arc;

use sweetspot::model::closed_form;
use sweetspot::render::colormap::lut_index;
use sweetspot::render::figure::{map_figure, ColorBar, MapLegend, MapPanel};
use sweetspot::render::plot::{line_plot, LinePlot, PlotAxis, RefLine, Series};
use sweetspot::render::raster::rasterise;
use sweetspot::render::scene::{Item, Raster, Rect, Scene, Text};
use sweetspot::render::{heatmap, ColorScale, Colormap};
use sweetspot::sample::Axis;

/// eta on the grid straight from the f64 model (row = lambda index).
fn eta_grid(kappa: &Axis, lambda: &Axis) -> Vec<f32> {
    let mut v = Vec::new();
    for i in 0..lambda.n {
        for j in 0..kappa.n {
            v.push(closed_form(kappa.value(j), lambda.value(i)).eta as f32);
        }
    }
    v
}

struct Built {
    scene: Scene,
    scale: ColorScale,
    lut: Vec<[u8; 4]>,
}

fn build(kappa: Axis, lambda: Axis, scale: Option<ColorScale>, pw: u32, ph: u32) -> Built {
    let values = eta_grid(&kappa, &lambda);
    let scale = scale.unwrap_or_else(|| ColorScale::fit(&values, false));
    let lut = Colormap::Viridis.lut();
    let px = heatmap(&values, kappa.n, lambda.n, &lut, scale);
    let panel = MapPanel {
        raster: Raster {
            width: kappa.n as u32,
            height: lambda.n as u32,
            rgba: Arc::new(px),
        },
        kappa,
        lambda,
        title: "Transmission efficiency η".into(),
        ridge: Vec::new(),
        contours: Vec::new(),
        maximum: None,
    };
    let bar = ColorBar {
        lut: lut.clone(),
        scale,
        label: ("transmission efficiency η".into(), "η".into()),
    };
    let legend = MapLegend {
        ridge: "optimum".into(),
        quantity_symbol: "η".into(),
        marker: None,
    };
    Built {
        scene: map_figure(&[panel], &bar, &legend, None, pw, ph),
        scale,
        lut,
    }
}

/// The plot area: the image item that is not the 1-pixel-wide colorbar.
fn plot_rect(s: &Scene) -> Rect {
    s.items
        .iter()
        .find_map(|i| match i {
            Item::Image { rect, raster } if !(raster.width == 1 && raster.height == 256) => {
                Some(*rect)
            }
            _ => None,
        })
        .expect("a plot image")
}

fn bar_rect(s: &Scene) -> Rect {
    s.items
        .iter()
        .find_map(|i| match i {
            Item::Image { rect, raster } if raster.width == 1 && raster.height == 256 => {
                Some(*rect)
            }
            _ => None,
        })
        .expect("a colorbar")
}

fn find_text<'a>(s: &'a Scene, markup: &str, pred: impl Fn(&Text) -> bool) -> &'a Text {
    s.texts()
        .find(|t| t.text == markup && pred(t))
        .unwrap_or_else(|| panic!("no label {markup}"))
}

/// A label's number (U+2212 minus).
fn number(label: &str) -> f64 {
    label.replace('\u{2212}', "-").parse().expect("a number")
}

#[test]
fn pixels_under_the_tick_labels_carry_the_colour_of_the_value_there() {
    // kappa = 10^-2 .. 10^2 in 81 log points puts 10^-1, 10^0, 10^1 on grid points 20, 40, 60;
    // lambda = 0 .. 1 in 41 points puts 0.2, 0.4, ... on grid points. Upscaled 7 x 9 per cell.
    let kappa = Axis::new(1e-2, 1e2, 81, true);
    let lambda = Axis::new(0.0, 1.0, 41, false);
    let b = build(kappa, lambda, None, 81 * 7, 41 * 9);
    let c = rasterise(&b.scene);
    let plot = plot_rect(&b.scene);
    let mut checked = 0;
    for (kl, k) in [("10^{\u{2212}1}", 0.1), ("10^{0}", 1.0), ("10^{1}", 10.0)] {
        // x-axis labels sit below the plot, centred on their tick.
        let tx = find_text(&b.scene, kl, |t| t.y > plot.bottom()).x;
        for t in b
            .scene
            .texts()
            .filter(|t| t.x < plot.x && t.y > plot.y && t.y < plot.bottom())
        {
            let Ok(l) = t.text.replace('\u{2212}', "-").parse::<f64>() else {
                continue;
            };
            let v = closed_form(k, l).eta as f32;
            let want = b.lut[lut_index(b.scale.normalise(v))];
            let got = c.get(tx.floor() as usize, t.y.floor() as usize);
            assert_eq!(got, want, "at kappa {k} ({kl}), lambda {l} ({})", t.text);
            checked += 1;
        }
    }
    assert!(checked >= 9, "{checked} probes");
}

#[test]
fn colorbar_pixels_carry_the_colour_of_their_labels() {
    let kappa = Axis::new(1e-2, 1e2, 64, true);
    let lambda = Axis::new(0.0, 1.0, 32, false);
    let scale = ColorScale {
        lo: 0.0,
        hi: 1.0,
        log: false,
    };
    let b = build(kappa, lambda, Some(scale), 512, 320);
    let c = rasterise(&b.scene);
    let bar = bar_rect(&b.scene);
    let plot = plot_rect(&b.scene);
    // Not squashed: the bar runs the height of the plot.
    assert_eq!(bar.h, plot.h);
    assert!(bar.w >= 15.0);
    let labels: Vec<&Text> = b.scene.texts().filter(|t| t.x > bar.right()).collect();
    assert!(labels.len() >= 4, "{} colorbar labels", labels.len());
    for t in labels.iter().filter(|t| t.text.parse::<f64>().is_ok()) {
        let v = number(&t.text);
        // The table has 256 entries over `bar.h` pixels: one pixel spans up to one entry.
        let i = lut_index(scale.normalise(v as f32));
        // (The end ticks lie on the frame: probe just inside it.)
        let y = t.y.floor().clamp(bar.y + 2.0, bar.bottom() - 3.0);
        let got = c.get((bar.x + bar.w / 2.0) as usize, y as usize);
        let near: Vec<[u8; 4]> = (i.saturating_sub(2)..=(i + 2).min(255))
            .map(|j| b.lut[j])
            .collect();
        assert!(
            near.contains(&got),
            "label {} at y {}: {got:?}",
            t.text,
            t.y
        );
    }
}

/// No text leaves the canvas, no two texts overlap, no axis text enters the plot.
fn assert_clean(s: &Scene, plot: Option<Rect>) {
    let canvas = Rect::new(0.0, 0.0, s.width as f32, s.height as f32);
    let texts: Vec<&Text> = s.texts().collect();
    for t in &texts {
        assert!(
            canvas.contains(&t.bounds()),
            "clipped: {:?} {:?}",
            t.text,
            t.bounds()
        );
        if let Some(p) = plot {
            assert!(!p.overlaps(&t.bounds()), "inside the plot: {:?}", t.text);
        }
    }
    for (i, a) in texts.iter().enumerate() {
        for b in &texts[i + 1..] {
            assert!(
                !a.bounds().overlaps(&b.bounds()),
                "overlap: {:?} and {:?}",
                a.text,
                b.text
            );
        }
    }
}

#[test]
fn maps_of_many_shapes_have_no_clipped_or_overlapping_text() {
    for (kappa, lambda, pw, ph, log) in [
        (
            Axis::new(1e-2, 1e2, 1024, true),
            Axis::new(0.0, 1.0, 512, false),
            1024,
            512,
            false,
        ),
        (
            Axis::new(1e-6, 1e6, 300, true),
            Axis::new(0.0, 100.0, 200, false),
            480,
            300,
            false,
        ),
        (
            Axis::new(0.5, 3.0, 8, true),
            Axis::new(0.0, 0.05, 4, false),
            480,
            300,
            true,
        ),
        (
            Axis::new(0.1, 20.0, 50, false),
            Axis::new(1e-3, 1.0, 40, true),
            600,
            400,
            true,
        ),
        (
            Axis::new(1.0, 1.0, 1, false),
            Axis::new(0.3, 0.3, 1, false),
            480,
            300,
            false,
        ),
    ] {
        let values = eta_grid(&kappa, &lambda);
        let scale = ColorScale::fit(&values, log);
        let b = build(kappa, lambda, Some(scale), pw, ph);
        assert_clean(&b.scene, Some(plot_rect(&b.scene)));
    }
}

#[test]
fn line_plots_have_no_clipped_or_overlapping_text() {
    let ks = Axis::new(1e-3, 1e6, 300, true);
    let series = [0.0, 0.1, 0.3, 1.0]
        .iter()
        .map(|&l| Series {
            label: format!("λ = {l}"),
            points: ks
                .values()
                .into_iter()
                .map(|k| (k, closed_form(k, l).eta))
                .collect(),
            marker: None,
        })
        .collect();
    let p = LinePlot {
        title: "Transmission efficiency against κ".into(),
        x: PlotAxis {
            label: "κ".into(),
            lo: ks.lo,
            hi: ks.hi,
            log: true,
        },
        y: PlotAxis {
            label: "η".into(),
            lo: 0.0,
            hi: 1.05,
            log: false,
        },
        series,
        refs: vec![RefLine {
            vertical: true,
            value: 1.0,
            label: "κ = 1".into(),
        }],
        marker_label: None,
        width: 600,
        height: 360,
    };
    let s = line_plot(&p);
    // Reference labels sit inside the plot by design: check the others.
    let mut s2 = s.clone();
    s2.items
        .retain(|i| !matches!(i, Item::Text(t) if t.text == "κ = 1"));
    assert_clean(&s2, None);
}

#[test]
fn svg_parses_and_carries_the_labels_and_the_raster() {
    let kappa = Axis::new(1e-2, 1e2, 40, true);
    let lambda = Axis::new(0.0, 1.0, 20, false);
    let b = build(kappa, lambda, None, 480, 300);
    let svg = sweetspot::render::svg::to_svg(&b.scene);
    let doc = roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.attribute("width"),
        Some(b.scene.width.to_string().as_str())
    );
    let labels: Vec<&str> = doc
        .descendants()
        .filter_map(|n| n.attribute("aria-label"))
        .collect();
    for want in [
        "Transmission efficiency η",
        "10\u{2212}1",
        "10\u{2212}2",
        "0.4",
        "transmission efficiency η",
    ] {
        assert!(labels.contains(&want), "no text {want:?} in {labels:?}");
    }
    // Every text group has outline path data.
    for g in doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("text"))
    {
        let d = g
            .first_element_child()
            .and_then(|p| p.attribute("d"))
            .unwrap_or("");
        assert!(d.starts_with('M') || d.is_empty());
    }
    // The embedded map decodes to the grid's size.
    let href = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "image")
        .filter_map(|n| n.attribute(("http://www.w3.org/1999/xlink", "href")))
        .find(|h| h.len() > 200)
        .expect("the map's image");
    let data = decode_base64(
        href.strip_prefix("data:image/png;base64,")
            .expect("a PNG data URI"),
    );
    let img = image::load_from_memory(&data).expect("a PNG");
    assert_eq!((img.width(), img.height()), (40, 20));
}

/// Base64 decoding written here (RFC 4648), independent of the encoder under test.
fn decode_base64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a') as u32 + 26,
            b'0'..=b'9' => (c - b'0') as u32 + 52,
            b'+' => 62,
            b'/' => 63,
            _ => 0,
        }
    };
    let mut out = Vec::new();
    for q in s.as_bytes().chunks(4) {
        let n = q.iter().fold(0u32, |n, &c| n << 6 | val(c));
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[test]
fn small_annotated_map_matches_its_golden_image() {
    // A 12 x 8 eta map with a ridge, a contour and the maximum, 480 x 300 plot. The golden was
    // rendered by this code and checked by eye; regenerate with SWEETSPOT_BLESS=1 after a
    // deliberate change, and look at it again. Tolerance: font rasterising may differ in the
    // last bit across platforms.
    let kappa = Axis::new(0.1, 10.0, 12, true);
    let lambda = Axis::new(0.0, 0.7, 8, false);
    let values = eta_grid(&kappa, &lambda);
    let scale = ColorScale::fit(&values, false);
    let lut = Colormap::Viridis.lut();
    let px = heatmap(&values, 12, 8, &lut, scale);
    let contours = vec![(
        0.6,
        sweetspot::render::contour::contour(&values, 12, 8, 0.6)
            .into_iter()
            .map(|l| {
                l.into_iter()
                    .map(|(c, r)| {
                        (
                            sweetspot::render::figure::axis_at(&kappa, c),
                            sweetspot::render::figure::axis_at(&lambda, r),
                        )
                    })
                    .collect()
            })
            .collect(),
    )];
    let ridge = vec![(0..8)
        .map(|i| (1.0 + 4.0 * i as f64 / 7.0, 0.3 * i as f64 / 7.0))
        .collect()];
    let panel = MapPanel {
        raster: Raster {
            width: 12,
            height: 8,
            rgba: Arc::new(px),
        },
        kappa,
        lambda,
        title: "Transmission efficiency η".into(),
        ridge,
        contours,
        maximum: Some((10.0, 0.7, 0.9)),
    };
    let bar = ColorBar {
        lut,
        scale,
        label: ("transmission efficiency η".into(), "η".into()),
    };
    let legend = MapLegend {
        ridge: "optimum κ^{*}(λ) of η".into(),
        quantity_symbol: "η".into(),
        marker: None,
    };
    let s = map_figure(&[panel], &bar, &legend, None, 480, 300);
    let c = rasterise(&s);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/map_small.png");
    if std::env::var_os("SWEETSPOT_BLESS").is_some() {
        sweetspot::render::output::write_png(&path, &c.px, c.width as u32, c.height as u32)
            .unwrap();
    }
    let g = image::open(&path).expect("the golden image").to_rgba8();
    assert_eq!(
        (g.width() as usize, g.height() as usize),
        (c.width, c.height)
    );
    let (mut sum, mut far) = (0u64, 0usize);
    for (a, b) in g.as_raw().iter().zip(&c.px) {
        let d = a.abs_diff(*b);
        sum += d as u64;
        if d > 32 {
            far += 1;
        }
    }
    let mean = sum as f64 / c.px.len() as f64;
    assert!(mean < 0.5, "mean difference {mean}");
    assert!(
        far < c.px.len() / 500,
        "{far} channel values differ by more than 32"
    );
}

#[test]
fn panels_side_by_side_share_one_colorbar_and_keep_text_clear() {
    // The layout of the profile comparison (paper): two panels, one colour scale.
    let kappa = Axis::new(1e-2, 1e3, 60, true);
    let lambda = Axis::new(0.0, 1.0, 30, false);
    let lut = Colormap::Viridis.lut();
    let scale = ColorScale {
        lo: 0.0,
        hi: 1.0,
        log: false,
    };
    let panels: Vec<MapPanel> = ["rigid hammer", "rect:2"]
        .iter()
        .map(|t| MapPanel {
            raster: Raster {
                width: 60,
                height: 30,
                rgba: Arc::new(heatmap(&eta_grid(&kappa, &lambda), 60, 30, &lut, scale)),
            },
            kappa,
            lambda,
            title: t.to_string(),
            ridge: Vec::new(),
            contours: Vec::new(),
            maximum: Some((1e3, 1.0, 0.99)),
        })
        .collect();
    let bar = ColorBar {
        lut: lut.clone(),
        scale,
        label: ("transmission efficiency η".into(), "η".into()),
    };
    let legend = MapLegend {
        ridge: "optimum".into(),
        quantity_symbol: "η".into(),
        marker: None,
    };
    let s = map_figure(&panels, &bar, &legend, Some("by profile"), 360, 260);
    let plots: Vec<Rect> = s
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Image { rect, raster } if raster.width > 1 => Some(*rect),
            _ => None,
        })
        .collect();
    assert_eq!(plots.len(), 2);
    assert!(!plots[0].overlaps(&plots[1]));
    assert_eq!(
        s.items
            .iter()
            .filter(|i| matches!(i, Item::Image { raster, .. } if raster.width == 1))
            .count(),
        1
    );
    for p in &plots {
        assert_clean(&s, Some(*p));
    }
    assert!(s.texts().any(|t| t.text == "rect:2") && s.texts().any(|t| t.text == "by profile"));
}

/// The frame of the (first) plot area of a line plot: its first outline-only rectangle.
fn frame_rects(s: &Scene) -> Vec<Rect> {
    s.items
        .iter()
        .filter_map(|i| match i {
            Item::Rect {
                rect,
                fill: None,
                stroke: Some(_),
            } => Some(*rect),
            _ => None,
        })
        .collect()
}

fn unit_plot(title: &str) -> LinePlot {
    LinePlot {
        title: title.into(),
        x: PlotAxis {
            label: "x".into(),
            lo: 0.0,
            hi: 1.0,
            log: false,
        },
        y: PlotAxis {
            label: "y".into(),
            lo: 0.0,
            hi: 1.0,
            log: false,
        },
        series: Vec::new(),
        refs: Vec::new(),
        marker_label: None,
        width: 400,
        height: 200,
    }
}

#[test]
fn a_band_fills_between_its_curves_and_bars_up_to_their_heights() {
    use sweetspot::render::plot::{line_plot_with, Band, Bins, Layers};
    use sweetspot::render::scene::Rgba;
    // A band from y = 0.25 to 0.75 over the whole x range, half transparent green: inside, the
    // green channel of white stays 255 and red goes to 255 (1 - a) by source-over blending
    // (d + (c - d) a with c = 0, a = 128/255): 127.
    let layers = Layers {
        bands: vec![Band {
            label: "band".into(),
            xs: vec![0.0, 1.0],
            lo: vec![0.25, 0.25],
            hi: vec![0.75, 0.75],
            color: Rgba([0, 255, 0, 128]),
        }],
        ..Layers::default()
    };
    let s = line_plot_with(&unit_plot("band"), &layers);
    let f = frame_rects(&s)[0];
    let c = rasterise(&s);
    let at = |x: f64, y: f64| {
        let px = f.x + (x as f32) * f.w;
        let py = f.bottom() - (y as f32) * f.h;
        c.get(px as usize, py as usize)
    };
    // (Probes off the round values of the grid lines.)
    for y in [0.33, 0.47, 0.63] {
        let p = at(0.37, y);
        assert!(
            p[0].abs_diff(127) <= 1 && p[1] == 255,
            "inside at {y}: {p:?}"
        );
    }
    for y in [0.13, 0.23, 0.77, 0.87] {
        assert_eq!(at(0.37, y)[0], 255, "outside at {y}");
    }
    // Bins over [0,1], [1,2], [2,3] of heights 1, 3, 2 on a y axis 0..4.
    let mut p = unit_plot("bars");
    p.x.hi = 3.0;
    p.y.hi = 4.0;
    let layers = Layers {
        bins: vec![Bins {
            label: None,
            edges: vec![0.0, 1.0, 2.0, 3.0],
            heights: vec![1.0, 3.0, 2.0],
            color: Rgba::rgb(0, 0, 255),
        }],
        ..Layers::default()
    };
    let s = line_plot_with(&p, &layers);
    let f = frame_rects(&s)[0];
    let c = rasterise(&s);
    let at = |x: f64, y: f64| {
        let px = f.x + (x / 3.0) as f32 * f.w;
        let py = f.bottom() - (y / 4.0) as f32 * f.h;
        c.get(px as usize, py as usize)[0]
    };
    for (x, y, filled) in [
        (0.5, 0.5, true),
        (0.5, 1.5, false),
        (1.5, 2.5, true),
        (1.5, 3.5, false),
        (2.5, 1.5, true),
        (2.5, 2.5, false),
    ] {
        assert_eq!(at(x, y) == 0, filled, "({x}, {y})");
    }
}

#[test]
fn wob_mc_and_sobol_figures_keep_their_text_clear_and_inside() {
    use sweetspot::analysis::sweetspot::{window, SpotSample};
    use sweetspot::figures::{mc, sobol, wob};
    use sweetspot::model::WobPoint;
    use sweetspot::render::scene::Rgba;
    // A ROP hump with its maximum inside the range, on a linear and a log WOB axis.
    for (lo, hi, n, log) in [(2e3, 40e3, 60, false), (2e3, 100e3, 50, true)] {
        let axis = Axis::new(lo, hi, n, log);
        let rows: Vec<WobPoint> = axis
            .values()
            .into_iter()
            .map(|w| WobPoint {
                wob: w,
                stiffness: 0.0,
                kappa: 0.0,
                lambda: 0.0,
                eta: 0.0,
                eta_frag: 0.0,
                energy: 0.0,
                rop: 11.0 * (w / 16e3) / (1.0 + (w / 16e3).powi(2)) * 2.0,
            })
            .collect();
        let spot = rows[rows.len() / 3];
        let bands: Vec<[f64; 3]> = rows
            .iter()
            .map(|r| [0.7 * r.rop, r.rop, 1.4 * r.rop])
            .collect();
        let plain = SpotSample {
            sorted: (0..500).map(|i| 12e3 + 20.0 * i as f64).collect(),
            censored_low: 0,
            censored_high: 0,
        };
        // 30 samples censored at the low end and 40 at the high end besides 430 inside.
        let mut sorted = vec![lo; 30];
        sorted.extend((0..430).map(|i| 12e3 + 20.0 * i as f64));
        sorted.extend(vec![hi; 40]);
        let censored = SpotSample {
            sorted,
            censored_low: 30,
            censored_high: 40,
        };
        let ws: Vec<f64> = rows.iter().map(|r| r.wob).collect();
        let rs: Vec<f64> = rows.iter().map(|r| r.rop).collect();
        let windows: Vec<_> = [0.01, 0.05]
            .iter()
            .map(|&f| window(&ws, &rs, f).unwrap())
            .collect();
        for (mcs, k) in [
            (None, 0),
            (Some((&bands, &plain)), 0),
            (Some((&bands, &censored)), 1),
        ] {
            let s = wob::wob_scene(
                "x/dth_granite.toml",
                &axis,
                &rows,
                (&spot, true),
                &windows,
                mcs,
            );
            let mut s2 = s.clone();
            s2.items
                .retain(|i| !matches!(i, Item::Text(t) if t.text.starts_with("sweet spot ")));
            assert!(
                s2.texts().count() < s.texts().count(),
                "the sweet spot is labelled"
            );
            assert_clean(&s2, None);
            if mcs.is_some() {
                // Two plots stacked, their plot areas aligned.
                let f = frame_rects(&s);
                // Two frames, the swatches of the two windows and the P10-P90 band, and with
                // censoring the censored bars' and the interior bars' swatches.
                assert_eq!(f.len(), 2 + 3 + 2 * k, "frames and legend swatches");
                let plots: Vec<&Rect> = f.iter().filter(|r| r.w > 100.0).collect();
                assert_eq!(plots[0].x, plots[1].x);
                assert_eq!(plots[0].w, plots[1].w);
                assert!(plots[1].y > plots[0].bottom());
            }
        }
    }
    // The histograms of a run: bars and four marks.
    let h = sweetspot::analysis::stats::Histogram {
        lo: 0.645,
        hi: 0.688,
        counts: (0..43)
            .map(|i| (1000.0 * (-((i as f64 - 15.0) / 6.0).powi(2)).exp()) as u64)
            .collect(),
    };
    let s = mc::stacked(vec![
        mc::histogram_plot(
            "Transmission efficiency η over 200000 samples at WOB = 8 kN".into(),
            "transmission efficiency η",
            &h,
            Rgba::rgb(174, 199, 232),
            mc::stat_marks(0.6613, [0.6553, 0.6611, 0.667], ""),
        ),
        mc::histogram_plot(
            "Rate of penetration (central 99.8 %; the end bins hold the rest)".into(),
            "rate of penetration ROP (m/h)",
            &h,
            Rgba::rgb(255, 187, 120),
            mc::stat_marks(11.49, [7.977, 11.11, 15.48], " m/h"),
        ),
    ]);
    assert_clean(&s, None);
    for want in [
        "mean 0.6613",
        "P10 0.6553",
        "P50 0.6611",
        "P90 0.667",
        "P90 15.48 m/h",
    ] {
        assert!(s.texts().any(|t| t.text == want), "{want}");
    }
    // Sobol bars: short names side by side, long ones turned a quarter; both clear.
    let idx = |k: usize| {
        (0..k)
            .map(|j| sweetspot::analysis::sobol::SobolIndex {
                first: 0.1 * j as f64,
                first_ci: [0.1 * j as f64 - 0.03, 0.1 * j as f64 + 0.03],
                total: 0.12 * j as f64,
                total_ci: [0.12 * j as f64 - 0.02, 0.12 * j as f64 + 0.04],
                first_above_total: false,
            })
            .collect::<Vec<_>>()
    };
    let short: Vec<String> = [
        "hammer.impact_velocity",
        "rock.modulus",
        "rock.density",
        "rock.specific_energy",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let long: Vec<String> = (0..8)
        .map(|j| format!("interface.some_rather_long_input_name_{j}"))
        .collect();
    for (keys, turned) in [(short, false), (long, true)] {
        let s = sobol::sobol_scene(&keys, &idx(keys.len()), "η", "WOB = 8000 N", 4000, 200);
        assert_clean(&s, None);
        for k in &keys {
            let t = find_text(&s, k, |_| true);
            assert_eq!(t.vertical, turned, "{k}");
        }
    }
}

#[test]
fn identify_figures_keep_their_text_clear_and_inside() {
    use sweetspot::figures::identify::{landscape_scene, waves_scene, Units, Waves};
    // Waves of a rect pulse and an exponential reflection with NaN ends (the shifted record).
    let n = 400;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.025).collect();
    let fi: Vec<f64> = t
        .iter()
        .map(|&t| if t > 0.5 { -0.18 } else { 0.0 })
        .collect();
    let model: Vec<f64> = t
        .iter()
        .map(|&t| 0.18 * (-(t - 0.5).max(0.0)).exp() - 0.1)
        .collect();
    let mut measured: Vec<f64> = model
        .iter()
        .enumerate()
        .map(|(k, m)| m + 0.003 * ((k * 7 % 11) as f64 - 5.0) / 5.0)
        .collect();
    measured[n - 3..].iter_mut().for_each(|v| *v = f64::NAN);
    let w = Waves {
        t: &t,
        incident: &fi,
        measured: &measured,
        model: &model,
        window: (0.3, 9.0),
    };
    for units in [
        Units::default(),
        Units {
            time_s: Some(2.4e-4),
            force_n: Some(3.1e5),
        },
    ] {
        let s = waves_scene(&w, units, (1.986, 0.2974));
        assert_clean(&s, None);
        let f = frame_rects(&s);
        let plots: Vec<&Rect> = f.iter().filter(|r| r.w > 100.0).collect();
        assert_eq!(plots.len(), 2, "waves above, residual below");
        assert_eq!((plots[0].x, plots[0].w), (plots[1].x, plots[1].w));
        let label = if units.time_s.is_some() {
            "time t (ms)"
        } else {
            "time τ (T^{*})"
        };
        assert!(s.texts().any(|t| t.text == label), "{label}");
    }
    // The landscape: a log misfit bowl around (2, 0.3), its colorbar named "misfit".
    for (nk, nl) in [(64, 48), (1024, 1024)] {
        let kappa = Axis::new(1e-2, 1e2, nk, true);
        let lambda = Axis::new(0.0, 1.5, nl, false);
        let mut misfit = Vec::with_capacity(nk * nl);
        for j in 0..nl {
            for i in 0..nk {
                let (k, l) = (kappa.value(i), lambda.value(j));
                misfit.push(((k / 2.0).ln().powi(2) + (l - 0.3).powi(2) + 1e-4) as f32);
            }
        }
        let s = landscape_scene(&kappa, &lambda, &misfit, (2.0, 0.3), 0.0044);
        let plot = plot_rect(&s);
        assert_clean(&s, Some(plot));
        assert!(s.texts().any(|t| t.text == "misfit"));
        assert!(s.texts().any(|t| t.text.starts_with("fit κ = 2, λ = 0.3")));
    }
}
