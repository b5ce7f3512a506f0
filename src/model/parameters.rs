//! A vehicle's parameters by path: every numeric field of its elements, named `element.field`
//! (`body.mass`, `front.tyre_stiffness`, `tandem.damping`, `payload.x`), from one field list per
//! element kind. Study overrides set them, a calibration fits them, a sensitivity screening
//! perturbs the ones that enter the equations of motion.
//!
//! Elements are `body` (the root body), each body and pin of an articulated vehicle, `payload`
//! (the payload bay), and each axle and suspension by its name;
//! the names and units of the fields are those of the vehicle file (`studies/README.md`).
//!
//! References: docs/physics.md section 1 (the elements and their fields).

use super::vehicle::{Axle, Body, PayloadBay, Pin, Suspension, Vehicle};
use crate::road::Cam;

/// A path that names no parameter of the vehicle.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    #[error("`{path}` is not of the form `element.field`")]
    NotAPath { path: String },
    #[error(
        "vehicle `{vehicle}` has no element `{element}`; its elements are: {}",
        elements.join(", ")
    )]
    NoElement {
        path: String,
        vehicle: String,
        element: String,
        elements: Vec<String>,
    },
    #[error("`{element}` has no field `{field}`; its fields are: {}", fields.join(", "))]
    NoField {
        path: String,
        element: String,
        field: String,
        fields: Vec<&'static str>,
    },
}

/// A numeric field of an element of kind `T`.
struct Field<T> {
    name: &'static str,
    value: fn(&T) -> f64,
    slot: fn(&mut T) -> &mut f64,
    /// Whether it enters the mass, damping and stiffness matrices or the axle positions. The
    /// CoG heights enter only the static load transfer, the rated payload only payload
    /// fractions, the tyre radius only a rolling contact's path, the cam only an envelope
    /// contact's.
    dynamic: bool,
}

macro_rules! field {
    ($t:ty, $name:ident, $dynamic:expr) => {
        Field::<$t> {
            name: stringify!($name),
            value: |e| e.$name,
            slot: |e| &mut e.$name,
            dynamic: $dynamic,
        }
    };
}

/// A field of an axle's tyre cam, `NaN` when the axle has none; setting one on an axle without
/// a cam gives it a cam whose other fields are `NaN`, which validation rejects by name.
macro_rules! cam {
    ($name:ident, $field:ident) => {
        Field::<Axle> {
            name: stringify!($name),
            value: |a| a.cam.map_or(f64::NAN, |c| c.$field),
            slot: |a| &mut a.cam.get_or_insert(Cam::UNSET).$field,
            dynamic: false,
        }
    };
}

const BODY: &[Field<Body>] = &[
    field!(Body, mass, true),
    field!(Body, pitch_inertia, true),
    field!(Body, cog_x, true),
    field!(Body, cog_height, false),
];
const PIN: &[Field<Pin>] = &[field!(Pin, x, true), field!(Pin, height, false)];
const AXLE: &[Field<Axle>] = &[
    field!(Axle, x, true),
    field!(Axle, mass, true),
    field!(Axle, tyre_stiffness, true),
    field!(Axle, tyre_damping, true),
    field!(Axle, tyre_radius, false),
    cam!(cam_a_e, a_e),
    cam!(cam_b_e, b_e),
    cam!(cam_c_e, c_e),
    cam!(cam_l_s, l_s),
];
const SUSPENSION: &[Field<Suspension>] = &[
    field!(Suspension, stiffness, true),
    field!(Suspension, damping, true),
];
const PAYLOAD: &[Field<PayloadBay>] = &[
    field!(PayloadBay, x, true),
    field!(PayloadBay, length, true),
    field!(PayloadBay, rated, false),
    field!(PayloadBay, cog_height, false),
];

fn names<T>(fields: &[Field<T>]) -> Vec<&'static str> {
    fields.iter().map(|f| f.name).collect()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Element {
    /// Body k (0 the root).
    Body(usize),
    /// The pin body k hangs on.
    Pin(usize),
    Axle(usize),
    Suspension(usize),
    Payload,
}

