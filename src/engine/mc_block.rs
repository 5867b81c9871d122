//! The CPU Monte Carlo block kernel behind `engine::cpu::monte_carlo`: one block of
//! `MC_BLOCK` samples (engine::mc) generated, evaluated and reduced in passes over tiles of
//! `TILE` samples, structure-of-arrays (one column per input slot, one per quantity), so that
//! each pass is a loop the compiler turns into vector code and the columns stay in L1.
//!
//! The order of the block's sums is fixed by the block alone: sample `k` of the block (0-based)
//! goes to lane `k % LANES`, each lane sums in index order, and each lane's sums go into the
//! exact accumulators. Tiles are whole multiples of `LANES`, so how a block is tiled does not
//! change a bit; non-finite samples (and the padding of a last, short tile) are NaN in the
//! quantity columns and add nothing, count in no bucket (they go to a spare one, dropped).

use super::lanes::{dispatch_isa, DetectedIsa};
use super::mc::{McJob, McSummary, ETA_BINS, MC_BLOCK};
use crate::model::drilling::rop_from_energy;
use crate::numeric::reduce::{sketch_bucket, SKETCH_BUCKETS};
use crate::sample::rng::sample_words;

/// Lanes of the sums (one AVX-512 register of f64).
pub const LANES: usize = 8;
/// Samples per tile of a block (a multiple of `LANES` dividing `MC_BLOCK`).
pub const TILE: usize = 256;
const _: () = assert!(TILE.is_multiple_of(LANES) && (MC_BLOCK as usize).is_multiple_of(TILE));

/// The spare bucket of the worker's sketch counts (and bin of its histogram) for the samples
/// left out.
const SPARE_BUCKET: u32 = SKETCH_BUCKETS as u32;
const SPARE_BIN: u32 = ETA_BINS as u32;

/// The lengths of the count arrays: the powers of two above the buckets and the spare one.
const SKETCH_SLOTS: usize = (SKETCH_BUCKETS + 1).next_power_of_two();
const HIST_SLOTS: usize = (ETA_BINS + 1).next_power_of_two();

/// A zeroed count array of `N` slots, on the heap.
fn zeroed<const N: usize>() -> Box<[u64; N]> {
    vec![0u64; N]
        .into_boxed_slice()
        .try_into()
        .expect("a vector of N slots")
}

/// Per-worker state: the running summary (sums, extremes, counts), dense counts with a spare
/// slot, and one tile of scratch columns.
pub struct Worker {
    summary: McSummary,
    /// Sketch counts of each quantity: `SKETCH_BUCKETS + 1` (the last is the spare one), in an
    /// array of a power-of-two length (`count`).
    counts: [Box<[u64; SKETCH_SLOTS]>; 5],
    /// eta histogram counts: `ETA_BINS + 1` (the last is the spare one), likewise.
    hist: Box<[u64; HIST_SLOTS]>,
    /// Per-sample slot vector, for the stiffness law when it is uncertain.
    slots: Vec<f64>,
    /// Column `s` holds slot `s` for every sample of the tile (fixed slots filled once).
    cols: Vec<Vec<f64>>,
    /// The four Philox output words of each sample.
    words: [Vec<u32>; 4],
    /// The normal laws' inversion scratch.
    scratch: Box<crate::sample::dist::QuantileScratch>,
    /// Which parts of the groups vary from sample to sample.
    varying: Varying,
    /// The stiffness at the job's WOB from the fixed inputs (used where the law is certain).
    fixed_stiffness: f64,
    kappa: Vec<f64>,
    lambda: Vec<f64>,
    /// The two parts of lambda (Rig::area_ratio, Rig::impedance_ratio_squared).
    area_ratio: Vec<f64>,
    impedance_ratio: Vec<f64>,
    energy: Vec<f64>,
    factor: Vec<f64>,
    eta: Vec<f64>,
    /// The sketch bucket (or eta histogram bin) of each sample, one quantity at a time.
    bucket: Vec<u32>,
}

/// The sums of one block, lane by lane.
struct BlockSums {
    s1: [[f64; LANES]; 5],
    s2: [[f64; LANES]; 5],
    lo: [[f64; LANES]; 5],
    hi: [[f64; LANES]; 5],
    good: u64,
}

