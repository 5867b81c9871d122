// Heatmap render pass: one fragment per grid cell, each value mapped through the colormap
// lookup texture (render::colormap's 256-entry LUT). CPU twin: render::heatmap, same steps:
// NaN -> NaN colour; t = (v - lo) * inv (linear) or (ln(max(v, lo)) - ln lo) * inv (log);
// index = min(floor(256 clamp(t, 0, 1)), 255) (render::colormap::lut_index).
// The linear path uses only correctly rounded operations (sub, mul, and a multiply by 256
// that is exact), so it agrees with the CPU bit for bit; the log path goes through WGSL's
// log and may differ by one LUT entry where a value sits on an entry's edge.

struct HeatParams {
    // Linear: lo and 1/(hi - lo). Log: ln(lo) and 1/(ln hi - ln lo). inv = 0: t = 0.5.
    offset: f32,
    inv: f32,
    // The scale's lo, the floor of log scales.
    lo: f32,
    is_log: u32,
    // Rows of this tile (the value texture holds them in value order, bottom row first).
    tile_rows: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    nan_color: vec4<u32>,
}

@group(0) @binding(0) var<uniform> hp: HeatParams;
@group(0) @binding(1) var values: texture_2d<f32>;
@group(0) @binding(2) var lut: texture_2d<u32>;

// One triangle that covers the whole target.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    return vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
}

fn lut_index(t: f32) -> u32 {
    let c = clamp(t, 0.0, 1.0);
    return min(u32(floor(c * 256.0)), 255u);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<u32> {
    let x = u32(p.x);
    let y = u32(p.y);
    // Image rows run top to bottom, value rows bottom to top.
    let v = textureLoad(values, vec2<u32>(x, hp.tile_rows - 1u - y), 0).r;
    if (is_nan_bits(v)) {
        return hp.nan_color;
    }
    var t: f32;
    if (hp.inv == 0.0) {
        t = 0.5;
    } else if (hp.is_log != 0u) {
        t = (log(max(v, hp.lo)) - hp.offset) * hp.inv;
    } else {
        t = (v - hp.offset) * hp.inv;
    }
    return textureLoad(lut, vec2<u32>(lut_index(t), 0u), 0);
}
