#!/usr/bin/env bash
# The svrl C API on an emulated Cortex-M4F: a C program (ffi/cortex-m4/)
# built with Debian's arm-none-eabi-gcc against the thumbv7em-none-eabihf
# libsvrl_ffi.a, run on QEMU mps2-an386, must print the same action hashes as
# the host (`firmware-sim replay --observations`) for the same model and the
# same observations of real episodes, with the recommended rule (epsilon-greedy,
# epsilon 0.1), greedy and with the paper's rule.
#
# The library is built with LTO and the `panic-never` feature, so the link
# itself proves that no panic is reachable from the C API.
#
# Models: the crate's example model (core/examples/nav-model.bin) and one
# trained here with the paper's defaults (200 trials, seed 3).
#
# Usage: bash .ci/c-api-qemu.sh   (from anywhere; installs what is missing)
# Ends with `c-api-qemu: N passed, M failed`; exits non-zero on any failure.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TARGET=thumbv7em-none-eabihf
WORK=$(mktemp -d -t svrl-c-api-qemu.XXXXXX)
SEED=2            # seed of the random rules on the observations
TRACE_SEED=5      # seed of the closed-loop episodes that record them
TRACE_EPISODES=3

passed=0
failed=0
pass() { echo "ok: $*"; passed=$((passed + 1)); }
fail() { echo "FAILED: $*"; failed=$((failed + 1)); }
finish() {
    echo "c-api-qemu: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}

# --- 1. Tools -----------------------------------------------------------------
rustup target list --installed | grep -qx "$TARGET" || rustup target add "$TARGET"
missing=()
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
[ -e /usr/lib/arm-none-eabi/lib/thumb/v7e-m+fp/hard/libc.a ] || missing+=(libnewlib-arm-none-eabi)
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
if [ "${#missing[@]}" -gt 0 ]; then
    # Debian: the update first, or the install can find nothing.
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
arm-none-eabi-gcc --version | head -n 1
qemu-system-arm --version | head -n 1

# --- 2. Host tools and the library ------------------------------------------
cd "$ROOT"
cargo build --release --locked -q -p svrl-trainer -p firmware-sim
cargo build --release --locked -q -p svrl-ffi --example observations_c
TRAINER="$ROOT/target/release/trainer"
SIM="$ROOT/target/release/firmware-sim"
OBS_C="$ROOT/target/release/examples/observations_c"
# `cargo rustc --crate-type staticlib` so that LTO applies (the package's
# crate types include `rlib`, for which cargo does not run LTO).
LIB_DIR="$ROOT/target/ffi-$TARGET"
if CARGO_PROFILE_RELEASE_LTO=true CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
        CARGO_PROFILE_RELEASE_OPT_LEVEL=s CARGO_PROFILE_RELEASE_DEBUG=0 \
        cargo rustc --release --locked -q -p svrl-ffi --lib --crate-type staticlib \
        --features panic-never --target "$TARGET" --target-dir "$LIB_DIR"; then
    pass "libsvrl_ffi.a for $TARGET (LTO, panic-never)"
else
    fail "libsvrl_ffi.a for $TARGET"
    finish
    exit 1
fi
LIB="$LIB_DIR/$TARGET/release/libsvrl_ffi.a"

"$TRAINER" learn --quiet --seed 3 --out "$WORK/trained.bin" >/dev/null
MODELS=("$ROOT/core/examples/nav-model.bin" "$WORK/trained.bin")

CFLAGS=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -std=c99
    -Wall -Wextra -Werror -ffunction-sections -fdata-sections)

hash_of() { # json-file -> action_hash
    sed -n 's/.*"action_hash":"\([0-9a-f]\{16\}\)".*/\1/p' "$1"
}

# --- 3. Per model: export, observations, build, run, compare -----------------
for model in "${MODELS[@]}"; do
    name=$(basename "$model" .bin)
    dir="$WORK/$name"
    mkdir -p "$dir"
    "$SIM" replay --model "$model" --policy paper --episodes "$TRACE_EPISODES" \
        --seed "$TRACE_SEED" --trace "$dir/trace.csv" >/dev/null
    "$TRAINER" export --model "$model" --format c-array --out-dir "$dir" >/dev/null
    "$OBS_C" "$dir/trace.csv" "$dir" >/dev/null
    elf="$dir/svrl-ffi-c.elf"
    if arm-none-eabi-gcc "${CFLAGS[@]}" -DSVRL_SEED="$SEED" -I "$ROOT/ffi/include" -I "$dir" \
            -nostartfiles -T "$ROOT/ffi/cortex-m4/mps2-an386.ld" -Wl,--gc-sections \
            -Wl,--no-warn-execstack \
            "$ROOT/ffi/cortex-m4/main.c" "$ROOT/ffi/cortex-m4/startup.c" \
            "$dir/svrl_model_data.c" "$dir/svrl_observations.c" "$LIB" -lc -lgcc \
            -o "$elf" 2>"$dir/link.log"; then
        pass "$name: C image links (no panic reachable in libsvrl_ffi.a)"
    else
        cat "$dir/link.log"
        fail "$name: C image build"
        continue
    fi
    command -v llvm-size >/dev/null && llvm-size -A "$elf" | grep -E '^\.(vectors|text|rodata|data|bss) '
    set +e
    timeout 300 qemu-system-arm -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
        -kernel "$elf" >"$dir/qemu.out" 2>&1
    status=$?
    set -e
    cat "$dir/qemu.out"
    if [ "$status" -eq 0 ] && grep -qx done "$dir/qemu.out"; then
        pass "$name: C image ran on mps2-an386 (error paths included)"
    else
        fail "$name: C image on QEMU: exit status $status (124 = timeout)"
    fi
    for policy in epsilon-greedy greedy paper; do
        args=(--policy "$policy")
        [ "$policy" = greedy ] || args+=(--seed "$SEED")
        "$SIM" replay --model "$model" --observations "$dir/trace.csv" "${args[@]}" --json \
            >"$dir/host-$policy.json"
        host=$(hash_of "$dir/host-$policy.json")
        chip=$(sed -n "s/^policy=$policy .*action_hash=\([0-9a-f]\{16\}\)$/\1/p" "$dir/qemu.out")
        if [ -n "$host" ] && [ "$host" = "$chip" ]; then
            pass "$name: $policy action_hash=$chip on the chip (C API) and the host (firmware-sim)"
        else
            fail "$name: $policy: chip '${chip:-none}' vs host '${host:-none}'"
        fi
    done
done

rm -rf "$WORK"
finish
