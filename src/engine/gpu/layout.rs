//! Rust twins of the structs declared in shaders/common.wgsl and shaders/heatmap.wgsl.
//! Sizes and offsets are asserted equal to naga's layout of the WGSL in tests/gpu.rs.

use bytemuck::{Pod, Zeroable};

use crate::engine::heatmap::ColorScale;
use crate::engine::Grid;
use crate::sample::Axis;

/// Invocations per workgroup of the compute kernels (`@workgroup_size(64)`).
pub const WORKGROUP_SIZE: u32 = 64;

/// Grid cases (`MODE_GRID`) or a list (`MODE_LIST`).
pub const MODE_GRID: u32 = 0;
pub const MODE_LIST: u32 = 1;

/// WGSL `AxisParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct AxisParams {
    pub lo: f32,
    pub span: f32,
    pub hi: f32,
    pub inv_last: f32,
    pub n: u32,
    pub is_log: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl AxisParams {
    /// The device's view of `axis`: `lo + t span` or `lo exp(t span)`, t = i/(n-1).
    /// The span is formed in f64 and rounded once.
    pub fn of(axis: &Axis) -> Self {
        let span = if axis.log {
            (axis.hi / axis.lo).ln()
        } else {
            axis.hi - axis.lo
        };
        AxisParams {
            lo: axis.lo as f32,
            span: span as f32,
            hi: axis.hi as f32,
            inv_last: if axis.n > 1 {
                (1.0 / (axis.n - 1) as f64) as f32
            } else {
                0.0
            },
            n: axis.n as u32,
            is_log: axis.log as u32,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

/// WGSL `Params`: one chunk of a closed-form batch.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct Params {
    pub kappa: AxisParams,
    pub lambda: AxisParams,
    pub first_row: u32,
    pub first_col: u32,
    pub count: u32,
    pub stride: u32,
    pub quantity: u32,
    pub mode: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl Params {
    /// Parameters of the grid chunk that starts at case `first` (kappa fastest).
    pub fn grid(grid: &Grid, first: u64, count: u32, stride: u32, quantity: u32) -> Self {
        let nk = grid.kappa.n as u64;
        Params {
            kappa: AxisParams::of(&grid.kappa),
            lambda: AxisParams::of(&grid.lambda),
            first_row: (first / nk) as u32,
            first_col: (first % nk) as u32,
            count,
            stride,
            quantity,
            mode: MODE_GRID,
            ..Default::default()
        }
    }

    /// Parameters of a list chunk (its cases are uploaded) whose first case is case `first`
    /// of the list.
    pub fn list(first: u64, count: u32, stride: u32, quantity: u32) -> Self {
        Params {
            first_col: first as u32,
            count,
            stride,
            quantity,
            mode: MODE_LIST,
            ..Default::default()
        }
    }
}

/// The transient kernel's quantity code (`Params::quantity`) that writes every quantity of
/// a case, [`Q_ALL_WIDTH`] f32 from `out[case * Q_ALL_WIDTH]` in the order of
/// `Quantity::id` (shaders/transient.wgsl `Q_ALL`).
pub const Q_ALL: u32 = 6;
/// See [`Q_ALL`].
pub const Q_ALL_WIDTH: u64 = 6;

/// WGSL `TransientParams` (shaders/transient.wgsl): what one segment of a transient batch
/// shares.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct TransientParams {
    /// gamma (unused when rigid) and 1/gamma (0 for gamma = inf).
    pub gamma: f32,
    pub inv_gamma: f32,
    pub rigid: u32,
    /// Nodes in the table.
    pub n_nodes: u32,
    /// The steps `k_begin..k_end` (node k-1 to node k) this segment takes.
    pub k_begin: u32,
    pub k_end: u32,
    /// First segment (start untouched) and last one (tail, write the quantity).
    pub first: u32,
    pub last: u32,
}

/// f32 words of per-case state the transient kernel keeps between segments (4 vec4).
pub const TRANSIENT_STATE_WORDS: u64 = 16;

impl TransientParams {
    pub fn new(gamma: f64, n_nodes: usize) -> Self {
        let rigid = gamma.is_infinite();
        TransientParams {
            gamma: if rigid { 0.0 } else { gamma as f32 },
            inv_gamma: if rigid { 0.0 } else { (1.0 / gamma) as f32 },
            rigid: rigid as u32,
            n_nodes: n_nodes as u32,
            k_begin: 1,
            k_end: n_nodes as u32,
            first: 1,
            last: 1,
        }
    }

    /// The segments of at most `per_segment` steps that cover steps `1..n_nodes` (one,
    /// first and last, when there are none).
    pub fn segments(gamma: f64, n_nodes: usize, per_segment: usize) -> Vec<Self> {
        let base = Self::new(gamma, n_nodes);
        let steps = n_nodes.saturating_sub(1);
        let per = per_segment.max(1);
        let count = steps.div_ceil(per).max(1);
        (0..count)
            .map(|i| TransientParams {
                k_begin: (1 + i * per) as u32,
                k_end: (1 + ((i + 1) * per).min(steps)) as u32,
                first: (i == 0) as u32,
                last: (i + 1 == count) as u32,
                ..base
            })
            .collect()
    }
}

/// WGSL `MisfitParams` (shaders/misfit.wgsl): what one segment of a misfit job shares.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct MisfitParams {
    /// gamma (unused when rigid) and 1/gamma (0 for gamma = inf).
    pub gamma: f32,
    pub inv_gamma: f32,
    pub rigid: u32,
    pub n_nodes: u32,
    /// The steps `k_begin..k_end` this segment takes; first and last segment.
    pub k_begin: u32,
    pub k_end: u32,
    pub first: u32,
    pub last: u32,
    /// Node spacing, candidate shifts, compared nodes `lo..hi`.
    pub h: f32,
    pub shifts: u32,
    pub lo: u32,
    pub hi: u32,
}

impl MisfitParams {
    /// The segments of at most `per_segment` steps over the job's record (the same cut as
    /// the transient kernel's).
    pub fn segments(job: &crate::engine::MisfitJob, per_segment: usize) -> Vec<Self> {
        let n = job.incident.len();
        TransientParams::segments(job.gamma, n, per_segment)
            .into_iter()
            .map(|t| MisfitParams {
                gamma: t.gamma,
                inv_gamma: t.inv_gamma,
                rigid: t.rigid,
                n_nodes: t.n_nodes,
                k_begin: t.k_begin,
                k_end: t.k_end,
                first: t.first,
                last: t.last,
                h: job.h as f32,
                shifts: job.shifts.clamp(1, crate::engine::misfit::MAX_SHIFTS) as u32,
                lo: job.compare.0.min(n) as u32,
                hi: job.compare.1.min(n) as u32,
            })
            .collect()
    }

    /// vec4 words of per-case state: the solver's two, then two accumulators per vec4.
    pub fn state_vec4(&self) -> u64 {
        2 + (self.shifts as u64).div_ceil(2)
    }
}

/// WGSL `HeatParams` (shaders/heatmap.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct HeatParams {
    pub offset: f32,
    pub inv: f32,
    pub lo: f32,
    pub is_log: u32,
    pub tile_rows: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub nan_color: [u32; 4],
}

