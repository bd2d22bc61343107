//! The parameters of a run in a simulator's world: the trainer's defaults
//! for a simulator ([`LearnParams::for_simulator`]) ← what the simulator
//! declares (its `defaults` and its trial cap) ← a `--config` file ←
//! overrides given as a table (the Python package's keyword arguments) ←
//! the flags, validated once. `trainer learn --env-cmd` and the Python
//! package's `svrl.learn` resolve through this one function, so the same
//! declaration and the same parameters give the same run.

use std::path::Path;

use super::Declaration;
use crate::learn::params::{LearnParams, ValidParams};

/// The parameter table a declaration brings: its `defaults`, and its
/// trial cap as `trial_cap` unless the defaults set one.
pub fn declared_table(decl: &Declaration) -> toml::Table {
    let mut sim = decl.defaults.clone().unwrap_or_default();
    if let Some(cap) = decl.trial_cap
        && !sim.contains_key("trial_cap")
    {
        sim.insert("trial_cap".into(), i64::from(cap).into());
    }
    sim
}

/// `base` (the defaults of a simulator, [`LearnParams::for_simulator`]) ←
/// `sim` (the parameters the simulator declares, a table of the config
/// file's structure, see [`declared_table`]) ← the TOML file `config` ←
/// `apply` (the flags), validated. Tables merge key by key, so a config's
/// `[svm_q]` keeps the simulator's other `svm_q` keys.
///
/// # Errors
///
/// A key of `sim` or of the config that is unknown or of the wrong type
/// (naming the key), `world` in `sim`, an unreadable config, or a value
/// out of range.
pub fn resolve_with(
    config: Option<&Path>,
    base: LearnParams,
    sim: &toml::Table,
    apply: impl FnOnce(&mut LearnParams),
) -> anyhow::Result<ValidParams> {
    resolve_over(config, base, sim, &toml::Table::new(), apply)
}

/// [`resolve_with`] with `over` (a table of the config file's structure)
/// merged over the config file and under `apply`; a bad key of it is
/// reported as `parameter (key `K`): …`.
///
/// # Errors
///
/// Those of [`resolve_with`], and a key of `over` that is unknown or of
/// the wrong type.
pub fn resolve_over(
    config: Option<&Path>,
    base: LearnParams,
    sim: &toml::Table,
    over: &toml::Table,
    apply: impl FnOnce(&mut LearnParams),
) -> anyhow::Result<ValidParams> {
    let base_world = base.world;
    let table = |p: &LearnParams| -> anyhow::Result<toml::Table> {
        let mut t = toml::Table::try_from(p)?;
        t.insert("svm_q".into(), toml::Value::try_from(&p.svm_q)?);
        Ok(t)
    };
    let mut merged = table(&base)?;
    if sim.contains_key("world") {
        anyhow::bail!("the simulator's defaults set `world`: the simulator is the world");
    }
    let base_table = merged.clone();
    merge_tables(&mut merged, sim.clone());
    let mut p: LearnParams = merged.clone().try_into().map_err(|e: toml::de::Error| {
        // TOML names a bad value's type but not its key: find the key.
        let key = culprit(&base_table, sim);
        anyhow::anyhow!("the simulator's defaults{key}: {}", e.message())
    })?;
    if let Some(path) = config {
        // Read and checked alone first: its errors name line and column.
        LearnParams::from_toml_file(path)?;
        let text = std::fs::read_to_string(path)?;
        let over: toml::Table = text.parse()?;
        merge_tables(&mut merged, over);
        p = merged.clone().try_into().map_err(|e: toml::de::Error| {
            anyhow::anyhow!("config {}: {}", path.display(), e.message())
        })?;
    }
    if !over.is_empty() {
        let under = merged.clone();
        merge_tables(&mut merged, over.clone());
        p = merged.try_into().map_err(|e: toml::de::Error| {
            let key = culprit(&under, over);
            anyhow::anyhow!("parameter{key}: {}", e.message())
        })?;
    }
    p.world = base_world;
    apply(&mut p);
    Ok(p.validate()?)
}

/// ` (key `K`)` for the first key of `over` (in a table: the first of its
/// keys) that alone over `base` does not deserialize, or nothing.
fn culprit(base: &toml::Table, over: &toml::Table) -> String {
    let fails = |one: toml::Table| {
        let mut t = base.clone();
        merge_tables(&mut t, one);
        t.try_into::<LearnParams>().is_err()
    };
    for (k, v) in over {
        if !fails(toml::Table::from_iter([(k.clone(), v.clone())])) {
            continue;
        }
        if let toml::Value::Table(inner) = v {
            for (ik, iv) in inner {
                let one = toml::Table::from_iter([(ik.clone(), iv.clone())]);
                if fails(toml::Table::from_iter([(k.clone(), one.into())])) {
                    return format!(" (key `{k}.{ik}`)");
                }
            }
        }
        return format!(" (key `{k}`)");
    }
    String::new()
}

/// `over`'s keys into `base`, tables merged key by key.
fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}
