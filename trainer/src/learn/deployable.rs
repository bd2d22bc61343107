//! The deployable model file's contents, the same for every learning
//! mode: per-action RBF decision functions in f32, the task's world, its
//! observation and action names, and how the model was made.

use svrl_core::model::{ActionSpec, ModelSpec, ProvenanceSpec};

use crate::svm::SvmModel;
use crate::task::TaskInfo;

/// The model file's contents for per-action decision functions `gens`
/// (each in f32) made as `provenance` says: `task`'s world, its
/// observation and action names. Every learning mode's model goes through
/// here.
pub fn deployable_spec(
    gens: &[SvmModel],
    provenance: ProvenanceSpec,
    task: &TaskInfo,
) -> ModelSpec {
    let actions = gens
        .iter()
        .map(|g| ActionSpec {
            gamma: g.gamma as f32,
            bias: g.bias as f32,
            support_vectors: g.support_vectors.iter().map(|&x| x as f32).collect(),
            coefs: g.coef.iter().map(|&x| x as f32).collect(),
        })
        .collect();
    let mut spec = ModelSpec::new(task.dim(), actions).with_provenance(provenance);
    spec.world = task.world.clone();
    spec.observation_names = task.observation_names.clone();
    spec.action_names = task.action_names.clone();
    spec
}