impl Worker {
    pub fn new(job: &McJob) -> Worker {
        let f = || vec![0.0; TILE];
        let u = || vec![0u32; TILE];
        let c = zeroed::<SKETCH_SLOTS>;
        Worker {
            summary: job.empty_summary(),
            counts: [c(), c(), c(), c(), c()],
            hist: zeroed(),
            slots: job.space.base.clone(),
            cols: job.space.base.iter().map(|&v| vec![v; TILE]).collect(),
            words: [u(), u(), u(), u()],
            scratch: Box::default(),
            varying: Varying::of(&job.space),
            fixed_stiffness: job.space.stiffness(&job.space.base, job.wob),
            kappa: f(),
            lambda: f(),
            area_ratio: f(),
            impedance_ratio: f(),
            energy: f(),
            factor: f(),
            eta: f(),
            bucket: u(),
        }
    }

    /// The summary of the blocks run, with the counts folded in (the spare slots dropped).
    pub fn finish(mut self) -> McSummary {
        for (q, c) in self.summary.quantities.iter_mut().zip(&self.counts) {
            for (a, b) in q.sketch.counts.iter_mut().zip(&c[..SKETCH_BUCKETS]) {
                *a += b;
            }
        }
        for (a, b) in self
            .summary
            .eta_hist
            .counts
            .iter_mut()
            .zip(&self.hist[..ETA_BINS])
        {
            *a += b;
        }
        self.summary
    }
}

