//! What a model costs on the chip: model bytes, instructions per decision
//! on the Cortex-M4F and the Cortex-M0 (from the firmware's measured
//! costs, [`PathCost`]), and whether code and model fit a flash budget
//! ([`footprint`]).

use svrl_core::model::{Encoding, Layout};

/// The decision cost of one firmware path: `fixed + per_sv·n` instructions
/// for `n` support vectors in all, and the code it needs in flash.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PathCost {
    /// The path.
    pub name: &'static str,
    /// Instructions per decision besides the support vectors (worst seen).
    pub fixed: u64,
    /// Instructions per support vector (worst case: no term skipped).
    pub per_sv: f64,
    /// Code bytes (`.text` + `.rodata`) of the deployable image
    /// (`--no-default-features --features policy-only`, with `int16` for
    /// an i16 path).
    pub code_bytes: u64,
}

// Measured by `firmware/measure.sh` (QEMU 7.2, `-icount shift=0,sleep=off`,
// 20 episodes per policy), 2026-12-15, commit 4115534 (firmware/README.md):
// the worst decision, as `fixed + per_sv·n` fitted to the synthetic f32
// models of 1000 and 4000 SVs (Cortex-M4F f32) and to the trained 444- and
// 2325-SV models (int16; each bound is at or above both measurements); the
// f32 Cortex-M0 cost is the 444-SV model's worst decision per SV (1 episode).
// Code: `.text` + `.rodata` of the deployable image for that target and
// encoding (`policy-only`, `--no-default-features`, plus `int16` for i16),
// measured by `.ci/firmware.sh` at commit 570b59d, with the image's check
// of the model's world by name (the f32 Cortex-M0 image by hand, the same
// build for thumbv6m-none-eabi).
// The int16 costs per decision: the same script, 2026-12-15 on branch
// `quant` (per-dimension scales, Q16 argument), the default and the trained
// 200-trial models as quantized by `trainer quantize` (worst decisions
// 21 960 and 106 120 on the Cortex-M4F, 34 687 and 154 687 on the Cortex-M0).
/// Cortex-M4F, f32 model.
pub const M4F_F32: PathCost = PathCost {
    name: "Cortex-M4F f32",
    fixed: 947,
    per_sv: 37.2,
    code_bytes: 8_144,
};
/// Cortex-M0, f32 model (soft float).
pub const M0_F32: PathCost = PathCost {
    name: "Cortex-M0 f32 (soft float)",
    fixed: 0,
    per_sv: 4145.0,
    code_bytes: 10_088,
};
/// Cortex-M4F, i16 model.
pub const M4F_I16: PathCost = PathCost {
    name: "Cortex-M4F i16",
    fixed: 2100,
    per_sv: 44.8,
    code_bytes: 10_824,
};
/// Cortex-M0, i16 model.
pub const M0_I16: PathCost = PathCost {
    name: "Cortex-M0 i16",
    fixed: 6370,
    per_sv: 63.8,
    code_bytes: 13_056,
};

// Shared-basis models (4 actions; costs per distinct support vector):
// measured by `firmware/` under QEMU 7.2 (`-icount shift=0,sleep=off`)
// 2026-12-22 on the seed-6 default model (249 distinct SVs, 20 episodes per
// rule; the f32 Cortex-M0 run 1 episode per rule) and on a model of no
// support vectors (the fixed cost), `fixed + per_sv·n` through both; code:
// the `policy-only` image with `--no-default-features --features
// shared-basis` (plus `int16` for i16).
/// Cortex-M4F, f32 shared-basis model of 4 actions (per distinct support
/// vector).
pub const M4F_F32_SHARED: PathCost = PathCost {
    name: "Cortex-M4F f32, shared basis",
    fixed: 1_400,
    per_sv: 42.1,
    code_bytes: 10_652,
};
/// Cortex-M0, f32 shared-basis model of 4 actions (soft float).
pub const M0_F32_SHARED: PathCost = PathCost {
    name: "Cortex-M0 f32 (soft float), shared basis",
    fixed: 4_750,
    per_sv: 4_833.0,
    code_bytes: 12_592,
};
/// Cortex-M4F, i16 shared-basis model of 4 actions.
pub const M4F_I16_SHARED: PathCost = PathCost {
    name: "Cortex-M4F i16, shared basis",
    fixed: 2_280,
    per_sv: 60.6,
    code_bytes: 15_580,
};
/// Cortex-M0, i16 shared-basis model of 4 actions.
pub const M0_I16_SHARED: PathCost = PathCost {
    name: "Cortex-M0 i16, shared basis",
    fixed: 5_875,
    per_sv: 78.1,
    code_bytes: 17_584,
};

