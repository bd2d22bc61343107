//! Tests of the protocol's messages: declarations and replies of both
//! versions, checked field by field.

use super::*;

fn step(line: &str) -> Result<Reply, Failure> {
    Reply::parse(line, 2, 1, Asked::Step, 0)
}

fn step2(line: &str, seq: u64) -> Result<Reply, Failure> {
    Reply::parse(line, 1, 2, Asked::Step, seq)
}

#[test]
fn declarations_are_checked() {
    let d = Declaration::parse(
        r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":3,"bounds":[[-1,1],null],"trial_cap":9}"#,
    )
    .unwrap();
    assert_eq!(d.observation_names, ["x0", "x1"]);
    assert_eq!(d.action_names, ["a0", "a1", "a2"]);
    assert_eq!(d.trial_cap, Some(9));
    assert_eq!(d.bounds[1], None);
    assert_eq!(
        (d.protocol, d.reward_threshold, &d.defaults),
        (1, None, &None)
    );
    for (line, needle) in [
        (
            r#"{"protocol":3,"world":"w","obs_dim":2,"n_actions":3}"#,
            "protocol 3",
        ),
        (
            r#"{"protocol":1,"world":"navigation","obs_dim":2,"n_actions":3}"#,
            "built-in",
        ),
        (
            r#"{"protocol":1,"world":"a,b","obs_dim":2,"n_actions":3}"#,
            "holds ','",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":17,"n_actions":3}"#,
            "obs_dim 17",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":9}"#,
            "n_actions 9",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"action_names":["l","l"]}"#,
            "twice",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"observation_names":["a"]}"#,
            "1 observation names for 2",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"bounds":[[1,0]]}"#,
            "low < high",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"trial_cap":0}"#,
            "trial_cap 0",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"colour":1}"#,
            "unknown field `colour`",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"reward_threshold":1}"#,
            "`reward_threshold` needs protocol 2",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"bounds":[[0,1,"periodic"]]}"#,
            "need protocol 2",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1e400,"n_actions":2}"#,
            "beyond the range",
        ),
        (r#"{"error":"no licence"}"#, "reported an error: no licence"),
        (
            r#"{"protocol":1,"world":"w*/int x;/*","obs_dim":1,"n_actions":2}"#,
            "holds '*'",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"observation_names":["action","b"]}"#,
            "column of the transition log",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":2,"n_actions":2,"observation_names":["x","s_x"]}"#,
            "begins with `s_`",
        ),
        (
            r#"{"protocol":1,"world":"w","obs_dim":1,"n_actions":2,"action_names":["a b","c"]}"#,
            "action name 0 \"a b\" holds ' '",
        ),
        ("[1]", "not a JSON object"),
    ] {
        let e = Declaration::parse(line).unwrap_err().to_string();
        assert!(e.contains(needle), "{line}: {e}");
    }
}

