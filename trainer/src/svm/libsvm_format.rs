//! LIBSVM's sparse text data format and its model file format.
//!
//! **Data.** One point per line: `label index:value index:value ...`, indices
//! 1-based and strictly increasing, a missing index meaning 0. Blank lines
//! are skipped. The dimension of the points is the largest index seen (at
//! most [`MAX_INDEX`]). For training, labels must be `+1` or `-1` (any
//! spelling `f64` parses to exactly ±1: `1`, `+1`, `-1.0`); other labels are
//! rejected rather than mapped, so a 0/1 file cannot silently train the
//! wrong problem. For prediction any finite label is accepted (it is only
//! compared with the prediction).
//!
//! **Model.** LIBSVM's own `svm_save_model` format (`svm_type c_svc`,
//! `kernel_type rbf`, `gamma`, `nr_class`, `total_sv`, `rho`, `label`,
//! `nr_sv`, then `SV` and one `coef index:value ...` line per support
//! vector), so LIBSVM's `svm-predict` reads the models written here and
//! this module reads LIBSVM's. Written with shortest round-trip decimals, so
//! a model read back is bitwise the model written. LIBSVM's decision value is
//! positive for the *first* label of the `label` line; reading maps that to
//! this crate's convention (positive = +1), whatever the order. A constant
//! (one-class) model is written as two classes with no support vectors and
//! `rho = −bias`; LIBSVM's one-class files (`nr_class 1`) are read too.
//!
//! Every error names the file, the 1-based line and the field.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::error::SvmError;
use super::model::SvmModel;
use super::points::Points;

/// A LIBSVM data or model file that cannot be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FormatError {
    /// A malformed line.
    #[error("{file}:{line}: {field}: {message}")]
    Parse {
        /// The file (or source name) being read.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Which field of the line (e.g. `"feature 3"`, `"label"`, `"rho"`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The points read are not a valid point set.
    #[error(transparent)]
    Points(#[from] SvmError),
}

/// Largest feature index accepted (keeps a malformed file from asking for a
/// huge dense matrix).
pub const MAX_INDEX: usize = 100_000;

/// Largest number of dense coordinates (`points × dimension`) a data file may
/// expand to.
const MAX_DENSE: usize = 1 << 27;

/// One parsed line of a data file.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseRow {
    /// 1-based line number in the source.
    pub line: usize,
    /// The label as written.
    pub label: f64,
    /// `(index, value)` pairs, indices 1-based and strictly increasing.
    pub features: Vec<(usize, f64)>,
}

/// A data file's rows before densifying.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SparseData {
    /// The rows in file order.
    pub rows: Vec<SparseRow>,
    /// The largest index seen (0 if no features at all).
    pub max_index: usize,
}

fn clip(token: &str) -> String {
    let mut s: String = token.chars().take(40).collect();
    if s.len() < token.len() {
        s.push('…');
    }
    s
}

fn parse_err(
    file: &str,
    line: usize,
    field: impl Into<String>,
    message: impl Into<String>,
) -> FormatError {
    FormatError::Parse {
        file: file.to_owned(),
        line,
        field: field.into(),
        message: message.into(),
    }
}

