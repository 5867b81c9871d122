//! `sweetspot explore`: a local web page over the maps. The server answers one page (HTML, JS
//! and CSS built into the binary) and a small API that computes views, cases and figures with
//! the same code as the command line; it reads and writes no file.
//!
//! - `server`: the listening socket, worker threads, the Host check, responses.
//! - `routes`: what each path answers, the grid cache and request cancellation.
//! - `request`: query strings validated by the command line's own parsers.
//! - `waves`: the waves of a pinned case.

pub mod request;
pub mod routes;
pub mod server;
pub mod waves;

pub use server::{serve, Options};
