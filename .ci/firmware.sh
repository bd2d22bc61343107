#!/usr/bin/env bash
# Firmware check: builds svrl-firmware for the Cortex-M4F, proves at link
# time that no panic is reachable in it, and checks host/chip parity, bit for
# bit, on three paths:
#
#   1. Cortex-M4F (thumbv7em-none-eabihf, QEMU mps2-an386), f32 model;
#   2. Cortex-M4F, int16 (quantized) model;
#   3. Cortex-M0 (thumbv6m-none-eabi, QEMU microbit = nRF51822), int16 model,
#      whose decision path must call no soft-float routine;
#   4. Cortex-M4F, f32 model of the Mountain Car world (the firmware replays
#      in the world the model records);
#   5. shared-basis models (format 3, what `svm-q` writes): f32 on the
#      Cortex-M4F, int16 on the Cortex-M4F and the Cortex-M0, each with all
#      four rules; the M4F f32 run self-tests the shared Thumb-2 routine.
#
# It also measures the deployable image (`policy-only`, f32 format 2 only):
# code <= SVRL_CODE_LIMIT (8192) bytes, static RAM + stack <= SVRL_RAM_LIMIT
# (3072), with its largest symbols; and the f32 worst decision on the
# Cortex-M4F <= SVRL_SV_LIMIT (40) instructions per support vector; for the
# shared-basis models the worst decision per distinct support vector at most
# SVRL_SHARED_SV_LIMIT (55, Cortex-M4F f32) and SVRL_SHARED_M0_LIMIT (130,
# Cortex-M0 int16), and the shared-basis deployable image (f32 formats 2 and
# 3) at most SVRL_SHARED_CODE_LIMIT (11264) bytes of code.
#
# Each run's `policy=… action_hash=…` lines must equal the host's
# (`firmware-sim replay`, the same svrl-core code), and the Cortex-M4F f32
# run's on-chip comparison of its Thumb-2 kernel with the portable one must
# find no difference.
#
# Usage: bash .ci/firmware.sh   (from anywhere; installs what is missing)
# Env:   SVRL_MODEL (default firmware/models/default.bin, f32),
#        SVRL_MODEL_I16 (default firmware/models/default-i16.bin),
#        SVRL_MODEL_MC (default firmware/models/mountain-car.bin),
#        SVRL_MODEL_SHARED, SVRL_MODEL_SHARED_I16 (default
#        firmware/models/svm-q.bin, svm-q-i16.bin: shared basis),
#        SVRL_SEED (1), SVRL_EPISODES (20; SVRL_EPISODES_MC, 5, for the
#        Mountain Car model, whose trials are capped at 10000 steps): the
#        same values go to the firmware builds and to the host reference.
# Ends with a `PASS`/`FAIL` line and `firmware: N passed, M failed`;
# exits non-zero on any failure.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
FW="$ROOT/firmware"
WORK=$(mktemp -d -t svrl-firmware-ci.XXXXXX)
MODEL_F32=${SVRL_MODEL:-$FW/models/default.bin}
MODEL_I16=${SVRL_MODEL_I16:-$FW/models/default-i16.bin}
MODEL_MC=${SVRL_MODEL_MC:-$FW/models/mountain-car.bin}
MODEL_SHARED=${SVRL_MODEL_SHARED:-$FW/models/svm-q.bin}
MODEL_SHARED_I16=${SVRL_MODEL_SHARED_I16:-$FW/models/svm-q-i16.bin}
EPISODES_MC=${SVRL_EPISODES_MC:-5}
export SVRL_SEED=${SVRL_SEED:-1}
export SVRL_EPISODES=${SVRL_EPISODES:-20}
case "$MODEL_F32" in /*) ;; *) MODEL_F32="$PWD/$MODEL_F32" ;; esac
case "$MODEL_I16" in /*) ;; *) MODEL_I16="$PWD/$MODEL_I16" ;; esac
case "$MODEL_MC" in /*) ;; *) MODEL_MC="$PWD/$MODEL_MC" ;; esac
case "$MODEL_SHARED" in /*) ;; *) MODEL_SHARED="$PWD/$MODEL_SHARED" ;; esac
case "$MODEL_SHARED_I16" in /*) ;; *) MODEL_SHARED_I16="$PWD/$MODEL_SHARED_I16" ;; esac

passed=0
failed=0
pass() { echo "ok: $*"; passed=$((passed + 1)); }
fail() { echo "FAILED: $*"; failed=$((failed + 1)); }
finish() {
    if [ "$failed" -eq 0 ]; then
        echo "PASS: firmware runs on the emulated Cortex-M4F and Cortex-M0 and matches the host bit for bit"
    else
        echo "FAIL: firmware check ($failed failed; logs in $WORK)"
    fi
    echo "firmware: $passed passed, $failed failed"
    [ "$failed" -eq 0 ]
}

# --- 1. Tools ---------------------------------------------------------------
for t in thumbv7em-none-eabihf thumbv6m-none-eabi; do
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
# llvm-objdump (the Cortex-M0 "no soft-float call" check), llvm-nm and
# llvm-size (the footprints): Debian's `llvm` package, whose unversioned
# names link to its llvm-N tools. Installed if missing; a check that needs
# them fails rather than being skipped.
if ! command -v llvm-objdump >/dev/null || ! command -v llvm-nm >/dev/null ||
    ! command -v llvm-size >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends llvm >/dev/null
fi
for tool in llvm-objdump llvm-nm llvm-size; do
    command -v "$tool" >/dev/null || { echo "FAILED: $tool not found (Debian package llvm)"; exit 1; }
done
llvm-objdump --version | grep -m 1 -i version
echo "models: f32 $MODEL_F32, i16 $MODEL_I16; seed=$SVRL_SEED episodes=$SVRL_EPISODES"

# --- 2. Builds ----------------------------------------------------------------
# build NAME TARGET MODEL [cargo args]: builds into its own target directory
# and copies the ELF to $WORK/NAME.elf.
build() {
    local name=$1 target=$2 model=$3
    shift 3
    if (cd "$FW" && SVRL_MODEL="$model" cargo build --release --locked --target "$target" \
            --target-dir "$FW/target/ci-$name" "$@") >"$WORK/build-$name.log" 2>&1; then
        cp "$FW/target/ci-$name/$target/release/svrl-firmware" "$WORK/$name.elf"
        pass "build $name ($target)"
    else
        tail -n 30 "$WORK/build-$name.log"
        fail "build $name ($target)"
        return 1
    fi
}
build m4f-f32 thumbv7em-none-eabihf "$MODEL_F32" || { finish; exit 1; }
build m4f-i16 thumbv7em-none-eabihf "$MODEL_I16" || true
build m0-i16 thumbv6m-none-eabi "$MODEL_I16" || true
SVRL_EPISODES=$EPISODES_MC build m4f-mc thumbv7em-none-eabihf "$MODEL_MC" || true
build m4f-shared thumbv7em-none-eabihf "$MODEL_SHARED" || true
build m4f-shared-i16 thumbv7em-none-eabihf "$MODEL_SHARED_I16" || true
build m0-shared-i16 thumbv6m-none-eabi "$MODEL_SHARED_I16" || true
for name in m4f-f32 m4f-i16 m0-i16 m4f-shared m4f-shared-i16 m0-shared-i16; do
    [ -f "$WORK/$name.elf" ] || continue
    echo "$name:"
    llvm-size -A "$WORK/$name.elf" | grep -E '^\.(vector_table|text|rodata|svrl_model|data|bss|uninit) '
done

# Link-time panic freedom: the panic handler of this build calls a symbol
# that exists nowhere, so it links only if no panic is reachable.
for t in thumbv7em-none-eabihf thumbv6m-none-eabi; do
    if (cd "$FW" && SVRL_MODEL="$MODEL_I16" cargo build --release --locked --features panic-never \
            --target "$t" --target-dir "$FW/target/panic-never") >"$WORK/panic-never-$t.log" 2>&1; then
        pass "panic-never build links for $t: no reachable panic in the firmware"
    else
        grep -E 'undefined symbol|referenced by' "$WORK/panic-never-$t.log" | head -n 20 || true
        fail "panic-never build for $t: a panic is reachable (see $WORK/panic-never-$t.log)"
    fi
done

# The Cortex-M0's int16 decision path is integer only: no soft-float call in
# the fixed-point kernel's functions (their disassembly, from the symbols).
for name in m0-i16 m0-shared-i16; do
    if [ ! -f "$WORK/$name.elf" ]; then
        fail "Cortex-M0 int16 decision path: no $name.elf to disassemble"
        continue
    fi
    llvm-objdump -d --no-show-raw-insn "$WORK/$name.elf" >"$WORK/$name.dis"
    awk '/^[0-9a-f]+ <.*(fixed_decisions|fixed5sum_4|decision_i16|fixed_to_f32|exp_q16|shared_sum_4x4|decisions_i16_shared|shared_fixed).*>:$/ {p=1; print; next}
         /^[0-9a-f]+ <.*>:$/ {p=0} p' "$WORK/$name.dis" >"$WORK/$name-kernel.dis"
    fns=$(grep -c '>:$' "$WORK/$name-kernel.dis" || true)
    if [ "$fns" -gt 0 ] && ! grep -qE 'bl.*__aeabi_[fd]' "$WORK/$name-kernel.dis"; then
        pass "Cortex-M0 int16 decision path ($name): $fns functions, no __aeabi_f*/__aeabi_d* call"
    else
        grep -E 'bl.*__aeabi_[fd]' "$WORK/$name-kernel.dis" | head -n 5 || true
        fail "Cortex-M0 int16 decision path ($name): soft-float calls or no kernel functions found ($fns)"
    fi
