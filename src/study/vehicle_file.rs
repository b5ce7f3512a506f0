//! Vehicle files: a [`RawVehicle`] resolved into a validated [`Vehicle`].
//!
//! A rigid vehicle has one `[body]`; an articulated one lists `[[body]]` tables with names (the
//! first is the root, a tractor), `[[pin]]` tables hanging each further body on another, and
//! names the body of every axle and of the payload (docs/physics.md section 13). Every name is
//! checked here, with the file's line: a pin or an axle naming no body, a body on two pins or on
//! none, pins in a cycle; then the vehicle is validated, and a vehicle that cannot stand on its
//! tyres, empty or laden to its rating (a body whose pitch nothing holds, an axle that would
//! have to pull on the road), is refused.

use std::path::Path;

use super::StudyError;
use super::check::num;
use super::raw::{RawBodies, RawBody, RawSuspensionKind, RawVehicle};
use super::source::{InputError, Source};
use crate::keypath::{KeyPath, Seg};
use crate::model::{Axle, Body, ModelError, Mount, PayloadBay, Pin, Seat, Suspension, Vehicle};
use crate::road::Cam;

/// Reads, resolves and validates a vehicle file.
pub fn load_vehicle(path: &Path) -> Result<Vehicle, StudyError> {
    let src = Source::read(path)?;
    Ok(vehicle_from_source(&src)?)
}

/// Resolves and validates a vehicle from its source text.
pub fn vehicle_from_source(src: &Source) -> Result<Vehicle, InputError> {
    let raw: RawVehicle = src.parse()?;
    let vehicle = resolve(&raw, src)?;
    let located = |mut e: ModelError| {
        pin_written_apart(&raw, &vehicle, e.key_mut());
        model_error(src, e)
    };
    vehicle.check_stands().map_err(located)?;
    Ok(vehicle)
}

/// The model names a body's pin under the body (`body[1].pin.x`); the file writes it as a
/// `[[pin]]` table of its own, where the error's line is (`pin[0].x`).
fn pin_written_apart(raw: &RawVehicle, v: &Vehicle, key: &mut KeyPath) {
    let [Seg::Key(body), Seg::Index(k), Seg::Key(pin), rest @ ..] = key.0.as_slice() else {
        return;
    };
    if body != "body" || pin != "pin" {
        return;
    }
    let name = v.bodies.get(*k).map(|b| b.name.as_str());
    if let Some(p) = raw.pin.iter().position(|p| Some(p.body.as_str()) == name) {
        *key = KeyPath::root()
            .key("pin")
            .index(p)
            .join(&KeyPath(rest.to_vec()));
    }
}

/// A model error located in its source file.
pub fn model_error(src: &Source, e: ModelError) -> InputError {
    match e {
        ModelError::OutOfRange { key, value, range } => {
            src.error(key, format!("{} is out of range: {range}", num(value)))
        }
        ModelError::Invalid { key, reason } => src.error(key, reason),
    }
}

fn resolve(raw: &RawVehicle, src: &Source) -> Result<Vehicle, InputError> {
    let names = unique_names(raw, src)?;
    let mut bodies = resolve_bodies(raw, src)?;
    resolve_pins(raw, src, &mut bodies)?;
    let body_of = |key: KeyPath, name: &Option<String>| body_index(src, &bodies, key, name);
    let axle_bodies = raw
        .axle
        .iter()
        .enumerate()
        .map(|(i, a)| body_of(KeyPath::root().key("axle").index(i), &a.body))
        .collect::<Result<Vec<_>, _>>()?;
    let payload_body = body_of(KeyPath::root().key("payload"), &raw.payload.body)?;
    let suspensions = resolve_suspensions(raw, src, &names, &bodies, &axle_bodies)?;
    Ok(Vehicle {
        name: raw.name.clone(),
        bodies,
        axles: raw
            .axle
            .iter()
            .zip(&axle_bodies)
            .map(|(a, &body)| Axle {
                name: a.name.clone(),
                body,
                x: a.x,
                mass: a.mass,
                tyre_stiffness: a.tyre_stiffness,
                tyre_damping: a.tyre_damping,
                tyre_radius: a.tyre_radius,
                cam: a.cam.map(|c| Cam {
                    a_e: c.a_e,
                    b_e: c.b_e,
                    c_e: c.c_e,
                    l_s: c.l_s,
                }),
            })
            .collect(),
        suspensions,
        payload_bay: PayloadBay {
            body: payload_body,
            x: raw.payload.x,
            length: raw.payload.length,
            rated: raw.payload.rated,
            cog_height: raw.payload.cog_height,
        },
        seat: raw.seat.map(|s| Seat { x: s.x }),
        payload: 0.0,
    })
}

