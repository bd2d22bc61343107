//! The deploy rule of a model's method, as the comments of both export
//! formats state it.

/// The deploy rule of a model made by `method`, for the generated comments.
pub fn deploy_rule(method: &str) -> String {
    match method {
        "svm-q" => "Deploy rule (svm-q model): take the action with the largest
              * decision value g_k(x) (greedy; epsilon-greedy while exploring). The
              * sign of g_k does not choose the action: every g_k may be negative."
            .into(),
        svrl_core::model::PAPER_METHOD => {
            "Deploy rule (paper model): pick uniformly among the actions with
              * g_k(x) > 0 (a uniformly random one if none is, or with probability
              * epsilon)."
                .into()
        }
        other => format!(
            "Deploy rule: unknown to this export (the model's method is `{}`);
              * see that method's documentation.",
            crate::names::comment_text(other)
        ),
    }
}
