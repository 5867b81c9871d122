#!/usr/bin/env bash
# Prepared check of the GPU engine on a real GPU (written for one NVIDIA GPU; under 3 minutes).
#
#   benches/gpu_device.sh [OUT_DIR]
#
# 1. build (or use prebuilt binaries where the machine has no crate registry: SWEETSPOT_BIN,
#    and GPU_TEST_BIN for the tests/gpu.rs binary, built on a machine with the registry and
#    carried over: `cargo test --release --test gpu --no-run` prints the test binary's path;
#    the prebuilt test binary skips the two naga tests, which read shaders/ through the
#    build machine's path and need no GPU anyway; GPU_MC_TEST_BIN likewise for tests/gpu_mc.rs);
# 2. list the adapters;
# 3. cross-check: tests/gpu.rs on the device (kernel vs f64 twin on fresh random cases and
#    grids, chunked == unchunked, GPU heatmap == CPU heatmap pixel for pixel; the transient
#    kernel against the f64 solver, eta within 1e-4, for every profile and regime; the misfit
#    kernel against its f64 twin, and `identify --backend gpu` recovering kappa, lambda), with
#    SWEETSPOT_REQUIRE_GPU=1 and WGPU_ADAPTER_NAME so they run on the real GPU, not lavapipe;
# 4. time: `bench` (kernel time by timestamp queries, end to end; the time-stepped rows on
#    a TR_SIDE x TR_SIDE grid of TR_STEPS steps) and `map` 4096 x 4096 to PNG end to end as a
#    user runs it; the per-case step doubling on the GPU (tests/gpu_ladder.rs, then a 2048 x
#    2048 halfsine map at the default accuracy, target 1 s); a map over a swept pulse parameter (1024 kappa x 64 D, the time-stepped
#    solver, one table per row) on the GPU and the CPU, within 1e-4; `identify --backend gpu` with
#    its default 1024 x 1024 brute force on a 2000-sample synthetic record (no target:
#    reported);
# 5. Monte Carlo: tests/gpu_mc.rs on the device (same draws as the CPU, statistics within f32
#    rounding, chunking invariance), the `bench` mc row at MC_N samples and `mc` as a user
#    runs it;
# 6. the Saltelli design: tests/gpu_sobol.rs on the device (GPU_SOBOL_TEST_BIN for a prebuilt
#    one) and `mc --sobol --at sweet-spot` at SOBOL_N samples on the GPU and on the CPU.
# Targets: closed-form kernel >= 1e10 cases/s and map 4096 x 4096 to PNG < 0.5 s;
# transient kernel (rigid hammer, gamma = inf) >= 1e12 case-steps/s; Monte Carlo
# 1e9 samples < 0.5 s (bench mc row, generation and reduction included).
# Everything goes to OUT_DIR (default $OUT, else ./gpu-device-out); exit 1 if a target fails.
set -uo pipefail
cd "$(dirname "$0")/.."
OUT_DIR=${1:-${OUT:-gpu-device-out}}
mkdir -p "$OUT_DIR"
ADAPTER=${ADAPTER:-NVIDIA}
SIDE=${SIDE:-16384} MAP_SIDE=${MAP_SIDE:-4096} MC_N=${MC_N:-1e9} SOBOL_N=${SOBOL_N:-1e5}
TR_SIDE=${TR_SIDE:-2048} TR_STEPS=${TR_STEPS:-2000}
export SWEETSPOT_REQUIRE_GPU=1 WGPU_ADAPTER_NAME="$ADAPTER"
log() { echo "== $*" | tee -a "$OUT_DIR/summary.txt"; }

BIN=${SWEETSPOT_BIN:-}
if [ -z "$BIN" ]; then
    log "build"
    cargo build --release --offline 2>&1 | tail -3 || cargo build --release 2>&1 | tail -3
    BIN=target/release/sweetspot
fi
[ -x "$BIN" ] || { log "no binary at $BIN"; exit 1; }

log "adapters"
"$BIN" adapters | tee -a "$OUT_DIR/summary.txt"
"$BIN" adapters --json > "$OUT_DIR/adapters.json"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>/dev/null | tee -a "$OUT_DIR/summary.txt"

log "cross-check (tests/gpu.rs on $ADAPTER)"
status=0
if [ -n "${GPU_TEST_BIN:-}" ]; then
    timeout 150 "$GPU_TEST_BIN" --test-threads=2 --nocapture \
        --skip every_wgsl_file_validates_with_naga --skip rust_and_wgsl_struct_layouts_agree \
        > "$OUT_DIR/tests.txt" 2>&1 || status=1