/// `mc_block` compiled for each instruction set (so that its passes vectorise with the CPU's
/// widest lanes; no fused multiply-add is introduced, so the numbers are the same on every
/// path), chosen at run time.
macro_rules! mc_block_for {
    ($name:ident, $($feature:literal),*) => {
        $(#[target_feature(enable = $feature)])*
        unsafe fn $name(job: &McJob, b: u64, w: &mut Worker) {
            mc_block(job, b, w)
        }
    };
}
mc_block_for!(mc_block_avx512, "avx512f", "avx512dq", "fma");
mc_block_for!(mc_block_avx2, "avx2", "fma");

/// Block `b` of `job` into the worker, on instruction set `isa` (detected on this CPU).
pub fn mc_block_dispatch(isa: DetectedIsa, job: &McJob, b: u64, w: &mut Worker) {
    dispatch_isa!(isa,
        avx512: mc_block_avx512(job, b, w),
        avx2: mc_block_avx2(job, b, w),
        plain: mc_block(job, b, w),
    )
}

#[inline(always)]
fn mc_block(job: &McJob, b: u64, w: &mut Worker) {
    let samples = job.block_samples(b);
    let len = (samples.end - samples.start) as usize;
    let mut sums = BlockSums {
        s1: [[0.0; LANES]; 5],
        s2: [[0.0; LANES]; 5],
        lo: [[f64::INFINITY; LANES]; 5],
        hi: [[f64::NEG_INFINITY; LANES]; 5],
        good: 0,
    };
    let mut t0 = 0;
    while t0 < len {
        let valid = (len - t0).min(TILE);
        // A short last tile is padded to whole lanes; the padding is left out in `quantities`.
        let padded = valid.div_ceil(LANES) * LANES;
        tile(job, samples.start + t0 as u64, valid, padded, w, &mut sums);
        t0 += TILE;
    }
    let s = &mut w.summary;
    s.n += sums.good;
    s.nonfinite += len as u64 - sums.good;
    for (j, a) in s.quantities.iter_mut().enumerate() {
        for l in 0..LANES {
            a.s1.add(sums.s1[j][l]);
            a.s2.add(sums.s2[j][l]);
            a.min = a.min.min(sums.lo[j][l]);
            a.max = a.max.max(sums.hi[j][l]);
        }
    }
}

/// Samples `i0 .. i0 + padded` (the first `valid` of them counted): draw, evaluate, reduce.
#[inline(always)]
fn tile(job: &McJob, i0: u64, valid: usize, padded: usize, w: &mut Worker, sums: &mut BlockSums) {
    let n = padded;
    draw(job, i0, n, w);
    if job.space.physics.is_some() {
        solved(job, n, w);
        quantities(job, valid, n, w, sums);
        return;
    }
    groups(job, n, w);
    // The closed form's objective (eta or eta_frag), batched (engine::lanes).
    super::lanes::closed_form_objective_f64(
        job.objective,
        &w.kappa[..n],
        &w.lambda[..n],
        &mut w.eta[..n],
    );
    quantities(job, valid, n, w, sums);
}

/// The samples of a tile on the solver the configuration needs beyond the closed form
/// (sample::space::Physics: the time-stepped solver or multiple reflections), one sample at a
/// time through `Space::point`, the samples of the tile in parallel. Fills the columns that
/// `quantities` reads: the efficiency, kappa, lambda, the impact energy and the ROP factor.
fn solved(job: &McJob, n: usize, w: &mut Worker) {
    use rayon::prelude::*;
    let space = &job.space;
    let cols = &w.cols;
    let points: Vec<(crate::model::WobPoint, f64, f64)> = (0..n)
        .into_par_iter()
        .map(|k| {
            let mut v = space.base.clone();
            for u in &space.uncertain {
                v[u.slot] = cols[u.slot][k];
            }
            let rig = space.rig(&v);
            (
                space.point(&v, job.wob, job.objective),
                rig.impact_energy(),
                rig.rop_factor(),
            )
        })
        .collect();
    for (k, (p, energy, factor)) in points.into_iter().enumerate() {
        w.eta[k] = job.objective.pick(p.eta, p.eta_frag);
        w.kappa[k] = p.kappa;
        w.lambda[k] = p.lambda;
        w.energy[k] = energy;
        w.factor[k] = factor;
    }
}

/// The inputs (sample i depends only on (seed, i); space.rs describes the words): Philox words
/// for the tile, then each input's inverse CDF over its column.
#[inline(always)]
fn draw(job: &McJob, i0: u64, n: usize, w: &mut Worker) {
    let key = job.key();
    for (g, group) in job.space.uncertain.chunks(4).enumerate() {
        let [w0, w1, w2, w3] = &mut w.words;
        let (w0, w1, w2, w3) = (&mut w0[..n], &mut w1[..n], &mut w2[..n], &mut w3[..n]);
        for k in 0..n {
            let x = sample_words(key, i0 + k as u64, g as u32, 0);
            w0[k] = x[0];
            w1[k] = x[1];
            w2[k] = x[2];
            w3[k] = x[3];
        }
        for (lane, u) in group.iter().enumerate() {
            u.dist.quantiles_into_with(
                &w.words[lane][..n],
                &mut w.cols[u.slot][..n],
                &mut w.scratch,
            );
        }
    }
}

/// Which parts of the groups, energy and ROP factor depend on an uncertain input. A part that
/// does not is computed once per tile, by the same function on the same fixed values, so the
/// bits are those of computing it per sample (and a division or square root is saved).
#[derive(Debug, Clone, Copy)]
struct Varying {
    stiffness: bool,
    kappa: bool,
    area_ratio: bool,
    impedance_ratio: bool,
    energy: bool,
    factor: bool,
}

impl Varying {
    /// lambda, from its two parts.
    fn lambda(&self) -> bool {
        self.area_ratio || self.impedance_ratio
    }

    fn of(space: &crate::sample::space::Space) -> Varying {
        use crate::sample::space::{
            BIT_AREA, BIT_DENSITY, BIT_MODULUS, FREQUENCY, HAMMER_MASS, HOLE_AREA, IMPACT_VELOCITY,
            ROCK_AREA, ROCK_DENSITY, ROCK_MODULUS, SPECIFIC_ENERGY,
        };
        // The hole area is the bit's when the configuration gives none.
        let hole = if space.hole_from_bit {
            BIT_AREA
        } else {
            HOLE_AREA
        };
        let any = |slots: &[usize]| space.uncertain.iter().any(|u| slots.contains(&u.slot));
        if space.physics.is_some() {
            // An elastic hammer's mass (so kappa and the energy) comes from slots of its own:
            // every part is taken per sample.
            let all = !space.uncertain.is_empty();
            return Varying {
                stiffness: all,
                kappa: all,
                area_ratio: all,
                impedance_ratio: all,
                energy: all,
                factor: all,
            };
        }
        let stiffness = space.law_uncertain();
        Varying {
            stiffness,
            kappa: stiffness || any(&[HAMMER_MASS, BIT_DENSITY, BIT_MODULUS, BIT_AREA]),
            area_ratio: any(&[BIT_AREA, ROCK_AREA]),
            impedance_ratio: any(&[BIT_MODULUS, BIT_DENSITY, ROCK_MODULUS, ROCK_DENSITY]),
            energy: any(&[HAMMER_MASS, IMPACT_VELOCITY]),
            factor: any(&[FREQUENCY, SPECIFIC_ENERGY, hole]),
        }
    }
}

/// `out[k] = f(k)` for every sample `k` of the tile, or `f(0)` for all when the part does not
/// vary. (A macro, not a function taking a closure: the closure would not be inlined into the
/// loop, which would then not vectorise.)
macro_rules! column {
    ($out:expr, $varies:expr; $k:ident => $f:expr) => {{
        let out: &mut [f64] = $out;
        if $varies {
            for ($k, o) in out.iter_mut().enumerate() {
                *o = $f;
            }
        } else if !out.is_empty() {
            let $k = 0;
            out.fill($f);
        }
    }};
}

/// The rig inputs of a tile, a column each.
struct RigColumns<'a> {
    hammer_mass: &'a [f64],
    impact_velocity: &'a [f64],
    frequency: &'a [f64],
    bit_modulus: &'a [f64],
    bit_density: &'a [f64],
    bit_area: &'a [f64],
    rock_modulus: &'a [f64],
    rock_density: &'a [f64],
    rock_area: &'a [f64],
    specific_energy: &'a [f64],
    threshold: &'a [f64],
    hole_area: &'a [f64],
}

