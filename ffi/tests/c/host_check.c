/*
 * Host test program of the svrl C API, built and run by ffi/tests/c_api.rs.
 *
 *     host_check MODEL OBSERVATIONS SEED [CORRUPT_MODEL...]
 *
 * MODEL is a model file, OBSERVATIONS raw little-endian floats (rows of the
 * model's dimension), SEED the seed of the random rules (the paper's and
 * epsilon-greedy, one generator each). Prints, one per line:
 *
 *     info dim=D n_actions=N n_sv=S version=V
 *     row I greedy=A g=XXXXXXXX,... paper=A epsilon-greedy=A   (g: float bits in hex)
 *     hash rows=R greedy=H paper=H epsilon-greedy=H            (H: 16 hex digits)
 *     load FILE status=S
 *     case NAME status=S untouched=U              (U: outputs left as they were)
 *     message S TEXT
 *     done
 *
 * The Rust test compares every line with svrl-core's own answers.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svrl.h"

/* FNV-1a 64 over action indices, one byte each: svrl's action hash. */
static uint64_t fnv1a(uint64_t h, uint32_t action) {
    h ^= (uint64_t)(action & 0xffu);
    return h * UINT64_C(0x100000001b3);
}
#define FNV_OFFSET UINT64_C(0xcbf29ce484222325)

static uint8_t *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", path);
        exit(2);
    }
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            cap *= 2;
            buf = realloc(buf, cap);
        }
    }
    fclose(f);
    if (!buf) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    *len = n;
    return buf;
}

