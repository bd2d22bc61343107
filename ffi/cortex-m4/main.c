/*
 * C test image of the svrl C API on a Cortex-M4F (QEMU mps2-an386), linked
 * against the thumbv7em-none-eabihf libsvrl_ffi.a. Built and run by
 * .ci/c-api-qemu.sh.
 *
 * The model comes from `trainer export --format c-array` (svrl_model_data.h)
 * and the observations of real episodes from `svrl-ffi`'s observations_c
 * example (svrl_observations.h). The program decides on every observation,
 * greedy and with the paper's rule from one generator seeded with
 * SVRL_SEED, and prints over semihosting
 *
 *     policy=greedy rows=N action_hash=HHHHHHHHHHHHHHHH
 *     policy=paper seed=S rows=N action_hash=HHHHHHHHHHHHHHHH
 *
 * which must equal `firmware-sim replay --observations` (its `action_hash`)
 * for the same model and observations. It also runs the API's error paths
 * on the chip, and reports the decision cost (under `-icount shift=0`, one
 * FPGAIO counter tick is 40 instructions) and the stack high-water mark.
 * Exits QEMU with status 0 on success, 1 on any failure.
 */
#include <stdint.h>
#include <string.h>

#include "svrl.h"
#include "svrl_model_data.h"
#include "svrl_observations.h"

#ifndef SVRL_SEED
#define SVRL_SEED 1
#endif

uint32_t svrl_test_stack_high_water(void);

/* --- Semihosting (ARM's bkpt 0xAB convention) ---------------------------- */

static uint32_t semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm("r0") = op;
    register const void *r1 __asm("r1") = arg;
    __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void svrl_test_exit(int ok) {
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (QEMU exit status 0) or
     * ADP_Stopped_RunTimeErrorUnknown (status 1). */
    semihost(0x18, (const void *)(uintptr_t)(ok ? 0x20026u : 0x20023u));
    for (;;) {
    }
}

static char line[160];
static unsigned pos;

