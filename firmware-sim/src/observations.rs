//! The observation CSV of the open loop.
//!
//! Format:
//!
//! * The first non-blank line is a header of comma-separated column names.
//!   It must name each observation component exactly once, in any order,
//!   by the names the model records (for a model without names, the
//!   world's: [`COLUMNS`] `d1,th1,d2,th2` for navigation); **other columns
//!   are ignored**, so a `--trace` file (which has
//!   `episode,step,d1,th1,d2,th2,…`) is a valid observation file; a column
//!   `s_<name>` stands for `<name>`, before a plain `<name>` column, so a
//!   transition log is one too (its `s` observations, even for components
//!   named like the log's `action` and `goal` columns).
//! * Every other non-blank line is a row with exactly as many fields as the
//!   header. The observation fields are parsed as f32 (Rust syntax:
//!   plain decimal or exponent notation; `NaN`/`inf` parse, and are then
//!   rejected by the model's observation check, not here). The ignored
//!   fields are not parsed.
//! * Fields are trimmed of spaces; `\r\n` line ends are accepted; blank
//!   lines are skipped; quoting is not supported (no field of this format
//!   needs it).
//!
//! Errors name the 1-based line number and the field.

use thiserror::Error;

/// The navigation world's observation columns, in observation order
/// `(d1, θ1, d2, θ2)`.
pub const COLUMNS: [&str; 4] = ["d1", "th1", "d2", "th2"];

/// One parsed observation row.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationRow {
    /// 1-based line number in the file.
    pub line: usize,
    /// The observation, in the model's component order.
    pub values: Vec<f32>,
}

/// Why an observation file was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CsvError {
    /// The file has no header line.
    #[error("the file is empty (expected a header with the columns {expected})")]
    Empty {
        /// The observation columns, comma-separated.
        expected: String,
    },
    /// The header does not name a required column.
    #[error("line {line}: the header has no column `{column}` (it needs {expected})")]
    MissingColumn {
        /// Line of the header.
        line: usize,
        /// The missing column.
        column: String,
        /// The observation columns, comma-separated.
        expected: String,
    },
    /// The header names a required column twice.
    #[error("line {line}: the header names column `{column}` twice")]
    DuplicateColumn {
        /// Line of the header.
        line: usize,
        /// The repeated column.
        column: String,
    },
    /// A row has the wrong number of fields.
    #[error("line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        /// Line of the row.
        line: usize,
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field is not a number.
    #[error("line {line}, field `{column}` (column {index}): {text:?} is not a number")]
    BadNumber {
        /// Line of the row.
        line: usize,
        /// Column name.
        column: String,
        /// 1-based column position.
        index: usize,
        /// The field's text.
        text: String,
    },
    /// The header is followed by no row.
    #[error("no observation rows after the header")]
    NoRows,
}

