//! Input-driven edits of a valid model's payload, with the header (length
//! and CRC) rebuilt afterwards, so every edit reaches the decoder and the
//! content checks behind the CRC.
//!
//! Byte 0 picks a seed model. Then 4-byte edits `[op, pos_lo, pos_hi, arg]`
//! until an `op` of 0xff; the rest is observations (see `check_file`).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use svrl_core_fuzz::{check_file, seed_models, wrap};

static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();

const SPECIAL: [f32; 8] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::MAX,
    f32::MIN,
    0.0,
    -0.0,
    1.0e-45,
];

fuzz_target!(|data: &[u8]| {
    let seeds = SEEDS.get_or_init(seed_models);
    let Some((&pick, mut rest)) = data.split_first() else {
        return;
    };
    let seed = &seeds[usize::from(pick) % seeds.len()];
    let version = u16::from_le_bytes([seed[4], seed[5]]);
    let mut p = seed[16..].to_vec();
    while let Some((edit, tail)) = rest.split_first_chunk::<4>() {
        rest = tail;
        let [op, lo, hi, arg] = *edit;
        if op == 0xff {
            break;
        }
        let pos = usize::from(u16::from_le_bytes([lo, hi]));
        let n = p.len();
        match op % 8 {
            0 if n > 0 => p[pos % n] = arg,
            1 if n > 0 => p[pos % n] ^= arg,
            2 => p.insert(pos % (n + 1), arg),
            3 if n > 0 => {
                p.remove(pos % n);
            }
            4 => p.truncate(pos % (n + 1)),
            5 if n >= 4 => {
                let at = pos % (n - 3);
                let v = SPECIAL[usize::from(arg) % SPECIAL.len()];
                p[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
            6 if n >= 4 => {
                // Scale 1..=8 consecutive floats by a power of two (reaches
                // huge or tiny values, e.g. all coefficients of an action).
                let count = 1 + usize::from(hi >> 5);
                let mut at = (pos & 0x1fff) % (n - 3);
                let scale = 2f32.powi(i32::from(arg as i8));
                for _ in 0..count {
                    if at + 4 > n {
                        break;
                    }
                    let v = f32::from_le_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]);
                    p[at..at + 4].copy_from_slice(&(v * scale).to_le_bytes());
                    at += 4;
                }
            }
            7 if n > 0 => {
                // Duplicate a span (grows sequences).
                let at = pos % n;
                let len = usize::from(arg).min(n - at);
                let span = p[at..at + len].to_vec();
                p.splice(at..at, span);
            }
            _ => {}
        }
    }
    check_file(&wrap(version, &p), rest);
});