done

# --- 2b. The deployable image: size, RAM, per-symbol accounting ----------------
# `policy-only` (loader, decisions, policy, reporting; no simulated world),
# f32 format 2 only (`--no-default-features`): at most CODE_LIMIT bytes of
# code (.text + .rodata; the model has its own section, the vector table is
# listed apart) and RAM_LIMIT of static RAM + measured stack. The same image
# with every format (default features) must decide the same actions. The
# int16 images are measured too (no limit: they carry both kernels).
CODE_LIMIT=${SVRL_CODE_LIMIT:-8192}
RAM_LIMIT=${SVRL_RAM_LIMIT:-3072}
# footprint NAME TARGET MACHINE MODEL [cargo args]: builds, runs under QEMU,
# prints the sizes and the largest symbols, leaves $WORK/NAME.{elf,out,syms}.
footprint() {
    local name=$1 target=$2 machine=$3 model=$4
    shift 4
    build "$name" "$target" "$model" --features policy-only "$@" || return 1
    timeout 300 qemu-system-arm -machine "$machine" -nographic \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
        -kernel "$WORK/$name.elf" >"$WORK/$name.out" 2>&1 || true
    llvm-nm --size-sort -S -C --radix=d "$WORK/$name.elf" | sort -k2 -n -r |
        awk '$3 ~ /^[tTrR]$/ && $4 != "svrl_firmware::MODEL" {printf "%6d %s %s\n", $2, $3, substr($0, index($0, $4))}' \
        | grep -v 'svrl_firmware::MODEL::' >"$WORK/$name.syms"
    local sizes code vt ram
    sizes=$(llvm-size -A "$WORK/$name.elf")
    code=$(awk '$1==".text"||$1==".rodata"{s+=$2} END{print s}' <<<"$sizes")
    vt=$(awk '$1==".vector_table"{print $2}' <<<"$sizes")
    ram=$(sed -n 's/^ram static_bytes=\([0-9]*\) stack_hwm_bytes=\([0-9]*\).*/\1 + \2/p' "$WORK/$name.out")
    echo "$name: code $code B (.text + .rodata; vector table $vt B), static + stack RAM ${ram:-?} B; $(grep '^policy-only' "$WORK/$name.out" || echo 'no policy-only line')"
    echo "$name: largest symbols (bytes, kind, name):"
    head -n 12 "$WORK/$name.syms" | sed 's/^/    /'
    echo "$code" >"$WORK/$name.code"
    grep -qx done "$WORK/$name.out"
}
if footprint deploy-f32 thumbv7em-none-eabihf mps2-an386 "$MODEL_F32" --no-default-features; then
    code=$(cat "$WORK/deploy-f32.code")
    read -r st hwm < <(sed -n 's/^ram static_bytes=\([0-9]*\) stack_hwm_bytes=\([0-9]*\).*/\1 \2/p' "$WORK/deploy-f32.out")
    if [ "$code" -le "$CODE_LIMIT" ]; then
        pass "deployable image (policy-only, f32): $code B of code <= $CODE_LIMIT"
    else
        fail "deployable image (policy-only, f32): $code B of code > $CODE_LIMIT"
    fi
    if [ $((st + hwm)) -le "$RAM_LIMIT" ]; then
        pass "deployable image RAM: $st static + $hwm stack = $((st + hwm)) B <= $RAM_LIMIT"
    else
        fail "deployable image RAM: $st static + $hwm stack = $((st + hwm)) B > $RAM_LIMIT"
    fi
