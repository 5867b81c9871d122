//! What an engine evaluates: the cases and the quantity.

use crate::error::InputError;
use crate::model::ClosedForm;
use crate::sample::Axis;

/// An output of the closed form (MODEL.md §3-4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[value(rename_all = "snake_case")]
pub enum Quantity {
    /// Transmission efficiency eta = eta_frag + eta_rad.
    Eta,
    /// Energy dissipated in the interface, over the incident energy.
    #[value(alias = "eta_frag")]
    EtaFrag,
    /// Energy radiated into the rock, over the incident energy.
    #[value(alias = "eta_rad")]
    EtaRad,
    /// Energy reflected back up the bit, over the incident energy (1 - eta).
    #[value(alias = "eta_refl")]
    EtaRefl,
    /// Magnitude of the peak transmitted force (units of F*).
    #[value(alias = "ft_max")]
    FtMax,
    /// Time of the peak force (units of T*).
    #[value(alias = "tau_p")]
    TauP,
}

impl Quantity {
    pub const ALL: [Quantity; 6] = [
        Quantity::Eta,
        Quantity::EtaFrag,
        Quantity::EtaRad,
        Quantity::EtaRefl,
        Quantity::FtMax,
        Quantity::TauP,
    ];

    /// The snake-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Eta => "eta",
            Quantity::EtaFrag => "eta_frag",
            Quantity::EtaRad => "eta_rad",
            Quantity::EtaRefl => "eta_refl",
            Quantity::FtMax => "ft_max",
            Quantity::TauP => "tau_p",
        }
    }

    /// A label for figures.
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Eta => "transmission efficiency eta",
            Quantity::EtaFrag => "fragmentation efficiency eta_frag",
            Quantity::EtaRad => "radiation efficiency eta_rad",
            Quantity::EtaRefl => "reflected fraction eta_refl",
            Quantity::FtMax => "peak force |f_tmax| / F*",
            Quantity::TauP => "peak time tau_p / T*",
        }
    }

    /// The id the shaders switch on (shaders/common.wgsl `Q_*`).
    pub fn id(self) -> u32 {
        self as u32
    }

    pub fn parse(text: &str) -> Result<Self, InputError> {
        Quantity::ALL
            .into_iter()
            .find(|q| q.name() == text)
            .ok_or_else(|| {
                let names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
                InputError::new(
                    "--quantity",
                    text,
                    format!("unknown quantity (one of {})", names.join(", ")),
                )
            })
    }

    /// Picks this quantity out of a closed-form result.
    pub fn of(self, c: &ClosedForm) -> f64 {
        match self {
            Quantity::Eta => c.eta,
            Quantity::EtaFrag => c.eta_frag,
            Quantity::EtaRad => c.eta_rad,
            Quantity::EtaRefl => c.eta_refl,
            Quantity::FtMax => c.ft_max,
            Quantity::TauP => c.tau_p,
        }
    }
}

/// A (kappa, lambda) grid: case `i = row * kappa.n + col`, lambda along rows, kappa fastest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub kappa: Axis,
    pub lambda: Axis,
}

impl Grid {
    pub fn len(&self) -> usize {
        self.kappa.n * self.lambda.n
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One case given explicitly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CasePoint {
    pub kappa: f64,
    pub lambda: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Cases {
    /// Generated from the axes where they are evaluated (no per-case upload).
    Grid(Grid),
    List(Vec<CasePoint>),
}

impl Cases {
    pub fn len(&self) -> usize {
        match self {
            Cases::Grid(g) => g.len(),
            Cases::List(l) => l.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The i-th case.
    pub fn case(&self, i: usize) -> CasePoint {
        match self {
            Cases::Grid(g) => CasePoint {
                kappa: g.kappa.value(i % g.kappa.n),
                lambda: g.lambda.value(i / g.kappa.n),
            },
            Cases::List(l) => l[i],
        }
    }
}

/// A batch: the cases and the quantity to evaluate for each.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    pub cases: Cases,
    pub quantity: Quantity,
}

impl Batch {
    pub fn grid(kappa: Axis, lambda: Axis, quantity: Quantity) -> Self {
        Batch {
            cases: Cases::Grid(Grid { kappa, lambda }),
            quantity,
        }
    }

    pub fn list(cases: Vec<CasePoint>, quantity: Quantity) -> Self {
        Batch {
            cases: Cases::List(cases),
            quantity,
        }
    }

    pub fn len(&self) -> usize {
        self.cases.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cases.is_empty()
    }
}
