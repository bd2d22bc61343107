#!/usr/bin/env bash
# The Cortex-M example of svrl-core (core/examples/cortex-m/, a standalone
# crate): format and lints, the build for thumbv7em-none-eabihf, a run on
# QEMU mps2-an386 for each deploy rule whose action hash must equal the
# host's (`firmware-sim replay --observations`, same model, observations and
# seed), and the code size of its `size-floor` build (model loading,
# decisions, policy, the loop; no output), per symbol.
#
# Usage: bash .ci/example.sh   (from anywhere; installs what is missing)
# Ends with `example: N passed, M failed`; exits non-zero on any failure.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
EX="$ROOT/core/examples/cortex-m"
TARGET=thumbv7em-none-eabihf
WORK=$(mktemp -d -t svrl-example.XXXXXX)
MODEL="$ROOT/core/examples/nav-model.bin"
OBS="$EX/observations.csv"
SEED=1

passed=0
failed=0
pass() { echo "ok: $*"; passed=$((passed + 1)); }
fail() { echo "FAILED: $*"; failed=$((failed + 1)); }
finish() {
    echo "example: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}

rustup target list --installed | grep -qx "$TARGET" || rustup target add "$TARGET"
if ! command -v qemu-system-arm >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends qemu-system-arm >/dev/null
fi

# The host side first, from the root: inside the example, its
# .cargo/config.toml would make every build a thumbv7em one.
(cd "$ROOT" && cargo build --release --locked -q -p firmware-sim)
SIM="$ROOT/target/release/firmware-sim"

cd "$EX"
if cargo fmt -- --check && cargo clippy --release --locked -q -- -D warnings; then
    pass "example: cargo fmt --check, clippy -D warnings"
else
    fail "example: fmt or clippy"
fi

for policy in epsilon-greedy greedy paper; do
    if SVRL_POLICY=$policy SVRL_SEED=$SEED cargo build --release --locked -q \
            --target-dir "$EX/target/$policy"; then
        pass "example builds for $TARGET ($policy)"
    else
        fail "example build ($policy)"
        continue
    fi
    elf="$EX/target/$policy/$TARGET/release/svrl-example"
    set +e
    timeout 120 qemu-system-arm -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
        -kernel "$elf" >"$WORK/$policy.out" 2>&1
    status=$?
    set -e
    cat "$WORK/$policy.out"
    [ "$status" -eq 0 ] && pass "example ran on mps2-an386 ($policy)" ||
        fail "example on QEMU ($policy): exit status $status (124 = timeout)"
    args=(--policy "$policy")
    [ "$policy" = greedy ] || args+=(--seed "$SEED")
    host=$("$SIM" replay --model "$MODEL" --observations "$OBS" "${args[@]}" --json |
        sed -n 's/.*"action_hash":"\([0-9a-f]\{16\}\)".*/\1/p')
    chip=$(sed -n "s/^policy=$policy .*action_hash=\([0-9a-f]\{16\}\)$/\1/p" "$WORK/$policy.out")
    if [ -n "$host" ] && [ "$host" = "$chip" ]; then
        pass "parity $policy: action_hash=$chip on the chip and the host"
    else
        fail "parity $policy: chip '${chip:-none}' vs host '${host:-none}'"
    fi
done

# Code size of the smallest image (no output). `.text` + `.rodata` without
# the model and the recorded observations is the code.
if cargo build --release --locked -q --features size-floor --target-dir "$EX/target/size-floor"; then
    elf="$EX/target/size-floor/$TARGET/release/svrl-example"
    pass "size-floor build"
    if command -v llvm-size >/dev/null && command -v arm-none-eabi-nm >/dev/null; then
        llvm-size -A "$elf" | grep -E '^\.(vector_table|text|rodata|data|bss) '
        sym() { # symbol pattern -> size in bytes
            local hex
            hex=$(arm-none-eabi-nm -S "$elf" | awk -v s="$1" '$4 ~ s {print $2; exit}')
            echo $((16#${hex:-0}))
        }
        text=$(llvm-size -A "$elf" | awk '$1==".text"{print $2}')
        rodata=$(llvm-size -A "$elf" | awk '$1==".rodata"{print $2}')
        model=$(sym 'svrl_example5MODEL')
        obs=$(sym 'OBSERVATIONS')
        echo "size-floor code (.text + .rodata - model - observations): $((text + rodata - model - obs)) bytes"
        echo "largest symbols:"
        arm-none-eabi-nm -C --size-sort -S "$elf" | tail -n 12
    fi
else
    fail "size-floor build"
fi

rm -rf "$WORK"
finish
