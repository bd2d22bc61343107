//! The transition log of the `svm-q` mode: the SPEC §5 CSV with two more
//! columns, `trial` and `part`: the trial each transition was collected in,
//! and which of its learning updates (a trial still running after
//! `retrain_steps` steps is learned from in parts, from 0).
//!
//! The mode collects failed trials too and learns within long trials, so
//! the updates cannot be told apart by goal rows; the two numbers let
//! `trainer fit` replay the learning loop exactly. The reader also takes
//! the plain SPEC §5 log (a real robot's, or the paper-exact mode's),
//! which it splits into trials at its goal rows (a trial ends with its goal
//! row; rows after the last one are a last trial), numbered from 1, each
//! one part.
//!
//! A task whose rewards are not −1 per step with the goal as its only
//! terminal state has two more columns, `reward` and `terminated`; without
//! them a row is a goal-reaching task's step (reward −1, terminal at the
//! goal).

use std::io::{Read, Write};
use std::path::Path;

use super::values::Outcome;
use crate::learn::transition_csv::{self, CsvError, parse_log_with, read_with};
use crate::task::Transition;

/// The extra columns, after the SPEC §5 ones.
pub const EXTRA_COLUMNS: &str = "trial,part";

/// One row of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// The transition.
    pub transition: Transition,
    /// Its reward and whether `s'` is terminal.
    pub outcome: Outcome,
    /// The trial it was collected in, from 1.
    pub trial: u32,
    /// The learning update of that trial it was collected for, from 0.
    pub part: u32,
}