impl HeatParams {
    pub fn new(scale: &ColorScale, tile_rows: u32, nan_color: [u8; 4]) -> Self {
        let (offset, inv) = scale.coefficients();
        HeatParams {
            offset,
            inv,
            lo: scale.lo,
            is_log: scale.log as u32,
            tile_rows,
            nan_color: nan_color.map(u32::from),
            ..Default::default()
        }
    }
}

/// A struct's name, size and `(field, offset)` pairs.
pub type StructLayout = (&'static str, usize, Vec<(&'static str, usize)>);

/// The layouts of every shared struct, for the layout test against naga.
pub fn layouts() -> Vec<StructLayout> {
    use std::mem::{offset_of, size_of};
    vec![
        (
            "AxisParams",
            size_of::<AxisParams>(),
            vec![
                ("lo", offset_of!(AxisParams, lo)),
                ("span", offset_of!(AxisParams, span)),
                ("hi", offset_of!(AxisParams, hi)),
                ("inv_last", offset_of!(AxisParams, inv_last)),
                ("n", offset_of!(AxisParams, n)),
                ("is_log", offset_of!(AxisParams, is_log)),
                ("_pad0", offset_of!(AxisParams, _pad0)),
                ("_pad1", offset_of!(AxisParams, _pad1)),
            ],
        ),
        (
            "Params",
            size_of::<Params>(),
            vec![
                ("kappa", offset_of!(Params, kappa)),
                ("lambda", offset_of!(Params, lambda)),
                ("first_row", offset_of!(Params, first_row)),
                ("first_col", offset_of!(Params, first_col)),
                ("count", offset_of!(Params, count)),
                ("stride", offset_of!(Params, stride)),
                ("quantity", offset_of!(Params, quantity)),
                ("mode", offset_of!(Params, mode)),
                ("_pad0", offset_of!(Params, _pad0)),
                ("_pad1", offset_of!(Params, _pad1)),
            ],
        ),
        (
            "TransientParams",
            size_of::<TransientParams>(),
            vec![
                ("gamma", offset_of!(TransientParams, gamma)),
                ("inv_gamma", offset_of!(TransientParams, inv_gamma)),
                ("rigid", offset_of!(TransientParams, rigid)),
                ("n_nodes", offset_of!(TransientParams, n_nodes)),
                ("k_begin", offset_of!(TransientParams, k_begin)),
                ("k_end", offset_of!(TransientParams, k_end)),
                ("first", offset_of!(TransientParams, first)),
                ("last", offset_of!(TransientParams, last)),
            ],
        ),
        (
            "MisfitParams",
            size_of::<MisfitParams>(),
            vec![
                ("gamma", offset_of!(MisfitParams, gamma)),
                ("inv_gamma", offset_of!(MisfitParams, inv_gamma)),
                ("rigid", offset_of!(MisfitParams, rigid)),
                ("n_nodes", offset_of!(MisfitParams, n_nodes)),
                ("k_begin", offset_of!(MisfitParams, k_begin)),
                ("k_end", offset_of!(MisfitParams, k_end)),
                ("first", offset_of!(MisfitParams, first)),
                ("last", offset_of!(MisfitParams, last)),
                ("h", offset_of!(MisfitParams, h)),
                ("shifts", offset_of!(MisfitParams, shifts)),
                ("lo", offset_of!(MisfitParams, lo)),
                ("hi", offset_of!(MisfitParams, hi)),
            ],
        ),
        (
            "HeatParams",
            size_of::<HeatParams>(),
            vec![
                ("offset", offset_of!(HeatParams, offset)),
                ("inv", offset_of!(HeatParams, inv)),
                ("lo", offset_of!(HeatParams, lo)),
                ("is_log", offset_of!(HeatParams, is_log)),
                ("tile_rows", offset_of!(HeatParams, tile_rows)),
                ("_pad0", offset_of!(HeatParams, _pad0)),
                ("_pad1", offset_of!(HeatParams, _pad1)),
                ("_pad2", offset_of!(HeatParams, _pad2)),
                ("nan_color", offset_of!(HeatParams, nan_color)),
            ],
        ),
    ]
}