static uint32_t bits(float v) {
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

static const svrl_policy GREEDY = {SVRL_POLICY_GREEDY, 0.0f};
static const svrl_policy PAPER = {SVRL_POLICY_PAPER, 0.3f};
/* The recommended deploy rule. */
static const svrl_policy EPS_GREEDY = {SVRL_POLICY_EPSILON_GREEDY, SVRL_RECOMMENDED_EPSILON};

/* Calls svrl_decide with sentinel outputs and reports the status and
 * whether the outputs (and the generator) were left untouched. */
static void decide_case(const char *name, const svrl_model *model, const float *obs,
                        size_t obs_len, svrl_policy policy, svrl_rng *rng, uint32_t *action,
                        float *values, size_t values_len) {
    uint32_t action_before = action ? *action : 0;
    float values_before[SVRL_MAX_ACTIONS];
    size_t nv = values && values_len <= SVRL_MAX_ACTIONS ? values_len : 0;
    if (nv) memcpy(values_before, values, nv * sizeof(float));
    svrl_rng rng_before;
    if (rng) memcpy(&rng_before, rng, sizeof rng_before);
    svrl_status s = svrl_decide(model, obs, obs_len, policy, rng, action, values, values_len);
    int untouched = (!action || *action == action_before) &&
                    (!nv || memcmp(values, values_before, nv * sizeof(float)) == 0) &&
                    (!rng || memcmp(rng, &rng_before, sizeof rng_before) == 0);
    printf("case %s status=%d untouched=%d\n", name, (int)s, untouched);
}

int main(int argc, char **argv) {
    if (argc < 4) {
        fprintf(stderr, "usage: host_check MODEL OBSERVATIONS SEED [CORRUPT_MODEL...]\n");
        return 2;
    }
    size_t model_len, obs_bytes;
    uint8_t *model_bytes = read_file(argv[1], &model_len);
    uint8_t *obs_raw = read_file(argv[2], &obs_bytes);
    uint64_t seed = strtoull(argv[3], NULL, 10);

    static svrl_model model; /* zeroed: not loaded */
    svrl_status s = svrl_model_load(&model, model_bytes, model_len);
    if (s != SVRL_OK) {
        printf("load %s status=%d\n", argv[1], (int)s);
        return 1;
    }
    svrl_model_info info;
    s = svrl_model_get_info(&model, &info);
    if (s != SVRL_OK) return 1;
    printf("info dim=%" PRIu32 " n_actions=%" PRIu32 " n_sv=%" PRIu32 " version=%" PRIu32
           " encoding=%" PRIu32 " layout=%" PRIu32 " n_distinct_sv=%" PRIu32 " world=%s\n",
           info.dim, info.n_actions, info.n_support_vectors, info.format_version, info.encoding,
           info.layout, info.n_distinct_support_vectors, info.world);

    /* Decisions on every observation row: greedy, the paper's rule and
     * epsilon-greedy, each random rule from its own generator seeded once
     * with SEED, rows in order. */
    size_t rows = obs_bytes / (sizeof(float) * info.dim);
    float *obs = malloc(rows * info.dim * sizeof(float) + 1);
    if (!obs) return 1;
    memcpy(obs, obs_raw, rows * info.dim * sizeof(float));
    svrl_rng rng = {{0}}, eg_rng = {{0}};
    if (svrl_rng_seed(&rng, seed) != SVRL_OK) return 1;
    if (svrl_rng_seed(&eg_rng, seed) != SVRL_OK) return 1;
    uint64_t h_greedy = FNV_OFFSET, h_paper = FNV_OFFSET, h_eg = FNV_OFFSET;
    for (size_t i = 0; i < rows; i++) {
        const float *x = obs + i * info.dim;
        uint32_t a_greedy, a_paper, a_eg;
        float g[SVRL_MAX_ACTIONS];
        s = svrl_decide(&model, x, info.dim, GREEDY, NULL, &a_greedy, g, SVRL_MAX_ACTIONS);
        if (s != SVRL_OK) {
            printf("row %zu greedy status=%d %s\n", i, (int)s, svrl_status_message(s));
            return 1;
        }
        s = svrl_decide(&model, x, info.dim, PAPER, &rng, &a_paper, NULL, 0);
        if (s != SVRL_OK) {
            printf("row %zu paper status=%d %s\n", i, (int)s, svrl_status_message(s));
            return 1;
        }
        s = svrl_decide(&model, x, info.dim, EPS_GREEDY, &eg_rng, &a_eg, NULL, 0);
        if (s != SVRL_OK) {
            printf("row %zu epsilon-greedy status=%d %s\n", i, (int)s, svrl_status_message(s));
            return 1;
        }
        printf("row %zu greedy=%" PRIu32 " g=", i, a_greedy);
        for (uint32_t k = 0; k < info.n_actions; k++)
            printf("%s%08" PRIx32, k ? "," : "", bits(g[k]));
        printf(" paper=%" PRIu32 " epsilon-greedy=%" PRIu32 "\n", a_paper, a_eg);
        h_greedy = fnv1a(h_greedy, a_greedy);
        h_paper = fnv1a(h_paper, a_paper);
        h_eg = fnv1a(h_eg, a_eg);
    }
    printf("hash rows=%zu greedy=%016" PRIx64 " paper=%016" PRIx64 " epsilon-greedy=%016" PRIx64
           "\n",
           rows, h_greedy, h_paper, h_eg);

    /* Every corrupt model file given: the loader's status. */
    for (int i = 4; i < argc; i++) {
        size_t len;
        uint8_t *bytes = read_file(argv[i], &len);
        static svrl_model bad;
        s = svrl_model_load(&bad, bytes, len);
        /* A failed load leaves the handle not loaded. */
        uint32_t a = 7;
        float x[4] = {1.0f, 0.0f, 1.0f, 0.0f};
        svrl_status after = svrl_decide(&bad, x, 4, GREEDY, NULL, &a, NULL, 0);
        printf("load %s status=%d then=%d\n", argv[i], (int)s, (int)after);
        free(bytes);
    }

    /* Load errors that are not about the file's bytes. */
    {
        static svrl_model m;
        static union {
            svrl_model model;
            unsigned char raw[sizeof(svrl_model) + 8];
        } buf;
        printf("case load_null_model status=%d untouched=1\n",
               (int)svrl_model_load(NULL, model_bytes, model_len));
        printf("case load_null_bytes status=%d untouched=1\n",
               (int)svrl_model_load(&m, NULL, model_len));
        printf("case load_misaligned_model status=%d untouched=1\n",
               (int)svrl_model_load((svrl_model *)(void *)(buf.raw + 4), model_bytes, model_len));
        printf("case load_len_above_ptrdiff_max status=%d untouched=1\n",
               (int)svrl_model_load(&m, model_bytes, SIZE_MAX));
        /* A length that would run past the end of the address space (the
         * library checks before reading anything). */
        printf("case load_len_wraps status=%d untouched=1\n",
               (int)svrl_model_load(&m, (const uint8_t *)(uintptr_t)(UINTPTR_MAX - 15), 64));
        printf("case load_empty status=%d untouched=1\n",
               (int)svrl_model_load(&m, model_bytes, 0));
    }

    /* Decision errors: every one leaves the outputs and the generator as
     * they were. */
    {
        static svrl_model unloaded; /* zeroed */
        svrl_rng unseeded = {{0}};
        float x[SVRL_MAX_DIM + 1] = {1.2f, 0.3f, 0.7f, -1.1f, 0.0f};
        static union {
            float f[SVRL_MAX_DIM + 2];
            unsigned char raw[(SVRL_MAX_DIM + 2) * sizeof(float)];
        } shifted;
        memcpy(shifted.raw + 1, x, 4 * sizeof(float));
        static union {
            svrl_model model;
            unsigned char raw[sizeof(svrl_model) + 8];
        } moved;
        memcpy(moved.raw + 4, &model, sizeof model);
        svrl_model copy;
        memcpy(&copy, &model, sizeof model);
        uint32_t action = 0xdeadbeefu;
        static union {
            uint64_t align; /* raw + 4 is then misaligned for an svrl_rng */
            float f[SVRL_MAX_ACTIONS + 1];
            unsigned char raw[(SVRL_MAX_ACTIONS + 1) * sizeof(float)];
        } out;
        float values[SVRL_MAX_ACTIONS];
        for (int k = 0; k < SVRL_MAX_ACTIONS; k++) values[k] = -12345.0f;
        float nan_x[4] = {1.2f, NAN, 0.7f, -1.1f};
        float inf_x[4] = {1.2f, 0.3f, INFINITY, -1.1f};
        float ninf_x[4] = {-INFINITY, 0.3f, 0.7f, -1.1f};
        float big_x[4] = {1.2f, 0.3f, 0.7f, 2.0e6f};
        svrl_policy bad_kind = {7u, 0.3f};
        svrl_policy eps_nan = {SVRL_POLICY_PAPER, NAN};
        svrl_policy eps_neg = {SVRL_POLICY_PAPER, -0.1f};
        svrl_policy eps_big = {SVRL_POLICY_PAPER, 1.5f};
        svrl_policy eg_nan = {SVRL_POLICY_EPSILON_GREEDY, NAN};
        svrl_policy eg_big = {SVRL_POLICY_EPSILON_GREEDY, 1.5f};

        decide_case("null_model", NULL, x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("unloaded_model", &unloaded, x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("misaligned_model", (const svrl_model *)(const void *)(moved.raw + 4), x, 4,
                    GREEDY, NULL, &action, values, 8);
        decide_case("null_observation", &model, NULL, 4, GREEDY, NULL, &action, values, 8);
        decide_case("null_action", &model, x, 4, GREEDY, NULL, NULL, values, 8);
        decide_case("null_values_with_len", &model, x, 4, GREEDY, NULL, &action, NULL, 8);
        decide_case("misaligned_observation", &model, (const float *)(const void *)(shifted.raw + 1),
                    4, GREEDY, NULL, &action, values, 8);
        decide_case("misaligned_action", &model, x, 4, GREEDY, NULL,
                    (uint32_t *)(void *)(out.raw + 2), values, 8);
        decide_case("misaligned_values", &model, x, 4, GREEDY, NULL, &action,
                    (float *)(void *)(out.raw + 1), 8);
        decide_case("values_too_short", &model, x, 4, GREEDY, NULL, &action, values, 3);
        decide_case("observation_too_short", &model, x, 3, GREEDY, NULL, &action, values, 8);
        decide_case("observation_too_long", &model, x, 5, GREEDY, NULL, &action, values, 8);
        decide_case("observation_huge_len", &model, x, SIZE_MAX, GREEDY, NULL, &action, values, 8);
        decide_case("observation_nan", &model, nan_x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("observation_inf", &model, inf_x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("observation_neg_inf", &model, ninf_x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("observation_out_of_range", &model, big_x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("paper_nan_observation", &model, nan_x, 4, PAPER, &rng, &action, values, 8);
        decide_case("bad_policy_kind", &model, x, 4, bad_kind, &rng, &action, values, 8);
        decide_case("epsilon_nan", &model, x, 4, eps_nan, &rng, &action, values, 8);
        decide_case("epsilon_negative", &model, x, 4, eps_neg, &rng, &action, values, 8);
        decide_case("epsilon_above_one", &model, x, 4, eps_big, &rng, &action, values, 8);
        decide_case("paper_null_rng", &model, x, 4, PAPER, NULL, &action, values, 8);
        decide_case("paper_unseeded_rng", &model, x, 4, PAPER, &unseeded, &action, values, 8);
        decide_case("paper_misaligned_rng", &model, x, 4, PAPER,
                    (svrl_rng *)(void *)(out.raw + 4), &action, values, 8);
        decide_case("epsilon_greedy_nan_observation", &model, nan_x, 4, EPS_GREEDY, &rng, &action,
                    values, 8);
        decide_case("epsilon_greedy_epsilon_nan", &model, x, 4, eg_nan, &rng, &action, values, 8);
        decide_case("epsilon_greedy_epsilon_above_one", &model, x, 4, eg_big, &rng, &action,
                    values, 8);
        decide_case("epsilon_greedy_null_rng", &model, x, 4, EPS_GREEDY, NULL, &action, values, 8);
        decide_case("epsilon_greedy_unseeded_rng", &model, x, 4, EPS_GREEDY, &unseeded, &action,
                    values, 8);
        decide_case("epsilon_greedy_misaligned_rng", &model, x, 4, EPS_GREEDY,
                    (svrl_rng *)(void *)(out.raw + 4), &action, values, 8);
        /* Successes, for contrast: the copied handle works, values may be
         * skipped, a generator may be passed to greedy (and is not used). */
        decide_case("ok_copied_handle", &copy, x, 4, GREEDY, NULL, &action, values, 8);
        decide_case("ok_no_values", &model, x, 4, GREEDY, NULL, &action, NULL, 0);
        decide_case("ok_greedy_ignores_rng", &model, x, 4, GREEDY, &rng, &action, values, 8);

        svrl_model_info info2 = {0};
        printf("case info_unloaded status=%d untouched=1\n",
               (int)svrl_model_get_info(&unloaded, &info2));
        printf("case info_null status=%d untouched=1\n", (int)svrl_model_get_info(&model, NULL));
        printf("case info_misaligned status=%d untouched=1\n",
               (int)svrl_model_get_info(&model, (svrl_model_info *)(void *)(out.raw + 1)));
        printf("case rng_seed_null status=%d untouched=1\n", (int)svrl_rng_seed(NULL, 1));
        printf("case rng_seed_misaligned status=%d untouched=1\n",
               (int)svrl_rng_seed((svrl_rng *)(void *)(out.raw + 4), 1));
    }

    /* Messages: every code from -1 to 60. */
    for (int code = -1; code <= 60; code++)
        printf("message %d %s\n", code, svrl_status_message(code));

    free(obs);
    free(obs_raw);
    free(model_bytes);
    printf("done\n");
    return 0;
}
