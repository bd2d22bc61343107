//! The transition log, the exchange format with real robots: one CSV row
//! per transition `(s, a, s', goal)`. `trainer learn --transitions` writes
//! it, `trainer fit` reads it.
//!
//! Columns are found by name in the header, in any order, with the `csv`
//! crate: `s_<name>` for each component of `s`, `t_<name>` for the same
//! component of `s'`, `action` (an index) and `goal` (0 or 1); other
//! columns are ignored. The components of an observation are the `s_`
//! columns in header order, and their names go into the model. The SPEC §5
//! navigation header [`CSV_HEADER`] is one such log. A header whose `s_` and
//! `t_` columns do not pair up, that lacks `action` or `goal`, names a
//! column twice or has more than [`svrl_core::MAX_DIM`] components, and a
//! row with a bad value (not a number, beyond f32's range, not finite, an
//! action index past the limit, a goal flag other than 0/1) are refused
//! with the file, line and column. A UTF-8 byte-order mark is accepted.

use std::io::{Read, Write};
use std::path::Path;

use crate::task::{Obs, Transition};

/// The header line of the navigation task's transition log (SPEC §5).
pub const CSV_HEADER: &str = "s_d1,s_th1,s_d2,s_th2,action,t_d1,t_th1,t_d2,t_th2,goal";

/// A transition log: the observation names and the transitions.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionLog {
    /// Observation component names (the `s_` columns, in header order).
    pub observation_names: Vec<String>,
    /// The rows.
    pub transitions: Vec<Transition>,
}

impl TransitionLog {
    /// One more than the largest action index (0 for no row).
    pub fn actions_seen(&self) -> usize {
        self.transitions
            .iter()
            .map(|t| t.action + 1)
            .max()
            .unwrap_or(0)
    }
}

/// The header of a log of observation components `names`:
/// `s_<name>…,action,t_<name>…,goal`.
pub fn header<S: AsRef<str>>(names: &[S]) -> String {
    let cols = |prefix: &str| {
        names
            .iter()
            .map(|n| format!("{prefix}{}", n.as_ref()))
            .collect::<Vec<_>>()
            .join(",")
    };
    format!("{},action,{},goal", cols("s_"), cols("t_"))
}

/// Writes transitions as a log with the observation names `names`
/// ([`header`]). Floats use Rust's shortest round-trip decimal form, so
/// reading them back gives the same bits.
pub fn write_csv<S: AsRef<str>>(
    w: &mut dyn Write,
    names: &[S],
    transitions: &[Transition],
) -> std::io::Result<()> {
    writeln!(w, "{}", header(names))?;
    for t in transitions {
        for v in t.s.iter() {
            write!(w, "{v},")?;
        }
        write!(w, "{}", t.action)?;
        for v in t.s2.iter() {
            write!(w, ",{v}")?;
        }
        writeln!(w, ",{}", u8::from(t.goal))?;
    }
    Ok(())
}

/// A transition log that cannot be used.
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
    /// The header is not a transition log's.
    #[error("{file}:{line}: header{}: {problem}", column.map_or(String::new(), |c| format!(", column {c}")))]
    Header {
        /// The file.
        file: String,
        /// 1-based line of the header.
        line: u64,
        /// 1-based column, when one column is at fault.
        column: Option<usize>,
        /// What is wrong.
        problem: String,
    },
    /// A row is malformed.
    #[error("{file}:{line}: column {column} `{field}`: {problem}")]
    Row {
        /// The file.
        file: String,
        /// 1-based line number.
        line: u64,
        /// 1-based column.
        column: usize,
        /// The column name.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// The file is not CSV (unequal row lengths, bad UTF-8, …).
    #[error("{file}:{line}: {problem}")]
    Malformed {
        /// The file.
        file: String,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        problem: String,
    },
}

/// Where each field of a transition is in a row.
struct Layout {
    names: Vec<String>,
    s: Vec<usize>,
    t: Vec<usize>,
    action: usize,
    goal: usize,
    /// Position of each extra column a reader asked for, if present.
    extra: Vec<Option<usize>>,
    header: Vec<String>,
}

/// The extra columns of one row that the caller of [`parse_log_with`]
/// asked for, by their index in its list.
pub(crate) struct ExtraFields<'a> {
    file: &'a str,
    line: u64,
    layout: &'a Layout,
    record: &'a csv::StringRecord,
}

