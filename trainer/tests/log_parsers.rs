//! Property tests of the transition-log readers that find columns by name
//! (`transition_csv::parse_log`, on which `parse_header` and the svm-q
//! log's reader stand) and of the svm-q log (`svm_q::log`): any
//! dimension, column order and extra columns read back to the transitions
//! written; rows in order read back with their trial and part; anything
//! else is an error naming the file and line, never a panic.

use proptest::prelude::*;
use svrl_core::world::NavWorld;
use svrl_trainer::learn::transition_csv::{CSV_HEADER, parse_header, parse_log};
use svrl_trainer::svm_q::log::{EXTRA_COLUMNS, LogRow, parse_csv, write_csv};
use svrl_trainer::svm_q::values::Outcome;
use svrl_trainer::task::Transition;
use svrl_trainer::task::obs;

/// A log of `dim`-component transitions with its columns shuffled by
/// `order` and `extra` ignored columns, as text.
fn shuffled_log(names: &[String], rows: &[Transition], order: &[usize], extra: usize) -> String {
    let mut header: Vec<String> = names.iter().map(|n| format!("s_{n}")).collect();
    header.push("action".into());
    header.extend(names.iter().map(|n| format!("t_{n}")));
    header.push("goal".into());
    header.extend((0..extra).map(|i| format!("note{i}")));
    let cells = |t: &Transition| -> Vec<String> {
        let mut c: Vec<String> = t.s.iter().map(|v| v.to_string()).collect();
        c.push(t.action.to_string());
        c.extend(t.s2.iter().map(|v| v.to_string()));
        c.push(u8::from(t.goal).to_string());
        c.extend((0..extra).map(|i| format!("x{i}")));
        c
    };
    let permute = |v: Vec<String>| -> String {
        order
            .iter()
            .map(|&i| v[i].clone())
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut text = permute(header);
    for t in rows {
        text.push('\n');
        text.push_str(&permute(cells(t)));
    }
    text.push('\n');
    text
}

/// Dimension, distinct names, rows, a column order and extra columns.
fn any_log() -> impl Strategy<Value = (Vec<String>, Vec<Transition>, Vec<usize>, usize)> {
    (1usize..=16, 0usize..3).prop_flat_map(|(dim, extra)| {
        let names = proptest::collection::btree_set("[a-z][a-z0-9]{0,5}", dim)
            .prop_map(|s| s.into_iter().collect::<Vec<_>>());
        let row = (
            proptest::collection::vec(-1e30f32..1e30, dim),
            0usize..8,
            proptest::collection::vec(-1e30f32..1e30, dim),
            any::<bool>(),
        )
            .prop_map(|(s, action, s2, goal)| Transition {
                s: obs(&s),
                action,
                s2: obs(&s2),
                goal,
            });
        let rows = proptest::collection::vec(row, 0..12);
        let order = Just((0..2 * dim + 2 + extra).collect::<Vec<_>>()).prop_shuffle();
        (names, rows, order, Just(extra))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn a_log_in_any_column_order_reads_back_to_its_transitions(
        (names, rows, order, extra) in any_log()
    ) {
        let text = shuffled_log(&names, &rows, &order, extra);
        let log = parse_log(text.as_bytes(), "any.csv", 8).unwrap();
        // The components are the `s_` columns in header order.
        let mut by_position: Vec<(usize, &String)> = names
            .iter()
            .enumerate()
            .map(|(j, n)| (order.iter().position(|&i| i == j).unwrap(), n))
            .collect();
        by_position.sort();
        let want: Vec<String> = by_position.iter().map(|(_, n)| (*n).clone()).collect();
        prop_assert_eq!(&log.observation_names, &want);
        let header_only = text.lines().next().unwrap();
        prop_assert_eq!(parse_header(header_only.as_bytes(), "any.csv").unwrap(), want.clone());
        // Each row's components, in the order of the names read.
        let pick = |o: &svrl_trainer::task::Obs| -> Vec<f32> {
            want.iter()
                .map(|n| o.as_slice()[names.iter().position(|m| m == n).unwrap()])
                .collect()
        };
        prop_assert_eq!(log.transitions.len(), rows.len());
        for (got, t) in log.transitions.iter().zip(&rows) {
            prop_assert_eq!(got.s.as_slice(), &pick(&t.s)[..]);
            prop_assert_eq!(got.s2.as_slice(), &pick(&t.s2)[..]);
            prop_assert_eq!((got.action, got.goal), (t.action, t.goal));
        }
    }

    #[test]
    fn a_log_reader_never_panics_and_names_file_and_line(
        header in prop_oneof![
            Just(CSV_HEADER.to_string()),
            Just(format!("{CSV_HEADER},{EXTRA_COLUMNS}")),
            "[a-z_,]{0,40}",
        ],
        rows in proptest::collection::vec("[-0-9.,eNaIif x]{0,50}", 0..5),
    ) {
        let text = format!("{header}\n{}", rows.join("\n"));
        if let Err(e) = parse_log(text.as_bytes(), "p.csv", 4) {
            prop_assert!(e.to_string().starts_with("p.csv:"), "{}", e);
        }
        if let Err(e) = parse_csv(text.as_bytes(), "q.csv", 4) {
            prop_assert!(e.to_string().starts_with("q.csv:"), "{}", e);
        }
    }

    #[test]
    fn svm_q_logs_in_order_read_back_and_out_of_order_ones_are_refused(
        rows in proptest::collection::vec(
            (prop::array::uniform4(-1e6f32..1e6), 0usize..4, prop::array::uniform4(-1e6f32..1e6),
             any::<bool>(), 0u32..3, 0u32..3),
            1..12,
        ),
        swap in any::<prop::sample::Index>(),
    ) {
        // (trial, part) made non-decreasing by accumulating the draws.
        let mut trial = 1;
        let mut part = 0;
        let log: Vec<LogRow> = rows
            .iter()
            .map(|&(s, action, s2, goal, dt, dp)| {
                if dt > 0 {
                    trial += dt;
                    part = 0;
                }
                part += dp;
                LogRow {
                    transition: Transition { s: s.into(), action, s2: s2.into(), goal },
                    outcome: Outcome::goal_task(goal),
                    trial,
                    part,
                }
            })
            .collect();
        let mut buf = Vec::new();
        let names: Vec<String> = NavWorld::OBSERVATION_NAMES.map(String::from).to_vec();
        write_csv(&mut buf, &names, &log).unwrap();
        prop_assert_eq!(&parse_csv(&buf[..], "log.csv", 4).unwrap(), &(names.clone(), log.clone()));
        // Two rows swapped out of order: refused, naming the later row.
        let i = swap.index(log.len());
        if let Some(j) = (i + 1..log.len())
            .find(|&j| (log[j].trial, log[j].part) > (log[i].trial, log[i].part))
        {
            let mut bad = log.clone();
            bad.swap(i, j);
            let mut buf = Vec::new();
            write_csv(&mut buf, &names, &bad).unwrap();
            let e = parse_csv(&buf[..], "log.csv", 4).unwrap_err().to_string();
            prop_assert!(e.contains("rows must be in order"), "{}", e);
            prop_assert!(e.starts_with("log.csv:"), "{}", e);
        }
    }
}