/// WGSL `McParams` (shaders/monte_carlo.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct McParams {
    pub shift_a: [f32; 4],
    pub win_a: [u32; 4],
    pub shift_e: f32,
    pub win_e: u32,
    pub key_lo: u32,
    pub key_hi: u32,
    pub first_block: u32,
    pub n_blocks: u32,
    pub n_lo: u32,
    pub n_hi: u32,
    pub groups_x: u32,
    pub n_inputs: u32,
    pub law: u32,
    pub hole_from_bit: u32,
    pub stiffness: f32,
    pub wob: f32,
    pub table_t: f32,
    /// 0: eta, 1: eta_frag (model::Objective).
    pub objective: u32,
}

/// WGSL `SobolParams` (shaders/mc_sobol.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Pod, Zeroable)]
pub struct SobolParams {
    pub first_lo: u32,
    pub first_hi: u32,
    pub count: u32,
    pub per_sample: u32,
    pub groups_x: u32,
    pub at_spot: u32,
    pub search: u32,
    pub _pad0: u32,
    pub ln_lo: f32,
    pub ln_hi: f32,
    pub wob_lo: f32,
    pub wob_hi: f32,
    /// WOBs of the ROP curve (binding 16), returned after each vector's 8 words.
    pub curve_n: u32,
    pub _pad1: u32,
    pub _pad2: u32,
    pub _pad3: u32,
}