/// The body an axle or the payload at `key` names: the one body of a rigid vehicle when it
/// names none, else the named one.
fn body_index(
    src: &Source,
    bodies: &[Body],
    key: KeyPath,
    name: &Option<String>,
) -> Result<usize, InputError> {
    let list = || {
        let names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
        names.join(", ")
    };
    match (name, bodies.len()) {
        (None, 1) => Ok(0),
        (None, _) => Err(src.error(
            key,
            format!(
                "name the body it belongs to (`body = \"...\"`): the vehicle has several, {}",
                list()
            ),
        )),
        (Some(n), _) => bodies.iter().position(|b| b.name == *n).ok_or_else(|| {
            src.error(
                key.key("body"),
                format!("no body is named `{n}`; bodies are: {}", list()),
            )
        }),
    }
}

/// The suspensions, each on the axle(s) it names and on their body.
fn resolve_suspensions(
    raw: &RawVehicle,
    src: &Source,
    names: &[String],
    bodies: &[Body],
    axle_bodies: &[usize],
) -> Result<Vec<Suspension>, InputError> {
    let axle_index = |s: usize, name: &str| -> Result<usize, InputError> {
        raw.axle.iter().position(|a| a.name == name).ok_or_else(|| {
            src.error(
                KeyPath::root().key("suspension").index(s).key("axles"),
                format!("no axle is named `{name}`; axles are: {}", names.join(", ")),
            )
        })
    };
    let mut suspensions = Vec::with_capacity(raw.suspension.len());
    for (s, rs) in raw.suspension.iter().enumerate() {
        let key = KeyPath::root().key("suspension").index(s);
        let mount = match (rs.kind, rs.axles.as_slice()) {
            (RawSuspensionKind::Plain, [a]) => Mount::Axle(axle_index(s, a)?),
            (RawSuspensionKind::WalkingBeam, [a, b]) => {
                Mount::WalkingBeam(axle_index(s, a)?, axle_index(s, b)?)
            }
            (RawSuspensionKind::Plain, _) => {
                let why = "a `plain` suspension names exactly one axle";
                return Err(src.error(key.key("axles"), why));
            }
            (RawSuspensionKind::WalkingBeam, _) => {
                let why = "a `walking_beam` names exactly two adjacent axles";
                return Err(src.error(key.key("axles"), why));
            }
        };
        let carried = match mount {
            Mount::Axle(i) | Mount::WalkingBeam(i, _) => axle_bodies[i],
        };
        if let Mount::WalkingBeam(i, j) = mount
            && axle_bodies[i] != axle_bodies[j]
        {
            return Err(src.error(
                key.key("axles"),
                format!(
                    "a walking beam pivots on one body: `{}` is on `{}` and `{}` on `{}`",
                    raw.axle[i].name,
                    bodies[axle_bodies[i]].name,
                    raw.axle[j].name,
                    bodies[axle_bodies[j]].name
                ),
            ));
        }
        if let Some(b) = &rs.body
            && *b != bodies[carried].name
        {
            return Err(src.error(
                key.key("body"),
                format!(
                    "a suspension acts on its axles' body, `{}`, not `{b}`",
                    bodies[carried].name
                ),
            ));
        }
        suspensions.push(Suspension {
            name: rs.name.clone(),
            mount,
            stiffness: rs.stiffness,
            damping: rs.damping,
        });
    }
    Ok(suspensions)
}

/// The bodies as written: a rigid vehicle's one `[body]` (named `body` unless it says), or the
/// named `[[body]]` tables; pins come after.
fn resolve_bodies(raw: &RawVehicle, src: &Source) -> Result<Vec<Body>, InputError> {
    let body = |b: &RawBody, name: String| Body {
        name,
        mass: b.mass,
        pitch_inertia: b.pitch_inertia,
        cog_x: b.cog_x,
        cog_height: b.cog_height,
        pin: None,
    };
    match &raw.body {
        RawBodies::One(b) => Ok(vec![body(b, b.name.clone().unwrap_or("body".into()))]),
        RawBodies::Many(list) if list.is_empty() => Err(src.error(
            KeyPath::root().key("body"),
            "a vehicle needs at least one body",
        )),
        RawBodies::Many(list) => list
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let key = KeyPath::root().key("body").index(k);
                match &b.name {
                    Some(n) => Ok(body(b, n.clone())),
                    None if list.len() == 1 => Ok(body(b, "body".into())),
                    None => Err(src.error(key, "each of several bodies needs a `name`")),
                }
            })
            .collect(),
    }
}