impl ExtraFields<'_> {
    /// The (trimmed) text of extra column `j`, if the header has it.
    pub(crate) fn get(&self, j: usize) -> Option<&str> {
        let i = self.layout.extra.get(j).copied().flatten()?;
        Some(self.record.get(i).unwrap_or(""))
    }

    /// A row error at extra column `j`, named `name` (a line error if the
    /// header lacks that column).
    pub(crate) fn error(&self, j: usize, name: &str, problem: String) -> CsvError {
        match self.layout.extra.get(j).copied().flatten() {
            Some(i) => CsvError::Row {
                file: self.file.to_string(),
                line: self.line,
                column: i + 1,
                field: name.to_string(),
                problem,
            },
            None => CsvError::Malformed {
                file: self.file.to_string(),
                line: self.line,
                problem: format!("no column `{name}`: {problem}"),
            },
        }
    }
}

fn layout(
    header: &csv::StringRecord,
    file: &str,
    line: u64,
    extra: &[&str],
) -> Result<Layout, CsvError> {
    let bad = |column: Option<usize>, problem: String| CsvError::Header {
        file: file.to_string(),
        line,
        column,
        problem,
    };
    let cols: Vec<String> = header
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let c = if i == 0 {
                c.trim_start_matches('\u{feff}')
            } else {
                c
            };
            c.trim().to_string()
        })
        .collect();
    let mut seen = std::collections::HashSet::new();
    for (i, c) in cols.iter().enumerate() {
        let ours = c == "action"
            || c == "goal"
            || c.starts_with("s_")
            || c.starts_with("t_")
            || extra.contains(&c.as_str());
        if ours && !seen.insert(c.as_str()) {
            return Err(bad(Some(i + 1), format!("column `{c}` is named twice")));
        }
    }
    let find = |name: &str| cols.iter().position(|c| c == name);
    let action = find("action").ok_or_else(|| bad(None, "no column `action`".into()))?;
    let goal = find("goal").ok_or_else(|| bad(None, "no column `goal`".into()))?;
    let mut names = Vec::new();
    let (mut s, mut t) = (Vec::new(), Vec::new());
    for (i, c) in cols.iter().enumerate() {
        if let Some(name) = c.strip_prefix("s_") {
            if name.is_empty() {
                return Err(bad(Some(i + 1), "column `s_` has no component name".into()));
            }
            if let Some(why) = crate::names::name_problem(name, crate::names::NameKind::Observation)
            {
                return Err(bad(
                    Some(i + 1),
                    format!("observation name {name:?} (column {c:?}) {why}"),
                ));
            }
            let partner = find(&format!("t_{name}")).ok_or_else(|| {
                bad(
                    Some(i + 1),
                    format!("column `{c}` has no partner `t_{name}`"),
                )
            })?;
            names.push(name.to_string());
            s.push(i);
            t.push(partner);
        } else if let Some(name) = c.strip_prefix("t_")
            && find(&format!("s_{name}")).is_none()
        {
            return Err(bad(
                Some(i + 1),
                format!("column `{c}` has no partner `s_{name}`"),
            ));
        }
    }
    if names.is_empty() {
        return Err(bad(
            None,
            "no observation columns (`s_<name>` with `t_<name>`)".into(),
        ));
    }
    if names.len() > svrl_core::MAX_DIM {
        return Err(bad(
            None,
            format!(
                "{} observation components, more than a model can have ({})",
                names.len(),
                svrl_core::MAX_DIM
            ),
        ));
    }
    let extra_at: Vec<Option<usize>> = extra.iter().map(|e| find(e)).collect();
    // The extra columns come in pairs, each pair all or none.
    for (names, at) in extra.chunks(2).zip(extra_at.chunks(2)) {
        if at.iter().any(Option::is_some)
            && let Some(j) = at.iter().position(Option::is_none)
        {
            return Err(bad(
                None,
                format!(
                    "the columns `{}` come together: `{}` is missing",
                    names.join(","),
                    names[j]
                ),
            ));
        }
    }
    Ok(Layout {
        names,
        s,
        t,
        action,
        goal,
        extra: extra_at,
        header: cols,
    })
}

/// A float field: a finite f32.
fn float(text: &str) -> Result<f32, String> {
    let v: f32 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() {
        return Ok(v);
    }
    let lower = text.to_ascii_lowercase();
    if lower.contains("inf") || lower.contains("nan") {
        Err(format!("`{text}` is not finite"))
    } else {
        Err(format!("`{text}` is out of range for f32"))
    }
}

