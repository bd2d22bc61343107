#!/usr/bin/env bash
# `trainer export --format cmsis-dsp` checked against the real CMSIS-DSP
# library (the `cmsisdsp` Python package wraps arm_svm_rbf_init_f32 and
# arm_svm_rbf_predict_f32): on the observations of real episodes, CMSIS-DSP
# must predict the sign of svrl-core's g_k for every action (near ties
# excepted and counted; see .ci/cmsis_dsp_check.py), and an f64 evaluation of
# the exported arrays must equal svrl-core's g_k within rounding.
#
# Models: the crate's example model and one trained here with the paper's
# defaults (200 trials, seed 3).
#
# Usage: bash .ci/cmsis-dsp.sh   (installs cmsisdsp and numpy with pip if
# missing; building cmsisdsp from source takes about a minute)
# Ends with `cmsis-dsp: N passed, M failed`; exits non-zero on any failure.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WORK=$(mktemp -d -t svrl-cmsis-dsp.XXXXXX)
PY=${PYTHON:-python3}

if ! "$PY" -c 'import cmsisdsp, numpy' 2>/dev/null; then
    "$PY" -m pip install --quiet --disable-pip-version-check cmsisdsp numpy
fi

cd "$ROOT"
cargo build --release --locked -q -p svrl-trainer -p firmware-sim
TRAINER="$ROOT/target/release/trainer"
SIM="$ROOT/target/release/firmware-sim"
"$TRAINER" learn --quiet --seed 3 --out "$WORK/trained.bin" >/dev/null

passed=0
failed=0
for model in "$ROOT/core/examples/nav-model.bin" "$WORK/trained.bin"; do
    name=$(basename "$model" .bin)
    dir="$WORK/$name"
    mkdir -p "$dir"
    "$SIM" replay --model "$model" --policy paper --episodes 10 --seed 11 \
        --trace "$dir/trace.csv" >/dev/null
    "$SIM" replay --model "$model" --observations "$dir/trace.csv" >"$dir/decisions.csv"
    "$TRAINER" export --model "$model" --format cmsis-dsp --out-dir "$dir" >/dev/null
    # The export is valid C99 (the tables; the init function needs arm_math.h).
    if cc -std=c99 -Wall -Wextra -Werror -pedantic -DSVRL_CMSIS_NO_CMSIS_INIT \
            -c "$dir/svrl_cmsis.c" -o "$dir/svrl_cmsis.o"; then
        echo "ok: $name: the exported C compiles (cc -std=c99 -Wall -Wextra -Werror -pedantic)"
        passed=$((passed + 1))
    else
        echo "FAILED: $name: the exported C does not compile"
        failed=$((failed + 1))
    fi
    echo "== $name"
    if "$PY" "$ROOT/.ci/cmsis_dsp_check.py" "$dir/svrl_cmsis.c" "$dir/svrl_cmsis.h" \
            "$dir/trace.csv" "$dir/decisions.csv" | tee "$dir/check.out"; then
        :
    fi
    p=$(sed -n 's/^cmsis-dsp: \([0-9]*\) passed, \([0-9]*\) failed$/\1/p' "$dir/check.out")
    f=$(sed -n 's/^cmsis-dsp: \([0-9]*\) passed, \([0-9]*\) failed$/\2/p' "$dir/check.out")
    passed=$((passed + ${p:-0}))
    failed=$((failed + ${f:-1}))
done

rm -rf "$WORK"
echo "cmsis-dsp: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
