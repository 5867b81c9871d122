//! From a drilling rig to the model's numbers and back (docs/model.md §9.1, §10): the stiffness law
//! K(WOB), the groups kappa and lambda, the energy per blow and the ROP proxy.

use super::{Objective, Physical};

/// The SI inputs of a rig that do not depend on the weight on bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// Hammer (piston) mass `m_h`, kg.
    pub hammer_mass: f64,
    /// Impact velocity `V0`, m/s.
    pub impact_velocity: f64,
    /// Impact frequency `f_imp`, Hz.
    pub frequency: f64,
    /// Bit Young's modulus `E`, Pa.
    pub bit_modulus: f64,
    /// Bit density `rho`, kg/m^3.
    pub bit_density: f64,
    /// Bit cross-section `A`, m^2.
    pub bit_area: f64,
    /// Rock Young's modulus `E_r`, Pa.
    pub rock_modulus: f64,
    /// Rock density `rho_r`, kg/m^3.
    pub rock_density: f64,
    /// Effective radiating area of the rock `A_eff` with `Z_r = A_eff sqrt(E_r rho_r)`, m^2:
    /// a column's area, or `model::rock::half_space_area` of the buttons (docs/model.md §9.2).
    pub rock_area: f64,
    /// Specific energy of the rock `SE`, J/m^3.
    pub specific_energy: f64,
    /// Energy of a blow that breaks nothing, J (0: none).
    pub threshold: f64,
    /// Area of the hole the bit drills `A_hole`, m^2.
    pub hole_area: f64,
}

/// The kappa and lambda of a rig at interface stiffness K (P 11), without the scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Groups {
    pub kappa: f64,
    pub lambda: f64,
}

impl Rig {
    /// The full physical case at interface stiffness `stiffness` (N/m).
    pub fn physical(&self, stiffness: f64) -> Physical {
        Physical {
            hammer_mass: self.hammer_mass,
            impact_velocity: self.impact_velocity,
            bit_modulus: self.bit_modulus,
            bit_density: self.bit_density,
            bit_area: self.bit_area,
            rock_modulus: self.rock_modulus,
            rock_density: self.rock_density,
            rock: super::RockContact::Column {
                area: self.rock_area,
            },
            stiffness,
        }
    }

    /// kappa and lambda (P 11) in the few operations the Monte Carlo hot path can afford:
    /// with `c^2 = E/rho`, `kappa = K m_h c^2/(E A)^2 = K m_h/(rho E A^2)`, and
    /// `lambda = (E A/c)/(A_r sqrt(E_r rho_r)) = (A/A_r) sqrt(E rho/(E_r rho_r))`. The parts are
    /// functions of their own, so that a Monte Carlo kernel can compute once a part whose inputs
    /// are all fixed (engine::mc_block) and get the same bits.
    #[inline(always)]
    pub fn groups(&self, stiffness: f64) -> Groups {
        Groups {
            kappa: self.kappa(stiffness),
            lambda: Rig::lambda_from(self.area_ratio(), self.impedance_ratio_squared()),
        }
    }

    /// `kappa = K m_h/(rho E A^2)` (P 11).
    #[inline(always)]
    pub fn kappa(&self, stiffness: f64) -> f64 {
        stiffness * self.hammer_mass
            / (self.bit_density * self.bit_modulus * self.bit_area * self.bit_area)
    }

    /// `A/A_r`.
    #[inline(always)]
    pub fn area_ratio(&self) -> f64 {
        self.bit_area / self.rock_area
    }

    /// `E rho/(E_r rho_r)`: the square of the ratio of the materials' impedances per area.
    #[inline(always)]
    pub fn impedance_ratio_squared(&self) -> f64 {
        self.bit_modulus * self.bit_density / (self.rock_modulus * self.rock_density)
    }

    /// `lambda = (A/A_r) sqrt(E rho/(E_r rho_r))` from its two parts.
    #[inline(always)]
    pub fn lambda_from(area_ratio: f64, impedance_ratio_squared: f64) -> f64 {
        area_ratio * impedance_ratio_squared.sqrt()
    }