/// Hangs each body after the first on its pin: every `[[pin]]` names two known bodies, no body
/// hangs on two pins or on none, the first on none, and no chain of pins comes back to itself.
fn resolve_pins(raw: &RawVehicle, src: &Source, bodies: &mut [Body]) -> Result<(), InputError> {
    let names: Vec<String> = bodies.iter().map(|b| b.name.clone()).collect();
    let find = |key: KeyPath, n: &str| {
        names.iter().position(|b| b == n).ok_or_else(|| {
            src.error(
                key,
                format!("no body is named `{n}`; bodies are: {}", names.join(", ")),
            )
        })
    };
    let mut pin_of: Vec<Option<usize>> = vec![None; bodies.len()];
    for (p, rp) in raw.pin.iter().enumerate() {
        let key = KeyPath::root().key("pin").index(p);
        let carried = find(key.key("body"), &rp.body)?;
        let carrier = find(key.key("on"), &rp.on)?;
        if carried == 0 {
            return Err(src.error(
                key.key("body"),
                format!(
                    "`{}` is the first body, the root: it stands on its axles and hangs on no pin",
                    rp.body
                ),
            ));
        }
        if carrier == carried {
            return Err(src.error(key.key("on"), "a body cannot hang on itself"));
        }
        if let Some(other) = pin_of[carried] {
            return Err(src.error(
                key.key("body"),
                format!(
                    "body `{}` already hangs on pin `{}`: a body hangs on one pin",
                    rp.body, raw.pin[other].name
                ),
            ));
        }
        pin_of[carried] = Some(p);
        bodies[carried].pin = Some(Pin {
            name: rp.name.clone(),
            carrier,
            x: rp.x,
            height: rp.height,
        });
    }
    for (k, pin) in pin_of.iter().enumerate().skip(1) {
        if pin.is_none() {
            return Err(src.error(
                KeyPath::root().key("body").index(k),
                format!(
                    "body `{}` hangs on no pin: every body after the first hangs on a \
                     `[[pin]]` of another body",
                    names[k]
                ),
            ));
        }
    }
    for (k, pin) in pin_of.iter().enumerate() {
        let Some(p) = pin else { continue };
        let mut at = k;
        for _ in 0..bodies.len() {
            at = bodies[at].pin.as_ref().map_or(0, |pin| pin.carrier);
        }
        if at != 0 {
            return Err(src.error(
                KeyPath::root().key("pin").index(*p),
                format!(
                    "the pins form a cycle through body `{}`: every chain of pins must end at \
                     the first body, `{}`",
                    names[k], names[0]
                ),
            ));
        }
    }
    Ok(())
}

/// Body, pin, axle and suspension names must be unique together, since overrides address them
/// by name.
fn unique_names(raw: &RawVehicle, src: &Source) -> Result<Vec<String>, InputError> {
    let mut seen: Vec<&str> = Vec::new();
    let bodies: Vec<(KeyPath, &str)> = match &raw.body {
        RawBodies::One(_) => Vec::new(),
        RawBodies::Many(list) => list
            .iter()
            .enumerate()
            .filter_map(|(k, b)| Some((KeyPath::root().key("body").index(k), b.name.as_deref()?)))
            .collect(),
    };
    let pins = raw
        .pin
        .iter()
        .enumerate()
        .map(|(p, pin)| (KeyPath::root().key("pin").index(p), pin.name.as_str()));
    let elements = bodies
        .into_iter()
        .chain(pins)
        .chain(
            raw.axle
                .iter()
                .enumerate()
                .map(|(i, a)| (KeyPath::root().key("axle").index(i), a.name.as_str())),
        )
        .chain(
            raw.suspension
                .iter()
                .enumerate()
                .map(|(i, s)| (KeyPath::root().key("suspension").index(i), s.name.as_str())),
        );
    for (key, name) in elements {
        if name.is_empty() || name == "body" || name == "payload" || seen.contains(&name) {
            return Err(src.error(
                key.key("name"),
                format!(
                    "`{name}` is not a valid element name: names must be non-empty, unique among \
                     bodies, pins, axles and suspensions, and not `body` or `payload`"
                ),
            ));
        }
        seen.push(name);
    }
    Ok(raw.axle.iter().map(|a| a.name.clone()).collect())
}