else
    timeout 150 cargo test --release --offline --test gpu -- --test-threads=2 --nocapture \
        > "$OUT_DIR/tests.txt" 2>&1 || status=1
fi
grep -E "test result|max relative error|worst eta error|worst relative difference|panicked" "$OUT_DIR/tests.txt" | tee -a "$OUT_DIR/summary.txt"

log "bench ($SIDE x $SIDE closed form; map $MAP_SIDE x $MAP_SIDE in process)"
"$BIN" bench --engines all --adapter "$ADAPTER" --side "$SIDE" --map-side "$MAP_SIDE" --repeat 5 --json \
    > "$OUT_DIR/bench.json" 2> "$OUT_DIR/bench.err" || status=1
log "bench, GPU only (transient rows: $TR_SIDE x $TR_SIDE cases, $TR_STEPS steps)"
"$BIN" bench --engines gpu --adapter "$ADAPTER" --side "$SIDE" --map-side 0 --repeat 5 \
    --mc-samples 1000 --transient-side "$TR_SIDE" --transient-steps "$TR_STEPS" --json \
    > "$OUT_DIR/bench_gpu.json" 2>> "$OUT_DIR/bench.err" || status=1

log "map 4096 x 4096 to PNG, end to end (process start to file written), best of 3"
best=999
for i in 1 2 3; do
    t0=$(date +%s.%N)
    "$BIN" map --backend gpu --adapter "$ADAPTER" --kappa 1e-2:1e2:4096:log --lambda 0:1:4096 \
        -o "$OUT_DIR/map4096.png" > /dev/null 2>> "$OUT_DIR/map.err" || status=1
    t1=$(date +%s.%N)
    best=$(echo "$t0 $t1 $best" | awk '{d = $2 - $1; print (d < $3) ? d : $3}')
done
echo "map 4096 x 4096 gpu: best $best s" | tee -a "$OUT_DIR/summary.txt"

log "transient at the default accuracy: map 256 x 256, halfsine:2 and exp, gamma = 3 (GPU and CPU)"
for p in halfsine:2 exp; do
    for be in gpu cpu; do
        t0=$(date +%s.%N)
        "$BIN" map --backend "$be" --adapter "$ADAPTER" --kappa 1e-2:1e2:256:log --lambda 0:1:256 \
            --pulse "$p" --gamma 3 --solver transient --data "$OUT_DIR/tr_default_${be}.npy" \
            > /dev/null 2>> "$OUT_DIR/map.err" || status=1
        t1=$(date +%s.%N)
        echo "$t0 $t1" | awk -v p="$p" -v be="$be" \
            '{printf "transient default accuracy %s %s: %.3f s\n", p, be, $2 - $1}' \
            | tee -a "$OUT_DIR/summary.txt"
    done
done

log "step doubling on the GPU (tests/gpu_ladder.rs on $ADAPTER; GPU_LADDER_TEST_BIN for a prebuilt one)"
if [ -n "${GPU_LADDER_TEST_BIN:-}" ]; then
    timeout 120 "$GPU_LADDER_TEST_BIN" --test-threads=1 --nocapture > "$OUT_DIR/tests_ladder.txt" 2>&1 || status=1
else
    timeout 120 cargo test --release --offline --test gpu_ladder -- --test-threads=1 --nocapture \
        > "$OUT_DIR/tests_ladder.txt" 2>&1 || status=1
fi
grep -E "test result|worst over|panicked" "$OUT_DIR/tests_ladder.txt" | tee -a "$OUT_DIR/summary.txt"

log "general pulse at the default accuracy: map 2048 x 2048, halfsine:2, gamma = 3, GPU (target 1 s), best of 2"
big=999
for i in 1 2; do
    t0=$(date +%s.%N)
    "$BIN" map --backend gpu --adapter "$ADAPTER" --kappa 1e-2:1e2:2048:log --lambda 0:1:2048 \
        --pulse halfsine:2 --gamma 3 --solver transient --data "$OUT_DIR/tr2048.npy" \
        > /dev/null 2>> "$OUT_DIR/map.err" || status=1
    t1=$(date +%s.%N)
    big=$(echo "$t0 $t1 $big" | awk '{d = $2 - $1; print (d < $3) ? d : $3}')
done
echo "$big" | awk '{printf "map 2048 x 2048 halfsine:2 gamma 3 default accuracy gpu: %.3f s (target 1 s): %s\n", $1, ($1 < 1) ? "ok" : "FAIL"}' \
    | tee -a "$OUT_DIR/summary.txt"
awk -v b="$big" 'BEGIN { exit !(b < 1) }' || status=1

