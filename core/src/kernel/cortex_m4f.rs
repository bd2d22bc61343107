//! The Cortex-M4F (FPv4-SP, hard float) routines of the f32 kernel, in
//! Thumb-2 assembly: each performs exactly the IEEE operations of its
//! portable Rust counterpart in [`super`], in the same order, so it gives the
//! same bits (the firmware checks this on the chip).

use super::{EXP_POLY, EXP_UNDERFLOW, LN2_HI, LN2_LO, LOG2E, ROUND};

unsafe extern "C" {
    /// See the `global_asm!` below.
    pub(super) fn svrl_decision_dim4(
        rows: *const [f32; 5],
        n: usize,
        x: &[f32; 4],
        gamma: f32,
        bias: f32,
    ) -> f32;
}

// `decision_4_portable` in Thumb-2 with the FPv4-SP unit (AAPCS, hard
// float): r0 = rows (lane-major, 20 bytes each), r1 = n, r2 = x,
// s0 = gamma, s1 = bias; returns the decision value in s0.
// Per support vector: one `vldmia` (sv_0..3, coef), the distance, the
// exact-skip test, `exp_neg_in_range` operation by operation, one `vmla`
// into the lane; the body is written twice so that one loop test serves two
// rows: 37 instructions per row, 14 when skipped (plus one per row pair).
core::arch::global_asm!(
    ".syntax unified",
    ".thumb",
    ".fpu fpv4-sp-d16",
    ".section .text.svrl_decision_dim4,\"ax\",%progbits",
    ".global svrl_decision_dim4",
    ".type svrl_decision_dim4,%function",
    ".thumb_func",
    ".p2align 2",
    "svrl_decision_dim4:",
    "    push {{r4, r5, r6, lr}}",
    "    vpush {{s16-s31}}",
    // s16-s19 x, s20 gamma, s13 bias, s21 -87, s22 log2e, s23 ROUND,
    // s24 ln2_hi, s25 ln2_lo, s26-s31 the polynomial, s15 = 1.0,
    // r12 = 2^k's exponent bias.
    "    vldmia r2, {{s16-s19}}",
    "    vmov.f32 s20, s0",
    "    vmov.f32 s13, s1",
    "    adr r2, 9f",
    "    vldmia r2, {{s21-s31}}",
    "    vmov.f32 s15, #1.0",
    "    mov.w r12, #0x3f800000",
    // r5 = bytes of a short lane (q rows), r6 = long lanes left (n mod 8),
    // r4 = lanes left; s14 = +0, the first lane's sum.
    "    lsrs r5, r1, #3",
    "    add.w r5, r5, r5, lsl #2",
    "    lsls r5, r5, #2",
    "    and r6, r1, #7",
    "    movs r4, #8",
    "    movs r2, #0",
    "    vmov s14, r2",
    "3:",
    // this lane's end r1 = r0 + r5, plus one row while long lanes are left
    "    add.w r1, r0, r5",
    "    subs r6, #1",
    "    it pl",
    "    addpl r1, #20",
    // rows come in pairs (two copies of the body, one loop test); an odd
    // count starts at the second copy (20·m bytes: bit 2 is m's parity)
    "    subs r2, r1, r0",
    "    beq 4f",
    "    tst r2, #4",
    "    bne 5f",
    "1:",
    "    vldmia r0!, {{s0-s4}}",
    // d_j = x_j - sv_j; d2 = ((d0² + d1²) + d2²) + d3²
    "    vsub.f32 s0, s16, s0",
    "    vsub.f32 s1, s17, s1",
    "    vsub.f32 s2, s18, s2",
    "    vsub.f32 s3, s19, s3",
    "    vmul.f32 s5, s0, s0",
    "    vmla.f32 s5, s1, s1",
    "    vmla.f32 s5, s2, s2",
    "    vmla.f32 s5, s3, s3",
    // a = -(gamma·d2); skip when a < -87 (exact, see add_term)
    "    vnmul.f32 s6, s5, s20",
    "    vcmp.f32 s6, s21",
    "    vmrs APSR_nzcv, fpscr",
    "    bmi 5f",
    // t = a·log2e + ROUND; k = t - ROUND; r = (a - k·hi) - k·lo
    "    vmov.f32 s7, s23",
    "    vmla.f32 s7, s6, s22",
    "    vsub.f32 s8, s7, s23",
    "    vmls.f32 s6, s8, s24",
    "    vmls.f32 s6, s8, s25",
    // p = ((((c0·r + c1)·r + c2)·r + c3)·r + c4)·r + c5
    "    vmov.f32 s9, s27",
    "    vmla.f32 s9, s26, s6",
    "    vmov.f32 s10, s28",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s29",
    "    vmla.f32 s9, s10, s6",
    "    vmov.f32 s10, s30",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s31",
    "    vmla.f32 s9, s10, s6",
    // y = p·(r·r) + r + 1
    "    vmul.f32 s10, s6, s6",
    "    vmla.f32 s6, s9, s10",
    "    vadd.f32 s6, s6, s15",
    // 2^k from t's bits: (t << 23) + 0x3f800000
    "    vmov r2, s7",
    "    add.w r2, r12, r2, lsl #23",
    "    vmov s7, r2",
    "    vmul.f32 s6, s6, s7",
    // lane += coef · e
    "    vmla.f32 s14, s4, s6",
    "5:",
    "    vldmia r0!, {{s0-s4}}",
    // d_j = x_j - sv_j; d2 = ((d0² + d1²) + d2²) + d3²
    "    vsub.f32 s0, s16, s0",
    "    vsub.f32 s1, s17, s1",
    "    vsub.f32 s2, s18, s2",
    "    vsub.f32 s3, s19, s3",
    "    vmul.f32 s5, s0, s0",
    "    vmla.f32 s5, s1, s1",
    "    vmla.f32 s5, s2, s2",
    "    vmla.f32 s5, s3, s3",
    // a = -(gamma·d2); skip when a < -87 (exact, see add_term)
    "    vnmul.f32 s6, s5, s20",
    "    vcmp.f32 s6, s21",
    "    vmrs APSR_nzcv, fpscr",
    "    bmi 2f",
    // t = a·log2e + ROUND; k = t - ROUND; r = (a - k·hi) - k·lo
    "    vmov.f32 s7, s23",
    "    vmla.f32 s7, s6, s22",
    "    vsub.f32 s8, s7, s23",
    "    vmls.f32 s6, s8, s24",
    "    vmls.f32 s6, s8, s25",
    // p = ((((c0·r + c1)·r + c2)·r + c3)·r + c4)·r + c5
    "    vmov.f32 s9, s27",
    "    vmla.f32 s9, s26, s6",
    "    vmov.f32 s10, s28",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s29",
    "    vmla.f32 s9, s10, s6",
    "    vmov.f32 s10, s30",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s31",
    "    vmla.f32 s9, s10, s6",
    // y = p·(r·r) + r + 1
    "    vmul.f32 s10, s6, s6",
    "    vmla.f32 s6, s9, s10",
    "    vadd.f32 s6, s6, s15",
    // 2^k from t's bits: (t << 23) + 0x3f800000
    "    vmov r2, s7",
    "    add.w r2, r12, r2, lsl #23",
    "    vmov s7, r2",
    "    vmul.f32 s6, s6, s7",
    // lane += coef · e
    "    vmla.f32 s14, s4, s6",
    "2:",
    "    cmp r0, r1",
    "    bne 1b",
    "4:",
    // keep the lane's sum; the next lane starts at +0 (s − s for finite s)
    "    vpush {{s14}}",
    "    vsub.f32 s14, s14, s14",
    "    subs r4, #1",
    "    bne 3b",
    // s7 = lane 0, …, s0 = lane 7 (pushed in order, popped lowest first);
    // (((l0+l1) + (l2+l3)) + ((l4+l5) + (l6+l7))) + bias
    "    vpop {{s0-s7}}",
    "    vadd.f32 s8, s7, s6",
    "    vadd.f32 s9, s5, s4",
    "    vadd.f32 s10, s3, s2",
    "    vadd.f32 s11, s1, s0",
    "    vadd.f32 s8, s8, s9",
    "    vadd.f32 s10, s10, s11",
    "    vadd.f32 s0, s8, s10",
    "    vadd.f32 s0, s0, s13",
    "    vpop {{s16-s31}}",
    "    pop {{r4, r5, r6, pc}}",
    ".p2align 2",
    "9:",
    ".word {underflow}",
    ".word {log2e}",
    ".word {round}",
    ".word {ln2_hi}",
    ".word {ln2_lo}",
    ".word {c0}",
    ".word {c1}",
    ".word {c2}",
    ".word {c3}",
    ".word {c4}",
    ".word {c5}",
    ".size svrl_decision_dim4, . - svrl_decision_dim4",
    underflow = const EXP_UNDERFLOW.to_bits(),
    log2e = const LOG2E.to_bits(),
    round = const ROUND.to_bits(),
    ln2_hi = const LN2_HI.to_bits(),
    ln2_lo = const LN2_LO.to_bits(),
    c0 = const EXP_POLY[0].to_bits(),
    c1 = const EXP_POLY[1].to_bits(),
    c2 = const EXP_POLY[2].to_bits(),
    c3 = const EXP_POLY[3].to_bits(),
    c4 = const EXP_POLY[4].to_bits(),
    c5 = const EXP_POLY[5].to_bits(),
);

