#!/usr/bin/env python3
"""The CMSIS-DSP export, checked against the real CMSIS-DSP library.

    cmsis_dsp_check.py EXPORT.c EXPORT.h OBSERVATIONS.csv DECISIONS.csv

EXPORT.c/.h: `trainer export --format cmsis-dsp` output. OBSERVATIONS.csv:
the observations (columns d1,th1,d2,th2, e.g. a `firmware-sim replay
--trace` file of real episodes). DECISIONS.csv: svrl-core's decision values
for the same rows (`firmware-sim replay --observations OBSERVATIONS.csv`,
columns row,g0..g{n-1},action).

The exported arrays are read from the C source (C99 hex float literals,
parsed exactly by float.fromhex), handed to the `cmsisdsp` package's
arm_svm_rbf_init_f32, and arm_svm_rbf_predict_f32 is asked for every action
at every observation. Checks:

1. an f64 evaluation of the exported arrays (numpy) agrees with svrl-core's
   g_k within the rounding bound below, at every row and action: the arrays
   are the model's;
2. CMSIS-DSP's class is 1 exactly when svrl-core's g_k > 0, at every row and
   action where |g_k| exceeds the rounding bound. Where |g_k| is within it
   (a near tie: the two evaluations may round to opposite signs, since
   CMSIS-DSP uses expf and its own summation order and svrl a fixed-order
   polynomial exp), the pair is counted and reported, not required to agree.

Rounding bound per row and action: (1e-6 + 2 (n_sv + 8) 2^-24) * S, with
S = |b| + sum_i |dual_i| K_i(x): svrl's exp has relative error <= 3e-7, a
float32 expf ~6e-8, and each of the n_sv + 8 float32 additions of either
evaluation can err by 2^-24 of the magnitudes summed.

Prints one line per check and a closing `N passed, M failed`; exits 1 on any
failure.
"""
import csv
import re
import sys

import cmsisdsp as dsp
import numpy as np


def arrays(source):
    """name -> list of floats, for every `const float NAME[...] = { ... };`."""
    out = {}
    for m in re.finditer(r"const float (\w+)\[[^\]]*\] = \{(.*?)\};", source, re.S):
        body = re.sub(r"/\*.*?\*/", "", m.group(2), flags=re.S)
        out[m.group(1)] = [float.fromhex(t.strip().rstrip("f")) for t in body.split(",") if t.strip()]
    return out


def defines(header):
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"#define (\w+) (\d+)u", header)}


def main():
    c_path, h_path, obs_path, dec_path = sys.argv[1:5]
    source = open(c_path).read()
    header = open(h_path).read()
    prefix = re.search(r"const int32_t (\w+)_classes\[2\] = \{0, 1\};", source).group(1)
    upper = prefix.upper()
    d = defines(header)
    n_actions, dim = d[upper + "_N_ACTIONS"], d[upper + "_DIM"]
    a = arrays(source)
    intercept = a[prefix + "_intercept"]
    gamma = a[prefix + "_gamma"]
    classes = np.array([0, 1], dtype=np.int32)

    with open(obs_path) as f:
        obs = np.array([[float(r[c]) for c in ("d1", "th1", "d2", "th2")] for r in csv.DictReader(f)],
                       dtype=np.float32)
    with open(dec_path) as f:
        rows = list(csv.DictReader(f))
        g_svrl = np.array([[float(r["g%d" % k]) for k in range(n_actions)] for r in rows])
    assert obs.shape == (len(rows), dim), (obs.shape, len(rows))

    passed = failed = 0

    def check(ok, what):
        nonlocal passed, failed
        print(("ok: " if ok else "FAILED: ") + what)
        if ok:
            passed += 1
        else:
            failed += 1

    ties = 0
    for k in range(n_actions):
        n_sv = d["%s_N_SV_%d" % (upper, k)]
        if n_sv:
            sv = np.array(a["%s_sv_%d" % (prefix, k)], dtype=np.float32)
            dual = np.array(a["%s_dual_%d" % (prefix, k)], dtype=np.float32)
        else:
            sv = np.zeros(0, dtype=np.float32)
            dual = np.zeros(0, dtype=np.float32)
        check(sv.size == n_sv * dim and dual.size == n_sv,
              "action %d: %d support vectors of dimension %d in the source" % (k, n_sv, dim))
        inst = dsp.arm_svm_rbf_instance_f32()
        dsp.arm_svm_rbf_init_f32(inst, n_sv, dim, float(np.float32(intercept[k])), dual, sv, classes,
                                 float(np.float32(gamma[k])))
        # f64 reference of the exported arrays and the rounding bound.
        svs = sv.astype(np.float64).reshape(n_sv, dim)
        x64 = obs.astype(np.float64)
        kern = np.exp(-gamma[k] * ((x64[:, None, :] - svs[None, :, :]) ** 2).sum(axis=2)) \
            if n_sv else np.zeros((len(obs), 0))
        g_ref = kern @ dual.astype(np.float64) + intercept[k]
        scale = np.abs(intercept[k]) + kern @ np.abs(dual.astype(np.float64))
        tol = (1e-6 + 2.0 * (n_sv + 8) * 2.0 ** -24) * scale
        worst = float(np.max(np.abs(g_ref - g_svrl[:, k]) / np.maximum(tol, 1e-300)))
        check(bool(np.all(np.abs(g_ref - g_svrl[:, k]) <= tol)),
              "action %d: the exported arrays evaluate to svrl-core's g_k (worst error %.3f of the bound)"
              % (k, worst))
        predicted = np.array([dsp.arm_svm_rbf_predict_f32(inst, x) for x in obs])
        positive = (g_svrl[:, k] > 0).astype(int)
        near = np.abs(g_svrl[:, k]) <= tol
        disagree = (predicted != positive)
        ties += int(near.sum())
        check(not bool(np.any(disagree & ~near)),
              "action %d: CMSIS-DSP arm_svm_rbf_predict_f32 gives the sign of svrl-core's g_k on %d of %d "
              "observations (%d positive; %d within the rounding bound of 0, of which %d disagree)"
              % (k, int((~disagree).sum()), len(obs), int(positive.sum()), int(near.sum()),
                 int((disagree & near).sum())))
    print("cmsis-dsp: %d observations x %d actions, %d near ties" % (len(obs), n_actions, ties))
    print("cmsis-dsp: %d passed, %d failed" % (passed, failed))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
