//! The shared-basis body of a version-3 file: one support set and γ for all
//! actions, read into one [`ActionSvm`] view per action (its coefficient
//! column; [`super::Model::shared_basis`] is the common view), with the
//! checks of a version-2 action applied to each action.

use super::action::{ActionSvm, Data};
use super::cursor::Cursor;
use super::reader::{check_f32_action, skip_padding};
use super::{Encoding, ModelError, Quantization};
use crate::{MAX_ACTIONS, fixed};

/// Reads the version-3 headers and data after the quantization.
pub(super) fn read<'a>(
    c: &mut Cursor<'a>,
    payload_len: usize,
    dim: usize,
    count: usize,
    encoding: Encoding,
    quantization: Option<&Quantization<'a>>,
    actions: &mut heapless::Vec<ActionSvm<'a>, MAX_ACTIONS>,
) -> Result<(), ModelError> {
    let mut biases = [0.0f32; MAX_ACTIONS];
    // An i16 model's biases are zigzag varints after `n_sv`; its block (what
    // each action's view borrows) runs from them through the rows.
    let (gamma, n) = match quantization {
        Some(q) => {
            let n = c.len()?;
            (q.gamma, n)
        }
        None => {
            let gamma = c.f32()?;
            let n = c.len()?;
            for b in biases.iter_mut().take(count) {
                *b = c.f32()?;
            }
            (gamma, n)
        }
    };
    let bias_start = c.rest;
    if let Some(q) = quantization {
        for (k, b) in biases.iter_mut().take(count).enumerate() {
            let v = c.zigzag()?;
            if !(-fixed::MAX_BIAS..=fixed::MAX_BIAS).contains(&v) {
                return Err(ModelError::BiasRange { action: k });
            }
            *b = fixed::fixed_to_f32(v, q.decision_frac());
        }
    }
    let at = payload_len - c.rest.len();
    skip_padding(c, at)?;
    let row_len = dim + count;
    let value_bytes = match encoding {
        Encoding::F32 => 4,
        Encoding::I16 => 2,
    };
    let len = n
        .checked_mul(row_len)
        .and_then(|v| v.checked_mul(value_bytes))
        .ok_or(ModelError::Malformed)?;
    let rows = c.take(len)?;
    // The i16 block: from the biases to the end of the rows.
    let used = bias_start.len() - c.rest.len();
    let block = bias_start.get(..used).unwrap_or(&[]);
    let at = payload_len - c.rest.len();
    skip_padding(c, at)?;
    for (k, &bias) in biases.iter().take(count).enumerate() {
        let (action, n_actions) = (k as u8, count as u8);
        let data = match encoding {
            Encoding::F32 => Data::SharedF32 {
                rows,
                action,
                n_actions,
            },
            Encoding::I16 => Data::SharedI16 {
                block,
                action,
                n_actions,
            },
        };
        let svm = ActionSvm {
            gamma,
            bias,
            n_sv: n,
            dim: dim as u8,
            data,
        };
        if encoding == Encoding::F32 {
            // Every value of the rows is checked once, with action 0.
            let values: &[u8] = if k == 0 { rows } else { &[] };
            check_f32_action(k, &svm, [values, &[]], rows, dim + k, row_len)?;
        }
        actions
            .push(svm)
            .map_err(|_| ModelError::BadActionCount { count })?;
    }
    Ok(())
}