unsafe extern "C" {
    /// See the second `global_asm!` below.
    pub(super) fn svrl_shared_lane_dim4_a4(
        rows: *const [f32; 8],
        n: usize,
        x: &[f32; 4],
        out: &mut [f32; 4],
        gamma: f32,
    );
}

// One lane of the shared-basis portable loop (`lane_sums_4_portable` in
// `shared`) for dimension 4 and 4 actions, in Thumb-2 with the FPv4-SP unit
// (AAPCS, hard float): r0 = the lane's rows (32 bytes each: sv_0..3,
// coef_0..3), r1 = their count, r2 = x, r3 = the four lane sums out,
// s0 = gamma. Per row: the distance, the exact-skip test and
// `exp_neg_in_range` as in `svrl_decision_dim4`, computed once, then one
// `vldmia` of the four coefficients and four `vmla` (non-fused: the product
// is rounded, then the sum, like `acc_k += c * e`): 42 instructions per row,
// 16 when skipped.
core::arch::global_asm!(
    ".syntax unified",
    ".thumb",
    ".fpu fpv4-sp-d16",
    ".section .text.svrl_shared_lane_dim4_a4,\"ax\",%progbits",
    ".global svrl_shared_lane_dim4_a4",
    ".type svrl_shared_lane_dim4_a4,%function",
    ".thumb_func",
    ".p2align 2",
    "svrl_shared_lane_dim4_a4:",
    "    vpush {{s16-s31}}",
    // s16-s19 x, s20 gamma, s21 -87, s22 log2e, s23 ROUND, s24 ln2_hi,
    // s25 ln2_lo, s26-s31 the polynomial, s15 = 1.0, r12 = 2^k's exponent
    // bias; s11-s14 the four sums, from +0.
    "    vldmia r2, {{s16-s19}}",
    "    vmov.f32 s20, s0",
    "    adr r2, 9f",
    "    vldmia r2, {{s21-s31}}",
    "    vmov.f32 s15, #1.0",
    "    mov.w r12, #0x3f800000",
    "    movs r2, #0",
    "    vmov s11, r2",
    "    vmov s12, r2",
    "    vmov s13, r2",
    "    vmov s14, r2",
    // r1 = end of the rows
    "    add.w r1, r0, r1, lsl #5",
    "    cmp r0, r1",
    "    beq 4f",
    "1:",
    "    vldmia r0!, {{s0-s3}}",
    // d_j = x_j - sv_j; d2 = ((d0² + d1²) + d2²) + d3²
    "    vsub.f32 s0, s16, s0",
    "    vsub.f32 s1, s17, s1",
    "    vsub.f32 s2, s18, s2",
    "    vsub.f32 s3, s19, s3",
    "    vmul.f32 s5, s0, s0",
    "    vmla.f32 s5, s1, s1",
    "    vmla.f32 s5, s2, s2",
    "    vmla.f32 s5, s3, s3",
    // a = -(gamma·d2); skip the row when a < -87 (exact, see add_term)
    "    vnmul.f32 s6, s5, s20",
    "    vcmp.f32 s6, s21",
    "    vmrs APSR_nzcv, fpscr",
    "    bmi 5f",
    // t = a·log2e + ROUND; k = t - ROUND; r = (a - k·hi) - k·lo
    "    vmov.f32 s7, s23",
    "    vmla.f32 s7, s6, s22",
    "    vsub.f32 s8, s7, s23",
    "    vmls.f32 s6, s8, s24",
    "    vmls.f32 s6, s8, s25",
    // p = ((((c0·r + c1)·r + c2)·r + c3)·r + c4)·r + c5
    "    vmov.f32 s9, s27",
    "    vmla.f32 s9, s26, s6",
    "    vmov.f32 s10, s28",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s29",
    "    vmla.f32 s9, s10, s6",
    "    vmov.f32 s10, s30",
    "    vmla.f32 s10, s9, s6",
    "    vmov.f32 s9, s31",
    "    vmla.f32 s9, s10, s6",
    // y = p·(r·r) + r + 1
    "    vmul.f32 s10, s6, s6",
    "    vmla.f32 s6, s9, s10",
    "    vadd.f32 s6, s6, s15",
    // 2^k from t's bits: (t << 23) + 0x3f800000
    "    vmov r2, s7",
    "    add.w r2, r12, r2, lsl #23",
    "    vmov s7, r2",
    "    vmul.f32 s6, s6, s7",
    // sum_k += coef_k · e, for the four actions
    "    vldmia r0!, {{s0-s3}}",
    "    vmla.f32 s11, s0, s6",
    "    vmla.f32 s12, s1, s6",
    "    vmla.f32 s13, s2, s6",
    "    vmla.f32 s14, s3, s6",
    "    cmp r0, r1",
    "    bne 1b",
    "    b 4f",
    "5:",
    // skipped: step over the coefficients
    "    adds r0, #16",
    "    cmp r0, r1",
    "    bne 1b",
    "4:",
    "    vstmia r3, {{s11-s14}}",
    "    vpop {{s16-s31}}",
    "    bx lr",
    ".p2align 2",
    "9:",
    ".word {underflow}",
    ".word {log2e}",
    ".word {round}",
    ".word {ln2_hi}",
    ".word {ln2_lo}",
    ".word {c0}",
    ".word {c1}",
    ".word {c2}",
    ".word {c3}",
    ".word {c4}",
    ".word {c5}",
    ".size svrl_shared_lane_dim4_a4, . - svrl_shared_lane_dim4_a4",
    underflow = const EXP_UNDERFLOW.to_bits(),
    log2e = const LOG2E.to_bits(),
    round = const ROUND.to_bits(),
    ln2_hi = const LN2_HI.to_bits(),
    ln2_lo = const LN2_LO.to_bits(),
    c0 = const EXP_POLY[0].to_bits(),
    c1 = const EXP_POLY[1].to_bits(),
    c2 = const EXP_POLY[2].to_bits(),
    c3 = const EXP_POLY[3].to_bits(),
    c4 = const EXP_POLY[4].to_bits(),
    c5 = const EXP_POLY[5].to_bits(),
);
