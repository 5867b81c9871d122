//! Figure scenes built from results passed in as data: the cli commands compute, then call
//! these to draw (render draws the scenes).

pub mod identify;
pub mod map;
pub mod mc;
pub mod sobol;
pub mod wob;

/// The text with its first letter in upper case (a title from a label).
pub fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
