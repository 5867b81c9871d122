//! From physical (SI) inputs to the dimensionless groups and scales (docs/model.md §1, §9.1).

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
    /// Effective radiating area of the rock `A_r`, m^2.
    pub rock_area: f64,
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
        // Z_r = A_r E_r / c_r = A_r sqrt(E_r rho_r)
        let z_rock = self.rock_area * (self.rock_modulus * self.rock_density).sqrt();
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
            rock_area: 6e-3,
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
        p.rock_area = p.bit_area;
        assert!((p.scaled().lambda - 1.0).abs() < 1e-12);
    }
}