/// Parses an observation file's text; `columns` are the observation
/// components' names, in order (a leading UTF-8 byte-order mark is
/// skipped, as every CSV reader of svrl does).
pub fn parse<S: AsRef<str>>(text: &str, columns: &[S]) -> Result<Vec<ObservationRow>, CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let expected = columns
        .iter()
        .map(AsRef::as_ref)
        .collect::<Vec<_>>()
        .join(",");
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let (header_line, header) = lines.next().ok_or_else(|| CsvError::Empty {
        expected: expected.clone(),
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut positions = vec![0usize; columns.len()];
    for (slot, column) in positions.iter_mut().zip(columns) {
        let column = column.as_ref();
        // A transition log names the observation `s_<name>`: it is a valid
        // observation file too. Its `s_` column is the observation even
        // where a plain `<name>` column exists (a log's `action` and
        // `goal`, or an observation `s_x` beside `x`).
        let prefixed = format!("s_{column}");
        let wanted = if names.contains(&prefixed.as_str()) {
            prefixed.as_str()
        } else {
            column
        };
        let mut found = names.iter().enumerate().filter(|(_, n)| **n == wanted);
        let (pos, _) = found.next().ok_or_else(|| CsvError::MissingColumn {
            line: header_line,
            column: column.to_string(),
            expected: expected.clone(),
        })?;
        if found.next().is_some() {
            return Err(CsvError::DuplicateColumn {
                line: header_line,
                column: column.to_string(),
            });
        }
        *slot = pos;
    }
    let mut rows = Vec::new();
    for (line, text) in lines {
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(CsvError::FieldCount {
                line,
                found: fields.len(),
                expected: names.len(),
            });
        }
        let mut values = vec![0.0f32; columns.len()];
        for ((value, &pos), column) in values.iter_mut().zip(&positions).zip(columns) {
            // `pos < names.len() == fields.len()`.
            let field = fields.get(pos).copied().unwrap_or_default();
            *value = field.parse().map_err(|_| CsvError::BadNumber {
                line,
                column: column.as_ref().to_string(),
                index: pos + 1,
                text: field.to_string(),
            })?;
        }
        rows.push(ObservationRow { line, values });
    }
    if rows.is_empty() {
        return Err(CsvError::NoRows);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn parse(text: &str) -> Result<Vec<ObservationRow>, CsvError> {
        super::parse(text, &COLUMNS)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any text: a result or an error, never a panic; errors are one line.
        #[test]
        fn parser_never_panics(body in "[-0-9.,eNaIif d1th2\\n]{0,120}") {
            let text = format!("d1,th1,d2,th2\n{body}");
            if let Err(e) = parse(&text) {
                prop_assert_eq!(e.to_string().lines().count(), 1);
            }
            let _ = parse(&body);
        }
    }

    #[test]
    fn plain_file() {
        let rows = parse("d1,th1,d2,th2\n1.5,0.25,0.7,-3.0\n2,1e-1,3,0\n").unwrap();
        assert_eq!(
            rows,
            vec![
                ObservationRow {
                    line: 2,
                    values: vec![1.5, 0.25, 0.7, -3.0]
                },
                ObservationRow {
                    line: 3,
                    values: vec![2.0, 0.1, 3.0, 0.0]
                },
            ]
        );
    }

    #[test]
    fn a_logs_s_columns_are_the_observation_whatever_the_names() {
        // Components named like the log's own columns, and `x` beside `s_x`.
        let log = "s_action,s_goal,action,t_action,t_goal,goal\n1,2,3,4,5,1\n";
        let rows = super::parse(log, &["action", "goal"]).unwrap();
        assert_eq!(rows[0].values, [1.0, 2.0]);
        let log = "s_x,s_s_x,action,t_x,t_s_x,goal\n1,2,0,3,4,0\n";
        let rows = super::parse(log, &["x", "s_x"]).unwrap();
        assert_eq!(rows[0].values, [1.0, 2.0]);
    }

    #[test]
    fn columns_by_name_extra_ignored_crlf_blank_lines_spaces() {
        let text =
            "\r\nepisode, th2 ,d2,note,th1,d1\r\n0, 4, 3, hello, 2, 1\r\n\r\n  \n1,8,7,x,6,5";
        let rows = parse(text).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].line, 3);
        assert_eq!(rows[0].values, [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(rows[1].line, 6);
        assert_eq!(rows[1].values, [5.0, 6.0, 7.0, 8.0]);
        let mc = super::parse(
            "step,velocity,position\n1,0.01,-0.5\n",
            &["position", "velocity"],
        );
        assert_eq!(mc.unwrap()[0].values, [-0.5, 0.01]);
    }

    #[test]
    fn non_finite_text_parses_for_the_model_to_reject() {
        let rows = parse("d1,th1,d2,th2\nNaN,inf,-inf,1e39\n").unwrap();
        let v = &rows[0].values;
        assert!(v[0].is_nan());
        assert_eq!(v[1], f32::INFINITY);
        assert_eq!(v[2], f32::NEG_INFINITY);
        assert_eq!(v[3], f32::INFINITY);
    }

    #[test]
    fn errors_name_line_and_field() {
        let empty = CsvError::Empty {
            expected: "d1,th1,d2,th2".into(),
        };
        assert_eq!(parse(""), Err(empty.clone()));
        assert_eq!(parse("\n \n"), Err(empty));
        assert_eq!(parse("d1,th1,d2,th2\n"), Err(CsvError::NoRows));
        assert_eq!(
            parse("d1,th1,d2\n1,2,3\n"),
            Err(CsvError::MissingColumn {
                line: 1,
                column: "th2".into(),
                expected: "d1,th1,d2,th2".into()
            })
        );
        assert_eq!(
            parse("d1,th1,d2,th2,d1\n1,2,3,4,5\n"),
            Err(CsvError::DuplicateColumn {
                line: 1,
                column: "d1".into()
            })
        );
        assert_eq!(
            parse("d1,th1,d2,th2\n1,2,3,4\n1,2,3\n"),
            Err(CsvError::FieldCount {
                line: 3,
                found: 3,
                expected: 4
            })
        );
        let e = parse("d1,th1,d2,th2\n1,2,3,4\n\n1,abc,3,4\n").unwrap_err();
        assert_eq!(
            e,
            CsvError::BadNumber {
                line: 4,
                column: "th1".into(),
                index: 2,
                text: "abc".into()
            }
        );
        assert_eq!(
            e.to_string(),
            "line 4, field `th1` (column 2): \"abc\" is not a number"
        );
        assert!(matches!(
            parse("d1,th1,d2,th2\n1,,3,4\n"),
            Err(CsvError::BadNumber { line: 2, .. })
        ));
    }

    #[test]
    fn ignored_columns_are_not_parsed() {
        let rows = parse("x,d1,th1,d2,th2\nnot a number,1,2,3,4\n").unwrap();
        assert_eq!(rows[0].values, [1.0, 2.0, 3.0, 4.0]);
    }
}