else
    fail "deployable image (policy-only, f32) did not build or run (see $WORK/deploy-f32.out)"
fi
if footprint deploy-all thumbv7em-none-eabihf mps2-an386 "$MODEL_F32"; then
    a=$(grep -o 'action_hash=[0-9a-f]*' "$WORK/deploy-f32.out" || true)
    b=$(grep -o 'action_hash=[0-9a-f]*' "$WORK/deploy-all.out" || true)
    if [ -n "$a" ] && [ "$a" = "$b" ]; then
        pass "policy-only f32 image decides as the all-formats image ($a)"
    else
        fail "policy-only images disagree: f32-only '${a:-none}' vs all formats '${b:-none}'"
    fi
else
    fail "policy-only image with every format did not build or run"
fi
# The deployable image of a shared-basis (`svm-q`) model: f32 format 2 and
# 3 (`--features shared-basis`), measured with its largest symbols; its
# actions must be those of the all-formats image.
if footprint deploy-shared thumbv7em-none-eabihf mps2-an386 "$MODEL_SHARED" --no-default-features --features shared-basis; then
    code=$(cat "$WORK/deploy-shared.code")
    if [ "$code" -le "${SVRL_SHARED_CODE_LIMIT:-11264}" ]; then
        pass "deployable image (policy-only, f32, shared basis): $code B of code <= ${SVRL_SHARED_CODE_LIMIT:-11264}"
    else
        fail "deployable image (policy-only, f32, shared basis): $code B of code > ${SVRL_SHARED_CODE_LIMIT:-11264}"
    fi
