//! A `[[bump]]` table resolved into bumps, for a study (whose dimensions may sweep) and for a
//! calibration (one bump of single numbers) alike: the keys its kind takes, each dimension
//! checked, a polyline's CSV read, and every variant built as a profile.
//!
//! References: docs/physics.md section 2 (the profiles); `studies/README.md` (the keys).

use std::path::Path;

use super::Bump;
use super::check::{Range, value_key};
use super::csv_file::read_polyline;
use super::expand::{grid, zip_groups};
use super::raw::{RawBump, RawBumpKind, RawValues};
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::road::{Contact, Profile, ProfileError, RoadPath};

/// A bump's variants: the grid (or zip) of its swept dimensions, at `key`. A combination that
/// is not a valid profile (an arc taller than half its width) stays in as an `invalid` case,
/// unless no combination is valid: then the bump itself is an input error. A bump of single
/// numbers has one variant, valid or an error.
pub fn resolve_bump(
    src: &Source,
    dir: &Path,
    key: &KeyPath,
    b: &RawBump,
) -> Result<Vec<Bump>, InputError> {
    let Some(shape) = b.kind.shape() else {
        return polyline_bump(src, dir, key, b).map(|bump| vec![bump]);
    };
    forbid(src, key, b.kind, "file", b.file.is_some())?;
    forbid(src, key, b.kind, "points", b.points.is_some())?;
    if shape.dimensions().len() == 2 {
        forbid(src, key, b.kind, "ramp", b.ramp.is_some())?;
    }
    let raw_values = [&b.height, &b.width, &b.ramp];
    let mut axes: Vec<Vec<f64>> = Vec::new();
    for (name, values) in shape.dimensions().iter().zip(raw_values) {
        axes.push(dimension(src, key, b.kind, name, values)?);
    }
    let names: Vec<&str> = shape.dimensions().to_vec();
    let lengths: Vec<usize> = axes.iter().map(Vec::len).collect();
    let zip = std::slice::from_ref(&b.zip);
    let groups = zip_groups(src, &key.key("zip"), zip, &names, &lengths)?;
    let mut out = Vec::new();
    let mut first_error = None;
    for combo in grid(&groups, &lengths) {
        let values: Vec<f64> = combo.iter().enumerate().map(|(d, &i)| axes[d][i]).collect();
        let profile = shape.profile(&values);
        if let Err(e) = RoadPath::new(profile.clone(), Contact::Point) {
            first_error.get_or_insert(e);
        }
        out.push(bump(b, profile));
    }
    if let Some(e) = first_error
        && out
            .iter()
            .all(|x| RoadPath::new(x.profile.clone(), Contact::Point).is_err())
    {
        return Err(profile_error(src, key, None, &e));
    }
    Ok(out)
}

fn bump(b: &RawBump, profile: Profile) -> Bump {
    Bump {
        name: b.name.clone(),
        profile,
        contact: b.contact.unwrap_or_default().kind(),
    }
}

/// A key the bump's kind does not take.
fn forbid(
    src: &Source,
    key: &KeyPath,
    kind: RawBumpKind,
    name: &str,
    present: bool,
) -> Result<(), InputError> {
    if present {
        Err(src.error(
            key.key(name),
            format!("`{name}` does not apply to a `{}` bump", kind.name()),
        ))
    } else {
        Ok(())
    }
}

/// The values of one dimension, each > 0 m.
fn dimension(
    src: &Source,
    key: &KeyPath,
    kind: RawBumpKind,
    name: &str,
    values: &Option<RawValues>,
) -> Result<Vec<f64>, InputError> {
    let k = key.key(name);
    let values = values.as_ref().ok_or_else(|| {
        src.error(
            k.clone(),
            format!("missing: a `{}` bump needs `{name}` (m)", kind.name()),
        )
    })?;
    let expanded = values.expand(src, &k)?;
    let positive = Range::above(0.0).unit("m");
    for (j, &v) in expanded.iter().enumerate() {
        positive.check(src, value_key(&k, values.is_sweep(), j), v)?;
    }
    Ok(expanded)
}

/// A polyline bump: its points, inline or read from its CSV, and the profile checked (a bad
/// point is reported against the CSV file and line, or against `points[i]`).
fn polyline_bump(src: &Source, dir: &Path, key: &KeyPath, b: &RawBump) -> Result<Bump, InputError> {
    for (name, present) in [
        ("height", b.height.is_some()),
        ("width", b.width.is_some()),
        ("ramp", b.ramp.is_some()),
        ("zip", !b.zip.is_empty()),
    ] {
        forbid(src, key, b.kind, name, present)?;
    }
    let (points, path, lines) = match (&b.points, b.file.as_deref()) {
        (Some(_), Some(_)) => {
            return Err(src.error(key.key("points"), "give `points` or `file`, not both"));
        }
        (Some(points), None) => (
            points.iter().map(|p| (p.0, p.1)).collect(),
            None,
            Vec::new(),
        ),
        (None, Some(file)) => {
            let path = dir.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                src.error(
                    key.key("file"),
                    format!("cannot read polyline file {}: {e}", path.display()),
                )
            })?;
            let read = read_polyline(&text, &path, &key.key("file"))?;
            (read.points, Some(path), read.lines)
        }
        (None, None) => {
            return Err(src.error(
                key.key("file"),
                "missing: a `polyline` bump needs `file` (CSV) or `points`",
            ));
        }
    };
    let profile = Profile::Polyline { points };
    let csv = path.as_deref().map(|p| (p, lines.as_slice()));
    RoadPath::new(profile.clone(), Contact::Point).map_err(|e| profile_error(src, key, csv, &e))?;
    Ok(bump(b, profile))
}

/// A profile error at its key; a polyline's points are reported against its CSV file and the
/// line each point was read from (`csv`: the file and those lines).
fn profile_error(
    src: &Source,
    key: &KeyPath,
    csv: Option<(&Path, &[usize])>,
    e: &ProfileError,
) -> InputError {
    let field = e.field();
    if let (Some((file, lines)), Some(rest)) = (csv, field.strip_prefix("points")) {
        let point: Option<usize> = rest
            .trim_start_matches('[')
            .split(']')
            .next()
            .and_then(|n| n.parse().ok());
        return InputError {
            file: file.to_owned(),
            line: point.and_then(|p| lines.get(p).copied()),
            key: key.key("file"),
            message: e.to_string(),
        };
    }
    src.error(field_key(key, field), e.to_string())
}

/// `key` extended by a profile error's field as written (`points[1].h`), index by index, so
/// that its line is the point's own.
fn field_key(key: &KeyPath, field: &str) -> KeyPath {
    field.split('.').fold(key.clone(), |k, part| {
        let mut pieces = part.split('[');
        let name = pieces.next().unwrap_or(part);
        pieces.fold(k.key(name), |k, index| {
            match index.trim_end_matches(']').parse() {
                Ok(i) => k.index(i),
                Err(_) => k.key(index),
            }
        })
    })
}