/// Parses a transition log. `file` names the source in errors; action
/// indices must be below `max_actions`.
pub fn parse_log(
    reader: impl Read,
    file: &str,
    max_actions: usize,
) -> Result<TransitionLog, CsvError> {
    let mut transitions = Vec::new();
    let observation_names = parse_log_with(reader, file, max_actions, &[], |t, _| {
        transitions.push(t);
        Ok(())
    })?;
    Ok(TransitionLog {
        observation_names,
        transitions,
    })
}

/// The observation names of a log's header (its `s_` columns), from the
/// text of its header line; see [`parse_log`] for what is refused.
pub fn parse_header(header: &[u8], file: &str) -> Result<Vec<String>, CsvError> {
    parse_log_with(header, file, 0, &[], |_, _| Ok(()))
}

/// [`parse_log`] with the columns `extra` found by name too, all of them
/// or none (a header with only some is refused): `each` gets every row's
/// transition and those fields (`None` without them), in file order.
/// Returns the observation names.
pub(crate) fn parse_log_with(
    reader: impl Read,
    file: &str,
    max_actions: usize,
    extra: &[&str],
    mut each: impl FnMut(Transition, &ExtraFields<'_>) -> Result<(), CsvError>,
) -> Result<Vec<String>, CsvError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(reader);
    let malformed = |e: csv::Error| {
        let line = e.position().map_or(0, csv::Position::line);
        let problem = match e.kind() {
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("{len} fields, the header has {expected_len}"),
            csv::ErrorKind::Utf8 { .. } => "not valid UTF-8".to_string(),
            _ => e.to_string(),
        };
        if let csv::ErrorKind::Io(_) = e.kind() {
            return CsvError::Read {
                file: file.to_string(),
                source: std::io::Error::other(e.to_string()),
            };
        }
        CsvError::Malformed {
            file: file.to_string(),
            line,
            problem,
        }
    };
    let mut records = rdr.records();
    let header = match records.next() {
        Some(h) => h.map_err(malformed)?,
        None => {
            return Err(CsvError::Header {
                file: file.to_string(),
                line: 1,
                column: None,
                problem: format!("the file is empty (expected a header such as `{CSV_HEADER}`)"),
            });
        }
    };
    let header_line = header.position().map_or(1, csv::Position::line);
    let l = layout(&header, file, header_line, extra)?;
    for rec in records {
        let rec = rec.map_err(malformed)?;
        let line = rec.position().map_or(0, csv::Position::line);
        let field = |i: usize| rec.get(i).unwrap_or("");
        let bad = |i: usize, problem: String| CsvError::Row {
            file: file.to_string(),
            line,
            column: i + 1,
            field: l.header.get(i).cloned().unwrap_or_default(),
            problem,
        };
        let obs = |cols: &[usize]| -> Result<Obs, CsvError> {
            let mut v = [0f32; svrl_core::MAX_DIM];
            for (slot, &i) in v.iter_mut().zip(cols) {
                *slot = float(field(i)).map_err(|p| bad(i, p))?;
            }
            Ok(Obs::from_slice(&v[..cols.len()]).unwrap_or_default())
        };
        let s = obs(&l.s)?;
        let a = field(l.action);
        let action: usize = a
            .parse()
            .map_err(|_| bad(l.action, format!("`{a}` is not an action index")))?;
        if action >= max_actions {
            return Err(bad(
                l.action,
                format!("action {action} is not in 0..{max_actions}"),
            ));
        }
        let s2 = obs(&l.t)?;
        let goal = match field(l.goal) {
            "0" => false,
            "1" => true,
            other => return Err(bad(l.goal, format!("`{other}` is not 0 or 1"))),
        };
        let fields = ExtraFields {
            file,
            line,
            layout: &l,
            record: &rec,
        };
        let t = Transition {
            s,
            action,
            s2,
            goal,
        };
        each(t, &fields)?;
    }
    Ok(l.names)
}

/// Reads a transition log file (see [`parse_log`]).
pub fn read_log(path: &Path, max_actions: usize) -> Result<TransitionLog, CsvError> {
    read_with(path, |r, name| parse_log(r, name, max_actions))
}

