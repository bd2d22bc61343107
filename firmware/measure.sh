#!/usr/bin/env bash
# Measures the firmware's decision cost on the emulated Cortex-M4 for
# synthetic models of 100, 1000 and 4000 support vectors (SVs), plus its
# footprint: builds one image per model, runs each under QEMU with
# `-icount shift=0,sleep=off` (1 instruction = 1 ns; the FPGAIO counter ticks once per
# 40 instructions) and prints a table. Models and logs go to $OUT
# (default: a fresh temp dir). Env: PROFILE (release | release-o3, default
# release), EPISODES (default 2), SIZES (default "100 1000 4000").
set -euo pipefail
cd "$(dirname "$0")"
PROFILE=${PROFILE:-release}
EPISODES=${EPISODES:-2}
SIZES=${SIZES:-100 1000 4000}
OUT=${OUT:-$(mktemp -d -t svrl-cost.XXXXXX)}
mkdir -p "$OUT"
TARGET=thumbv7em-none-eabihf
qemu() {
    timeout 600 qemu-system-arm -machine mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0,sleep=off -kernel "$1" >"$2" 2>&1
}
(cd tools && cargo build --release -q)
echo "profile=$PROFILE episodes=$EPISODES out=$OUT"
printf '%-6s %-8s %-10s %-10s %-10s %-12s %-12s %-10s %s\n' SVs policy decisions instr_mean instr_max text+rodata model stack_hwm parity
for n in $SIZES; do
    model="$OUT/model-$n.bin"
    (cd tools && cargo run --release -q --bin gen-model -- --svs "$n" --seed 7 --out "$model") >/dev/null
    SVRL_MODEL="$model" SVRL_SEED=1 SVRL_EPISODES="$EPISODES" cargo build -q --profile "$PROFILE"
    elf="$OUT/svrl-firmware-$n.elf"
    cp "target/$TARGET/$PROFILE/svrl-firmware" "$elf"
    qemu "$elf" "$OUT/run-$n.log" || { echo "run failed for $n SVs:"; cat "$OUT/run-$n.log"; exit 1; }
    # Bit-for-bit parity with the host (firmware-sim) for this model too.
    # (From the root: firmware/.cargo/config.toml would build it for the chip.)
    for policy in greedy paper; do
        (cd .. && cargo run --release --locked -q -p firmware-sim -- replay --model "$model" \
            --seed 1 --episodes "$EPISODES" --policy "$policy") | grep "^policy=$policy "
    done >"$OUT/host-$n.log"
    if ! diff <(grep '^policy=' "$OUT/run-$n.log") "$OUT/host-$n.log" >/dev/null; then
        echo "PARITY FAILED for $n SVs:"; grep '^policy=' "$OUT/run-$n.log"; cat "$OUT/host-$n.log"; exit 1
    fi
    sizes=$(llvm-size -A "$elf")
    code=$(awk '$1==".text"||$1==".rodata"{s+=$2} END{print s}' <<<"$sizes")
    msize=$(awk '$1==".svrl_model"{print $2}' <<<"$sizes")
    hwm=$(sed -n 's/.*stack_hwm_bytes=\([0-9]*\).*/\1/p' "$OUT/run-$n.log")
    while read -r _ pol dec _ _ mean max; do
        printf '%-6s %-8s %-10s %-10s %-10s %-12s %-12s %-10s %s\n' "$n" "${pol#policy=}" "${dec#decisions=}" \
            "${mean#instr_mean=}" "${max#instr_max=}" "$code" "$msize" "$hwm" ok
    done < <(grep '^cost ' "$OUT/run-$n.log")
done | tee "$OUT/table.txt"
# Per-SV slope between the two largest models (greedy: every decision
# evaluates every SV of every action, with no random branch).
read -r -a sz <<<"$SIZES"
if [ "${#sz[@]}" -ge 2 ]; then
    a=${sz[-2]}; b=${sz[-1]}
    ma=$(awk -v n="$a" '$1==n && $2=="greedy"{print $4}' "$OUT/table.txt")
    mb=$(awk -v n="$b" '$1==n && $2=="greedy"{print $4}' "$OUT/table.txt")
    awk -v a="$a" -v b="$b" -v ma="$ma" -v mb="$mb" 'BEGIN{
        s=(mb-ma)/(b-a); printf "per-SV (greedy, slope %s..%s SVs): %.2f instructions; fixed part: %.0f instructions\n", a, b, s, ma-s*a }'
fi
