//! The command line: clap definitions and one runner per subcommand. No physics here.

mod adapters;
mod args;
mod bench;
mod calibrate;
mod curve;
pub mod error;
mod explore;
pub mod identify;
mod map;
pub mod mapfig;
pub mod mc;
mod merge;
pub(crate) mod model_args;
mod paper;
pub(crate) mod point;
pub mod progress;
mod ridge;
pub mod sobol;
mod synth;
pub mod wob;

use clap::{Parser, Subcommand};

pub use args::*;

#[derive(Debug, Parser)]
#[command(
    name = "sweetspot",
    version,
    about = "Stress-wave energy transfer in percussive drilling: efficiency maps, optima and the weight-on-bit sweet spot",
    long_about = "Explores the 1D percussive-drilling model of Song, Aamo, Kane & Detournay: the fraction eta of a hammer blow's energy that crosses the bit-rock interface, as a function of the scaled interface stiffness kappa and the bit/rock impedance ratio lambda."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Every output for one case, from (kappa, lambda) or from SI inputs.
    #[command(allow_negative_numbers = true)]
    Point(point::PointArgs),
    /// A quantity over a (kappa, lambda) grid: PNG image and NPY/CSV data.
    #[command(allow_negative_numbers = true)]
    Map(map::MapArgs),
    /// A quantity against kappa, one curve per lambda, optima marked: PNG/SVG and CSV.
    #[command(allow_negative_numbers = true)]
    Curve(curve::CurveArgs),
    /// The paper's analysis from the engine's numbers: figures and report.md/report.html.
    #[command(allow_negative_numbers = true)]
    Paper(paper::PaperArgs),
    /// The kappa that maximises eta for each lambda, and the critical impedance ratio.
    #[command(allow_negative_numbers = true)]
    Ridge(ridge::RidgeArgs),
    /// ROP against weight on bit for a drilling configuration, and the sweet spot.
    Wob(wob::WobArgs),
    /// Monte Carlo over a drilling configuration's uncertain inputs at one WOB (or --sobol).
    Mc(mc::McArgs),
    /// Join the parts of sharded runs (mc summaries or map tiles) into the unsharded result.
    ///
    /// Every part is checked first (its checksums, its run identity, its counts), and every
    /// shard of the run must be there once.
    Merge(merge::MergeArgs),
    /// Fit kappa and lambda (and gamma) of the interface to measured incident and reflected waves.
    #[command(allow_negative_numbers = true)]
    Identify(identify::IdentifyArgs),
    /// Fit a configuration's free keys to a rig's ROP log (wob_n,rop_m_per_h rows), with 95%
    /// intervals, identifiability and the fitted sweet spot.
    Calibrate(calibrate::CalibrateArgs),
    /// Write synthetic measured waves (t,f_i,f_r) for a known interface, with seeded noise.
    #[command(allow_negative_numbers = true)]
    Synth(synth::SynthArgs),
    /// The parametric explorer: a local web page of maps over (kappa, lambda), with the waves
    /// of any case and the figures of `map` to download.
    Explore(explore::ExploreArgs),
    /// Time each engine kernel on fixed sizes.
    #[command(allow_negative_numbers = true)]
    Bench(bench::BenchArgs),
    /// Every GPU adapter wgpu finds: backend, type, driver, limits, f64 and timestamps.
    Adapters(adapters::AdaptersArgs),
}

pub fn run(cli: Cli) -> crate::Result<()> {
    match cli.command {
        Command::Point(a) => point::run(a),
        Command::Map(a) => map::run(a),
        Command::Ridge(a) => ridge::run(a),
        Command::Curve(a) => curve::run(a),
        Command::Paper(a) => paper::run(a),
        Command::Wob(a) => wob::run(a),
        Command::Mc(a) => mc::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Explore(a) => explore::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Adapters(a) => adapters::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Calibrate(a) => calibrate::run(a),
    }
}