/// What a model costs on the chip.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Footprint {
    /// The model file's size.
    pub model_bytes: usize,
    /// Per firmware path that runs this encoding: the path, instructions per
    /// decision (worst case), code + model bytes in flash.
    pub paths: Vec<(PathCost, u64, u64)>,
    /// The flash budget asked for, and whether each path fits it.
    pub flash_budget: Option<u64>,
}

/// The footprint of a model of `svs` stored support vectors (per action
/// in all; a shared basis's distinct ones, for 4 actions) in `encoding` and
/// `layout`, `model_bytes` long, against an optional flash budget in bytes.
pub fn footprint(
    encoding: Encoding,
    layout: Layout,
    svs: usize,
    model_bytes: usize,
    flash_budget: Option<u64>,
) -> Footprint {
    let costs: &[PathCost] = match (encoding, layout) {
        (Encoding::F32, Layout::PerAction) => &[M4F_F32, M0_F32],
        (Encoding::I16, Layout::PerAction) => &[M4F_I16, M0_I16],
        (Encoding::F32, Layout::SharedBasis) => &[M4F_F32_SHARED, M0_F32_SHARED],
        (Encoding::I16, Layout::SharedBasis) => &[M4F_I16_SHARED, M0_I16_SHARED],
    };
    let total_svs = svs;
    Footprint {
        model_bytes,
        paths: costs
            .iter()
            .map(|c| {
                let instr = c.fixed + (c.per_sv * total_svs as f64).ceil() as u64;
                (*c, instr, c.code_bytes + model_bytes as u64)
            })
            .collect(),
        flash_budget,
    }
}

impl Footprint {
    /// One line per path.
    pub fn render(&self) -> String {
        let mut s = format!("footprint: model {} bytes", self.model_bytes);
        for (c, instr, flash) in &self.paths {
            s += &format!(
                "\n  {}: {} instructions per decision (worst case), {} bytes of flash with the code",
                c.name, instr, flash
            );
            if let Some(b) = self.flash_budget {
                s += if *flash <= b {
                    ", fits"
                } else {
                    ", does not fit"
                };
                s += &format!(" {b} bytes");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn footprints_bound_the_measured_worst_decisions() {
        // (encoding, SVs, worst instructions measured, path index)
        for (enc, n, worst, path) in [
            (Encoding::F32, 444, 17_400, 0),
            (Encoding::F32, 2325, 87_000, 0),
            (Encoding::F32, 4000, 149_000, 0),
            (Encoding::F32, 444, 1_840_125, 1),
            (Encoding::I16, 444, 21_960, 0),
            (Encoding::I16, 2325, 106_120, 0),
            (Encoding::I16, 444, 34_687, 1),
            (Encoding::I16, 2325, 154_687, 1),
        ] {
            let f = footprint(enc, Layout::PerAction, n, 1000, Some(64 << 10));
            let (_, instr, flash) = f.paths[path];
            assert!(instr >= worst, "{enc} {n}: {instr} < {worst}");
            assert!(
                instr <= worst + worst / 50,
                "{enc} {n}: {instr} far above {worst}"
            );
            assert!(flash > 1000);
        }
        let f = footprint(
            Encoding::I16,
            Layout::PerAction,
            2325,
            23_436,
            Some(64 << 10),
        );
        assert!(f.render().contains("fits 65536"));
        let f = footprint(
            Encoding::F32,
            Layout::PerAction,
            4476,
            89_600,
            Some(64 << 10),
        );
        assert!(f.render().contains("does not fit"));
    }

    #[test]
    fn shared_basis_footprints_bound_the_measured_worst_decisions() {
        // (encoding, distinct SVs, worst instructions measured, path index)
        for (enc, n, worst, path) in [
            (Encoding::F32, 0, 1_400, 0),
            (Encoding::F32, 249, 11_880, 0),
            (Encoding::F32, 249, 1_207_937, 1),
            (Encoding::I16, 0, 2_280, 0),
            (Encoding::I16, 249, 17_360, 0),
            (Encoding::I16, 0, 5_875, 1),
            (Encoding::I16, 249, 25_312, 1),
        ] {
            let f = footprint(enc, Layout::SharedBasis, n, 8_416, None);
            let (_, instr, _) = f.paths[path];
            assert!(instr >= worst, "{enc} {n}: {instr} < {worst}");
            assert!(
                instr <= worst + worst / 50,
                "{enc} {n}: {instr} far above {worst}"
            );
        }
        // The shared file of the same model costs less than its per-action one.
        let shared = footprint(Encoding::F32, Layout::SharedBasis, 249, 8_416, None);
        let per = footprint(Encoding::F32, Layout::PerAction, 996, 20_384, None);
        assert!(shared.paths[0].1 * 3 < per.paths[0].1);
    }
}
