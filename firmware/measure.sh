#!/usr/bin/env bash
# Measures the firmware's decision cost and footprint on the emulated chips:
# for each model file, builds the image for the Cortex-M4F (mps2-an386) and,
# for an int16 model (or with M0_F32=1 also for f32), for the Cortex-M0
# (microbit), runs it under QEMU with `-icount shift=0,sleep=off` (1
# instruction = 1 ns; the counters tick every 40 / 62.5 instructions), checks
# its `policy=` lines against `firmware-sim replay` (bit-for-bit parity) and prints a
# table: instructions per decision and per support vector (mean and worst
# over the replays of all three rules), code (.text + .rodata), model bytes and
# stack high-water mark.
#
# Env: MODELS (model files; default: a 0-SV model for the fixed cost, the
# committed default models, and synthetic f32 models of 1000 and 4000 SVs
# for the per-SV slope), EPISODES (default 2), PROFILE (release |
# release-o3), M0_F32 (1: also run f32 models on the Cortex-M0, soft float,
# slow), OUT (default: a fresh temp dir for models, images and logs).
set -euo pipefail
cd "$(dirname "$0")"
FW=$PWD
PROFILE=${PROFILE:-release}
EPISODES=${EPISODES:-2}
OUT=${OUT:-$(mktemp -d -t svrl-cost.XXXXXX)}
mkdir -p "$OUT"
(cd tools && cargo build --release -q)
TOOLS=tools/target/x86_64-unknown-linux-gnu/release
if [ ! -x "$TOOLS/gen-model" ]; then TOOLS=tools/target/release; fi
if [ -z "${MODELS:-}" ]; then
    MODELS="$OUT/synthetic-0.bin $FW/models/default.bin $FW/models/default-i16.bin"
    "$TOOLS/gen-model" --svs 0 --out "$OUT/synthetic-0.bin" >/dev/null
    for n in 1000 4000; do
        "$TOOLS/gen-model" --svs "$n" --seed 7 --out "$OUT/synthetic-$n.bin" >/dev/null
        MODELS="$MODELS $OUT/synthetic-$n.bin"
    done
fi
echo "profile=$PROFILE episodes=$EPISODES out=$OUT"
printf '%-22s %-4s %-5s %6s %9s %9s %8s %8s %7s %7s %6s %s\n' model enc chip SVs instr_mean instr_max \
    sv_mean sv_max code model stack parity
for model in $MODELS; do
    name=$(basename "$model" .bin)
    # The host reference is firmware-sim (from the root: firmware/.cargo/config.toml
    # would build it for the chip); its report ends with the firmware's own line.
    # The firmware's order: the recommended rule, greedy, the paper's.
    for policy in epsilon-greedy greedy paper; do
        (cd .. && cargo run --release --locked -q -p firmware-sim -- replay --model "$model" \
            --seed 1 --episodes "$EPISODES" --policy "$policy") | grep "^policy=$policy "
    done >"$OUT/host-$name.log"
    chips="m4f"
    if [ "$(head -c 6 "$model" | tail -c 2 | od -An -tu2 | tr -d ' ')" = 2 ] &&
        [ "$(dd if="$model" bs=1 skip=18 count=1 2>/dev/null | od -An -tu1 | tr -d ' ')" = 1 ]; then
        enc=i16
        chips="m4f m0"
    else
        enc=f32
        [ "${M0_F32:-0}" = 1 ] && chips="m4f m0"
    fi
    for chip in $chips; do
        if [ "$chip" = m4f ]; then
            target=thumbv7em-none-eabihf machine=mps2-an386
        else
            target=thumbv6m-none-eabi machine=microbit
        fi
        SVRL_MODEL="$model" SVRL_SEED=1 SVRL_EPISODES="$EPISODES" \
            cargo build -q --profile "$PROFILE" --target "$target" --target-dir "$OUT/target-$chip"
        elf="$OUT/$name-$chip.elf"
        cp "$OUT/target-$chip/$target/$PROFILE/svrl-firmware" "$elf"
        log="$OUT/run-$name-$chip.log"
        timeout 3000 qemu-system-arm -machine "$machine" -nographic \
            -semihosting-config enable=on,target=native -icount shift=0,sleep=off \
            -kernel "$elf" >"$log" 2>&1 || { echo "run failed: $name on $chip"; cat "$log"; exit 1; }
        parity=ok
        diff <(grep '^policy=' "$log") "$OUT/host-$name.log" >/dev/null || parity=FAILED
        sizes=$(llvm-size -A "$elf")
        code=$(awk '$1==".text"||$1==".rodata"{s+=$2} END{print s}' <<<"$sizes")
        msize=$(awk '$1==".svrl_model"{print $2}' <<<"$sizes")
        hwm=$(sed -n 's/.*stack_hwm_bytes=\([0-9]*\).*/\1/p' "$log")
        svs=$(sed -n 's/.* support_vectors=\([0-9]*\) .*/\1/p' "$log")
        # mean over every policy's decisions, worst over all
        read -r mean max < <(awk '/^cost /{for(i=2;i<=NF;i++){split($i,kv,"="); v[kv[1]]=kv[2]}
            d+=v["decisions"]; s+=v["instr_mean"]*v["decisions"]; if(v["instr_max"]>m)m=v["instr_max"]}
            END{printf "%d %d\n", s/d, m}' "$log")
        awk -v n="$name" -v e="$enc" -v c="$chip" -v svs="$svs" -v mean="$mean" -v max="$max" \
            -v code="$code" -v ms="$msize" -v hwm="$hwm" -v p="$parity" 'BEGIN{
            if (svs > 0) { a=sprintf("%.1f", mean/svs); b=sprintf("%.1f", max/svs) } else { a="-"; b="-" }
            printf "%-22s %-4s %-5s %6d %9d %9d %8s %8s %7d %7d %6d %s\n", n, e, c, svs, mean, max, a, b, code, ms, hwm, p }'
        [ "$parity" = ok ] || { echo "PARITY FAILED for $name on $chip"; exit 1; }
    done
done | tee "$OUT/table.txt"
# Per-SV slope (worst decision) between the two largest synthetic models.
awk '$1 ~ /^synthetic-[1-9]/ && $3 == "m4f" {n[++k]=$4; m[k]=$6}
    END{ if (k >= 2) { s=(m[k]-m[k-1])/(n[k]-n[k-1]);
        printf "per-SV slope, worst decision, %d..%d SVs (m4f f32): %.2f instructions; fixed part %.0f\n", n[k-1], n[k], s, m[k]-s*n[k] } }' \
    "$OUT/table.txt"
