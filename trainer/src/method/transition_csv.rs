//! The transition log of SPEC §5, the exchange format with real robots: one
//! CSV row per transition, `s`, the action index, `s'` and the goal flag.
//! `trainer learn --transitions` writes it, `trainer fit` reads it.

use std::io::{BufRead, Write};
use std::path::Path;

use super::dataset::Transition;

/// The header line of the transition CSV (SPEC §5).
pub const CSV_HEADER: &str = "s_d1,s_th1,s_d2,s_th2,action,t_d1,t_th1,t_d2,t_th2,goal";

/// Writes transitions as SPEC §5 CSV. Floats use Rust's shortest
/// round-trip decimal form, so reading them back gives the same bits.
pub fn write_csv(w: &mut dyn Write, transitions: &[Transition]) -> std::io::Result<()> {
    writeln!(w, "{CSV_HEADER}")?;
    for t in transitions {
        let [a, b, c, d] = t.s;
        let [e, f, g, h] = t.s2;
        writeln!(
            w,
            "{a},{b},{c},{d},{},{e},{f},{g},{h},{}",
            t.action,
            u8::from(t.goal)
        )?;
    }
    Ok(())
}

/// A transition CSV that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CsvError {
    /// The file could not be read.
    #[error("cannot read {file}: {source}")]
    Read {
        /// The file.
        file: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The first line is not the expected header.
    #[error("{file}:1: expected the header `{CSV_HEADER}`")]
    Header {
        /// The file.
        file: String,
    },
    /// A row is malformed.
    #[error("{file}:{line}: field `{field}`: {problem}")]
    Row {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The column name.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
}

const FIELDS: [&str; 10] = [
    "s_d1", "s_th1", "s_d2", "s_th2", "action", "t_d1", "t_th1", "t_d2", "t_th2", "goal",
];

/// Parses one CSV data row.
pub(crate) fn parse_row(
    text: &str,
    n_actions: usize,
) -> Result<Transition, (&'static str, String)> {
    let cols: Vec<&str> = text.split(',').map(str::trim).collect();
    if cols.len() != FIELDS.len() {
        let field = FIELDS.get(cols.len()).copied().unwrap_or("goal");
        return Err((
            field,
            format!("expected {} fields, found {}", FIELDS.len(), cols.len()),
        ));
    }
    let float = |i: usize| -> Result<f32, (&'static str, String)> {
        let v: f32 = cols[i]
            .parse()
            .map_err(|_| (FIELDS[i], format!("`{}` is not a number", cols[i])))?;
        if !v.is_finite() {
            return Err((FIELDS[i], format!("`{}` is not finite", cols[i])));
        }
        Ok(v)
    };
    let s = [float(0)?, float(1)?, float(2)?, float(3)?];
    let action: usize = cols[4]
        .parse()
        .map_err(|_| ("action", format!("`{}` is not an action index", cols[4])))?;
    if action >= n_actions {
        return Err(("action", format!("{action} is not in 0..{n_actions}")));
    }
    let s2 = [float(5)?, float(6)?, float(7)?, float(8)?];
    let goal = match cols[9] {
        "0" => false,
        "1" => true,
        other => return Err(("goal", format!("`{other}` is not 0 or 1"))),
    };
    Ok(Transition {
        s,
        action,
        s2,
        goal,
    })
}

/// Reads SPEC §5 CSV text. `file` names the source in errors. Blank lines
/// are ignored.
pub fn parse_csv(
    reader: impl BufRead,
    file: &str,
    n_actions: usize,
) -> Result<Vec<Transition>, CsvError> {
    let mut out = Vec::new();
    for (i, line) in reader.lines().enumerate() {
        let line = line.map_err(|source| CsvError::Read {
            file: file.to_string(),
            source,
        })?;
        let text = line.trim();
        if i == 0 {
            if text.trim_start_matches('\u{feff}') != CSV_HEADER {
                return Err(CsvError::Header {
                    file: file.to_string(),
                });
            }
            continue;
        }
        if text.is_empty() {
            continue;
        }
        let t = parse_row(text, n_actions).map_err(|(field, problem)| CsvError::Row {
            file: file.to_string(),
            line: i + 1,
            field,
            problem,
        })?;
        out.push(t);
    }
    Ok(out)
}

/// Reads a SPEC §5 CSV file.
pub fn read_csv(path: &Path, n_actions: usize) -> Result<Vec<Transition>, CsvError> {
    read_with(path, |r, name| parse_csv(r, name, n_actions))
}

/// Opens `path` and hands it, buffered, with its name for errors, to
/// `parse` (a CSV reader of this module's or of the `svm-q` mode's log).
pub(crate) fn read_with<T>(
    path: &Path,
    parse: impl FnOnce(std::io::BufReader<std::fs::File>, &str) -> Result<T, CsvError>,
) -> Result<T, CsvError> {
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|source| CsvError::Read {
        file: name.clone(),
        source,
    })?;
    parse(std::io::BufReader::new(f), &name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: [f32; 4], a: usize, s2: [f32; 4], goal: bool) -> Transition {
        Transition {
            s,
            action: a,
            s2,
            goal,
        }
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let ts = vec![
            t(
                [1.5, 0.1, 0.7, -3.1415925],
                2,
                [1.4, 0.2, 0.6, 3.1415925],
                false,
            ),
            t([0.1000001, 1e-7, 0.5, 0.0], 0, [0.05, -2.5, 0.9, 1.0], true),
        ];
        let mut buf = Vec::new();
        write_csv(&mut buf, &ts).unwrap();
        let back = parse_csv(&buf[..], "x.csv", 4).unwrap();
        assert_eq!(back, ts);
    }

    #[test]
    fn bad_rows_name_file_line_and_field() {
        let cases = [
            ("1,2,3,4,0,1,2,3,4,0\n1,2,x,4,0,1,2,3,4,0\n", 3, "s_d2"),
            ("1,2,3,4,7,1,2,3,4,0\n", 2, "action"),
            ("1,2,3,4,0,1,2,3,4,2\n", 2, "goal"),
            ("1,2,3,4,0,1,2,3\n", 2, "t_th2"),
            ("1,2,3,4,0,1,NaN,3,4,0\n", 2, "t_th1"),
        ];
        for (body, line, field) in cases {
            let text = format!("{CSV_HEADER}\n{body}");
            let e = parse_csv(text.as_bytes(), "log.csv", 4)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("log.csv:{line}: field `{field}`")),
                "{e}"
            );
        }
        let e = parse_csv("a,b\n".as_bytes(), "log.csv", 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("header"), "{e}");
    }
}
