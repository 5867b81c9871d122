//! The rock side of the interface: how a rock's elastic constants become the impedance
//! `Z_r` that sets `lambda = Z/Z_r` (docs/model.md, "The rock side").
//!
//! Two mappings:
//! - a column: a bar of rock of area `A_r` under the bit, `Z_r = A_r sqrt(E_r rho_r)`;
//! - a half-space under the bit's buttons: each button of radius `a` acts as a rigid
//!   circular punch on an elastic half-space, whose vertical response Lysmer's analog
//!   replaces by a dashpot `C = 3.4 a^2 sqrt(G rho_r)/(1 - nu)` with `G = E_r/(2 (1 + nu))`;
//!   `N` buttons act in parallel, `Z_r = N C`.
//!
//! Both are `Z_r = A_eff sqrt(E_r rho_r)` with an effective area that depends only on the
//! geometry and Poisson's ratio, so every kernel keeps the column's form.

/// Lysmer's dashpot coefficient for a rigid circular punch on a half-space.
pub const LYSMER_COEFFICIENT: f64 = 3.4;

/// How the rock under the bit radiates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RockContact {
    /// A rock column of cross-section `area` (m^2).
    Column { area: f64 },
    /// `buttons` rigid circular punches of radius `button_radius` (m) on a half-space of
    /// Poisson's ratio `poisson`, in (-1, 1/2).
    HalfSpace {
        buttons: f64,
        button_radius: f64,
        poisson: f64,
    },
}

impl RockContact {
    /// The area `A_eff` with `Z_r = A_eff sqrt(E_r rho_r)`, m^2.
    ///
    /// Half-space: `N 3.4 a^2 sqrt(G rho)/(1 - nu) = A_eff sqrt(E rho)` with
    /// `G = E/(2 (1 + nu))` gives `A_eff = 3.4 N a^2/((1 - nu) sqrt(2 (1 + nu)))`.
    pub fn effective_area(&self) -> f64 {
        match *self {
            RockContact::Column { area } => area,
            RockContact::HalfSpace {
                buttons,
                button_radius,
                poisson,
            } => half_space_area(buttons, button_radius, poisson),
        }
    }

    /// The rock impedance `Z_r` (N s/m) for a rock of modulus `E_r` (Pa) and density `rho_r`.
    pub fn impedance(&self, rock_modulus: f64, rock_density: f64) -> f64 {
        self.effective_area() * (rock_modulus * rock_density).sqrt()
    }
}

/// `A_eff = 3.4 N a^2/((1 - nu) sqrt(2 (1 + nu)))`: the column area with the impedance of `N`
/// Lysmer dashpots of radius `a` on a half-space of Poisson's ratio `nu`.
pub fn half_space_area(buttons: f64, button_radius: f64, poisson: f64) -> f64 {
    LYSMER_COEFFICIENT * buttons * button_radius * button_radius
        / ((1.0 - poisson) * (2.0 * (1.0 + poisson)).sqrt())
}

/// Lysmer's dashpot of one button straight from its definition, for tests and reports:
/// `C = 3.4 a^2 sqrt(G rho)/(1 - nu)`, `G = E/(2 (1 + nu))`.
pub fn lysmer_dashpot(
    button_radius: f64,
    rock_modulus: f64,
    rock_density: f64,
    poisson: f64,
) -> f64 {
    let shear_modulus = rock_modulus / (2.0 * (1.0 + poisson));
    LYSMER_COEFFICIENT * button_radius * button_radius * (shear_modulus * rock_density).sqrt()
        / (1.0 - poisson)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_space_impedance_is_n_lysmer_dashpots() {
        let (e, rho) = (60e9, 2707.0);
        for &(n, a, nu) in &[
            (1.0, 3e-3, 0.2),
            (8.0, 6e-3, 0.0),
            (12.0, 5e-3, 0.35),
            (3.0, 1e-2, -0.5),
        ] {
            let contact = RockContact::HalfSpace {
                buttons: n,
                button_radius: a,
                poisson: nu,
            };
            let direct = n * lysmer_dashpot(a, e, rho, nu);
            let z = contact.impedance(e, rho);
            assert!((z - direct).abs() <= 1e-13 * direct, "{z} vs {direct}");
        }
    }

    #[test]
    fn column_impedance_is_area_times_rock_impedance_per_area() {
        let contact = RockContact::Column { area: 6e-3 };
        let z = contact.impedance(60e9, 2700.0);
        let c_r = (60e9f64 / 2700.0).sqrt();
        let expected = 6e-3 * 60e9 / c_r; // A_r E_r / c_r
        assert!((z - expected).abs() <= 1e-12 * expected);
    }

    #[test]
    fn half_space_impedance_scales_with_button_area_and_count() {
        let base = half_space_area(1.0, 1e-3, 0.25);
        assert!((half_space_area(4.0, 1e-3, 0.25) - 4.0 * base).abs() <= 1e-15);
        assert!((half_space_area(1.0, 2e-3, 0.25) - 4.0 * base).abs() <= 1e-15);
        // At nu = 0: 3.4 a^2/sqrt(2).
        let a = 1e-2;
        let zero = half_space_area(1.0, a, 0.0);
        assert!((zero - 3.4 * a * a / 2f64.sqrt()).abs() <= 1e-15);
    }
}