#[test]
fn protocol_2_declarations_bring_periodic_bounds_threshold_and_defaults() {
    let d = Declaration::parse(
        r#"{"protocol":2,"world":"w","obs_dim":4,"n_actions":2,
            "bounds":[[-1,1],[-3.5,3.5,"periodic"],{"low":0,"high":2,"periodic":true},null],
            "max_episode_steps":500,"reward_threshold":475.0,
            "defaults":{"trials":40,"svm_q":{"sigma_gen":0.4}}}"#,
    )
    .unwrap();
    assert_eq!(d.protocol, 2);
    let periodic: Vec<_> = d.bounds.iter().map(|b| b.map(|b| b.periodic)).collect();
    assert_eq!(periodic, [Some(false), Some(true), Some(true), None]);
    assert_eq!(d.bounds[1].map(|b| (b.low, b.high)), Some((-3.5, 3.5)));
    assert_eq!(d.trial_cap, Some(500));
    assert_eq!(d.reward_threshold, Some(475.0));
    let defaults = d.defaults.unwrap();
    assert_eq!(defaults["trials"].as_integer(), Some(40));
    assert_eq!(defaults["svm_q"]["sigma_gen"].as_float(), Some(0.4));
    for (rest, needle) in [
        (r#""defaults":[1]"#, "not an object"),
        (r#""defaults":{"trials":null}"#, "null is not allowed"),
        (r#""reward_threshold":"high""#, "not a number"),
        (r#""reward_threshold":1e400"#, "beyond the range"),
        (r#""max_episode_steps":0"#, "max_episode_steps 0"),
        (r#""max_episode_steps":5,"trial_cap":6"#, "differ"),
        (r#""bounds":[[0,1,"angle"]]"#, "not null, [low, high]"),
        (
            r#""bounds":[{"low":0,"high":1,"wrap":true}]"#,
            "unknown field `wrap`",
        ),
        (r#""bounds":[{"low":0,"periodic":true}]"#, "bounds 0 is"),
        (r#""bounds":[[0,1e39]]"#, "not finite"),
    ] {
        let line = format!(r#"{{"protocol":2,"world":"w","obs_dim":1,"n_actions":2,{rest}}}"#);
        let e = Declaration::parse(&line).unwrap_err().to_string();
        assert!(e.contains(needle), "{line}: {e}");
    }
}

#[test]
fn protocol_1_replies_are_checked() {
    let r = step(r#"{"observation":[1,2.5],"goal":true}"#).unwrap();
    assert_eq!(r.observation.as_slice(), [1.0, 2.5]);
    assert!(r.goal && r.terminated && !r.truncated && !r.reset && !r.collided);
    assert_eq!(r.reward, STEP_REWARD);
    for (line, needle) in [
        (r#"{"observation":[1]}"#, "1 components"),
        (r#"{"observation":[1,NaN],"goal":false}"#, "NaN or Infinity"),
        (
            r#"{"observation":[1,-Infinity],"goal":false}"#,
            "NaN or Infinity",
        ),
        (r#"{"observation":[1,1e39],"goal":false}"#, "component 1"),
        (r#"{"observation":[1,-1.5e6],"goal":false}"#, "beyond ±1e6"),
        (r#"{"observation":[1,2]}"#, "no `goal`"),
        (r#"{"goal":true}"#, "no `observation`"),
        (r#"{"error":"motor fault"}"#, "motor fault"),
        (r#"{"error":"two\nlines"}"#, "two\nlines"),
        ("hello", "malformed"),
        (r#"{"observation":"NaN","goal":false}"#, "not a list"),
        (r#"{"observation":[1,"a"],"goal":false}"#, "component 1"),
        (r#"{"observation":[1,2],"goal":1}"#, "not true or false"),
        (
            r#"{"observation":[1,2],"goal":false,"reward":3}"#,
            "`reward` needs protocol 2",
        ),
        (
            r#"{"observation":[1,2],"goal":false,"seq":3}"#,
            "`seq` needs protocol 2",
        ),
    ] {
        let e = step(line).unwrap_err().to_string();
        assert!(e.contains(needle), "{line}: {e}");
    }
}

#[test]
fn reset_replies_carry_no_step_fields() {
    let ok = Reply::parse(r#"{"observation":[1,2]}"#, 2, 1, Asked::Reset, 0).unwrap();
    assert!(!ok.goal && !ok.terminated);
    for field in [
        "goal",
        "reset",
        "collided",
        "reward",
        "terminated",
        "truncated",
    ] {
        for protocol in [1, 2] {
            let line = format!(r#"{{"seq":4,"observation":[1,2],"{field}":false}}"#);
            let line = if protocol == 1 {
                line.replace(r#""seq":4,"#, "")
            } else {
                line
            };
            let e = Reply::parse(&line, 2, protocol, Asked::Reset, 4)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!("unknown field `{field}` in a reset reply")),
                "{e}"
            );
        }
    }
}

#[test]
fn protocol_2_replies_carry_reward_ends_and_the_sequence_number() {
    let r = step2(r#"{"seq":7,"observation":[0.5]}"#, 7).unwrap();
    assert_eq!(r.reward, -1.0);
    assert!(!r.goal && !r.terminated && !r.truncated);
    let r = step2(
        r#"{"seq":7,"observation":[0.5],"reward":1.5,"terminated":true}"#,
        7,
    )
    .unwrap();
    assert!(r.terminated && !r.goal && r.reward == 1.5);
    let r = step2(r#"{"seq":7,"observation":[0.5],"goal":true}"#, 7).unwrap();
    assert!(r.goal && r.terminated && !r.truncated);
    let r = step2(r#"{"seq":7,"observation":[0.5],"truncated":true}"#, 7).unwrap();
    assert!(r.truncated && !r.terminated);
    let r = step2(
        r#"{"seq":7,"observation":[0.5],"terminated":true,"truncated":true}"#,
        7,
    )
    .unwrap();
    assert!(r.terminated && !r.truncated, "the terminal state wins");
    for (line, needle) in [
        (r#"{"observation":[0.5]}"#, "no `seq`"),
        (r#"{"seq":6,"observation":[0.5]}"#, "seq 6"),
        (r#"{"seq":8,"observation":[0.5]}"#, "seq 8"),
        (r#"{"seq":-7,"observation":[0.5]}"#, "not a whole number"),
        (r#"{"seq":7,"observation":[0.5],"reward":1e39}"#, "reward"),
        (r#"{"seq":7,"observation":[0.5],"reward":-1e39}"#, "reward"),
        (r#"{"seq":7,"observation":[0.5],"reward":NaN}"#, "NaN"),
        (
            r#"{"seq":7,"observation":[0.5],"reward":"1"}"#,
            "not a number",
        ),
        (
            r#"{"seq":7,"observation":[0.5],"goal":true,"truncated":true}"#,
            "`goal` with `truncated`",
        ),
        (
            r#"{"seq":7,"observation":[0.5],"goal":true,"terminated":false}"#,
            "`goal` with `terminated: false`",
        ),
        (
            r#"{"seq":7,"observation":[0.5],"reset":true,"terminated":true}"#,
            "`reset` with",
        ),
        (
            r#"{"seq":7,"observation":[0.5],"done":true}"#,
            "unknown field `done`",
        ),
        (
            r#"{"seq":7,"observation":[0.5],"terminated":0}"#,
            "not true or false",
        ),
    ] {
        let e = step2(line, 7).unwrap_err().to_string();
        assert!(e.contains(needle), "{line}: {e}");
    }
    // An error reply is the simulator's, with or without a sequence number.
    let e = step2(r#"{"error":"fault"}"#, 7).unwrap_err().to_string();
    assert!(e.contains("fault"), "{e}");
}

#[test]
fn messages_carry_the_sequence_number_in_protocol_2_only() {
    assert_eq!(reset_message(1, 5, 1), r#"{"op":"reset","seed":5}"#);
    assert_eq!(reset_message(2, 5, 1), r#"{"op":"reset","seed":5,"seq":1}"#);
    assert_eq!(step_message(1, 2, 3), r#"{"op":"step","action":2}"#);
    assert_eq!(step_message(2, 2, 3), r#"{"op":"step","action":2,"seq":3}"#);
    assert_eq!(close_message(1, 4), r#"{"op":"close"}"#);
    assert_eq!(close_message(2, 4), r#"{"op":"close","seq":4}"#);
}