impl RigColumns<'_> {
    /// The rig of sample `k` (only the fields a caller reads are loaded, once inlined).
    #[inline(always)]
    fn at(&self, k: usize) -> crate::model::Rig {
        crate::model::Rig {
            hammer_mass: self.hammer_mass[k],
            impact_velocity: self.impact_velocity[k],
            frequency: self.frequency[k],
            bit_modulus: self.bit_modulus[k],
            bit_density: self.bit_density[k],
            bit_area: self.bit_area[k],
            rock_modulus: self.rock_modulus[k],
            rock_density: self.rock_density[k],
            rock_area: self.rock_area[k],
            specific_energy: self.specific_energy[k],
            threshold: self.threshold[k],
            hole_area: self.hole_area[k],
        }
    }
}

/// The groups (P 11), impact energy and ROP factor per sample from the columns (Rig's
/// formulas, docs/model.md §9.1), each part per sample only where it varies.
#[inline(always)]
fn groups(job: &McJob, n: usize, w: &mut Worker) {
    use crate::model::Rig;
    use crate::sample::space::{
        BIT_AREA, BIT_DENSITY, BIT_MODULUS, FREQUENCY, HAMMER_MASS, HOLE_AREA, IMPACT_VELOCITY,
        ROCK_AREA, ROCK_DENSITY, ROCK_MODULUS, SPECIFIC_ENERGY, THRESHOLD,
    };
    let space = &job.space;
    let vary = w.varying;
    let c = &w.cols;
    let hole = if space.hole_from_bit {
        BIT_AREA
    } else {
        HOLE_AREA
    };
    let col = |s: usize| &c[s][..n];
    let rigs = RigColumns {
        hammer_mass: col(HAMMER_MASS),
        impact_velocity: col(IMPACT_VELOCITY),
        frequency: col(FREQUENCY),
        bit_modulus: col(BIT_MODULUS),
        bit_density: col(BIT_DENSITY),
        bit_area: col(BIT_AREA),
        rock_modulus: col(ROCK_MODULUS),
        rock_density: col(ROCK_DENSITY),
        rock_area: col(ROCK_AREA),
        specific_energy: col(SPECIFIC_ENERGY),
        threshold: col(THRESHOLD),
        hole_area: col(hole),
    };
    let stiffness = &mut w.eta[..n]; // scratch until the closed form overwrites it
    if vary.stiffness {
        for (k, st) in stiffness.iter_mut().enumerate() {
            for u in &space.uncertain {
                w.slots[u.slot] = c[u.slot][k];
            }
            *st = space.stiffness(&w.slots, job.wob);
        }
    } else {
        stiffness.fill(w.fixed_stiffness);
    }
    let stiffness = &w.eta[..n];
    let (area, imp) = (&mut w.area_ratio[..n], &mut w.impedance_ratio[..n]);
    column!(&mut w.kappa[..n], vary.kappa; k => rigs.at(k).kappa(stiffness[k]));
    column!(area, vary.area_ratio; k => rigs.at(k).area_ratio());
    column!(imp, vary.impedance_ratio; k => rigs.at(k).impedance_ratio_squared());
    let (area, imp) = (&w.area_ratio[..n], &w.impedance_ratio[..n]);
    column!(&mut w.lambda[..n], vary.lambda(); k => Rig::lambda_from(area[k], imp[k]));
    column!(&mut w.energy[..n], vary.energy; k => rigs.at(k).impact_energy());
    column!(&mut w.factor[..n], vary.factor; k => rigs.at(k).rop_factor());
}