else
    fail "deployable image (policy-only, f32, shared basis) did not build or run"
fi
footprint deploy-m4f-i16 thumbv7em-none-eabihf mps2-an386 "$MODEL_I16" --no-default-features --features int16 ||
    fail "policy-only int16 image (Cortex-M4F) did not build or run"
footprint deploy-m0-i16 thumbv6m-none-eabi microbit "$MODEL_I16" --no-default-features --features int16 ||
    fail "policy-only int16 image (Cortex-M0) did not build or run"

# --- 2c. defmt and the nRF52840-DK ------------------------------------------------
# The replay image reporting through defmt over semihosting, run under QEMU
# and decoded by `defmt-print` (installed if missing): its policy lines are
# compared with the host's below. Then the nRF52840-DK images (defmt over
# RTT, for `probe-rs run`): no board here, so everything up to the probe is
# checked: they build for its target and memory layout, hold the RTT control
# block and the defmt section, and fit its flash and RAM.
build m4f-defmt thumbv7em-none-eabihf "$MODEL_F32" --features defmt-semihosting || true
if ! command -v defmt-print >/dev/null; then
    cargo install defmt-print --version 1.2.0 --locked >"$WORK/defmt-print-install.log" 2>&1 ||
        tail -n 20 "$WORK/defmt-print-install.log"