/// Opens `path` and hands it, buffered, with its name for errors, to
/// `parse` (a reader of this module's log or of the `svm-q` mode's).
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

/// [`parse_log`]'s transitions only.
pub fn parse_csv(
    reader: impl Read,
    file: &str,
    max_actions: usize,
) -> Result<Vec<Transition>, CsvError> {
    parse_log(reader, file, max_actions).map(|l| l.transitions)
}

/// [`read_log`]'s transitions only.
pub fn read_csv(path: &Path, max_actions: usize) -> Result<Vec<Transition>, CsvError> {
    read_log(path, max_actions).map(|l| l.transitions)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: [f32; 4], a: usize, s2: [f32; 4], goal: bool) -> Transition {
        Transition {
            s: s.into(),
            action: a,
            s2: s2.into(),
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
        write_csv(&mut buf, &["d1", "th1", "d2", "th2"], &ts).unwrap();
        assert!(buf.starts_with(CSV_HEADER.as_bytes()));
        let back = parse_csv(&buf[..], "x.csv", 4).unwrap();
        assert_eq!(back, ts);
    }

    #[test]
    fn columns_are_found_by_name_in_any_order() {
        let text = "\u{feff}note,t_b,goal,s_a,action,t_a,s_b\nx,2,1,0.5,3,0.25,1.5\n\n";
        let log = parse_log(text.as_bytes(), "r.csv", 8).unwrap();
        assert_eq!(log.observation_names, ["a", "b"]);
        assert_eq!(log.transitions.len(), 1);
        let t = &log.transitions[0];
        assert_eq!(
            (t.s.as_slice(), t.s2.as_slice()),
            (&[0.5, 1.5][..], &[0.25, 2.0][..])
        );
        assert_eq!((t.action, t.goal), (3, true));
        assert_eq!(log.actions_seen(), 4);
    }

    #[test]
    fn bad_headers_name_the_column() {
        for (header, want) in [
            (
                "s_a,action,goal",
                "header, column 1: column `s_a` has no partner `t_a`",
            ),
            (
                "s_a,action,t_a,t_b,goal",
                "header, column 4: column `t_b` has no partner `s_b`",
            ),
            ("s_a,action,t_a", "header: no column `goal`"),
            (
                "s_a,s_a,action,t_a,goal",
                "header, column 2: column `s_a` is named twice",
            ),
            ("x,action,goal", "header: no observation columns"),
        ] {
            let e = parse_log(format!("{header}\n").as_bytes(), "h.csv", 4)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("h.csv:1: {want}")), "{e}");
        }
        let many: Vec<String> = (0..17)
            .flat_map(|i| [format!("s_{i}"), format!("t_{i}")])
            .collect();
        let e = parse_log(
            format!("{},action,goal\n", many.join(",")).as_bytes(),
            "h.csv",
            4,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("17 observation components"), "{e}");
    }

    #[test]
    fn bad_rows_name_file_line_and_field() {
        let cases = [
            (
                "1,2,3,4,0,1,2,3,4,0\n1,2,x,4,0,1,2,3,4,0\n",
                "log.csv:3: column 3 `s_d2`: `x` is not a number",
            ),
            (
                "1,2,3,4,7,1,2,3,4,0\n",
                "log.csv:2: column 5 `action`: action 7 is not in 0..4",
            ),
            ("1,2,3,4,0,1,2,3,4,2\n", "log.csv:2: column 10 `goal`"),
            (
                "1,2,3,4,0,1,2,3\n",
                "log.csv:2: 8 fields, the header has 10",
            ),
            (
                "1,2,3,4,0,1,NaN,3,4,0\n",
                "log.csv:2: column 7 `t_th1`: `NaN` is not finite",
            ),
            (
                "1,2,3,4,0,1,1e39,3,4,0\n",
                "log.csv:2: column 7 `t_th1`: `1e39` is out of range for f32",
            ),
        ];
        for (body, want) in cases {
            let text = format!("{CSV_HEADER}\n{body}");
            let e = parse_csv(text.as_bytes(), "log.csv", 4)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(want), "{e}");
        }
        let e = parse_csv(&b"s_a,action,t_a,goal\n\xff,0,1,0\n"[..], "log.csv", 4)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("log.csv:2"), "{e}");
        let e = parse_csv("a,b\n".as_bytes(), "log.csv", 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("header"), "{e}");
    }
}