/// Where a parameter sits in a vehicle: found once from a path (or listed by
/// [`Vehicle::parameters`]), then read and set without a search and without failing, on that
/// vehicle or any copy of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamId {
    element: Element,
    field: usize,
}

impl ParamId {
    /// The field's name (`mass`, `tyre_stiffness`, `cam_a_e`).
    pub fn field(&self) -> &'static str {
        match self.element {
            Element::Body(_) => BODY[self.field].name,
            Element::Pin(_) => PIN[self.field].name,
            Element::Axle(_) => AXLE[self.field].name,
            Element::Suspension(_) => SUSPENSION[self.field].name,
            Element::Payload => PAYLOAD[self.field].name,
        }
    }

    /// Whether the field enters the equations of motion ([`VehicleParameter::dynamic`]).
    pub fn is_dynamic(&self) -> bool {
        match self.element {
            Element::Body(_) => BODY[self.field].dynamic,
            Element::Pin(_) => PIN[self.field].dynamic,
            Element::Axle(_) => AXLE[self.field].dynamic,
            Element::Suspension(_) => SUSPENSION[self.field].dynamic,
            Element::Payload => PAYLOAD[self.field].dynamic,
        }
    }

    /// Whether the field shapes the path a tyre follows over a bump (its radius rolling, its
    /// cam under envelope contact).
    pub fn shapes_the_road(&self) -> bool {
        matches!(self.element, Element::Axle(_))
            && (self.field() == "tyre_radius" || self.field().starts_with("cam_"))
    }
}

/// One entry of a vehicle's parameter table.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParameter {
    /// `element.field`.
    pub path: String,
    /// The value, in the field's SI unit.
    pub value: f64,
    pub id: ParamId,
    /// Whether it enters the equations of motion under point contact (masses, inertia, CoG
    /// position, axle positions, rates, the payload bay's position and length); the CoG heights,
    /// the rated payload and the tyre radius do not.
    pub dynamic: bool,
}

fn push_fields<T>(
    out: &mut Vec<VehicleParameter>,
    name: &str,
    element: Element,
    fields: &[Field<T>],
    e: &T,
) {
    for (field, f) in fields.iter().enumerate() {
        out.push(VehicleParameter {
            path: format!("{name}.{}", f.name),
            value: (f.value)(e),
            id: ParamId { element, field },
            dynamic: f.dynamic,
        });
    }
}

impl Vehicle {
    /// Every parameter, in file order: bodies (each followed by its pin), axles, suspensions,
    /// payload bay.
    ///
    /// ```
    /// let v = speedbump::samples::sx3255dr434c();
    /// let p = v.parameters();
    /// assert_eq!(p[0].path, "body.mass");
    /// assert!(p.iter().any(|p| p.path == "tandem.damping" && p.value == 30e3));
    /// ```
    pub fn parameters(&self) -> Vec<VehicleParameter> {
        let mut out = Vec::new();
        for (k, b) in self.bodies.iter().enumerate() {
            push_fields(&mut out, &b.name, Element::Body(k), BODY, b);
            if let Some(pin) = &b.pin {
                push_fields(&mut out, &pin.name, Element::Pin(k), PIN, pin);
            }
        }
        for (i, a) in self.axles.iter().enumerate() {
            push_fields(&mut out, &a.name, Element::Axle(i), AXLE, a);
        }
        for (i, s) in self.suspensions.iter().enumerate() {
            push_fields(&mut out, &s.name, Element::Suspension(i), SUSPENSION, s);
        }
        let bay = &self.payload_bay;
        push_fields(&mut out, "payload", Element::Payload, PAYLOAD, bay);
        out
    }

