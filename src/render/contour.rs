//! Contour lines by marching squares on a grid of values at the cell centres, joined into
//! polylines. Coordinates are fractional grid indices (column, row), row 0 at the bottom.

use std::collections::HashMap;

/// An edge of the lattice between grid points: (column, row, 0 = towards +column, 1 = +row).
type EdgeId = (usize, usize, u8);

/// The polylines where `values` (rows x cols, row-major, row 0 first) crosses `level`.
/// Cells with a NaN corner are skipped. Saddles are resolved by the mean of the four corners.
pub fn contour(values: &[f32], cols: usize, rows: usize, level: f64) -> Vec<Vec<(f64, f64)>> {
    if cols < 2 || rows < 2 {
        return Vec::new();
    }
    let v = |c: usize, r: usize| values[r * cols + c] as f64;
    // Where the level crosses an edge, by linear interpolation along it.
    let point = |e: EdgeId| -> (f64, f64) {
        let (c, r, d) = e;
        let (a, b) = if d == 0 {
            (v(c, r), v(c + 1, r))
        } else {
            (v(c, r), v(c, r + 1))
        };
        let t = if b != a { (level - a) / (b - a) } else { 0.5 };
        let t = t.clamp(0.0, 1.0);
        if d == 0 {
            (c as f64 + t, r as f64)
        } else {
            (c as f64, r as f64 + t)
        }
    };
    let mut segs: Vec<(EdgeId, EdgeId)> = Vec::new();
    for r in 0..rows - 1 {
        for c in 0..cols - 1 {
            let (v0, v1, v2, v3) = (v(c, r), v(c + 1, r), v(c + 1, r + 1), v(c, r + 1));
            if !(v0.is_finite() && v1.is_finite() && v2.is_finite() && v3.is_finite()) {
                continue;
            }
            // Corners 0 (c, r), 1 (c+1, r), 2 (c+1, r+1), 3 (c, r+1); bit set when above.
            let idx = (v0 > level) as u8
                | ((v1 > level) as u8) << 1
                | ((v2 > level) as u8) << 2
                | ((v3 > level) as u8) << 3;
            // Edges: bottom, right, top, left.
            let (b, rt, t, l) = ((c, r, 0), (c + 1, r, 1), (c, r + 1, 0), (c, r, 1));
            let centre_above = (v0 + v1 + v2 + v3) / 4.0 > level;
            match idx {
                0 | 15 => {}
                1 | 14 => segs.push((l, b)),
                2 | 13 => segs.push((b, rt)),
                3 | 12 => segs.push((l, rt)),
                4 | 11 => segs.push((rt, t)),
                6 | 9 => segs.push((b, t)),
                7 | 8 => segs.push((l, t)),
                5 => {
                    if centre_above {
                        segs.push((l, t));
                        segs.push((b, rt));
                    } else {
                        segs.push((l, b));
                        segs.push((rt, t));
                    }
                }
                10 => {
                    if centre_above {
                        segs.push((l, b));
                        segs.push((rt, t));
                    } else {
                        segs.push((l, t));
                        segs.push((b, rt));
                    }
                }
                _ => unreachable!("four bits"),
            }
        }
    }
    join(&segs)
        .into_iter()
        .map(|p| p.into_iter().map(point).collect())
        .collect()
}

/// Chains segments that share edges into polylines.
fn join(segs: &[(EdgeId, EdgeId)]) -> Vec<Vec<EdgeId>> {
    let mut at: HashMap<EdgeId, Vec<usize>> = HashMap::new();
    for (i, (a, b)) in segs.iter().enumerate() {
        at.entry(*a).or_default().push(i);
        at.entry(*b).or_default().push(i);
    }
    let mut used = vec![false; segs.len()];
    let mut lines = Vec::new();
    let next = |e: EdgeId, used: &[bool]| -> Option<usize> {
        at.get(&e)?.iter().copied().find(|&j| !used[j])
    };
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = vec![segs[start].0, segs[start].1];
        // Grow forwards from the end, then backwards from the start.
        for forward in [true, false] {
            loop {
                let end = if forward {
                    *line.last().unwrap()
                } else {
                    line[0]
                };
                let Some(j) = next(end, &used) else { break };
                used[j] = true;
                let (a, b) = segs[j];
                let other = if a == end { b } else { a };
                if forward {
                    line.push(other);
                } else {
                    line.insert(0, other);
                }
            }
        }
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_is_one_closed_ring_of_the_right_radius() {
        // f = x^2 + y^2 on a 41 x 41 grid centred at (20, 20): the level 100 is the circle of
        // radius 10. Linear interpolation of a convex function places the crossing slightly
        // outside the true circle, by at most h^2/(8 r) ~ 0.0125 cells for unit spacing.
        let n = 41;
        let vals: Vec<f32> = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32 - 20.0, (i / n) as f32 - 20.0);
                x * x + y * y
            })
            .collect();
        let lines = contour(&vals, n, n, 100.0);
        assert_eq!(lines.len(), 1);
        let ring = &lines[0];
        assert_eq!(ring.first(), ring.last(), "closed");
        for &(x, y) in ring {
            let r = ((x - 20.0).powi(2) + (y - 20.0).powi(2)).sqrt();
            assert!((r - 10.0).abs() < 0.06, "r = {r}");
        }
    }

    #[test]
    fn plane_gives_one_straight_line() {
        // f = column: the level 2.5 is the vertical line column = 2.5 across all rows.
        let vals: Vec<f32> = (0..30).map(|i| (i % 6) as f32).collect();
        let lines = contour(&vals, 6, 5, 2.5);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].len(), 5);
        assert!(lines[0].iter().all(|p| (p.0 - 2.5).abs() < 1e-12));
    }
}