    /// Kinetic energy of the hammer at impact, `m_h V0^2/2`, J (the incident energy).
    #[inline(always)]
    pub fn impact_energy(&self) -> f64 {
        0.5 * self.hammer_mass * self.impact_velocity * self.impact_velocity
    }

    /// The ROP proxy in m/h for the efficiency `eta` of the chosen objective (docs/model.md §10):
    /// `ROP = f_imp (eta E_impact - E_threshold)^+ / (SE A_hole)`, times 3600 s/h.
    /// The threshold is subtracted (a blow below it breaks nothing, and the proxy stays
    /// continuous in eta so that the sweet spot is a smooth maximum).
    #[inline(always)]
    pub fn rop(&self, eta: f64) -> f64 {
        rop_from_energy(
            eta * self.impact_energy(),
            self.threshold,
            self.rop_factor(),
        )
    }

    /// `3600 f_imp/(SE A_hole)`: metres per hour per joule of useful energy per blow.
    #[inline(always)]
    pub fn rop_factor(&self) -> f64 {
        3600.0 * self.frequency / (self.specific_energy * self.hole_area)
    }
}

/// ROP (m/h) from the energy transmitted per blow, the threshold and `Rig::rop_factor`.
#[inline(always)]
pub fn rop_from_energy(energy: f64, threshold: f64, factor: f64) -> f64 {
    // (x)^+ that keeps NaN a NaN (f64::max would turn it into 0 and hide it).
    let excess = energy - threshold;
    factor * if excess < 0.0 { 0.0 } else { excess }
}

/// K(WOB): increasing in WOB (docs/model.md §10).
#[derive(Debug, Clone, PartialEq)]
pub enum StiffnessLaw {
    /// `K = stiffness_ref (wob/wob_ref)^exponent`.
    Power {
        stiffness_ref: f64,
        wob_ref: f64,
        exponent: f64,
    },
    /// Measured points (wob ascending), linear interpolation between them.
    Table { wob: Vec<f64>, stiffness: Vec<f64> },
}

impl StiffnessLaw {
    /// K at `wob` (N). The table law needs `wob` inside its points (checked where parsed).
    pub fn stiffness(&self, wob: f64) -> f64 {
        match self {
            StiffnessLaw::Power {
                stiffness_ref,
                wob_ref,
                exponent,
            } => stiffness_ref * (wob / wob_ref).powf(*exponent),
            StiffnessLaw::Table { wob: w, stiffness } => table_interpolate(w, stiffness, wob),
        }
    }
}

/// Linear interpolation in a table with ascending abscissae `x` (clamped at the ends).
pub fn table_interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    // First point above `at`: x[j-1] <= at < x[j].
    let j = x.partition_point(|&v| v <= at);
    let t = (at - x[j - 1]) / (x[j] - x[j - 1]);
    y[j - 1] + t * (y[j] - y[j - 1])
}

/// Everything the `wob` command reports for one weight on bit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WobPoint {
    /// Weight on bit, N.
    pub wob: f64,
    /// Interface pseudo-stiffness K, N/m.
    pub stiffness: f64,
    pub kappa: f64,
    pub lambda: f64,
    /// The paper's transmission efficiency (fragmentation + radiation).
    pub eta: f64,
    /// The interface's loop area alone (docs/model.md §6).
    pub eta_frag: f64,
    /// Useful energy per blow `objective m_h V0^2/2`, J (the objective's efficiency).
    pub energy: f64,
    /// ROP proxy from `energy`, m/h.
    pub rop: f64,
}

/// The closed form (rigid hammer, gamma = inf) at one WOB, the paper's objective.
pub fn wob_point(rig: &Rig, law: &StiffnessLaw, wob: f64) -> WobPoint {
    wob_point_with(rig, law, wob, Objective::Eta)
}