log "swept pulse: map 1024 x 64 over kappa and D (halfsine:0.5:4:64), gamma = 3, 2000 steps (GPU and CPU)"
for be in gpu cpu; do
    t0=$(date +%s.%N)
    "$BIN" map --backend "$be" --adapter "$ADAPTER" --kappa 1e-2:1e2:1024:log --lambda 0.3 \
        --pulse halfsine:0.5:4:64 --gamma 3 --steps 2000 --solver transient \
        --data "$OUT_DIR/sweep_${be}.npy" > /dev/null 2>> "$OUT_DIR/map.err" || status=1
    t1=$(date +%s.%N)
    echo "$t0 $t1" | awk -v be="$be" '{printf "swept pulse map %s: %.3f s\n", be, $2 - $1}' \
        | tee -a "$OUT_DIR/summary.txt"
done
python3 - "$OUT_DIR/sweep_gpu.npy" "$OUT_DIR/sweep_cpu.npy" <<'PY' | tee -a "$OUT_DIR/summary.txt" || status=1
import struct, sys
def load(p):
    b = open(p, "rb").read()
    d = b[10 + struct.unpack("<H", b[8:10])[0]:]
    return struct.unpack(f"<{len(d) // 4}f", d)
g, c = load(sys.argv[1]), load(sys.argv[2])
err = max(abs(a - b) for a, b in zip(g, c))
print(f"swept pulse map: max |gpu - cpu| {err:.2e} (bound 1e-4): {'ok' if err < 1e-4 else 'FAIL'}")
sys.exit(0 if err < 1e-4 and len(g) == len(c) == 1024 * 64 else 1)
PY

log "Monte Carlo cross-check (tests/gpu_mc.rs on $ADAPTER)"
if [ -n "${GPU_MC_TEST_BIN:-}" ]; then
    timeout 120 "$GPU_MC_TEST_BIN" --test-threads=1 --nocapture \
        --skip rust_and_wgsl_monte_carlo_structs_agree > "$OUT_DIR/tests_mc.txt" 2>&1 || status=1
else
    timeout 120 cargo test --release --offline --test gpu_mc -- --test-threads=1 --nocapture \
        > "$OUT_DIR/tests_mc.txt" 2>&1 || status=1
fi
grep -E "test result|worst|panicked" "$OUT_DIR/tests_mc.txt" | tee -a "$OUT_DIR/summary.txt"

log "Monte Carlo $MC_N samples (bench mc row, best of 3; then mc end to end)"
"$BIN" bench --engines gpu --adapter "$ADAPTER" --side 256 --map-side 0 --transient-side 2 \
    --transient-steps 10 --repeat 3 --mc-samples "$MC_N" --json > "$OUT_DIR/bench_mc.json" \
    2> "$OUT_DIR/bench_mc.err" || status=1
t0=$(date +%s.%N)
"$BIN" mc --config examples/dth_granite.toml -n "$MC_N" --backend gpu --json \
    > "$OUT_DIR/mc.json" 2> "$OUT_DIR/mc.err" || status=1
t1=$(date +%s.%N)
grep "^mc:" "$OUT_DIR/mc.err" | tee -a "$OUT_DIR/summary.txt"
echo "mc -n $MC_N end to end (process start to JSON): $(echo "$t0 $t1" | awk '{print $2 - $1}') s" \
    | tee -a "$OUT_DIR/summary.txt"

log "Sobol design (tests/gpu_sobol.rs on $ADAPTER; mc --sobol at the sweet spot, $SOBOL_N samples, GPU and CPU)"
if [ -n "${GPU_SOBOL_TEST_BIN:-}" ]; then
    timeout 120 "$GPU_SOBOL_TEST_BIN" --test-threads=1 --nocapture \
        --skip rust_and_wgsl_sobol_structs_agree > "$OUT_DIR/tests_sobol.txt" 2>&1 || status=1
else
    timeout 120 cargo test --release --offline --test gpu_sobol -- --test-threads=1 --nocapture \
        > "$OUT_DIR/tests_sobol.txt" 2>&1 || status=1
fi
grep -E "test result|worst|interior|panicked" "$OUT_DIR/tests_sobol.txt" | tee -a "$OUT_DIR/summary.txt"
for be in gpu cpu; do
    t0=$(date +%s.%N)
    "$BIN" mc --config examples/dth_granite.toml -n "$SOBOL_N" --sobol --at sweet-spot \
        --bootstrap 10 --backend "$be" --json > "$OUT_DIR/sobol_$be.json" 2> "$OUT_DIR/sobol_$be.err" \
        || status=1
    t1=$(date +%s.%N)
    grep "^sobol:" "$OUT_DIR/sobol_$be.err" | tee -a "$OUT_DIR/summary.txt"
    echo "mc --sobol --at sweet-spot -n $SOBOL_N --backend $be end to end: $(echo "$t0 $t1" | awk '{print $2 - $1}') s" \
        | tee -a "$OUT_DIR/summary.txt"
