#!/usr/bin/env bash
# The fuzz targets of svrl-core (core/fuzz: model_load, model_mutate), built
# with libFuzzer's coverage instrumentation and each run for a bounded time
# from the seed corpus that make_corpus writes.
#
# cargo-fuzz is not needed: it passes these flags to cargo. They are stable
# rustc options (`-Cpasses=sancov-module`, `-Cllvm-args=…`); only the address
# sanitizer of `cargo fuzz` needs nightly, so this runs on the stable
# toolchain without it: what it finds is a panic (every check in
# svrl_core_fuzz::check_file is an assert, debug assertions are on), an
# abort or a crash; a silent bad memory access inside svrl-core's few
# `unsafe` blocks (the aligned views of the model data, one UTF-8 view)
# would go unnoticed without the sanitizer. The host triple is given so
# that the flags reach the targets and not the build scripts.
#
# Usage: bash .ci/fuzz.sh   (from anywhere)
# Env:   SVRL_FUZZ_SECONDS (45): seconds per target.
# Fails on a crash (the input is kept in core/fuzz/artifacts/TARGET/) or if
# a target does not build or run.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FUZZ="$ROOT/core/fuzz"
SECONDS_PER_TARGET=${SVRL_FUZZ_SECONDS:-45}
HOST=$(rustc -vV | sed -n 's/^host: //p')
cd "$FUZZ"

# The seed corpus, by the uninstrumented helper (it runs every seed through
# the targets' checks first).
cargo build --release --locked --bin make_corpus --target-dir target/plain
./target/plain/release/make_corpus

export RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cdebug-assertions"
cargo build --release --locked --target "$HOST" --bin model_load --bin model_mutate
unset RUSTFLAGS

for target in model_load model_mutate; do
    mkdir -p "artifacts/$target"
    echo "fuzz $target for ${SECONDS_PER_TARGET} s"
    if ! "target/$HOST/release/$target" -max_total_time="$SECONDS_PER_TARGET" -jobs=1 \
            -artifact_prefix="artifacts/$target/" -print_final_stats=1 \
            "corpus/$target" >"fuzz-$target.log" 2>&1; then
        tail -n 40 "fuzz-$target.log"
        echo "FAILED: fuzz target $target (input in core/fuzz/artifacts/$target/)"
        exit 1
    fi
    grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb)|^#[0-9]+.*DONE' "fuzz-$target.log" || true
    # A run that did not execute anything did not fuzz.
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "fuzz-$target.log")
    if [ "${runs:-0}" -lt 100 ]; then
        tail -n 20 "fuzz-$target.log"
        echo "FAILED: fuzz target $target ran ${runs:-0} inputs"
        exit 1
    fi
    echo "ok: $target, $runs inputs, no crash"
done
