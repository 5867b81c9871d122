//! From physical (SI) inputs to the dimensionless groups and scales (docs/model.md §1, §9.1,
//! §9.2).

use super::rock::RockContact;

/// A drilling case in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physical {
    /// Hammer (piston) mass `m_h`, kg.
    pub hammer_mass: f64,
    /// Impact velocity `V0`, m/s.
    pub impact_velocity: f64,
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
    /// How the rock radiates: a column, or a half-space under buttons (docs/model.md §9.2).
    pub rock: RockContact,
    /// Interface loading pseudo-stiffness `K`, N/m.
    pub stiffness: f64,
}

/// The dimensionless groups and the scales that convert back to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaled {
    /// `kappa = K m_h c^2/(E A)^2` (P 11).
    pub kappa: f64,
    /// `lambda = Z/Z_r` (P 11).
    pub lambda: f64,
    /// Bar speed of the bit `c = sqrt(E/rho)`, m/s.
    pub bar_speed: f64,
    /// Time scale `T* = m_h c/(E A)`, s (P 7).
    pub time_scale: f64,
    /// Force scale `F* = E A V0/c`, N (P 7).
    pub force_scale: f64,
    /// Displacement scale `U* = m_h c V0/(E A)`, m (P 7).
    pub displacement_scale: f64,
    /// Impact energy `m_h V0^2/2`, J.
    pub impact_energy: f64,
}

impl Physical {
    /// The groups and scales of docs/model.md §1, §9.1. Inputs must be positive and finite
    /// (checked where they are parsed).
    pub fn scaled(&self) -> Scaled {
        let c = (self.bit_modulus / self.bit_density).sqrt();
        let ea = self.bit_modulus * self.bit_area;
        let z_bit = ea / c;
        // Z_r = A_eff sqrt(E_r rho_r): a column's area, or N Lysmer dashpots (docs/model.md §9.2)
        let z_rock = self.rock.impedance(self.rock_modulus, self.rock_density);
        let time_scale = self.hammer_mass * c / ea;
        Scaled {
            kappa: self.stiffness * self.hammer_mass * c * c / (ea * ea),
            lambda: z_bit / z_rock,
            bar_speed: c,
            time_scale,
            force_scale: ea * self.impact_velocity / c,
            displacement_scale: time_scale * self.impact_velocity,
            impact_energy: 0.5 * self.hammer_mass * self.impact_velocity * self.impact_velocity,
        }
    }
}

impl Scaled {
    /// Energy scale `F* U* = m_h V0^2`, J (twice the impact energy).
    pub fn energy_scale(&self) -> f64 {
        self.force_scale * self.displacement_scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel_on_granite() -> Physical {
        Physical {
            hammer_mass: 10.0,
            impact_velocity: 8.0,
            bit_modulus: 210e9,
            bit_density: 7850.0,
            bit_area: 3e-3,
            rock_modulus: 60e9,
            rock_density: 2700.0,
            rock: RockContact::Column { area: 6e-3 },
            stiffness: 2e9,
        }
    }

    #[test]
    fn energy_scale_is_twice_the_impact_energy() {
        let s = steel_on_granite().scaled();
        assert!((s.energy_scale() - 2.0 * s.impact_energy).abs() < 1e-9 * s.impact_energy);
    }

    #[test]
    fn kappa_is_stiffness_times_time_over_force_per_displacement() {
        // kappa = K U*/F*: the spring force at the displacement scale over the force scale.
        let p = steel_on_granite();
        let s = p.scaled();
        let k = p.stiffness * s.displacement_scale / s.force_scale;
        assert!((s.kappa - k).abs() < 1e-12 * k);
    }

    #[test]
    fn lambda_is_one_for_identical_bar_and_rock() {
        let mut p = steel_on_granite();
        p.rock_modulus = p.bit_modulus;
        p.rock_density = p.bit_density;
        p.rock = RockContact::Column { area: p.bit_area };
        assert!((p.scaled().lambda - 1.0).abs() < 1e-12);
    }

    #[test]
    fn half_space_lambda_is_bit_impedance_over_n_dashpots() {
        // lambda = Z/(N C) with Z = E A/c and C = 3.4 a^2 sqrt(G rho_r)/(1 - nu) (§9.2).
        let mut p = steel_on_granite();
        let (n, a, nu) = (6.0, 5e-3, 0.25);
        p.rock = RockContact::HalfSpace {
            buttons: n,
            button_radius: a,
            poisson: nu,
        };
        let z = p.bit_modulus * p.bit_area / (p.bit_modulus / p.bit_density).sqrt();
        let g = p.rock_modulus / (2.0 * (1.0 + nu));
        let c = 3.4 * a * a * (g * p.rock_density).sqrt() / (1.0 - nu);
        let want = z / (n * c);
        assert!((p.scaled().lambda / want - 1.0).abs() < 1e-13);
    }
}