/// The closed form at one WOB, energy and ROP from `objective` (docs/model.md §6).
pub fn wob_point_with(rig: &Rig, law: &StiffnessLaw, wob: f64, objective: Objective) -> WobPoint {
    let stiffness = law.stiffness(wob);
    rig_point(rig, stiffness, wob, objective)
}

/// A rig at interface stiffness `stiffness` (N/m) and weight on bit `wob` (N).
pub fn rig_point(rig: &Rig, stiffness: f64, wob: f64, objective: Objective) -> WobPoint {
    let g = rig.groups(stiffness);
    let case = super::closed_form(g.kappa, g.lambda);
    let useful = objective.of(&case);
    WobPoint {
        wob,
        stiffness,
        kappa: g.kappa,
        lambda: g.lambda,
        eta: case.eta,
        eta_frag: case.eta_frag,
        energy: useful * rig.impact_energy(),
        rop: rig.rop(useful),
    }
}

/// An elastic hammer (piston): a free bar of length `L_h`, cross-section `A_h`, modulus `E_h`
/// and density `rho_h` striking the bit at `V0` (docs/model.md §2, §9.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticHammer {
    pub length: f64,
    pub area: f64,
    pub modulus: f64,
    pub density: f64,
}

impl ElasticHammer {
    /// `m_h = rho_h A_h L_h`, kg.
    pub fn mass(&self) -> f64 {
        self.density * self.area * self.length
    }

    /// `Z_h = A_h sqrt(E_h rho_h)`, N s/m.
    pub fn impedance(&self) -> f64 {
        self.area * (self.modulus * self.density).sqrt()
    }

    /// `z = Z_h/Z` against a bit of modulus `E`, density `rho` and area `A`. The hammer's
    /// incident wave is `stepped:z` (docs/model.md §2): steps of `2 L_h/c_h = 2/z` T*, the
    /// first of amplitude `z/(1+z)` F*, each later one times `(z-1)/(z+1)`.
    pub fn impedance_ratio(&self, bit_modulus: f64, bit_density: f64, bit_area: f64) -> f64 {
        self.impedance() / (bit_area * (bit_modulus * bit_density).sqrt())
    }
}

/// How one blow is solved (docs/model.md §4, §7, §8).
#[derive(Clone, Copy)]
pub enum Blow<'a> {
    /// Rigid hammer (`exp`), `gamma = inf`, one pass: the closed form (§4).
    Closed,
    /// One pass of the time-stepped solver (§7), steps chosen per case on the ladder (a
    /// piecewise-linear profile has one level and is exact).
    Ladder {
        ladder: &'a super::Ladder,
        gamma: f64,
    },
    /// One pass over a piecewise-linear table (an elastic hammer's steps): exact.
    Table {
        incident: &'a super::Incident,
        gamma: f64,
    },
    /// The hammer `top` (rigid, or elastic: a bar) on a bit of round trip `tau_b` (T*):
    /// multiple reflections until the stop rule holds (§8).
    Reflections {
        tau_b: f64,
        gamma: f64,
        top: super::reflections::Top,
    },
}

/// Tolerance of the stop rule of multiple reflections in `wob` and `mc` (docs/model.md §8).
pub const REFLECTIONS_TOL: f64 = 1e-6;

/// `(eta, eta_frag)` of one blow at `kappa`, `lambda` (fractions of the impact energy).
pub fn blow_efficiencies(kappa: f64, lambda: f64, blow: &Blow) -> (f64, f64) {
    let law = |gamma: f64| super::Law {
        kappa,
        lambda,
        gamma,
    };
    match *blow {
        Blow::Closed => {
            let c = super::closed_form(kappa, lambda);
            (c.eta, c.eta_frag)
        }
        Blow::Ladder { ladder, gamma } => {
            let a = super::transient_to(&law(gamma), ladder);
            (a.t.eta, a.t.eta_frag)
        }
        Blow::Table { incident, gamma } => {
            let t = super::transient(&law(gamma), incident, None);
            (t.eta, t.eta_frag)
        }
        Blow::Reflections { tau_b, gamma, top } => {
            thread_local! {
                static RING: std::cell::RefCell<super::BitRing> =
                    std::cell::RefCell::new(super::BitRing::new());
            }
            let d = super::reflections::steps_per_trip(tau_b, None);
            let r = RING.with(|ring| {
                super::reflections_with(
                    &law(gamma),
                    top,
                    tau_b,
                    d,
                    super::Stop::Settled(REFLECTIONS_TOL),
                    &mut ring.borrow_mut(),
                )
            });
            (r.eta_total, r.eta_frag)
        }
    }
}

