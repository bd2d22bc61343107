//! Property tests of the trainer's text parsers (transition CSV, TOML
//! config) — never a panic, errors name the line — and degenerate data:
//! one class only, duplicate points, a single transition, an empty log.

use proptest::prelude::*;
use svrl_core::Model;
use svrl_trainer::learn::LearnParams;
use svrl_trainer::learn::transition_csv::{CSV_HEADER, parse_csv, write_csv};
use svrl_trainer::paper::fit;
use svrl_trainer::task::TaskInfo;
use svrl_trainer::task::Transition;

use crate::util::params;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn csv_parser_never_panics_and_names_the_line(
        rows in proptest::collection::vec("[-0-9.,eNaIif ]{0,60}", 0..6)
    ) {
        let text = format!("{CSV_HEADER}\n{}", rows.join("\n"));
        if let Err(e) = parse_csv(text.as_bytes(), "p.csv", 4) {
            let msg = e.to_string();
            prop_assert!(msg.starts_with("p.csv:"), "{}", msg);
        }
    }

    #[test]
    fn csv_round_trips_any_finite_transitions(
        v in proptest::collection::vec((prop::array::uniform4(-1e6f32..1e6), 0usize..4,
                                        prop::array::uniform4(-1e6f32..1e6), any::<bool>()), 0..20)
    ) {
        let ts: Vec<Transition> = v.into_iter()
            .map(|(s, action, s2, goal)| Transition {
                s: s.into(),
                action,
                s2: s2.into(),
                goal,
            })
            .collect();
        let mut buf = Vec::new();
        write_csv(&mut buf, &["d1", "th1", "d2", "th2"], &ts).unwrap();
        prop_assert_eq!(parse_csv(&buf[..], "x.csv", 4).unwrap(), ts);
    }

    #[test]
    fn toml_parser_never_panics(text in "[a-z_= 0-9.\"\\n\\[\\]-]{0,80}") {
        if let Err(e) = LearnParams::from_toml_str(&text) {
            prop_assert_eq!(e.to_string().lines().count(), 1);
        }
    }
}

fn t(s: [f32; 4], action: usize, s2: [f32; 4], goal: bool) -> Transition {
    Transition {
        s: s.into(),
        action,
        s2: s2.into(),
        goal,
    }
}

fn check_model(bytes: &[u8]) -> Model<'_> {
    let m = Model::from_bytes(bytes).expect("model loads");
    for a in m.actions() {
        assert!(a.bias().is_finite());
        assert!(a.coefs().all(f32::is_finite));
    }
    m
}

#[test]
fn a_single_transition_gives_a_constant_model() {
    let (l, _) = fit(
        &params(),
        TaskInfo::navigation(),
        &[t([0.2, 0.1, 0.9, 0.3], 0, [0.05, 0.0, 0.9, 0.3], true)],
    )
    .unwrap();
    let m = check_model(l.model_bytes().unwrap());
    assert_eq!(m.total_support_vectors(), 0);
    let obs = [1.0, 0.0, 1.0, 0.0];
    // The one goal transition makes advance positive; the others have no data.
    assert_eq!(m.decision(0, &obs).unwrap(), Some(1.0));
    for k in 1..4 {
        assert_eq!(m.decision(k, &obs).unwrap(), Some(-1.0));
    }
}

#[test]
fn one_class_only_and_duplicates_finish_without_nan() {
    // No goal at all: every value is "none", generalization leaves everything out.
    let rows: Vec<Transition> = (0..50)
        .map(|i| {
            let x = i as f32 * 0.05;
            t(
                [1.0 + x, 0.1, 1.0, 0.2],
                i % 4,
                [1.1 + x, 0.1, 1.0, 0.2],
                false,
            )
        })
        .collect();
    let (l, _) = fit(&params(), TaskInfo::navigation(), &rows).unwrap();
    let m = check_model(l.model_bytes().unwrap());
    assert_eq!(m.total_support_vectors(), 0);
    // Exact duplicates (with d_th = 0 they are all kept): the kernel matrix is
    // singular, the solver must still finish.
    let p = LearnParams {
        d_th: 0.0,
        ..LearnParams::default()
    }
    .validate()
    .unwrap();
    let dup: Vec<Transition> = (0..40)
        .map(|i| {
            let goal = i % 2 == 0;
            t(
                [0.3, 0.0, 1.0, 0.0],
                0,
                [if goal { 0.05 } else { 0.5 }, 0.0, 1.0, 0.0],
                goal,
            )
        })
        .collect();
    let (l, retrainings) = fit(&p, TaskInfo::navigation(), &dup).unwrap();
    assert_eq!(retrainings, 21, "one per goal row, one for the last row");
    check_model(l.model_bytes().unwrap());
}

#[test]
fn an_empty_log_gives_no_model() {
    let (l, retrainings) = fit(&params(), TaskInfo::navigation(), &[]).unwrap();
    assert!(l.model_bytes().is_none());
    assert_eq!(retrainings, 0);
}
