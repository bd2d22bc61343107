#!/usr/bin/env bash
# Firmware check: builds svrl-firmware for the Cortex-M4F, proves at
# link time that no panic is reachable in it, runs it under QEMU (mps2-an386)
# and checks that each policy's replay hash equals the host's, bit for bit.
#
# Usage: bash .ci/firmware.sh   (from anywhere; installs what is missing)
# Env:   SVRL_MODEL (default firmware/models/default.bin), SVRL_SEED (1),
#        SVRL_EPISODES (20): the same values go to the firmware build and to
#        the host reference. SVRL_FIRMWARE_M0=1 also builds the whole
#        firmware for thumbv6m-none-eabi (Cortex-M0, soft float), runs it on
#        mps2-an385 (a Cortex-M3 executes ARMv6-M code; QEMU has no M0 board)
#        and checks its hashes too (adds ~3 minutes).
# Ends with a `PASS`/`FAIL` line and `firmware: N passed, M failed`;
# exits non-zero on any failure.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FW="$ROOT/firmware"
TARGET=thumbv7em-none-eabihf
WORK=$(mktemp -d -t svrl-firmware-ci.XXXXXX)
export SVRL_MODEL=${SVRL_MODEL:-$FW/models/default.bin}
export SVRL_SEED=${SVRL_SEED:-1}
export SVRL_EPISODES=${SVRL_EPISODES:-20}
case "$SVRL_MODEL" in /*) ;; *) SVRL_MODEL="$PWD/$SVRL_MODEL" ;; esac

passed=0
failed=0
pass() { echo "ok: $*"; passed=$((passed + 1)); }
fail() { echo "FAILED: $*"; failed=$((failed + 1)); }
finish() {
    if [ "$failed" -eq 0 ]; then
        echo "PASS: firmware runs on the emulated Cortex-M4 and matches the host bit for bit"
    else
        echo "FAIL: firmware check ($failed failed; logs in $WORK)"
    fi
    echo "firmware: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}

# --- 1. Tools ---------------------------------------------------------------
for t in "$TARGET" thumbv6m-none-eabi; do
    if ! rustup target list --installed | grep -qx "$t"; then
        rustup target add "$t"
    fi
done
if ! command -v qemu-system-arm >/dev/null; then
    # Debian: the update first, or the install can find nothing.
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends qemu-system-arm >/dev/null
fi
qemu-system-arm --version | head -n 1

# --- 2. Build ---------------------------------------------------------------
echo "model=$SVRL_MODEL seed=$SVRL_SEED episodes=$SVRL_EPISODES"
if (cd "$FW" && cargo build --release --locked); then
    pass "firmware release build"
else
    fail "firmware release build"
    finish
    exit 1
fi
ELF="$FW/target/$TARGET/release/svrl-firmware"
if command -v llvm-size >/dev/null; then
    llvm-size -A "$ELF" | grep -E '^\.(vector_table|text|rodata|svrl_model|data|bss|uninit) '
fi

# Link-time panic freedom: the panic handler of this build calls a symbol
# that exists nowhere, so it links only if no panic is reachable.
if (cd "$FW" && cargo build --release --locked --features panic-never \
        --target-dir "$FW/target/panic-never") >"$WORK/panic-never.log" 2>&1; then
    pass "panic-never build links: no reachable panic in the firmware"
else
    grep -E 'undefined symbol|referenced by' "$WORK/panic-never.log" | head -n 20 || true
    fail "panic-never build: a panic is reachable (see $WORK/panic-never.log)"
fi

# svrl-core must also build for the smallest Cortex-M (ARMv6-M, no FPU).
if (cd "$FW" && cargo build --release --locked -p svrl-core --target thumbv6m-none-eabi) \
        >"$WORK/thumbv6m.log" 2>&1; then
    pass "svrl-core builds for thumbv6m-none-eabi (Cortex-M0)"
else
    tail -n 30 "$WORK/thumbv6m.log"
    fail "svrl-core build for thumbv6m-none-eabi"
fi

# --- 3. Run on the emulated Cortex-M4 -------------------------------------
# -icount shift=0,sleep=off: 1 instruction = 1 ns of virtual time and no
# host-time warps, so the decision-cost figures are instruction counts and
# the run is deterministic (identical counts from run to run).
set +e
timeout 120 qemu-system-arm -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
    -kernel "$ELF" >"$WORK/firmware.out" 2>&1
status=$?
set -e
cat "$WORK/firmware.out"
if [ "$status" -eq 0 ] && grep -qx 'done' "$WORK/firmware.out"; then
    pass "firmware ran under QEMU and exited with success"
else
    fail "firmware under QEMU: exit status $status (124 = timeout)"
fi

# --- 4. Host reference --------------------------------------------------------
# The host side is firmware-sim (svrl-core only, the same `replay`): its text
# report ends with the firmware's own line (svrl_core::ReportLine), one run
# per policy.
host_reference() {
    local policy
    for policy in greedy paper; do
        cargo run --release --locked -q --manifest-path "$ROOT/Cargo.toml" -p firmware-sim -- \
            replay --model "$SVRL_MODEL" --seed "$SVRL_SEED" --episodes "$SVRL_EPISODES" \
            --policy "$policy" | grep "^policy=$policy "
    done
}
if host_reference >"$WORK/host.out" 2>"$WORK/host.err"; then
    echo "host reference:"
    cat "$WORK/host.out"
else
    cat "$WORK/host.err"
    fail "host reference replay"
fi

# --- 5. Compare -----------------------------------------------------------------
hash_of() { # file policy -> action_hash
    sed -n "s/^policy=$2 .*action_hash=\([0-9a-f]\{16\}\)$/\1/p" "$1" | head -n 1
}
for policy in greedy paper; do
    fw=$(hash_of "$WORK/firmware.out" "$policy")
    host=$(hash_of "$WORK/host.out" "$policy")
    fw_line=$(grep "^policy=$policy " "$WORK/firmware.out" || true)
    host_line=$(grep "^policy=$policy " "$WORK/host.out" || true)
    if [ -n "$fw" ] && [ "$fw" = "$host" ] && [ "$fw_line" = "$host_line" ]; then
        pass "parity $policy: action_hash=$fw on chip and host"
    else
        fail "parity $policy: chip '${fw_line:-none}' vs host '${host_line:-none}'"
    fi
done

# --- 6. Optional: the whole firmware on ARMv6-M (soft float) -----------------
if [ "${SVRL_FIRMWARE_M0:-0}" = 1 ]; then
    M0_ELF="$FW/target/thumbv6m-none-eabi/release/svrl-firmware"
    set +e
    (cd "$FW" && cargo build --release --locked --target thumbv6m-none-eabi) &&
        timeout 600 qemu-system-arm -machine mps2-an385 -nographic \
            -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
            -kernel "$M0_ELF" >"$WORK/firmware-m0.out" 2>&1
    status=$?
    set -e
    cat "$WORK/firmware-m0.out" 2>/dev/null || true
    if [ "$status" -eq 0 ] && diff <(grep '^policy=' "$WORK/firmware-m0.out") \
            <(grep '^policy=' "$WORK/host.out") >/dev/null; then
        pass "thumbv6m firmware on mps2-an385 matches the host bit for bit"
    else
        fail "thumbv6m firmware on mps2-an385 (status $status)"
    fi
fi

finish
