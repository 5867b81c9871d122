//! Impact profiles: the incident wave `f_i(tau)` at the bit-rock interface (docs/model.md §2).
//!
//! Every profile becomes an [`Incident`]: a table of nodes `(tau_k, f_k)`, the incident force
//! being linear between nodes (equal times mark a jump) and zero after the last node. The
//! time-stepped solver is exact for such a wave, so the only discretisation error is the
//! linear interpolation of a smooth profile between its nodes; the automatic node placement
//! controls exactly that defect.
//!
//! Normalisation (docs/model.md §2): `exp` (the rigid hammer) and `stepped:r` (an elastic hammer of
//! the bit's material) come from hammer models, whose impact energy is 1/2 in units of
//! `m_h V0^2`: `exp` carries all of it, `stepped:r` with `r < 1` only `2r/(1+r)^2` (the rest
//! stays with the hammer). Every other shape is scaled to incident energy 1/2. The scaling is
//! applied to the node table itself, so the piecewise-linear wave the solver sees carries
//! exactly the target energy; the model is linear in amplitude, so efficiencies do not depend
//! on it.

use std::path::PathBuf;

/// Where an exponential profile is cut: `exp(-40)` ~ 4e-18 of the amplitude.
const EXP_END: f64 = 40.0;
/// Where `tau exp(-tau)` is cut: ~ 1e-18 of its peak.
const TEXP_END: f64 = 46.0;
/// Most steps of a `stepped:r` profile (its tail is cut where the energy left is < 1e-30).
const MAX_STEPS_OF_STEPPED: usize = 100_000;
/// The shape of an impact profile (docs/model.md §2).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Pulse {
    /// `-exp(-tau)`: the rigid hammer (the paper's case, P 6, P 8).
    Exp,
    /// A rectangle of duration `D`.
    Rect { duration: f64 },
    /// `-tau exp(-tau)`: the paper's finite-element load.
    Texp,
    /// `-sin(pi tau/D)` on `0 < tau < D`.
    HalfSine { duration: f64 },
    /// Elastic hammer of the bit's material, area ratio `r = A_h/A`.
    Stepped { ratio: f64 },
    /// A measured wave: times (from 0, in T*) and forces, linear between samples.
    Sampled {
        source: PathBuf,
        t: Vec<f64>,
        f: Vec<f64>,
    },
}

/// The numbers the GPU twin switches on (shaders/transient.wgsl `P_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PulseKind {
    Exp = 0,
    Rect = 1,
    Texp = 2,
    HalfSine = 3,
    Stepped = 4,
    Sampled = 5,
}

/// How the nodes of a smooth profile are placed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Steps {
    /// `n` equal steps over the profile's support.
    Fixed(usize),
    /// Steps chosen so that the linear interpolation defect at each step's midpoint,
    /// `|f(mid) - (f(a) + f(b))/2|`, stays below `tol` (relative to the profile's peak).
    Auto { tol: f64 },
    /// Steps chosen per case for the answer: eta and ft_max within `rel` (relative, with a
    /// floor, docs/model.md §7) by step doubling on nested tables (model::transient::Ladder).
    /// Callers that need one table for every case get [`Steps::table_tol`]'s table.
    Accuracy { rel: f64 },
}

/// Interpolation tolerance of the single table that `Steps::Accuracy` stands for where one
/// table serves every case (the GPU, multiple reflections): `rel` times this.
pub const TABLE_TOL_PER_ACCURACY: f64 = 1e-3;

/// Default accuracy of eta and ft_max (relative, docs/model.md §7).
pub const DEFAULT_ACCURACY: f64 = 1e-6;

/// Largest `--tol` (and accuracy) accepted.
pub const MAX_TOL: f64 = 1e-2;

impl Default for Steps {
    fn default() -> Self {
        Steps::Accuracy {
            rel: DEFAULT_ACCURACY,
        }
    }
}

impl Steps {
    /// The node-placement rule of one table for every case: `Accuracy` becomes the
    /// interpolation tolerance `TABLE_TOL_PER_ACCURACY rel`.
    pub fn table(self) -> Steps {
        match self {
            Steps::Accuracy { rel } => Steps::Auto {
                tol: TABLE_TOL_PER_ACCURACY * rel,
            },
            s => s,
        }
    }
}