static void put(const char *s) {
    while (*s && pos < sizeof line - 2) line[pos++] = *s++;
}
static void put_u32(uint32_t v) {
    char buf[11];
    int i = 10;
    buf[i] = 0;
    do {
        buf[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    put(buf + i);
}
static void put_hex64(uint64_t v) {
    char buf[17];
    for (int i = 15; i >= 0; i--) {
        buf[i] = "0123456789abcdef"[v & 0xf];
        v >>= 4;
    }
    buf[16] = 0;
    put(buf);
}
static void end_line(void) {
    line[pos++] = '\n';
    line[pos] = 0;
    semihost(0x04, line); /* SYS_WRITE0 */
    pos = 0;
}

/* --- The checks -------------------------------------------------------- */

/* The MPS2 FPGAIO free-running counter (25 MHz). */
#define COUNTER (*(volatile uint32_t *)0x40028018u)

static uint64_t fnv1a(uint64_t h, uint32_t action) {
    h ^= (uint64_t)(action & 0xffu);
    return h * UINT64_C(0x100000001b3);
}
#define FNV_OFFSET UINT64_C(0xcbf29ce484222325)

static svrl_model model;  /* zeroed: not loaded */
static uint8_t corrupt[SVRL_MODEL_DATA_LEN];
static int failures;

static void expect(const char *what, svrl_status got, svrl_status want) {
    if (got != want) {
        put("FAILED: ");
        put(what);
        put(" status=");
        put_u32((uint32_t)got);
        put(" expected=");
        put_u32((uint32_t)want);
        end_line();
        failures++;
    }
}

static void observation(uint32_t row, float x[4]) {
    memcpy(x, svrl_observations_bits[row], 4 * sizeof(float));
}

int main(void) {
    svrl_status s = svrl_model_load(&model, svrl_model_data, svrl_model_data_len);
    svrl_model_info info = {0};
    if (s == SVRL_OK) s = svrl_model_get_info(&model, &info);
    put("svrl-ffi-c model_status=");
    put_u32((uint32_t)s);
    put(" model_bytes=");
    put_u32((uint32_t)svrl_model_data_len);
    put(" support_vectors=");
    put_u32(info.n_support_vectors);
    put(" actions=");
    put_u32(info.n_actions);
    put(" rows=");
    put_u32(SVRL_OBSERVATIONS_ROWS);
    end_line();
    if (s != SVRL_OK) {
        put("error: ");
        put(svrl_status_message(s));
        end_line();
        return 1;
    }

    const svrl_policy greedy = {SVRL_POLICY_GREEDY, 0.0f};
    const svrl_policy paper = {SVRL_POLICY_PAPER, 0.3f};
    svrl_rng rng = {{0}};
    expect("rng_seed", svrl_rng_seed(&rng, SVRL_SEED), SVRL_OK);
    uint64_t h_greedy = FNV_OFFSET, h_paper = FNV_OFFSET;
    uint64_t ticks = 0;
    uint32_t ticks_max = 0;
    for (uint32_t r = 0; r < SVRL_OBSERVATIONS_ROWS; r++) {
        float x[4], g[SVRL_MAX_ACTIONS];
        uint32_t a;
        observation(r, x);
        uint32_t t0 = COUNTER;
        s = svrl_decide(&model, x, 4, greedy, NULL, &a, g, SVRL_MAX_ACTIONS);
        uint32_t dt = COUNTER - t0;
        ticks += dt;
        if (dt > ticks_max) ticks_max = dt;
        expect("greedy", s, SVRL_OK);
        h_greedy = fnv1a(h_greedy, a);
        s = svrl_decide(&model, x, 4, paper, &rng, &a, NULL, 0);
        expect("paper", s, SVRL_OK);
        h_paper = fnv1a(h_paper, a);
    }
    put("policy=greedy rows=");
    put_u32(SVRL_OBSERVATIONS_ROWS);
    put(" action_hash=");
    put_hex64(h_greedy);
    end_line();
    put("policy=paper seed=");
    put_u32(SVRL_SEED);
    put(" rows=");
    put_u32(SVRL_OBSERVATIONS_ROWS);
    put(" action_hash=");
    put_hex64(h_paper);
    end_line();
    put("cost decisions=");
    put_u32(SVRL_OBSERVATIONS_ROWS);
    put(" instr_mean=");
    put_u32((uint32_t)(ticks * 40u / SVRL_OBSERVATIONS_ROWS));
    put(" instr_max=");
    put_u32(ticks_max * 40u);
    end_line();

    /* Error paths on the chip. */
    {
        float x[5], bad[4];
        uint32_t a = 0;
        float g[SVRL_MAX_ACTIONS];
        static union {
            float f[6];
            uint8_t raw[24];
        } shifted;
        static svrl_model unloaded;
        observation(0, x);
        memcpy(bad, x, sizeof bad);
        uint32_t nan_bits = 0x7fc00000u;
        memcpy(&bad[2], &nan_bits, sizeof nan_bits);
        expect("nan", svrl_decide(&model, bad, 4, greedy, NULL, &a, g, 8),
               SVRL_ERR_OBSERVATION_NOT_FINITE);
        bad[2] = 2.0e6f;
        expect("out_of_range", svrl_decide(&model, bad, 4, greedy, NULL, &a, g, 8),
               SVRL_ERR_OBSERVATION_OUT_OF_RANGE);
        expect("length", svrl_decide(&model, x, 5, greedy, NULL, &a, g, 8),
               SVRL_ERR_OBSERVATION_LENGTH);
        memcpy(shifted.raw + 1, x, 4 * sizeof(float));
        expect("misaligned",
               svrl_decide(&model, (const float *)(const void *)(shifted.raw + 1), 4, greedy, NULL,
                           &a, g, 8),
               SVRL_ERR_MISALIGNED);
        expect("short_values", svrl_decide(&model, x, 4, greedy, NULL, &a, g, 2),
               SVRL_ERR_BUFFER_TOO_SMALL);
        expect("null", svrl_decide(&model, NULL, 4, greedy, NULL, &a, g, 8),
               SVRL_ERR_NULL_POINTER);
        expect("unloaded", svrl_decide(&unloaded, x, 4, greedy, NULL, &a, g, 8),
               SVRL_ERR_NOT_LOADED);
        memcpy(corrupt, svrl_model_data, sizeof corrupt);
        corrupt[sizeof corrupt - 1] ^= 1;
        expect("crc", svrl_model_load(&unloaded, corrupt, sizeof corrupt),
               SVRL_ERR_MODEL_CRC_MISMATCH);
        expect("truncated", svrl_model_load(&unloaded, svrl_model_data, svrl_model_data_len - 1),
               SVRL_ERR_MODEL_LENGTH_MISMATCH);
        put("errors checked=9 failed=");
        put_u32((uint32_t)failures);
        end_line();
    }

    put("ram stack_hwm_bytes=");
    put_u32(svrl_test_stack_high_water());
    put(" handle_bytes=");
    put_u32((uint32_t)sizeof(svrl_model));
    end_line();
    put(failures ? "FAILED" : "done");
    end_line();
    return failures ? 1 : 0;
}
