// Declarations shared by every kernel. Each shader module is compiled as
// common.wgsl followed by the kernel's own file (src/engine/gpu/pipelines.rs).
// The Rust twins of these structs are in src/engine/gpu/layout.rs; their sizes and
// offsets are asserted equal in a test (naga's layouter against bytemuck).

// Quantities (engine::Quantity::id).
const Q_ETA: u32 = 0u;
const Q_ETA_FRAG: u32 = 1u;
const Q_ETA_RAD: u32 = 2u;
const Q_ETA_REFL: u32 = 3u;
const Q_FT_MAX: u32 = 4u;
const Q_TAU_P: u32 = 5u;

// Where the cases come from.
const MODE_GRID: u32 = 0u;
const MODE_LIST: u32 = 1u;

// One sampled axis LO:HI:N[:log] (sample::Axis), reduced to what the device needs.
struct AxisParams {
    lo: f32,
    // hi - lo (linear) or ln(hi/lo) (log).
    span: f32,
    // The last point, returned exactly as the CPU's Axis::value does.
    hi: f32,
    // 1/(n-1), 0 when n = 1.
    inv_last: f32,
    n: u32,
    is_log: u32,
    _pad0: u32,
    _pad1: u32,
}

// One chunk of a closed-form batch.
struct Params {
    kappa: AxisParams,
    lambda: AxisParams,
    // Grid: the chunk's first case is (first_row, first_col); case `local` of the chunk is
    // at column (first_col + local) % n_kappa of row first_row + (first_col + local) / n_kappa.
    // List: first_col is the index of the chunk's first case in the list.
    first_row: u32,
    first_col: u32,
    // Cases in this chunk.
    count: u32,
    // Invocations per row of the 2D dispatch (workgroups in x times the workgroup size).
    stride: u32,
    quantity: u32,
    mode: u32,
    _pad0: u32,
    _pad1: u32,
}

// The i-th point of an axis: lo + t span (linear) or lo exp(t span) (log), t = i/(n-1);
// the last point is hi exactly.
fn axis_value(a: AxisParams, i: u32) -> f32 {
    if (i + 1u >= a.n) {
        return select(a.lo, a.hi, a.n > 1u);
    }
    let t = f32(i) * a.inv_last;
    if (a.is_log != 0u) {
        return a.lo * exp(t * a.span);
    }
    return a.lo + t * a.span;
}

// NaN test on the bits (a compiler may assume that floats are never NaN).
fn is_nan_bits(v: f32) -> bool {
    return (bitcast<u32>(v) & 0x7fffffffu) > 0x7f800000u;
}
