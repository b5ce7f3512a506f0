//! Vehicle overrides: `[overrides]` sets or sweeps any vehicle parameter by its path
//! `element.field` (`tandem.damping = [20e3, 30e3, 40e3]`), for every vehicle of the study.
//! Paths expand as a grid in sorted order (the first slowest), except those named together in a
//! `zip` group, which vary together.

use std::collections::BTreeMap;

use super::expand::{grid, zip_groups};
use super::raw::RawValues;
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::model::{ParamId, Vehicle};

/// Vehicle variants with the override values that made them.
#[derive(Debug, Clone)]
pub struct Variants {
    pub vehicles: Vec<Vehicle>,
    pub params: Vec<String>,
    pub values: Vec<Vec<f64>>,
}

/// Expands the overrides over every vehicle file. A variant that is not a valid vehicle (a
/// negative damping, say, or a pin that tips it over its axles) stays in as an `invalid`
/// case, unless every variant of a vehicle is invalid: then the override is an input error.
pub fn resolve(
    src: &Source,
    raw: &BTreeMap<String, BTreeMap<String, RawValues>>,
    zip: &[Vec<String>],
    files: &[Vehicle],
) -> Result<Variants, InputError> {
    let root = KeyPath::root().key("overrides");
    let mut params = Vec::new();
    let mut keys = Vec::new();
    let mut lists = Vec::new();
    // ids[f][p]: override path p located in vehicle file f.
    let mut ids: Vec<Vec<ParamId>> = vec![Vec::new(); files.len()];
    for (element, fields) in raw {
        for (field, values) in fields {
            let path = format!("{element}.{field}");
            let key = root.key(element).key(field);
            let expanded = values.expand(src, &key)?;
            for (f, v) in files.iter().enumerate() {
                let id = locate_once(v, &path, &ids[f], &params)
                    .map_err(|why| src.error(key.clone(), why))?;
                ids[f].push(id);
            }
            params.push(path);
            keys.push(key);
            lists.push(expanded);
        }
    }
    let names: Vec<&str> = params.iter().map(String::as_str).collect();
    let lengths: Vec<usize> = lists.iter().map(Vec::len).collect();
    let groups = zip_groups(src, &KeyPath::root().key("zip"), zip, &names, &lengths)?;
    let combos = grid(&groups, &lengths);
    let mut out = Variants {
        vehicles: Vec::new(),
        params,
        values: Vec::new(),
    };
    for (base, ids) in files.iter().zip(&ids) {
        let mut any_valid = false;
        let mut first_error = None;
        for combo in &combos {
            let values: Vec<f64> = combo
                .iter()
                .enumerate()
                .map(|(p, &i)| lists[p][i])
                .collect();
            let mut v = base.clone();
            for (id, value) in ids.iter().zip(&values) {
                v.set_value(*id, *value);
            }
            // Only whether some variant stands decides here (each case is judged as it runs),
            // so once one does, the others are not checked.
            match if any_valid { Ok(()) } else { v.check_stands() } {
                Ok(()) => any_valid = true,
                Err(mut e) => {
                    if let Some(path) = by_name(&v, e.key_mut()) {
                        *e.key_mut() = path;
                    }
                    first_error.get_or_insert(e);
                }
            }
            out.vehicles.push(v);
            out.values.push(values);
        }
        if let (false, Some(e)) = (any_valid, first_error) {
            let key = keys.first().cloned().unwrap_or_else(|| root.clone());
            return Err(src.error(
                key,
                format!("no override combination gives a valid `{}`: {e}", base.name),
            ));
        }
    }
    Ok(out)
}

/// Where `path` sits in `v`, unless it names no parameter or the same one as an earlier path
/// (`located[j]` of `paths[j]`): the root body answers to its own name and to `body`.
fn locate_once(
    v: &Vehicle,
    path: &str,
    located: &[ParamId],
    paths: &[String],
) -> Result<ParamId, String> {
    let id = v.locate(path).map_err(|e| e.to_string())?;
    match located.iter().position(|&other| other == id) {
        None => Ok(id),
        Some(j) => Err(format!(
            "`{}` and `{path}` name the same parameter of `{}` (the root body's own name and \
             `body` are one): override it once",
            paths[j], v.name
        )),
    }
}

/// A model error's key in the override form of its element's name (`fifth_wheel.x` for
/// `body[1].pin.x`, `semitrailer.cog_x` for `body[1].cog_x`, `drive.mass` for `axle[1].mass`,
/// `tandem.damping` for `suspension[1].damping`),
/// as the study's `[overrides]` wrote it; `None` for a key of no named element.
fn by_name(v: &Vehicle, key: &KeyPath) -> Option<KeyPath> {
    use crate::keypath::Seg;
    let (name, rest) = match key.0.as_slice() {
        [Seg::Key(b), Seg::Index(k), Seg::Key(p), rest @ ..] if b == "body" && p == "pin" => {
            (v.bodies.get(*k)?.pin.as_ref()?.name.clone(), rest)
        }
        [Seg::Key(b), Seg::Index(k), rest @ ..] if b == "body" => {
            (v.bodies.get(*k)?.name.clone(), rest)
        }
        [Seg::Key(a), Seg::Index(i), rest @ ..] if a == "axle" => {
            (v.axles.get(*i)?.name.clone(), rest)
        }
        [Seg::Key(s), Seg::Index(j), rest @ ..] if s == "suspension" => {
            (v.suspensions.get(*j)?.name.clone(), rest)
        }
        _ => return None,
    };
    Some(KeyPath::root().key(&name).join(&KeyPath(rest.to_vec())))
}
