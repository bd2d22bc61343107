//! The input scale of a model (header flag `FLAG_INPUT_SCALE`): written,
//! read back, applied as `x'_j = w_j·x_j` before the kernel (so a scaled
//! model decides at `x` as the unscaled one at `w·x`, bit for bit), and
//! refused when it is not a finite number > 0 or the flag is set where no
//! version knows it.

mod common;

use common::{random_obs, random_spec, rng, wrap_with};
use svrl_core::model::{FLAG_INPUT_SCALE, HEADER_LEN, MAGIC};
use svrl_core::{Model, ModelError};

const SCALE: [f32; 3] = [0.5, 7.142_857, 2.0];

fn scaled(seed: u64) -> (Vec<u8>, Vec<u8>) {
    let mut r = rng(seed);
    let plain = random_spec(&mut r, 3, 3, |_, k| 5 + k);
    let mut spec = plain.clone();
    spec.input_scale = Some(SCALE.to_vec());
    (plain.to_bytes().unwrap(), spec.to_bytes().unwrap())
}

#[test]
fn a_scaled_model_decides_at_x_as_the_unscaled_one_at_w_x() {
    for seed in 0..20 {
        let (plain, scaled) = scaled(seed);
        let (p, s) = (
            Model::from_bytes(&plain).unwrap(),
            Model::from_bytes(&scaled).unwrap(),
        );
        assert!(!p.has_input_scale() && s.has_input_scale());
        assert_eq!(u16::from_le_bytes([scaled[6], scaled[7]]), FLAG_INPUT_SCALE);
        assert_eq!(
            (0..3).map(|j| s.input_scale(j)).collect::<Vec<_>>(),
            SCALE.to_vec()
        );
        assert_eq!(p.input_scale(0), 1.0);
        let mut r = rng(100 + seed);
        for _ in 0..50 {
            let x = random_obs(&mut r, 3);
            let wx: Vec<f32> = x.iter().zip(SCALE).map(|(x, w)| x * w).collect();
            assert_eq!(s.decisions(&x).unwrap(), p.decisions(&wx).unwrap());
        }
        // The owned form keeps it, and writes the same bytes again.
        assert_eq!(s.to_spec().to_bytes().unwrap(), scaled);
    }
}

#[test]
fn a_bad_scale_is_refused_by_the_writer_and_the_reader() {
    let mut r = rng(3);
    let mut spec = random_spec(&mut r, 3, 3, |_, _| 2);
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        spec.input_scale = Some(vec![1.0, bad, 1.0]);
        assert_eq!(spec.to_bytes(), Err(ModelError::BadInputScale));
    }
    spec.input_scale = Some(vec![1.0, 1.0]);
    assert!(matches!(
        spec.to_bytes(),
        Err(ModelError::BadDimension { dim: 2 })
    ));
    // In a file: the scale 7.142857 replaced by 0, the CRC fixed.
    let (_, file) = scaled(4);
    let mut payload = file[HEADER_LEN..].to_vec();
    let needle = SCALE[1].to_le_bytes();
    let at = payload.windows(4).position(|w| w == needle).unwrap();
    payload[at..at + 4].copy_from_slice(&0.0f32.to_le_bytes());
    let broken = wrap_with(MAGIC, 2, FLAG_INPUT_SCALE, &payload);
    assert_eq!(Model::from_bytes(&broken), Err(ModelError::BadInputScale));
    // The flag without the scale: the payload is read as if it had one,
    // which it does not: refused, never a panic.
    let (plain, _) = scaled(5);
    let flagged = wrap_with(MAGIC, 2, FLAG_INPUT_SCALE, &plain[HEADER_LEN..]);
    assert!(Model::from_bytes(&flagged).is_err());
    // Any other flag bit is unknown.
    let other = wrap_with(MAGIC, 2, 2, &plain[HEADER_LEN..]);
    assert_eq!(
        Model::from_bytes(&other),
        Err(ModelError::UnknownFlags { flags: 2 })
    );
}

#[test]
fn an_observation_scaled_out_of_range_is_an_error_not_an_overflow() {
    let mut r = rng(6);
    let mut spec = random_spec(&mut r, 3, 3, |_, _| 2);
    spec.input_scale = Some(vec![1e30, 1.0, 1.0]);
    let bytes = spec.to_bytes().unwrap();
    let m = Model::from_bytes(&bytes).unwrap();
    assert!(m.decisions(&[1.0, 0.0, 0.0]).is_err());
    assert!(m.decisions(&[0.0, 0.0, 0.0]).is_ok());
}