    /// The parameter at `path`: `body.*`, `payload.*`, or an axle's or a suspension's field by
    /// the element's name.
    pub fn locate(&self, path: &str) -> Result<ParamId, PathError> {
        let (element, field) = path.split_once('.').ok_or_else(|| PathError::NotAPath {
            path: path.to_owned(),
        })?;
        let (at, fields) = match element {
            "body" => (Element::Body(0), names(BODY)),
            "payload" => (Element::Payload, names(PAYLOAD)),
            name => {
                let pin = |b: &Body| b.pin.as_ref().is_some_and(|p| p.name == name);
                if let Some(k) = self.bodies.iter().position(|b| b.name == name) {
                    (Element::Body(k), names(BODY))
                } else if let Some(k) = self.bodies.iter().position(pin) {
                    (Element::Pin(k), names(PIN))
                } else if let Some(i) = self.axles.iter().position(|a| a.name == name) {
                    (Element::Axle(i), names(AXLE))
                } else if let Some(i) = self.suspensions.iter().position(|s| s.name == name) {
                    (Element::Suspension(i), names(SUSPENSION))
                } else {
                    return Err(self.no_element(path, name));
                }
            }
        };
        let index = fields.iter().position(|f| *f == field);
        let index = index.ok_or_else(|| PathError::NoField {
            path: path.to_owned(),
            element: element.to_owned(),
            field: field.to_owned(),
            fields,
        })?;
        Ok(ParamId {
            element: at,
            field: index,
        })
    }

    fn no_element(&self, path: &str, element: &str) -> PathError {
        let bodies = self.bodies.iter().filter(|b| b.name != "body");
        let pins = self.bodies.iter().filter_map(|b| b.pin.as_ref());
        let elements = ["body", "payload"]
            .into_iter()
            .chain(bodies.map(|b| b.name.as_str()))
            .chain(pins.map(|p| p.name.as_str()))
            .chain(self.axles.iter().map(|a| a.name.as_str()))
            .chain(self.suspensions.iter().map(|s| s.name.as_str()))
            .map(str::to_owned)
            .collect();
        PathError::NoElement {
            path: path.to_owned(),
            vehicle: self.name.clone(),
            element: element.to_owned(),
            elements,
        }
    }

    /// The value at `path` (SI units, as in the vehicle file).
    pub fn get(&self, path: &str) -> Result<f64, PathError> {
        Ok(self.value(self.locate(path)?))
    }

    /// Sets one parameter by its path (SI units, as in the vehicle file). The vehicle is not
    /// re-validated here: [`Vehicle::validate`] judges the result.
    ///
    /// ```
    /// let mut v = speedbump::samples::sx3255dr434c();
    /// v.set("tandem.damping", 20e3).unwrap();
    /// assert_eq!(v.suspensions[1].damping, 20e3);
    /// let e = v.set("tandem.colour", 1.0).unwrap_err();
    /// assert_eq!(e.to_string(), "`tandem` has no field `colour`; its fields are: stiffness, damping");
    /// ```
    pub fn set(&mut self, path: &str, value: f64) -> Result<(), PathError> {
        let id = self.locate(path)?;
        self.set_value(id, value);
        Ok(())
    }

    /// The value of a located parameter.
    ///
    /// # Panics
    /// If `id` was located on a vehicle with more axles or suspensions than this one.
    pub fn value(&self, id: ParamId) -> f64 {
        let f = id.field;
        match id.element {
            Element::Body(k) => (BODY[f].value)(&self.bodies[k]),
            Element::Pin(k) => (PIN[f].value)(self.bodies[k].pin.as_ref().expect("a located pin")),
            Element::Axle(i) => (AXLE[f].value)(&self.axles[i]),
            Element::Suspension(i) => (SUSPENSION[f].value)(&self.suspensions[i]),
            Element::Payload => (PAYLOAD[f].value)(&self.payload_bay),
        }
    }

    /// Sets a located parameter.
    ///
    /// # Panics
    /// If `id` was located on a vehicle with more axles or suspensions than this one.
    pub fn set_value(&mut self, id: ParamId, value: f64) {
        let f = id.field;
        let slot = match id.element {
            Element::Body(k) => (BODY[f].slot)(&mut self.bodies[k]),
            Element::Pin(k) => (PIN[f].slot)(self.bodies[k].pin.as_mut().expect("a located pin")),
            Element::Axle(i) => (AXLE[f].slot)(&mut self.axles[i]),
            Element::Suspension(i) => (SUSPENSION[f].slot)(&mut self.suspensions[i]),
            Element::Payload => (PAYLOAD[f].slot)(&mut self.payload_bay),
        };
        *slot = value;
    }
}