/// The five quantities as columns, in place of the columns they come from (eta, kappa, lambda;
/// the energy per blow over the impact energy, the ROP over its factor: a tile's columns stay
/// in L1), NaN where a sample is left out (a non-finite output or the padding past `valid`);
/// then per quantity the lane sums, extremes and sketch counts, and the eta histogram.
#[inline(always)]
fn quantities(job: &McJob, valid: usize, n: usize, w: &mut Worker, sums: &mut BlockSums) {
    // The samples kept in this tile.
    let good = {
        let (eta, kappa, lambda) = (&mut w.eta[..n], &mut w.kappa[..n], &mut w.lambda[..n]);
        let (energy, factor) = (&mut w.energy[..n], &mut w.factor[..n]);
        let th = &w.cols[crate::sample::space::THRESHOLD][..n];
        let mut good = 0u64;
        for k in 0..n {
            let e = eta[k] * energy[k];
            let rop = rop_from_energy(e, th[k], factor[k]);
            let v = [eta[k], kappa[k], lambda[k], e, rop];
            // All five finite: x * 0 is 0 for a finite x and NaN otherwise (one compare, where
            // a chain of `is_finite` tests would not vectorise).
            let zero = v[0] * 0.0 + v[1] * 0.0 + v[2] * 0.0 + v[3] * 0.0 + v[4] * 0.0;
            let ok = (k < valid) & (zero == 0.0);
            good += ok as u64;
            let keep = |x: f64| if ok { x } else { f64::NAN };
            eta[k] = keep(v[0]);
            kappa[k] = keep(v[1]);
            lambda[k] = keep(v[2]);
            energy[k] = keep(v[3]);
            factor[k] = keep(v[4]);
        }
        sums.good += good;
        good
    };
    let q: [&[f64]; 5] = [&w.eta, &w.kappa, &w.lambda, &w.energy, &w.factor].map(|c| &c[..n]);
    let bucket = &mut w.bucket[..n];
    let vary = w.varying;
    // kappa and lambda where none of their inputs is uncertain: one value in every sample.
    let fixed = [false, !vary.kappa, !vary.lambda(), false, false];
    for (j, (&shift, counts)) in job.shift.iter().zip(&mut w.counts).enumerate() {
        let q = q[j];
        if fixed[j] && good > 0 {
            // Every sample kept holds the value v; where v is the shift itself (the nominal
            // value, by the same function of the same inputs), each adds an exact zero to its
            // lane's sums, so they do not move, the extremes become v and its bucket counts
            // every sample kept: the loops below, at once.
            let v = q.iter().copied().find(|x| !x.is_nan()).unwrap_or(f64::NAN);
            if v - shift == 0.0 {
                sums.lo[j][0] = sums.lo[j][0].min(v);
                sums.hi[j][0] = sums.hi[j][0].max(v);
                counts[sketch_bucket(v) & (SKETCH_SLOTS - 1)] += good;
                continue;
            }
        }
        let (mut s1, mut s2) = (sums.s1[j], sums.s2[j]);
        let (mut lo, mut hi) = (sums.lo[j], sums.hi[j]);
        for x in q.chunks_exact(LANES) {
            let x: &[f64; LANES] = x.try_into().expect("whole lanes");
            for l in 0..LANES {
                // Shifted sums (engine::mc); a left-out sample (NaN) adds an exact zero.
                let d = x[l] - shift;
                let d = if d.is_nan() { 0.0 } else { d };
                s1[l] += d;
                s2[l] += d * d;
            }
            for l in 0..LANES {
                // NaN compares false, so a left-out sample moves no extreme.
                lo[l] = if x[l] < lo[l] { x[l] } else { lo[l] };
                hi[l] = if x[l] > hi[l] { x[l] } else { hi[l] };
            }
        }
        let of = |x: f64| {
            let v = sketch_bucket(x) as u32;
            if x.is_nan() {
                SPARE_BUCKET
            } else {
                v
            }
        };
        let first = q.first().map_or(SPARE_BUCKET, |&x| of(x));
        let mut same = true;
        for (b, &x) in bucket.iter_mut().zip(q) {
            *b = of(x);
            same &= *b == first;
        }
        (sums.s1[j], sums.s2[j]) = (s1, s2);
        (sums.lo[j], sums.hi[j]) = (lo, hi);
        count(counts, bucket, same);
    }
    // The eta histogram (numeric::reduce::Histogram::bin, bit for bit).
    let h = &w.summary.eta_hist;
    let bins = h.counts.len();
    let (hlo, width, nb) = (h.lo, h.hi - h.lo, bins as f64);
    let last = (bins - 1) as f64;
    // `(x - lo)/width` is `(x - lo) * (1/width)` exactly when the width is a power of two
    // (eta's [0, 1] is), and a multiply is much cheaper than a divide.
    let pow2 = width.is_normal() && width.to_bits() & ((1u64 << 52) - 1) == 0;
    let inv_width = 1.0 / width;
    let bin = |t: f64| {
        // As `(t as usize).min(bins - 1)` with NaN and negatives to 0: a clamp, then the
        // truncation (a floor, c >= 0) and conversion by adding 2^52, whose low bits are then
        // the integer (`as` conversions do not vectorise).
        const TWO52: f64 = 4_503_599_627_370_496.0;
        let c = if t > 0.0 { t.min(last) } else { 0.0 };
        let r = (c + TWO52) - TWO52; // c rounded to the nearest integer
        let f = if r > c { r - 1.0 } else { r };
        (f + TWO52).to_bits() as u32
    };
    let out = bucket.iter_mut().zip(q[0]);
    if pow2 {
        for (b, &x) in out {
            let c = bin((x - hlo) * inv_width * nb);
            *b = if x.is_nan() { SPARE_BIN } else { c };
        }
    } else {
        for (b, &x) in out {
            let c = bin((x - hlo) / width * nb);
            *b = if x.is_nan() { SPARE_BIN } else { c };
        }
    }
    let first = bucket.first().copied().unwrap_or(SPARE_BIN);
    let same = bucket.iter().fold(true, |all, &b| all & (b == first));
    count(&mut w.hist, bucket, same);
}

/// `counts[b] += 1` for each bucket of a column; `same`: every bucket is the first (checked by
/// the caller as it fills the column, in vector code), as for a quantity that does not vary,
/// whose one-by-one increments of one counter would wait on each other: added at once.
/// (Not inlined: scalar code, which gets its registers to itself.)
#[inline(never)]
fn count<const N: usize>(counts: &mut [u64; N], buckets: &[u32], same: bool) {
    const { assert!(N.is_power_of_two()) };
    let Some(&first) = buckets.first() else {
        return;
    };
    // Every bucket is at most the spare one, below N: the mask changes nothing, and indexing
    // needs no bounds check.
    if same {
        counts[first as usize & (N - 1)] += buckets.len() as u64;
        return;
    }
    for &b in buckets {
        counts[b as usize & (N - 1)] += 1;
    }
}