/// [`rig_point`] for any blow: the closed form is `rig_point` itself, bit for bit.
pub fn rig_point_blow(
    rig: &Rig,
    stiffness: f64,
    wob: f64,
    objective: Objective,
    blow: &Blow,
) -> WobPoint {
    if let Blow::Closed = blow {
        return rig_point(rig, stiffness, wob, objective);
    }
    let g = rig.groups(stiffness);
    let (eta, eta_frag) = blow_efficiencies(g.kappa, g.lambda, blow);
    let useful = objective.pick(eta, eta_frag);
    WobPoint {
        wob,
        stiffness,
        kappa: g.kappa,
        lambda: g.lambda,
        eta,
        eta_frag,
        energy: useful * rig.impact_energy(),
        rop: rig.rop(useful),
    }
}

/// The bit's round trip in T*: `tau_b = 2 L_b/(c T*)` with `T* = m_h c/(E A)`, i.e.
/// `2 rho A L_b/m_h`, twice the bit's mass over the hammer's (docs/model.md §9.1).
pub fn bit_round_trip(rig: &Rig, bit_length: f64) -> f64 {
    2.0 * rig.bit_density * rig.bit_area * bit_length / rig.hammer_mass
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> Rig {
        Rig {
            hammer_mass: 20.0,
            impact_velocity: 8.0,
            frequency: 30.0,
            bit_modulus: 210e9,
            bit_density: 7850.0,
            bit_area: 8e-3,
            rock_modulus: 60e9,
            rock_density: 2650.0,
            rock_area: 2e-2,
            specific_energy: 2e8,
            threshold: 0.0,
            hole_area: 1.1e-2,
        }
    }

    #[test]
    fn fast_groups_equal_the_definitions() {
        // Against Physical::scaled, which follows (P 7, P 11) literally through c and Z.
        let r = rig();
        let s = r.physical(3e9).scaled();
        let g = r.groups(3e9);
        assert!((g.kappa / s.kappa - 1.0).abs() < 1e-13);
        assert!((g.lambda / s.lambda - 1.0).abs() < 1e-13);
    }

    #[test]
    fn rop_is_power_over_specific_energy_times_area() {
        // eta = 1, no threshold: every joule of 640 J per blow at 30 Hz = 19.2 kW goes into
        // 2e8 J/m^3 * 1.1e-2 m^2, i.e. 19200/2.2e6 m/s.
        let r = rig();
        let want = 19_200.0 / 2.2e6 * 3600.0;
        assert!((r.rop(1.0) / want - 1.0).abs() < 1e-14);
        let mut t = r;
        t.threshold = 700.0;
        assert_eq!(t.rop(1.0), 0.0);
        // A non-finite efficiency stays visible: never a silent 0.
        assert!(t.rop(f64::NAN).is_nan());
    }

    #[test]
    fn table_interpolates_linearly_and_hits_its_points() {
        let (x, y) = ([1.0, 2.0, 4.0], [10.0, 20.0, 60.0]);
        assert_eq!(table_interpolate(&x, &y, 2.0), 20.0);
        assert_eq!(table_interpolate(&x, &y, 3.0), 40.0);
        assert_eq!(table_interpolate(&x, &y, 4.0), 60.0);
        assert_eq!(table_interpolate(&x, &y, 1.5), 15.0);
    }
}