/// Writes the rows under observation names `names`, SPEC §5 columns
/// first, then `trial,part`, then `reward,terminated` if any row is not a
/// goal-reaching task's step. Floats are written in Rust's shortest
/// round-trip form, so they read back to the same bits.
pub fn write_csv(w: &mut dyn Write, names: &[String], rows: &[LogRow]) -> std::io::Result<()> {
    let rewards = rows
        .iter()
        .any(|r| r.outcome != Outcome::goal_task(r.transition.goal));
    let header = transition_csv::header(names);
    write!(w, "{header},{EXTRA_COLUMNS}")?;
    writeln!(w, "{}", if rewards { ",reward,terminated" } else { "" })?;
    for r in rows {
        let t = &r.transition;
        for v in t.s.iter() {
            write!(w, "{v},")?;
        }
        write!(w, "{}", t.action)?;
        for v in t.s2.iter() {
            write!(w, ",{v}")?;
        }
        write!(w, ",{},{},{}", u8::from(t.goal), r.trial, r.part)?;
        if rewards {
            write!(
                w,
                ",{},{}",
                r.outcome.reward,
                u8::from(r.outcome.terminated)
            )?;
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Reads a log with or without the extra columns (see the [module](self)
/// doc), its columns found by name as in
/// [`crate::learn::transition_csv`]. `(trial, part)` must not decrease
/// from row to row. `file` names the source in errors. Returns the
/// observation names and the rows.
pub fn parse_csv(
    reader: impl Read,
    file: &str,
    n_actions: usize,
) -> Result<(Vec<String>, Vec<LogRow>), CsvError> {
    const NAMES: [&str; 4] = ["trial", "part", "reward", "terminated"];
    let mut out: Vec<LogRow> = Vec::new();
    let mut next_trial = 1u32;
    let names = parse_log_with(reader, file, n_actions, &NAMES, |t, extra| {
        let number = |j: usize, text: &str| {
            text.parse::<u32>()
                .map_err(|_| extra.error(j, NAMES[j], format!("`{text}` is not a number ≥ 0")))
        };
        let outcome = match (extra.get(2), extra.get(3)) {
            (None, None) => Outcome::goal_task(t.goal),
            (Some(r), Some(d)) => {
                let reward = r
                    .parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        extra.error(2, NAMES[2], format!("`{r}` is not a finite number"))
                    })?;
                let terminated = match d {
                    "0" => false,
                    "1" => true,
                    _ => return Err(extra.error(3, NAMES[3], format!("`{d}` is not 0 or 1"))),
                };
                if t.goal && !terminated {
                    return Err(extra.error(3, NAMES[3], "a goal row must be terminated".into()));
                }
                Outcome { reward, terminated }
            }
            (Some(_), None) | (None, Some(_)) => {
                return Err(extra.error(
                    2,
                    NAMES[2],
                    "`reward` and `terminated` come together".into(),
                ));
            }
        };
        let row = match (extra.get(0), extra.get(1)) {
            (None, None) => {
                let r = LogRow {
                    transition: t,
                    outcome,
                    trial: next_trial,
                    part: 0,
                };
                if outcome.terminated {
                    next_trial += 1;
                }
                r
            }
            (Some(trial), Some(part)) => {
                let (trial, part) = (number(0, trial)?, number(1, part)?);
                if let Some(prev) = out.last()
                    && (trial, part) < (prev.trial, prev.part)
                {
                    return Err(extra.error(
                        0,
                        NAMES[0],
                        format!(
                            "trial {trial} part {part} after trial {} part {}: rows must be in order",
                            prev.trial, prev.part
                        ),
                    ));
                }
                LogRow {
                    transition: t,
                    outcome,
                    trial,
                    part,
                }
            }
            // The reader takes both extra columns or neither.
            (Some(_), None) | (None, Some(_)) => {
                return Err(extra.error(0, NAMES[0], "`trial` and `part` come together".into()));
            }
        };
        out.push(row);
        Ok(())
    })?;
    Ok((names, out))
}

/// Reads a log file (see [`parse_csv`]).
pub fn read_csv(path: &Path, n_actions: usize) -> Result<(Vec<String>, Vec<LogRow>), CsvError> {
    read_with(path, |r, name| parse_csv(r, name, n_actions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::transition_csv::CSV_HEADER;

    fn nav_names() -> Vec<String> {
        svrl_core::world::NavWorld::OBSERVATION_NAMES
            .map(String::from)
            .to_vec()
    }

    fn t(x: f32, goal: bool) -> Transition {
        Transition {
            s: [x, 0.25, 1.0 / 3.0, -3.1415925].into(),
            action: 2,
            s2: [x + 0.1, 1e-7, 0.5, 3.1415925].into(),
            goal,
        }
    }

    fn row(x: f32, goal: bool, trial: u32, part: u32) -> LogRow {
        LogRow {
            transition: t(x, goal),
            outcome: Outcome::goal_task(goal),
            trial,
            part,
        }
    }

    #[test]
    fn round_trips_bit_for_bit_with_trials_and_parts() {
        let rows = vec![
            row(1.0, false, 1, 0),
            row(1.1, false, 1, 1),
            row(1.2, true, 4, 0),
            row(0.7, false, 5, 2),
        ];
        let mut buf = Vec::new();
        write_csv(&mut buf, &nav_names(), &rows).unwrap();
        assert_eq!(
            parse_csv(&buf[..], "x.csv", 4).unwrap(),
            (nav_names(), rows)
        );
    }

    #[test]
    fn a_plain_log_is_split_at_goal_rows() {
        let ts = [
            t(1.0, false),
            t(1.1, true),
            t(0.5, false),
            t(0.6, true),
            t(0.2, false),
        ];
        let mut buf = Vec::new();
        let names = svrl_core::world::NavWorld::OBSERVATION_NAMES;
        transition_csv::write_csv(&mut buf, &names, &ts).unwrap();
        let (_, back) = parse_csv(&buf[..], "x.csv", 4).unwrap();
        let numbers: Vec<(u32, u32)> = back.iter().map(|r| (r.trial, r.part)).collect();
        assert_eq!(numbers, [(1, 0), (1, 0), (2, 0), (2, 0), (3, 0)]);
        assert_eq!(back[3].transition, ts[3]);
    }

    #[test]
    fn bad_extra_columns_name_file_line_and_field() {
        let r = "1,2,3,4,0,1,2,3,4,0";
        for (body, want) in [
            (
                format!("{r},x,0\n"),
                "log.csv:2: column 11 `trial`: `x` is not a number",
            ),
            (
                format!("{r},1,-1\n"),
                "log.csv:2: column 12 `part`: `-1` is not a number",
            ),
            (
                format!("{r},3,0\n{r},2,5\n"),
                "log.csv:3: column 11 `trial`: trial 2 part 5 after trial 3 part 0",
            ),
            (
                "1,2,3,4,9,1,2,3,4,0,1,0\n".to_string(),
                "log.csv:2: column 5 `action`",
            ),
            (format!("{r}\n"), "log.csv:2: 10 fields, the header has 12"),
        ] {
            let text = format!("{CSV_HEADER},{EXTRA_COLUMNS}\n{body}");
            let e = parse_csv(text.as_bytes(), "log.csv", 4)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(want), "{e}");
        }
        let e = parse_csv(format!("{CSV_HEADER},trial\n").as_bytes(), "log.csv", 4)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("log.csv:1: header: the columns `trial,part` come together"),
            "{e}"
        );
        // Columns by name, in any order, with a byte-order mark; only the
        // navigation task's observations.
        let text = "\u{feff}part,goal,t_th2,t_d2,t_th1,t_d1,action,s_d1,s_th1,s_d2,s_th2,trial\n\
                    1,0,4,3,2,1,2,1,2,3,4,7\n";
        let (names, rows) = parse_csv(text.as_bytes(), "log.csv", 4).unwrap();
        assert_eq!(names, nav_names());
        assert_eq!((rows[0].trial, rows[0].part), (7, 1));
        assert_eq!(rows[0].transition.s.as_slice(), &[1.0, 2.0, 3.0, 4.0][..]);
    }

    #[test]
    fn rewards_and_terminal_states_round_trip() {
        let mut rows = vec![row(1.0, false, 1, 0), row(1.1, false, 1, 0)];
        rows[0].outcome = Outcome {
            reward: 1.0,
            terminated: false,
        };
        rows[1].outcome = Outcome {
            reward: 0.5,
            terminated: true,
        };
        let mut buf = Vec::new();
        write_csv(&mut buf, &nav_names(), &rows).unwrap();
        let text = String::from_utf8(buf.clone()).unwrap();
        assert!(
            text.lines()
                .next()
                .unwrap()
                .ends_with(",trial,part,reward,terminated")
        );
        assert_eq!(parse_csv(&buf[..], "x.csv", 4).unwrap().1, rows);
        let bad = text.replace(",0.5,1", ",NaN,1");
        let e = parse_csv(bad.as_bytes(), "x.csv", 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`reward`: `NaN` is not a finite number"), "{e}");
    }
}
