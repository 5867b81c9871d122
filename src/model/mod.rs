//! The physics of docs/model.md in f64: pure functions, no I/O, no GPU.
//! Every other path (the GPU shaders, the f32 kernels) is checked against this module.

pub mod closed_form;
pub mod drilling;
pub mod groups;
pub mod interface;
pub mod objective;
pub mod pulse;
pub mod quantity;
pub mod reflections;
pub mod rock;
pub mod transient;

pub use closed_form::{closed_form, ClosedForm};
pub use drilling::{Rig, StiffnessLaw, WobPoint};
pub use groups::{Physical, Scaled};
pub use interface::{Contact, Law, Regime};
pub use objective::Objective;
pub use pulse::{Incident, Pulse, Steps};
pub use quantity::Quantity;
pub use reflections::{reflections, reflections_with, BitRing, Reflections, Stop, Top};
pub use rock::RockContact;
pub use transient::{reflected_wave, transient, transient_to, Accurate, Ladder, Transient};
