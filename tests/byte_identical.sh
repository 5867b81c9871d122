#!/usr/bin/env bash
# Byte-identical check for refactors that must not change behaviour.
#
#   tests/byte_identical.sh run BINARY OUTDIR   run the README's commands with BINARY into OUTDIR
#   tests/byte_identical.sh cmp DIR_A DIR_B     compare two such folders byte for byte
#   tests/byte_identical.sh check REF_BIN NEW_BIN
#                                               both of the above in temporary folders
#
# The binary's file name shows in --help: give both binaries the name `sweetspot` (each in
# its own folder).
#
# Every command's stdout (JSON and text), stderr and exit code, and every file it writes
# (PNG, SVG, NPY, CSV, JSON sidecars, paper's folder, shards and their merge) are kept,
# with the wall-clock times in stdout and stderr masked.
# Sizes are the README's where they run in seconds, smaller where not; the CPU engine is
# forced (`--backend cpu`) where a command has one, so that the outputs do not depend on
# the adapters of the machine. `bench` (timings), `explore` (a server) and `adapters`
# (the machine's GPUs) have no stable output and are left out.
set -u

run_all() {
    local bin out
    bin=$(realpath "$1")
    out=$2
    mkdir -p "$out"
    out=$(realpath "$out")
    local root
    root=$(cd "$(dirname "$0")/.." && pwd)
    cd "$out" || exit 1
    cp "$root/examples/dth_granite.toml" "$root/examples/paper_fe.toml" .
    local n=0
    # c NAME ARGS...: run one command, keeping stdout, stderr and the exit code.
    c() {
        local name=$1
        shift
        n=$((n + 1))
        "$bin" "$@" >"$name.stdout" 2>"$name.stderr"
        echo $? >"$name.rc"
    }
    export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
    export RAYON_NUM_THREADS=2
    c version --version
    c help --help
    for sub in point map ridge curve paper wob mc merge identify synth; do
        c "help-$sub" "$sub" --help
    done
    # point
    c point1 point --kappa 1 --lambda 0
    c point2 point --kappa 2.5 --lambda 0.2 --json
    c point-si point --hammer-mass 10 --impact-velocity 8 \
        --bit-modulus 210e9 --bit-density 7850 --bit-area 3e-3 \
        --rock-modulus 60e9 --rock-density 2700 --rock-area 6e-3 --stiffness 2e9 --json
    c point-hs point --hammer-mass 10 --impact-velocity 8 \
        --bit-modulus 210e9 --bit-density 7850 --bit-area 3e-3 \
        --rock-modulus 60e9 --rock-density 2700 --stiffness 2e9 \
        --rock-contact half-space --buttons 8 --button-radius 6e-3 --rock-poisson 0.25
    c point-refl point --kappa 1 --lambda 0.3 --bit-length 2 --passes 4 --json
    c point-gamma point --kappa 1 --lambda 0.3 --gamma 3 --pulse halfsine:2 --json
    c point-bad point --kappa -1 --lambda 0
    # map: the README's figure, an SVG, npy/csv data, bare, other quantities and profiles
    c map-readme map -o eta.png --contours 0.3,0.5,0.6,0.8 --kappa 1e-2:1e3:1000:log \
        --lambda 0:1:500 --backend cpu
    c map-data map --kappa 1e-2:1e2:256:log --lambda 0:1:256 --quantity eta \
        -o eta256.png --data eta256.npy --backend cpu
    c map-svg map --kappa 1e-2:1e2:64:log --lambda 0:1:48 --quantity ft_max -o ft.svg \
        --data ft.csv --colormap magma --log-color --backend cpu
    c map-bare map --kappa 1e-2:1e2:64:log --lambda 0:1:64 --bare -o bare.png --backend cpu
    c map-range map --kappa 1e-2:1e2:64:log --lambda 0:1:64 --quantity eta_refl \
        --range 0:1 --colormap rdbu -o refl.png --backend cpu
    c map-transient map --kappa 1e-2:1e2:32:log --lambda 0:1:24 --gamma 3 --pulse rect:2 \
        -o tr.png --data tr.npy --backend cpu
    c map-sweep map --kappa 1e-2:1e2:32:log --lambda 0.2 --pulse rect:0.5:8:16 \
        -o sweep.png --data sweep.npy --backend cpu
    c map-refl map --kappa 1e-2:1e2:16:log --lambda 0:1:12 --bit-length 2 --passes 3 \
        -o mrefl.png --data mrefl.npy --backend cpu
    # map shards and merge
    for i in 1 2 3; do
        c "map-shard$i" map --kappa 1e-2:1e2:64:log --lambda 0:1:30 --shard "$i/3" \
            --data "tile-$i.npy" --backend cpu
    done
    c merge-map merge tile-1.npy tile-2.npy tile-3.npy --data merged.npy -o merged.png
    c merge-missing merge tile-1.npy tile-2.npy --data merged2.npy
    # ridge
    c ridge1 ridge --lambda 0:1:21
    c ridge2 ridge --lambda 0:0.5:6 --kappa-max 1e8 --json
    c ridge-frag ridge --objective eta_frag --lambda 0:2:9 --json
    # curve
    c curve1 curve --lambda 0,0.1,0.3 -o eta.svg --data eta.csv
    c curve2 curve --lambda 0,0.2 --quantity ft_max -o ft_curve.png
    c curve-frag curve --objective eta_frag --quantity eta -o eta_at_frag_optimum.png
    # wob
    c wob1 wob --config dth_granite.toml -o rop.png --json
    c wob-mc wob --config dth_granite.toml --mc 200 -o rop_bands.png --json
    c wob-frag wob --config dth_granite.toml --objective eta_frag
    c wob-svg wob --config paper_fe.toml -o rop_fe.svg
    # mc, its shards and merge
    c mc1 mc --config dth_granite.toml -n 1e5 --seed 42 -o hist.png --json --backend cpu
    c mc-svg mc --config dth_granite.toml -n 2e4 --seed 3 -o hist.svg --backend cpu
    c mc-sobol mc --config dth_granite.toml -n 400 --sobol -o sobol.png --json
    for i in 1 2 3 4; do
        c "mc-shard$i" mc --config dth_granite.toml -n 1e5 --seed 7 --shard "$i/4" \
            -o "mc-$i.json" --backend cpu
    done
    c merge-mc merge mc-1.json mc-2.json mc-3.json mc-4.json --json
    c merge-mc-missing merge mc-1.json mc-3.json mc-4.json --json
    # synth and identify
    c synth synth --kappa 2 --lambda 0.3 --pulse rect:15 --noise 0.02 --seed 7 -o waves.csv
    c identify identify waves.csv --plot fit.png --landscape misfit.png --json --backend cpu
    c identify-waves identify waves.csv --waves idwaves.csv --plot fit.svg --backend cpu
    # paper
    c paper paper -o paper/
    # Wall-clock times are the only outputs that change from run to run: they are replaced
    # by "T" in the kept stdout and stderr (the JSON's "seconds", the "in 0.157 s" and the
    # rates of the summaries on stderr). Files written by the commands are kept as they are.
    sed -E -i -e 's/"seconds":[0-9.eE+-]+/"seconds":T/g' \
        -e 's/\b[0-9]+\.[0-9]+ (m?s)\b/T \1/g' \
        -e 's/\([0-9.]+ ([kMG]? ?samples\/s)\)/(T \1)/g' ./*.stdout ./*.stderr
    echo "$n commands" >&2
}

cmp_dirs() {
    local a=$1 b=$2 bad=0
    if ! diff -rq "$a" "$b" >/dev/null; then
        diff -rq "$a" "$b"
        bad=1
    fi
    local count
    count=$(find "$a" -type f | wc -l)
    if [ "$bad" = 0 ]; then
        echo "byte-identical: $count files"
    else
        echo "DIFFERENT (of $count files)"
    fi
    return $bad
}

case "${1:-}" in
run) run_all "$2" "$3" ;;
cmp) cmp_dirs "$2" "$3" ;;
check)
    tmp=$(mktemp -d)
    (run_all "$2" "$tmp/ref")
    (run_all "$3" "$tmp/new")
    cmp_dirs "$tmp/ref" "$tmp/new"
    ;;
*)
    sed -n 2,16p "$0"
    exit 2
    ;;
esac