/// Parse LIBSVM data text. `file` names the source in errors.
pub fn parse_data(text: &str, file: &str) -> Result<SparseData, FormatError> {
    let mut data = SparseData::default();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let mut tokens = raw.split_whitespace();
        let Some(label_tok) = tokens.next() else {
            continue;
        };
        let label: f64 = label_tok.parse().map_err(|_| {
            parse_err(
                file,
                line,
                "label",
                format!("`{}` is not a number", clip(label_tok)),
            )
        })?;
        if !label.is_finite() {
            return Err(parse_err(
                file,
                line,
                "label",
                format!("`{}` is not finite", clip(label_tok)),
            ));
        }
        let mut features = Vec::new();
        let mut last = 0usize;
        for (f, tok) in tokens.enumerate() {
            let field = format!("feature {} (`{}`)", f + 1, clip(tok));
            let (i, v) = tok
                .split_once(':')
                .ok_or_else(|| parse_err(file, line, &field, "expected index:value"))?;
            let index: usize = i.parse().map_err(|_| {
                parse_err(file, line, &field, "the index is not a positive integer")
            })?;
            if index == 0 {
                return Err(parse_err(file, line, &field, "indices start at 1"));
            }
            if index > MAX_INDEX {
                return Err(parse_err(
                    file,
                    line,
                    &field,
                    format!("index above the limit of {MAX_INDEX}"),
                ));
            }
            if index <= last {
                return Err(parse_err(
                    file,
                    line,
                    &field,
                    format!("index {index} does not increase (previous {last})"),
                ));
            }
            let value: f64 = v
                .parse()
                .map_err(|_| parse_err(file, line, &field, "the value is not a number"))?;
            if !value.is_finite() {
                return Err(parse_err(file, line, &field, "the value is not finite"));
            }
            last = index;
            features.push((index, value));
        }
        data.max_index = data.max_index.max(last);
        data.rows.push(SparseRow {
            line,
            label,
            features,
        });
    }
    Ok(data)
}

impl SparseData {
    /// Dense points of dimension `max(max_index, min_dim, 1)`.
    pub fn to_points(&self, min_dim: usize, file: &str) -> Result<Points, FormatError> {
        let dim = self.max_index.max(min_dim).max(1);
        let total = self.rows.len().saturating_mul(dim);
        if total > MAX_DENSE {
            return Err(parse_err(
                file,
                self.rows.last().map_or(0, |r| r.line),
                "dimension",
                format!(
                    "{} points of dimension {dim} are too many to hold densely",
                    self.rows.len()
                ),
            ));
        }
        let mut flat = vec![0.0; total];
        for (r, row) in self.rows.iter().enumerate() {
            for &(i, v) in &row.features {
                flat[r * dim + i - 1] = v;
            }
        }
        Ok(Points::new(dim, flat)?)
    }

    /// The labels as ±1, or an error naming the line of the first other one.
    pub fn labels_pm1(&self, file: &str) -> Result<Vec<i8>, FormatError> {
        self.rows
            .iter()
            .map(|r| {
                if r.label == 1.0 {
                    Ok(1)
                } else if r.label == -1.0 {
                    Ok(-1)
                } else {
                    Err(parse_err(
                        file,
                        r.line,
                        "label",
                        format!("{} is not +1 or -1", r.label),
                    ))
                }
            })
            .collect()
    }
}