done

log "identify --backend gpu, 1024 x 1024 brute force (2000-sample rect record), best of 3"
"$BIN" synth --kappa 2 --lambda 0.3 --pulse rect:15 --duration 20 --pre 1 --noise 0.02 --seed 9 \
    -o "$OUT_DIR/identify.csv" > /dev/null 2>> "$OUT_DIR/identify.err" || status=1
for i in 1 2 3; do
    t0=$(date +%s.%N)
    "$BIN" identify "$OUT_DIR/identify.csv" --backend gpu --adapter "$ADAPTER" --json \
        > "$OUT_DIR/identify.json" 2>> "$OUT_DIR/identify.err" || status=1
    t1=$(date +%s.%N)
    python3 -c "import json,sys; v=json.load(open(sys.argv[1])); b=v['brute_force']; \
print(f\"identify gpu: wall {float(sys.argv[3])-float(sys.argv[2]):.3f} s, brute force {b['seconds']:.3f} s \
({b['cases']} cases, {b['coarse_samples']} nodes), kappa {v['kappa']:.4f} lambda {v['lambda']:.4f}\")" \
        "$OUT_DIR/identify.json" "$t0" "$t1" | tee -a "$OUT_DIR/summary.txt" || status=1
done

log "targets"
python3 - "$OUT_DIR/bench.json" "$best" "$OUT_DIR/bench_gpu.json" "$OUT_DIR/bench_mc.json" <<'PY' | tee -a "$OUT_DIR/summary.txt" || status=1
import json, sys
rows = json.load(open(sys.argv[1]))["results"]
ok = True
k = [r for r in rows if r["backend"] == "gpu" and r["kernel"] == "closed_form"
     and r.get("measure") == "kernel_timestamps"]
if not k:
    print("FAIL: no kernel_timestamps row (no TIMESTAMP_QUERY?)"); ok = False
else:
    rate = k[0]["cases_per_s"]
    print(f"kernel {rate:.3e} cases/s (target 1e10): {'ok' if rate >= 1e10 else 'FAIL'}")
    ok &= rate >= 1e10
for r in rows:
    if r["kernel"] == "map_png":
        print(f"map_png in process, {r['backend']}: {r['seconds']:.3f} s")
try:
    grows = json.load(open(sys.argv[3]))["results"]
except (OSError, ValueError) as e:
    print(f"FAIL: no GPU bench rows ({e})"); grows = []; ok = False
for r in grows:
    if r["kernel"].startswith("transient"):
        print(f"{r['kernel']:<19} {r['measure']:<18} {r['case_steps_per_s']:.3e} case-steps/s "
              f"({r['n']} cases x {r['steps']} steps, {r['seconds']:.4f} s)")
t = [r for r in grows if r["kernel"] == "transient" and r["measure"] == "kernel_timestamps"]
if not t:
    print("FAIL: no transient kernel_timestamps row"); ok = False
else:
    rate = t[0]["case_steps_per_s"]
    print(f"transient kernel {rate:.3e} case-steps/s (target 1e12): {'ok' if rate >= 1e12 else 'FAIL'}")
    ok &= rate >= 1e12
m = float(sys.argv[2])
print(f"map 4096 x 4096 to PNG end to end {m:.3f} s (target 0.5 s): {'ok' if m < 0.5 else 'FAIL'}")
ok &= m < 0.5
try:
    mc = [r for r in json.load(open(sys.argv[4]))["results"]
          if r["kernel"] == "mc" and r["backend"] == "gpu"]
except (OSError, ValueError, KeyError):
    mc = []
if not mc:
    print("FAIL: no gpu mc row"); ok = False
else:
    r = mc[0]
    t1e9 = 1e9 / r["samples_per_s"]
    print(f"mc {r['n']:.3g} samples in {r['seconds']:.3f} s: {r['samples_per_s']:.3e} samples/s, "
          f"1e9 in {t1e9:.3f} s (target 0.5 s): {'ok' if t1e9 < 0.5 else 'FAIL'}")
    ok &= t1e9 < 0.5
sys.exit(0 if ok else 1)
PY
[ "$status" = 0 ] && log "all targets met" || log "some check failed (status $status)"
exit "$status"
