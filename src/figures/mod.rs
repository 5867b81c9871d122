//! Figure scenes built from results passed in as data: the cli commands compute, then call
//! these to draw (render draws the scenes).

pub mod sobol;