/// The file's text, without a leading UTF-8 byte-order mark (skipped as by
/// every CSV reader of svrl).
fn read_text(path: &Path) -> Result<String, FormatError> {
    // The points take about as many bytes as the text (8 per coordinate,
    // a few digits each), so the text may be an eighth of the budget.
    let limit = crate::budget::get() / 8;
    let what = "an eighth of the memory budget (--memory)";
    let text = svrl_io::read::read_to_string_limited(path, limit, what).map_err(|source| {
        FormatError::Io {
            path: path.to_owned(),
            source,
        }
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Read a training file: points and ±1 labels.
pub fn read_training_data(path: &Path) -> Result<(Points, Vec<i8>), FormatError> {
    let name = path.display().to_string();
    let data = parse_data(&read_text(path)?, &name)?;
    let labels = data.labels_pm1(&name)?;
    Ok((data.to_points(0, &name)?, labels))
}

/// Read a data file for prediction: points (of dimension at least `min_dim`)
/// and the labels as written.
pub fn read_data(path: &Path, min_dim: usize) -> Result<(Points, Vec<f64>), FormatError> {
    let name = path.display().to_string();
    let data = parse_data(&read_text(path)?, &name)?;
    let labels = data.rows.iter().map(|r| r.label).collect();
    Ok((data.to_points(min_dim, &name)?, labels))
}

/// Format an f64 in the shortest form that reads back to the same value,
/// in exponent notation only for very small or large magnitudes.
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// LIBSVM data text for dense points and labels (zeros are written out).
pub fn format_data(points: &Points, labels: &[f64]) -> String {
    let mut s = String::new();
    for (x, &l) in points.rows().zip(labels) {
        s.push_str(&fmt_f64(l));
        for (i, v) in x.iter().enumerate() {
            let _ = write!(s, " {}:{}", i + 1, fmt_f64(*v));
        }
        s.push('\n');
    }
    s
}

/// Write `contents` to `path` atomically with the trainer's
/// [`crate::io::write_atomic`] (temporary file in the same directory, synced,
/// then renamed).
fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), FormatError> {
    crate::io::write_atomic(path, contents).map_err(|e| FormatError::Io {
        path: e.path,
        source: e.source,
    })
}

/// The model in LIBSVM's model-file format. Support vectors of class +1
/// come first (LIBSVM groups them by class), label order `1 -1`.
pub fn format_model(model: &SvmModel) -> String {
    let dim = model.dim.max(1);
    let svs: Vec<(&[f64], f64)> = model
        .support_vectors
        .chunks_exact(dim)
        .zip(model.coef.iter().copied())
        .collect();
    let pos: Vec<_> = svs.iter().filter(|(_, c)| *c > 0.0).collect();
    let neg: Vec<_> = svs.iter().filter(|(_, c)| *c <= 0.0).collect();
    let mut s = String::new();
    let _ = writeln!(s, "svm_type c_svc");
    let _ = writeln!(s, "kernel_type rbf");
    let _ = writeln!(s, "gamma {}", fmt_f64(model.gamma));
    let _ = writeln!(s, "nr_class 2");
    let _ = writeln!(s, "total_sv {}", svs.len());
    let _ = writeln!(s, "rho {}", fmt_f64(-model.bias));
    let _ = writeln!(s, "label 1 -1");
    let _ = writeln!(s, "nr_sv {} {}", pos.len(), neg.len());
    let _ = writeln!(s, "SV");
    for (x, c) in pos.into_iter().chain(neg) {
        s.push_str(&fmt_f64(*c));
        for (i, v) in x.iter().enumerate() {
            if *v != 0.0 {
                let _ = write!(s, " {}:{}", i + 1, fmt_f64(*v));
            }
        }
        s.push('\n');
    }
    s
}

/// `svm-predict`'s output: one line `label decision_value` per decision
/// value, the label `1` if it is > 0, else `-1`.
pub fn format_predictions(decisions: &[f64]) -> String {
    let mut out = String::with_capacity(decisions.len() * 24);
    for &d in decisions {
        let label: i8 = if d > 0.0 { 1 } else { -1 };
        let _ = writeln!(out, "{label} {}", fmt_f64(d));
    }
    out
}

/// Writes [`format_predictions`] to `path` atomically.
pub fn write_predictions(path: &Path, decisions: &[f64]) -> Result<(), FormatError> {
    write_atomic(path, format_predictions(decisions).as_bytes())
}

/// Write a model file atomically.
pub fn write_model(path: &Path, model: &SvmModel) -> Result<(), FormatError> {
    write_atomic(path, format_model(model).as_bytes())
}

/// Read a model file (ours or LIBSVM's, C-SVC with the RBF kernel, labels
/// ±1).
pub fn read_model(path: &Path) -> Result<SvmModel, FormatError> {
    parse_model(&read_text(path)?, &path.display().to_string())
}

/// Parse model text; `file` names the source in errors.
pub fn parse_model(text: &str, file: &str) -> Result<SvmModel, FormatError> {
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l));
    let mut gamma = None;
    let mut nr_class = None;
    let mut total_sv = None;
    let mut rho: Option<Vec<f64>> = None;
    let mut labels: Option<Vec<i64>> = None;
    let mut last_line = 0;
    let mut in_sv = false;
    for (line, raw) in lines.by_ref() {
        last_line = line;
        let mut tok = raw.split_whitespace();
        let Some(key) = tok.next() else { continue };
        let rest: Vec<&str> = tok.collect();
        let one = |name: &str| -> Result<&str, FormatError> {
            match rest.as_slice() {
                [v] => Ok(*v),
                _ => Err(parse_err(file, line, name, "expected exactly one value")),
            }
        };
        let num = |name: &str, v: &str| -> Result<f64, FormatError> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    parse_err(
                        file,
                        line,
                        name,
                        format!("`{}` is not a finite number", clip(v)),
                    )
                })
        };
        let int = |name: &str, v: &str| -> Result<i64, FormatError> {
            v.parse::<i64>().map_err(|_| {
                parse_err(file, line, name, format!("`{}` is not an integer", clip(v)))
            })
        };
        match key {
            "svm_type" => {
                if one(key)? != "c_svc" {
                    return Err(parse_err(
                        file,
                        line,
                        key,
                        "only c_svc models are supported",
                    ));
                }
            }
            "kernel_type" => {
                if one(key)? != "rbf" {
                    return Err(parse_err(file, line, key, "only rbf kernels are supported"));
                }
            }
            "gamma" => {
                let g = num(key, one(key)?)?;
                if g <= 0.0 {
                    return Err(parse_err(file, line, key, "gamma must be positive"));
                }
                gamma = Some(g);
            }
            "nr_class" => {
                let c = int(key, one(key)?)?;
                if c != 1 && c != 2 {
                    return Err(parse_err(
                        file,
                        line,
                        key,
                        "only 1 or 2 classes are supported",
                    ));
                }
                nr_class = Some(c as usize);
            }
            "total_sv" => {
                let t = int(key, one(key)?)?;
                if !(0..=1 << 40).contains(&t) {
                    return Err(parse_err(file, line, key, "out of range"));
                }
                total_sv = Some(t as usize);
            }
            "rho" => rho = Some(rest.iter().map(|v| num(key, v)).collect::<Result<_, _>>()?),
            "label" => labels = Some(rest.iter().map(|v| int(key, v)).collect::<Result<_, _>>()?),
            "nr_sv" => {
                rest.iter()
                    .map(|v| int(key, v))
                    .collect::<Result<Vec<_>, _>>()?;
            }
            "probA" | "probB" | "degree" | "coef0" => {}
            "SV" => {
                in_sv = true;
                break;
            }
            other => {
                return Err(parse_err(file, line, clip(other), "unknown header key"));
            }
        }
    }
    let missing = |what: &str| {
        parse_err(
            file,
            last_line,
            what,
            format!("`{what}` is missing from the header"),
        )
    };
    if !in_sv {
        return Err(missing("SV"));
    }
    let gamma = gamma.ok_or_else(|| missing("gamma"))?;
    let nr_class = nr_class.ok_or_else(|| missing("nr_class"))?;
    let total_sv = total_sv.ok_or_else(|| missing("total_sv"))?;
    let labels = labels.ok_or_else(|| missing("label"))?;
    if labels.len() != nr_class || labels.iter().any(|&l| l != 1 && l != -1) {
        return Err(parse_err(
            file,
            last_line,
            "label",
            "labels must be 1 and -1 (or one of them)",
        ));
    }
    if nr_class == 1 {
        return Ok(SvmModel::constant(0, gamma, labels[0] as f64));
    }
    if labels[0] == labels[1] {
        return Err(parse_err(
            file,
            last_line,
            "label",
            "the two labels are equal",
        ));
    }
    let rho = match rho.as_deref() {
        Some([r]) => *r,
        _ => {
            return Err(parse_err(
                file,
                last_line,
                "rho",
                "expected one rho value for two classes",
            ));
        }
    };
    // LIBSVM's decision is positive for labels[0].
    let sign = labels[0] as f64;
    let mut coef = Vec::with_capacity(total_sv.min(1 << 20));
    let mut sparse: Vec<Vec<(usize, f64)>> = Vec::with_capacity(total_sv.min(1 << 20));
    let mut dim = 0;
    for (line, raw) in lines {
        if raw.trim().is_empty() {
            continue;
        }
        let row = parse_data(raw, file).map_err(|e| match e {
            FormatError::Parse { field, message, .. } => parse_err(
                file,
                line,
                if field == "label" {
                    "coef".to_owned()
                } else {
                    field
                },
                message,
            ),
            other => other,
        })?;
        let Some(r) = row.rows.into_iter().next() else {
            continue;
        };
        if coef.len() == total_sv {
            return Err(parse_err(
                file,
                line,
                "SV",
                format!("more than total_sv = {total_sv} support vectors"),
            ));
        }
        dim = dim.max(r.features.last().map_or(0, |f| f.0));
        coef.push(sign * r.label);
        sparse.push(r.features);
    }
    if coef.len() != total_sv {
        return Err(parse_err(
            file,
            last_line,
            "SV",
            format!("{} support vectors, total_sv says {total_sv}", coef.len()),
        ));
    }
    let dim = dim.max(1);
    let mut support_vectors = vec![0.0; coef.len() * dim];
    for (k, feats) in sparse.iter().enumerate() {
        for &(i, v) in feats {
            support_vectors[k * dim + i - 1] = v;
        }
    }
    Ok(SvmModel {
        dim,
        gamma,
        support_vectors,
        coef,
        bias: -sign * rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn parse_error(text: &str) -> (usize, String, String) {
        match parse_data(text, "t.libsvm") {
            Err(FormatError::Parse {
                file,
                line,
                field,
                message,
            }) => {
                assert_eq!(file, "t.libsvm");
                (line, field, message)
            }
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn parses_sparse_lines() {
        let d = parse_data("+1 1:0.5 3:-2\n\n-1 2:1e-3\r\n1\n", "t").unwrap();
        assert_eq!(d.max_index, 3);
        assert_eq!(d.rows.len(), 3);
        assert_eq!(d.rows[1].line, 3);
        let p = d.to_points(0, "t").unwrap();
        assert_eq!(p.dim(), 3);
        assert_eq!(p.row(0), &[0.5, 0.0, -2.0]);
        assert_eq!(p.row(1), &[0.0, 1e-3, 0.0]);
        assert_eq!(p.row(2), &[0.0, 0.0, 0.0]);
        assert_eq!(d.labels_pm1("t").unwrap(), vec![1, -1, 1]);
        assert_eq!(d.to_points(5, "t").unwrap().dim(), 5);
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let ok = "1 1:0\n";
        let (line, field, _) = parse_error(&format!("{ok}{ok}x 1:2\n"));
        assert_eq!((line, field.as_str()), (3, "label"));
        let (line, field, msg) = parse_error(&format!("{ok}-1 1:2 3\n"));
        assert_eq!(line, 2);
        assert!(field.starts_with("feature 2"), "{field}");
        assert!(msg.contains("index:value"));
        let (_, _, msg) = parse_error("1 2:1 2:3");
        assert!(msg.contains("does not increase"));
        let (_, _, msg) = parse_error("1 0:1");
        assert!(msg.contains("start at 1"));
        let (_, _, msg) = parse_error("1 1:abc");
        assert!(msg.contains("not a number"));
        let (_, _, msg) = parse_error("1 1:nan");
        assert!(msg.contains("not finite"));
        let (_, _, msg) = parse_error("1 -3:1");
        assert!(msg.contains("positive integer"));
        let (_, _, msg) = parse_error("1 999999999:1");
        assert!(msg.contains("limit"));
        let (_, _, msg) = parse_error("inf 1:1");
        assert!(msg.contains("not finite"));
        let d = parse_data("1 1:1\n2 1:1\n", "f").unwrap();
        match d.labels_pm1("f") {
            Err(e @ FormatError::Parse { line: 2, .. }) => {
                assert_eq!(e.to_string(), "f:2: label: 2 is not +1 or -1");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn model_round_trips_bitwise() {
        let m = SvmModel {
            dim: 3,
            gamma: 5.555555555555555,
            support_vectors: vec![0.1, 0.0, -3.25, 1e-9, 2.0, 0.0],
            coef: vec![-0.3333333333333333, 10.0],
            bias: 0.123456789012345,
        };
        let back = parse_model(&format_model(&m), "m").unwrap();
        // Written with class +1 first, so the SVs are reordered.
        assert_eq!(back.coef, vec![10.0, -0.3333333333333333]);
        assert_eq!(back.support_vectors, vec![1e-9, 2.0, 0.0, 0.1, 0.0, -3.25]);
        assert_eq!(back.bias.to_bits(), m.bias.to_bits());
        assert_eq!(back.gamma.to_bits(), m.gamma.to_bits());
        for x in [[0.0, 0.0, 0.0], [0.1, 1.0, -2.0]] {
            let (a, b) = (m.decision(&x), back.decision(&x));
            assert!((a - b).abs() <= 1e-15 * a.abs().max(1.0), "{a} {b}");
        }
        let c = SvmModel::constant(4, 1.0, -1.0);
        let back = parse_model(&format_model(&c), "m").unwrap();
        assert!(back.is_constant());
        assert_eq!(back.decision(&[1.0, 2.0, 3.0, 4.0]), -1.0);
    }

    #[test]
    fn reads_libsvm_label_order_and_one_class_files() {
        let text = "svm_type c_svc\nkernel_type rbf\ngamma 0.5\nnr_class 2\ntotal_sv 2\nrho 0.25\n\
                    label -1 1\nnr_sv 1 1\nSV\n2 1:1\n-2 2:1\n";
        let m = parse_model(text, "m").unwrap();
        // LIBSVM: dec = 2 K(x, e1) - 2 K(x, e2) - 0.25, positive for label -1.
        let x = [1.0, 0.0];
        let libsvm_dec = 2.0 - 2.0 * (-0.5f64 * 2.0).exp() - 0.25;
        assert!((m.decision(&x) + libsvm_dec).abs() < 1e-15);
        let one = "svm_type c_svc\nkernel_type rbf\ngamma 1\nnr_class 1\ntotal_sv 0\nrho\nlabel 1\nnr_sv 0\nSV\n";
        let m = parse_model(one, "m").unwrap();
        assert!(m.is_constant());
        assert_eq!(m.decision(&[3.0]), 1.0);
        for bad in [
            "svm_type nu_svc\n",
            "svm_type c_svc\nkernel_type linear\n",
            "gamma x\n",
            "nonsense 1\nSV\n",
            "svm_type c_svc\nSV\n",
            "gamma 1\nnr_class 2\ntotal_sv 2\nrho 0\nlabel 1 -1\nSV\n1 1:1\n",
            "gamma 1\nnr_class 2\ntotal_sv 1\nrho 0\nlabel 1 -1\nSV\n1 1:1 1:2\n",
        ] {
            assert!(
                matches!(parse_model(bad, "m"), Err(FormatError::Parse { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn fmt_f64_round_trips() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-7,
            -3.5e-300,
            1e20,
            5.555555555555555,
            f64::MAX,
        ] {
            assert_eq!(fmt_f64(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }

    proptest! {
        #[test]
        fn parser_never_panics(s in "\\PC{0,200}") {
            let _ = parse_data(&s, "p");
            let _ = parse_model(&s, "p");
        }

        #[test]
        fn parser_never_panics_on_near_miss_lines(
            lines in proptest::collection::vec("[-+0-9.e: a-z]{0,30}", 0..8)
        ) {
            let s = lines.join("\n");
            if let Ok(d) = parse_data(&s, "p") {
                let _ = d.to_points(0, "p");
                let _ = d.labels_pm1("p");
            }
            let _ = parse_model(&format!("gamma 1\nnr_class 2\ntotal_sv 1\nrho 0\nlabel 1 -1\nSV\n{s}"), "p");
        }
    }
}