/// A piecewise-linear incident wave: `f_i` linear between nodes, zero after the last one.
/// `t` is non-decreasing; two nodes at the same time are a jump.
#[derive(Debug, Clone, PartialEq)]
pub struct Incident {
    pub t: Vec<f64>,
    pub f: Vec<f64>,
}

impl Incident {
    /// `int f_i^2 dtau`, exact for the piecewise-linear wave:
    /// over a step, `h (a^2 + a b + b^2)/3`.
    pub fn energy(&self) -> f64 {
        let mut e = 0.0;
        for k in 1..self.t.len() {
            let (a, b) = (self.f[k - 1], self.f[k]);
            e += (self.t[k] - self.t[k - 1]) * (a * a + a * b + b * b) / 3.0;
        }
        e
    }

    /// Number of steps (intervals between nodes, jumps included).
    pub fn steps(&self) -> usize {
        self.t.len().saturating_sub(1)
    }

    /// The last node's time.
    pub fn end(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// Scales the forces so that the wave carries `target` energy.
    pub fn normalise(&mut self, target: f64) {
        let e = self.energy();
        if e > 0.0 {
            let s = (target / e).sqrt();
            for v in &mut self.f {
                *v *= s;
            }
        }
    }

    /// Value at `tau` (right limit at a jump), zero outside the table.
    pub fn at(&self, tau: f64) -> f64 {
        let n = self.t.len();
        if n == 0 || tau < self.t[0] || tau > self.t[n - 1] {
            return 0.0;
        }
        // The last node with t <= tau.
        let k = self.t.partition_point(|&x| x <= tau);
        if k >= n {
            return self.f[n - 1];
        }
        let (ta, tb) = (self.t[k - 1], self.t[k]);
        let w = if tb > ta { (tau - ta) / (tb - ta) } else { 1.0 };
        self.f[k - 1] + w * (self.f[k] - self.f[k - 1])
    }
}

impl Pulse {
    pub fn kind(&self) -> PulseKind {
        match self {
            Pulse::Exp => PulseKind::Exp,
            Pulse::Rect { .. } => PulseKind::Rect,
            Pulse::Texp => PulseKind::Texp,
            Pulse::HalfSine { .. } => PulseKind::HalfSine,
            Pulse::Stepped { .. } => PulseKind::Stepped,
            Pulse::Sampled { .. } => PulseKind::Sampled,
        }
    }

    /// The profile's parameter (D or r), if it has one.
    pub fn parameter(&self) -> Option<f64> {
        match self {
            Pulse::Rect { duration } | Pulse::HalfSine { duration } => Some(*duration),
            Pulse::Stepped { ratio } => Some(*ratio),
            _ => None,
        }
    }

    /// The same profile with its parameter replaced (unchanged when it has none).
    pub fn with_parameter(&self, v: f64) -> Pulse {
        match self {
            Pulse::Rect { .. } => Pulse::Rect { duration: v },
            Pulse::HalfSine { .. } => Pulse::HalfSine { duration: v },
            Pulse::Stepped { .. } => Pulse::Stepped { ratio: v },
            p => p.clone(),
        }
    }

    /// The name of the parameter, for axis labels.
    pub fn parameter_name(&self) -> Option<&'static str> {
        match self {
            Pulse::Rect { .. } | Pulse::HalfSine { .. } => Some("D"),
            Pulse::Stepped { .. } => Some("r"),
            _ => None,
        }
    }

    /// The spec it was given as.
    pub fn spec(&self) -> String {
        match self {
            Pulse::Exp => "exp".into(),
            Pulse::Rect { duration } => format!("rect:{duration}"),
            Pulse::Texp => "texp".into(),
            Pulse::HalfSine { duration } => format!("halfsine:{duration}"),
            Pulse::Stepped { ratio } => format!("stepped:{ratio}"),
            Pulse::Sampled { source, .. } => format!("csv:{}", source.display()),
        }
    }

    /// Whether this is the paper's rigid hammer, for which the closed form holds.
    pub fn is_rigid_hammer(&self) -> bool {
        matches!(self, Pulse::Exp)
    }

