//! Arbitrary input as (model bytes, observations).
//!
//! Byte 0–1: little-endian u16; its low 14 bits give the length of the model
//! part, its top bit asks for the header (length and CRC) to be rebuilt
//! around that part, so that random payloads reach the decoder, bit 14 then
//! chooses format version 1 instead of 2. The rest is observations (see
//! `check_file`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use svrl_core_fuzz::{check_file, wrap};

fuzz_target!(|data: &[u8]| {
    let Some((head, rest)) = data.split_first_chunk::<2>() else {
        return;
    };
    let word = u16::from_le_bytes(*head);
    let len = usize::from(word & 0x3fff).min(rest.len());
    let (model, obs) = rest.split_at(len);
    if word & 0x8000 != 0 {
        // Treat the model part as a payload behind a valid header.
        let version = if word & 0x4000 != 0 { 1 } else { 2 };
        check_file(&wrap(version, model), obs);
    } else {
        check_file(model, obs);
    }
});