fi
board_check() { # name elf: layout and symbols of an nRF52840-DK image
    local name=$1 elf=$2 syms sizes
    syms=$(llvm-nm "$elf")
    sizes=$(llvm-size -A "$elf")
    local stack reset rtt flash ram
    stack=$(awk '$3=="_stack_start"{print $1}' <<<"$syms")
    reset=$(awk '$3=="Reset"{print $1}' <<<"$syms")
    rtt=$(awk '$3=="_SEGGER_RTT"{print $1}' <<<"$syms")
    flash=$(awk '$1==".vector_table"||$1==".text"||$1==".rodata"||$1==".svrl_model"||$1==".data"{s+=$2} END{print s}' <<<"$sizes")
    ram=$(awk '$1==".data"||$1==".bss"||$1==".uninit"{s+=$2} END{print s}' <<<"$sizes")
    echo "$name: Reset at 0x$reset, stack top 0x$stack, _SEGGER_RTT at 0x$rtt, flash $flash B, static RAM $ram B, .defmt $(awk '$1==".defmt"{print $2}' <<<"$sizes") B"
    if [ "$stack" = 20040000 ] && [ -n "$rtt" ] && [ "$((16#$rtt))" -ge $((16#20000000)) ] &&
        [ "$((16#$reset))" -lt $((1024 * 1024)) ] && [ "$flash" -le $((1024 * 1024)) ] &&
        grep -q '^\.defmt ' <<<"$sizes"; then
        pass "$name: nRF52840 layout (1 MiB flash at 0, 256 KiB RAM at 0x2000_0000), RTT block and defmt section present"
    else
        fail "$name: not a valid nRF52840-DK image (see above)"
    fi
}
if build nrf52840dk thumbv7em-none-eabihf "$MODEL_F32" --no-default-features --features board-nrf52840dk,defmt-rtt; then
    board_check nrf52840dk "$WORK/nrf52840dk.elf"
fi
if build nrf52840dk-deploy thumbv7em-none-eabihf "$MODEL_F32" --no-default-features \
        --features board-nrf52840dk,defmt-rtt,policy-only; then
    board_check nrf52840dk-deploy "$WORK/nrf52840dk-deploy.elf"
    echo "nrf52840dk-deploy: code $(llvm-size -A "$WORK/nrf52840dk-deploy.elf" | awk '$1==".text"||$1==".rodata"{s+=$2} END{print s}') B (.text + .rodata, with defmt-rtt)"
fi

# --- 3. Host reference ----------------------------------------------------------
# The host side is firmware-sim itself (svrl-core only, the same `replay`):
# its text report ends with the firmware's own `policy=...` line.
host_reference() { # model [episodes] -> policy lines
    local policy
    for policy in epsilon-greedy greedy paper guarded; do
        cargo run --release --locked -q --manifest-path "$ROOT/Cargo.toml" -p firmware-sim -- \
            replay --model "$1" --seed "$SVRL_SEED" --episodes "${2:-$SVRL_EPISODES}" \
            --policy "$policy" | grep "^policy=$policy "
    done
}
for m in f32 i16 mc shared shared-i16; do
    model=$MODEL_F32 episodes=$SVRL_EPISODES
    [ "$m" = i16 ] && model=$MODEL_I16
    [ "$m" = mc ] && model=$MODEL_MC episodes=$EPISODES_MC
    [ "$m" = shared ] && model=$MODEL_SHARED
    [ "$m" = shared-i16 ] && model=$MODEL_SHARED_I16
    if host_reference "$model" "$episodes" >"$WORK/host-$m.out" 2>"$WORK/host-$m.err"; then
        echo "host reference ($m):"
        cat "$WORK/host-$m.out"
    else
        cat "$WORK/host-$m.err"
        fail "host reference replay ($m)"
    fi
done

# --- 4. Run on the emulated chips and compare ------------------------------------
# -icount shift=0,sleep=off: 1 instruction = 1 ns of virtual time and no
# host-time warps, so the decision-cost figures are instruction counts and
# the runs are deterministic (identical counts from run to run).
run_and_compare() { # name machine host-file
    local name=$1 machine=$2 host=$3 status policy
    [ -f "$WORK/$name.elf" ] || return 0
    set +e
    timeout 300 qemu-system-arm -machine "$machine" -nographic \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
        -kernel "$WORK/$name.elf" >"$WORK/$name.out" 2>&1
    status=$?
    set -e
    echo "$name on $machine:"
    cat "$WORK/$name.out"
    if [ "$status" -eq 0 ] && grep -qx 'done' "$WORK/$name.out"; then
        pass "$name ran under QEMU ($machine) and exited with success"
    else
        fail "$name under QEMU ($machine): exit status $status (124 = timeout)"
    fi
    for policy in epsilon-greedy greedy paper guarded; do
        local fw_line host_line
        fw_line=$(grep "^policy=$policy " "$WORK/$name.out" || true)
        host_line=$(grep "^policy=$policy " "$host" || true)
        if [ -n "$fw_line" ] && [ "$fw_line" = "$host_line" ]; then
            pass "parity $name $policy: ${fw_line##* } on chip and host"
        else
            fail "parity $name $policy: chip '${fw_line:-none}' vs host '${host_line:-none}'"
        fi
    done
}
run_and_compare m4f-f32 mps2-an386 "$WORK/host-f32.out"
if grep -q '^selftest kernel decisions=[1-9][0-9]* mismatches=0$' "$WORK/m4f-f32.out"; then
    pass "Cortex-M4F f32 kernel routine equals the portable kernel on the chip"
else
    fail "Cortex-M4F f32 kernel self-test: $(grep '^selftest' "$WORK/m4f-f32.out" || echo 'no line')"
fi
# The chip's decision cost: the f32 worst case per support vector (worst
# decision of the epsilon-greedy, greedy and paper replays over the model's
# support vectors, fixed costs included) at most SVRL_SV_LIMIT (40)
# instructions. The guarded replay visits other states (it does not loop
# where greedy does), so its worst decision is a different sample: it is
# printed, not held to the limits of these fixed replays.
sv_limit=${SVRL_SV_LIMIT:-40}
if [ -f "$WORK/m4f-f32.out" ]; then
    read -r svs worst < <(awk '/^svrl-firmware /{for(i=2;i<=NF;i++){split($i,kv,"="); if(kv[1]=="support_vectors")n=kv[2]}}
        /^cost / && $2 != "policy=guarded" {for(i=2;i<=NF;i++){split($i,kv,"="); if(kv[1]=="instr_max" && kv[2]>m)m=kv[2]}}
        END{print n+0, m+0}' "$WORK/m4f-f32.out")
    if [ "$svs" -gt 0 ] && [ "$worst" -le $((sv_limit * svs)) ]; then
        pass "Cortex-M4F f32 worst decision: $worst instructions for $svs SVs = $(awk -v w="$worst" -v n="$svs" 'BEGIN{printf "%.1f", w/n}') per SV <= $sv_limit"
    else
        fail "Cortex-M4F f32 worst decision: $worst instructions for $svs SVs exceeds $sv_limit per SV"
    fi
fi
# The defmt image: QEMU's stdout is defmt's binary stream; defmt-print
# turns it back into the same lines.
if [ -f "$WORK/m4f-defmt.elf" ]; then
    if command -v defmt-print >/dev/null; then
        set +e
        timeout 300 qemu-system-arm -machine mps2-an386 -nographic \
            -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
            -kernel "$WORK/m4f-defmt.elf" >"$WORK/m4f-defmt.bin" 2>"$WORK/m4f-defmt.err"
        status=$?
        defmt-print -e "$WORK/m4f-defmt.elf" --log-format '{s}' <"$WORK/m4f-defmt.bin" >"$WORK/m4f-defmt.out" 2>&1
        set -e
        echo "m4f-defmt on mps2-an386 (decoded by defmt-print):"
        cat "$WORK/m4f-defmt.out"
        for policy in epsilon-greedy greedy paper guarded; do
            fw_line=$(grep "^policy=$policy " "$WORK/m4f-defmt.out" || true)
            host_line=$(grep "^policy=$policy " "$WORK/host-f32.out" || true)
            if [ "$status" -eq 0 ] && [ -n "$fw_line" ] && [ "$fw_line" = "$host_line" ]; then
                pass "parity m4f-defmt $policy (defmt over semihosting, decoded): ${fw_line##* }"
            else
                fail "parity m4f-defmt $policy: exit $status, chip '${fw_line:-none}' vs host '${host_line:-none}'"
            fi
        done
    else
        fail "defmt-print is not installed and could not be installed (see $WORK/defmt-print-install.log)"
    fi
fi
run_and_compare m4f-i16 mps2-an386 "$WORK/host-i16.out"
run_and_compare m0-i16 microbit "$WORK/host-i16.out"
run_and_compare m4f-mc mps2-an386 "$WORK/host-mc.out"

# The shared-basis models: parity on both chips, the Thumb-2 shared routine
# against the portable loop on the chip, and the cost per distinct support
# vector (the firmware's `support_vectors=` counts distinct ones).
run_and_compare m4f-shared mps2-an386 "$WORK/host-shared.out"
run_and_compare m4f-shared-i16 mps2-an386 "$WORK/host-shared-i16.out"
run_and_compare m0-shared-i16 microbit "$WORK/host-shared-i16.out"
if grep -q 'layout=shared-basis' "$WORK/m4f-shared.out" 2>/dev/null &&
    grep -q '^selftest kernel decisions=[1-9][0-9]* mismatches=0$' "$WORK/m4f-shared.out"; then
    pass "Cortex-M4F shared-basis routine equals the portable loop on the chip"
else
    fail "Cortex-M4F shared-basis self-test: $(grep -E '^(svrl-firmware|selftest)' "$WORK/m4f-shared.out" 2>/dev/null | tr '\n' ' ' || echo 'no line')"
fi
per_distinct_sv() { # out-file -> "svs worst"
    awk '/^svrl-firmware /{for(i=2;i<=NF;i++){split($i,kv,"="); if(kv[1]=="support_vectors")n=kv[2]}}
        /^cost / && $2 != "policy=guarded" {for(i=2;i<=NF;i++){split($i,kv,"="); if(kv[1]=="instr_max" && kv[2]>m)m=kv[2]}}
        END{print n+0, m+0}' "$1"
}
for check in "m4f-shared ${SVRL_SHARED_SV_LIMIT:-55} Cortex-M4F f32" \
    "m0-shared-i16 ${SVRL_SHARED_M0_LIMIT:-130} Cortex-M0 int16"; do
    read -r name limit chip <<<"$check"
    [ -f "$WORK/$name.out" ] || continue
    read -r svs worst < <(per_distinct_sv "$WORK/$name.out")
    if [ "$svs" -gt 0 ] && [ "$worst" -le $((limit * svs)) ]; then
        pass "$chip shared basis worst decision: $worst instructions for $svs distinct SVs = $(awk -v w="$worst" -v n="$svs" 'BEGIN{printf "%.1f", w/n}') per SV <= $limit"
    else
        fail "$chip shared basis worst decision: $worst instructions for $svs distinct SVs exceeds $limit per SV"
    fi
done

finish