    /// The incident energy after normalisation, in units of `m_h V0^2` (impact energy 1/2).
    pub fn target_energy(&self) -> f64 {
        match *self {
            // First step only: duration 2/r, amplitude r/(1+r): 2r/(1+r)^2 (docs/model.md §2).
            Pulse::Stepped { ratio } if ratio < 1.0 => 2.0 * ratio / ((1.0 + ratio).powi(2)),
            _ => 0.5,
        }
    }

    /// The piecewise-constant levels of `stepped:r` (docs/model.md §2): duration `2/r` each, the
    /// first of amplitude `r/(1+r)`, each later one times `R = (r-1)/(r+1)` while `R > 0`.
    /// Cut where the energy left is below 1e-30 of the total.
    fn stepped_levels(ratio: f64) -> Vec<f64> {
        let first = ratio / (1.0 + ratio);
        let big_r = (ratio - 1.0) / (ratio + 1.0);
        let mut levels = vec![-first];
        if big_r > 0.0 {
            // Energy left after k steps, relative: R^(2k).
            let mut a = first;
            while levels.len() < MAX_STEPS_OF_STEPPED {
                a *= big_r;
                if (a / first).powi(2) < 1e-30 {
                    break;
                }
                levels.push(-a);
            }
        }
        levels
    }

    /// The times where the profile has a jump or a kink, from 0 to its end (inclusive).
    fn breakpoints(&self) -> Vec<f64> {
        match *self {
            Pulse::Exp => vec![0.0, EXP_END],
            Pulse::Texp => vec![0.0, TEXP_END],
            Pulse::Rect { duration } | Pulse::HalfSine { duration } => vec![0.0, duration],
            Pulse::Stepped { ratio } => {
                let n = Self::stepped_levels(ratio).len();
                (0..=n).map(|k| k as f64 * 2.0 / ratio).collect()
            }
            Pulse::Sampled { ref t, .. } => t.clone(),
        }
    }

