//! The one rule for the names that come from outside — a simulator's world,
//! observation and action names, the observation columns of a transition
//! log, `fit --world` — checked once where they enter, so that every output
//! they reach takes them as they are: C comments of the exports, CSV
//! headers (`s_<name>`, `t_<name>`), JSON, the model file.
//!
//! A name is 1 to [`NAME_MAX`] bytes of ASCII letters, digits and
//! [`PUNCTUATION`] (no space, comma, quote, `*` or `/`, so no CSV field
//! boundary and no comment delimiter). A component name (an observation or
//! action name) is moreover none of the log's own columns
//! ([`RESERVED_COLUMNS`]) and does not begin with `s_` or `t_`, so that
//! the columns of a log never collide.
//!
//! The C names of `trainer export --name` follow
//! [`crate::deploy::export::check_name`].

use svrl_core::model::NAME_MAX;

/// The characters a name may hold besides ASCII letters and digits.
pub const PUNCTUATION: &str = "_-.+:";

/// The columns of a transition log that are not observations.
pub const RESERVED_COLUMNS: &[&str] = &["action", "goal", "trial", "part"];

/// What a name names (for messages and the rule for components).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NameKind {
    /// A world's name.
    World,
    /// An observation component's name.
    Observation,
    /// An action's name.
    Action,
}

/// Why `name` breaks the rule for a `kind` name, if it does.
pub fn name_problem(name: &str, kind: NameKind) -> Option<String> {
    if name.is_empty() || name.len() > NAME_MAX {
        return Some(format!("must be 1 to {NAME_MAX} bytes"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || PUNCTUATION.contains(*c)))
    {
        return Some(format!(
            "holds {c:?}: a name is ASCII letters, digits and `{PUNCTUATION}`"
        ));
    }
    if kind != NameKind::World {
        if RESERVED_COLUMNS.contains(&name) {
            return Some(format!(
                "is a column of the transition log ({})",
                RESERVED_COLUMNS.join(", ")
            ));
        }
        if name.starts_with("s_") || name.starts_with("t_") {
            return Some("begins with `s_` or `t_`, the prefixes of the log's columns".into());
        }
    }
    None
}

/// Text from a model (or a path) for a C comment: characters outside
/// printable ASCII become `?`, and `/*` and `*/` are broken apart, so the
/// text can neither end the comment nor open another one. Names that
/// passed [`name_problem`] come out unchanged.
pub fn comment_text(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_graphic() || c == ' ' {
                c
            } else {
                '?'
            }
        })
        .collect();
    while out.contains("*/") || out.contains("/*") {
        out = out.replace("*/", "* /").replace("/*", "/ *");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_are_safe_everywhere_pass() {
        for name in [
            "x0",
            "a0:x0-",
            "a1:x0+",
            "torque-",
            "cart_velocity",
            "v1.2",
            "S_x",
        ] {
            assert_eq!(name_problem(name, NameKind::Observation), None, "{name}");
        }
        assert_eq!(name_problem("gym-MountainCar-v0", NameKind::World), None);
        // The log's columns are fine as a world's name.
        assert_eq!(name_problem("goal", NameKind::World), None);
    }

    #[test]
    fn names_that_could_break_an_output_or_collide_are_refused() {
        for (name, needle) in [
            ("", "1 to 32 bytes"),
            ("x".repeat(33).as_str(), "1 to 32 bytes"),
            ("s_a*/int evil_v=42;/*", "holds '*'"),
            ("a/b", "holds '/'"),
            ("a,b", "holds ','"),
            ("a b", "holds ' '"),
            ("a\"b", "holds '\"'"),
            ("é", "holds 'é'"),
            ("a\nb", "holds '\\n'"),
            ("a\\b", "holds '\\\\'"),
            ("action", "column of the transition log"),
            ("goal", "column of the transition log"),
            ("trial", "column of the transition log"),
            ("part", "column of the transition log"),
            ("s_x", "begins with `s_`"),
            ("t_", "begins with `s_` or `t_`"),
        ] {
            let e = name_problem(name, NameKind::Observation).unwrap_or_default();
            assert!(e.contains(needle), "{name:?}: {e}");
        }
    }

    #[test]
    fn comment_text_cannot_close_or_open_a_comment() {
        for text in [
            "s_a*/int evil_v=42;/*",
            "*/*/",
            "/*/",
            "a**//b",
            "x\n#define y",
        ] {
            let c = comment_text(text);
            assert!(!c.contains("*/") && !c.contains("/*"), "{text:?}: {c:?}");
            assert!(!c.contains('\n'), "{c:?}");
        }
        assert_eq!(comment_text("a0:x0-"), "a0:x0-");
        assert_eq!(comment_text("dir/model.bin"), "dir/model.bin");
    }
}
