//! Writes a Scene as SVG 1.1. Text becomes glyph outlines of the embedded font (so the file
//! looks the same without the font installed), each text in a group whose `aria-label` holds
//! the words; rasters become PNG data URIs drawn pixelated.

use std::fmt::Write;

use super::scene::{Item, Raster, Rgba, Scene};
use super::text::{plain, typeface};

fn color(c: Rgba) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0[0], c.0[1], c.0[2])
}

fn opacity(attr: &str, c: Rgba) -> String {
    if c.0[3] == 255 {
        String::new()
    } else {
        format!(" {attr}=\"{:.3}\"", c.0[3] as f32 / 255.0)
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Standard base64 (RFC 4648 §4) with padding.
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        out.push(T[(n >> 18) as usize & 63] as char);
        out.push(T[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 {
            T[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if chunk.len() > 2 {
            T[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

/// A raster encoded as PNG in memory.
pub fn png_bytes(r: &Raster) -> Vec<u8> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let mut buf = Vec::new();
    PngEncoder::new_with_quality(&mut buf, CompressionType::Default, FilterType::Adaptive)
        .write_image(&r.rgba, r.width, r.height, image::ExtendedColorType::Rgba8)
        .expect("encoding a PNG into memory does not fail");
    buf
}

/// The SVG document of `scene`.
pub fn to_svg(scene: &Scene) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" version=\"1.1\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">",
        w = scene.width,
        h = scene.height
    );
    let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    let mut clips = 0;
    for item in &scene.items {
        match item {
            Item::Rect { rect, fill, stroke } => {
                let _ = write!(
                    s,
                    "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\"",
                    rect.x, rect.y, rect.w, rect.h
                );
                match fill {
                    Some(f) => {
                        let _ = write!(s, " fill=\"{}\"{}", color(*f), opacity("fill-opacity", *f));
                    }
                    None => s.push_str(" fill=\"none\""),
                }
                if let Some((c, w)) = stroke {
                    let _ = write!(
                        s,
                        " stroke=\"{}\" stroke-width=\"{w}\"{}",
                        color(*c),
                        opacity("stroke-opacity", *c)
                    );
                }
                s.push_str("/>\n");
            }
            Item::Line {
                points,
                color: c,
                width,
                dash,
                clip,
            } => {
                if points.len() < 2 {
                    continue;
                }
                let mut clip_attr = String::new();
                if let Some(r) = clip {
                    clips += 1;
                    let _ = writeln!(
                        s,
                        "<clipPath id=\"c{clips}\"><rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\"/></clipPath>",
                        r.x, r.y, r.w, r.h
                    );
                    clip_attr = format!(" clip-path=\"url(#c{clips})\"");
                }
                let pts: Vec<String> = points
                    .iter()
                    .map(|(x, y)| format!("{x:.2},{y:.2}"))
                    .collect();
                let _ = write!(
                    s,
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{}{}",
                    pts.join(" "),
                    color(*c),
                    opacity("stroke-opacity", *c),
                    clip_attr
                );
                if let Some((on, off)) = dash {
                    let _ = write!(s, " stroke-dasharray=\"{on},{off}\"");
                }
                s.push_str("/>\n");
            }
            Item::Circle {
                cx,
                cy,
                r,
                fill,
                stroke,
            } => {
                let _ = write!(s, "<circle cx=\"{cx:.2}\" cy=\"{cy:.2}\" r=\"{r:.2}\"");
                match fill {
                    Some(f) => {
                        let _ = write!(s, " fill=\"{}\"{}", color(*f), opacity("fill-opacity", *f));
                    }
                    None => s.push_str(" fill=\"none\""),
                }
                if let Some((c, w)) = stroke {
                    let _ = write!(s, " stroke=\"{}\" stroke-width=\"{w}\"", color(*c));
                }
                s.push_str("/>\n");
            }
            Item::Text(t) => {
                let (layout, u, v) = t.place();
                let d = typeface().svg_path(&layout, |x, y| t.to_figure(u + x, v + y));
                let _ = writeln!(
                    s,
                    "<g class=\"text\" aria-label=\"{}\" fill=\"{}\"{}><path d=\"{d}\"/></g>",
                    escape(&plain(&t.text)),
                    color(t.color),
                    opacity("fill-opacity", t.color)
                );
            }
            Item::Polygon { points, fill, clip } => {
                if points.len() < 3 {
                    continue;
                }
                let mut clip_attr = String::new();
                if let Some(r) = clip {
                    clips += 1;
                    let _ = writeln!(
                        s,
                        "<clipPath id=\"c{clips}\"><rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\"/></clipPath>",
                        r.x, r.y, r.w, r.h
                    );
                    clip_attr = format!(" clip-path=\"url(#c{clips})\"");
                }
                let pts: Vec<String> = points
                    .iter()
                    .map(|(x, y)| format!("{x:.2},{y:.2}"))
                    .collect();
                let _ = writeln!(
                    s,
                    "<polygon points=\"{}\" fill=\"{}\"{} fill-rule=\"evenodd\"{}/>",
                    pts.join(" "),
                    color(*fill),
                    opacity("fill-opacity", *fill),
                    clip_attr
                );
            }
            Item::Image { rect, raster } => {
                let _ = writeln!(
                    s,
                    "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" style=\"image-rendering:pixelated;image-rendering:crisp-edges\" xlink:href=\"data:image/png;base64,{}\"/>",
                    rect.x,
                    rect.y,
                    rect.w,
                    rect.h,
                    base64(&png_bytes(raster))
                );
            }
        }
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        // RFC 4648 §10.
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