    /// The raw shape on the open interval after `tau` (right limit), zero past the end.
    fn shape_right(&self, tau: f64, levels: &[f64]) -> f64 {
        match *self {
            Pulse::Exp if tau < EXP_END => -(-tau).exp(),
            Pulse::Texp if tau < TEXP_END => -tau * (-tau).exp(),
            Pulse::Rect { duration } if tau < duration => -1.0,
            Pulse::HalfSine { duration } if tau < duration => {
                -(std::f64::consts::PI * tau / duration).sin()
            }
            Pulse::Stepped { ratio } => {
                // Step index; the knots are k (2/r) up to rounding, hence the 1e-9.
                let k = (tau * ratio / 2.0 + 1e-9).floor();
                if k >= 0.0 && (k as usize) < levels.len() {
                    levels[k as usize]
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }

    /// The raw shape just before `tau` (left limit).
    fn shape_left(&self, tau: f64, levels: &[f64]) -> f64 {
        match *self {
            Pulse::Exp if tau <= EXP_END => -(-tau).exp(),
            Pulse::Texp if tau <= TEXP_END => -tau * (-tau).exp(),
            Pulse::Rect { duration } if tau <= duration => -1.0,
            Pulse::HalfSine { duration } if tau <= duration => {
                -(std::f64::consts::PI * tau / duration).sin()
            }
            Pulse::Stepped { ratio } => {
                // The level of the step that ends at or after tau.
                let k = (tau * ratio / 2.0 - 1e-9).ceil() - 1.0;
                if k >= 0.0 && (k as usize) < levels.len() {
                    levels[k as usize]
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }

    /// True for profiles that are piecewise linear (rect, stepped, a measured record): the
    /// solver is exact for their node table, so no step control is needed.
    pub fn is_piecewise_linear(&self) -> bool {
        !matches!(self, Pulse::Exp | Pulse::Texp | Pulse::HalfSine { .. })
    }

    /// `int sqrt(|f''|) dtau` of a smooth profile's shape (peak 1): with the rule
    /// `h^2 |f''|/8 <= T` the automatic placement needs about `int sqrt(|f''|/(8T)) dtau`
    /// nodes. Values: exp `2`; halfsine `int_0^D (pi/D) sqrt(sin) = pi * 0.7628`;
    /// texp `int sqrt(|tau - 2| e^-tau) / e^-1 ~ 4.7` (quadrature, rounded up).
    fn curvature_integral(&self) -> f64 {
        match self {
            Pulse::Exp => 2.0,
            Pulse::HalfSine { .. } => std::f64::consts::PI * 0.7628,
            Pulse::Texp => 4.7,
            _ => 0.0,
        }
    }

    /// About how many nodes `Steps` gives this profile (an upper estimate, for the memory
    /// check before a table is built).
    pub fn nodes_estimate(&self, steps: Steps) -> f64 {
        let base = self.breakpoints().len() as f64 * 2.0 + 16.0;
        match steps.table() {
            Steps::Fixed(n) => base + n as f64,
            Steps::Auto { tol } => base + 1.5 * self.curvature_integral() / (8.0 * tol).sqrt(),
            Steps::Accuracy { .. } => unreachable!("table() maps Accuracy to Auto"),
        }
    }

    /// The node table of `steps` with every step of a smooth profile halved `halvings` times
    /// (the nested tables of the step doubling in model::transient::Ladder).
    pub fn incident_halved(&self, steps: Steps, halvings: u32) -> Incident {
        self.incident_with(steps.table(), halvings)
    }

    /// The node table of this profile, normalised (module doc).
    pub fn incident(&self, steps: Steps) -> Incident {
        self.incident_with(steps.table(), 0)
    }

    fn incident_with(&self, steps: Steps, halvings: u32) -> Incident {
        if let Pulse::Sampled { t, f, .. } = self {
            // Zero before the first sample (the table starts there: the solver begins at
            // the first node) and after the last one (a jump to zero where it is nonzero).
            let mut inc = Incident {
                t: t.clone(),
                f: f.clone(),
            };
            if let (Some(&tl), Some(&fl)) = (inc.t.last(), inc.f.last()) {
                if fl != 0.0 {
                    inc.t.push(tl);
                    inc.f.push(0.0);
                }
            }
            inc.normalise(self.target_energy());
            return inc;
        }
        let levels = match *self {
            Pulse::Stepped { ratio } => Self::stepped_levels(ratio),
            _ => Vec::new(),
        };
        let bps = self.breakpoints();
        let end = *bps.last().unwrap_or(&0.0);
        let smooth = matches!(self, Pulse::Exp | Pulse::Texp | Pulse::HalfSine { .. });
        // Knots: breakpoints, plus the fixed grid or the adaptive nodes of smooth segments.
        let mut knots: Vec<f64> = Vec::new();
        match steps {
            Steps::Fixed(n) => {
                let n = n.max(1);
                let mut j = 0;
                for i in 0..=n {
                    let x = end * i as f64 / n as f64;
                    while j < bps.len() && bps[j] < x {
                        knots.push(bps[j]);
                        j += 1;
                    }
                    if j < bps.len() && bps[j] == x {
                        j += 1;
                    }
                    knots.push(x);
                }
            }
            Steps::Auto { tol } if smooth => {
                let peak = match self {
                    Pulse::Texp => (-1f64).exp(),
                    _ => 1.0,
                };
                let tol = tol * peak;
                for w in bps.windows(2) {
                    adaptive_nodes(
                        |x| self.shape_right(x, &levels),
                        w[0],
                        w[1],
                        tol,
                        &mut knots,
                    );
                }
                knots.push(end);
            }
            Steps::Auto { .. } | Steps::Accuracy { .. } => knots.extend_from_slice(&bps),
        }
        knots.dedup();
        if smooth {
            for _ in 0..halvings {
                let mut finer = Vec::with_capacity(2 * knots.len());
                for w in knots.windows(2) {
                    finer.push(w[0]);
                    finer.push(0.5 * (w[0] + w[1]));
                }
                finer.extend(knots.last());
                knots = finer;
            }
        }
        // Nodes: at each knot the left limit, then the right limit when they differ.
        let mut inc = Incident {
            t: Vec::with_capacity(knots.len() + 2),
            f: Vec::with_capacity(knots.len() + 2),
        };
        for (i, &x) in knots.iter().enumerate() {
            let right = self.shape_right(x, &levels);
            if i == 0 {
                inc.t.push(x);
                inc.f.push(right);
                continue;
            }
            let left = self.shape_left(x, &levels);
            inc.t.push(x);
            inc.f.push(left);
            if right != left {
                inc.t.push(x);
                inc.f.push(right);
            }
        }
        match self {
            Pulse::Stepped { .. } => {} // hammer model: native amplitude, energy exact already
            Pulse::Exp => {
                // The hammer model's energy is 1/2; the table is rescaled by the tiny factor
                // that makes its piecewise-linear energy exactly 1/2 as well.
                inc.normalise(0.5);
            }
            _ => inc.normalise(self.target_energy()),
        }
        inc
    }
}

/// Appends nodes on `[a, b)` so that `|f(mid) - (f(x) + f(x+h))/2| <= tol` on every step;
/// the step grows by at most 2x and shrinks to meet the tolerance (the defect is O(h^2)).
fn adaptive_nodes(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, out: &mut Vec<f64>) {
    let mut x = a;
    let mut h = ((b - a) / 16.0).min((8.0 * tol).sqrt() * 4.0).max(1e-12);
    out.push(a);
    let mut fx = f(x);
    let mut guard = 0usize;
    while x < b && guard < 50_000_000 {
        guard += 1;
        let hh = h.min(b - x);
        let fb = f(x + hh);
        let d = (f(x + 0.5 * hh) - 0.5 * (fx + fb)).abs();
        if d > tol && hh > 1e-12 {
            h = hh * 0.5_f64.max(0.9 * (tol / d).sqrt());
            continue;
        }
        x += hh;
        fx = fb;
        if x < b {
            out.push(x);
        }
        let grow = if d > 0.0 { 0.9 * (tol / d).sqrt() } else { 2.0 };
        h = hh * grow.clamp(0.5, 2.0);
    }
}

/// The durations (T*) and area (impedance) ratios a profile accepts: bounds that keep its
/// table finite (a stepped ratio r has 2/r-long steps, R^2k of the energy after k steps).
pub const PARAMETER_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=1e3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_profile_carries_its_target_energy() {
        for p in [
            Pulse::Exp,
            Pulse::Rect { duration: 0.7 },
            Pulse::Texp,
            Pulse::HalfSine { duration: 3.0 },
            Pulse::Stepped { ratio: 3.0 },
            Pulse::Stepped { ratio: 0.5 },
        ] {
            let spec = format!("{p:?}");
            for steps in [Steps::Fixed(400), Steps::default()] {
                let inc = p.incident(steps);
                assert!(
                    (inc.energy() - p.target_energy()).abs() < 1e-12,
                    "{spec}: {}",
                    inc.energy()
                );
            }
        }
    }

    #[test]
    fn stepped_energy_is_the_hammer_model_sum() {
        // Sum over the steps of (2/r) (r/(1+r))^2 R^2k = (2r/(1+r)^2)/(1 - R^2) = 1/2 for r > 1
        // (1 - R^2 = 4r/(1+r)^2): no normalisation is applied to stepped, so the table's
        // energy is the sum itself.
        for r in [1.0, 2.0, 7.5] {
            let inc = Pulse::Stepped { ratio: r }.incident(Steps::default());
            assert!((inc.energy() - 0.5).abs() < 1e-12, "r = {r}");
            // First level r/(1+r), lasting 2/r.
            assert!((inc.at(0.5 / r) + r / (1.0 + r)).abs() < 1e-15);
        }
        let inc = Pulse::Stepped { ratio: 0.25 }.incident(Steps::default());
        assert!((inc.energy() - 2.0 * 0.25 / 1.5625).abs() < 1e-15);
        assert_eq!(inc.end(), 8.0);
    }

    #[test]
    fn automatic_nodes_meet_the_interpolation_tolerance() {
        for p in [Pulse::Exp, Pulse::Texp, Pulse::HalfSine { duration: 2.0 }] {
            let tol = 1e-8;
            let inc = p.incident(Steps::Auto { tol });
            // Midpoint defect of every step against the (normalised) shape.
            let s = inc.f[1] / p.shape_right(inc.t[1], &[]);
            let peak = inc.f.iter().fold(0f64, |m, v| m.max(v.abs()));
            let mut worst: f64 = 0.0;
            for k in 1..inc.t.len() {
                let (a, b) = (inc.t[k - 1], inc.t[k]);
                if b > a {
                    let mid = s * p.shape_right(0.5 * (a + b), &[]);
                    worst = worst.max((mid - 0.5 * (inc.f[k - 1] + inc.f[k])).abs());
                }
            }
            let _ = peak;
            assert!(worst <= 1.01 * tol * s.abs(), "{p:?}: {worst}");
        }
    }
}
