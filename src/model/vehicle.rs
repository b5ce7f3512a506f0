//! The vehicle's elements and their validation (their parameters by path: `parameters.rs`).
//!
//! A vehicle has one or more rigid sprung bodies (docs/physics.md sections 1 and 13). The first
//! is the root (a rigid truck's body, a tractor); every further body hangs on a pin (a fifth
//! wheel) on another body and on its own axles. Every axle belongs to one body, and so does the
//! payload bay.

use crate::keypath::KeyPath;
use crate::road::Cam;

/// A model that cannot be simulated, with the value that makes it so.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A number outside its physical range.
    #[error("`{key}` = {} is out of range: {range}", shown(*value))]
    OutOfRange {
        key: KeyPath,
        value: f64,
        range: String,
    },
    /// A structural problem, such as an axle with no suspension.
    #[error("`{key}`: {reason}")]
    Invalid { key: KeyPath, reason: String },
}

/// A value as a message shows it: as Rust writes it, unless it is so large or so small that it
/// would run to hundreds of digits (`1e300`), then in scientific notation.
fn shown(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

impl ModelError {
    /// The key of the value at fault.
    pub fn key_mut(&mut self) -> &mut KeyPath {
        match self {
            Self::OutOfRange { key, .. } | Self::Invalid { key, .. } => key,
        }
    }
}

/// A sprung body of the curb vehicle (no payload).
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name, unique among the vehicle's elements; `body` for the one body of a rigid vehicle
    /// whose file names none.
    pub name: String,
    /// Sprung mass `m_b` \[m2\], kg; > 0.
    pub mass: f64,
    /// Pitch inertia `J` \[J2x\] about the body's centre of gravity, kg·m²; > 0.
    pub pitch_inertia: f64,
    /// Distance `a` of the CoG behind the front axle, m; within the wheelbase.
    pub cog_x: f64,
    /// Height of the CoG above the road, m; > 0: of the whole curb vehicle for a rigid one,
    /// of this body for a body of several. Only the load transfer under longitudinal
    /// acceleration uses it.
    pub cog_height: f64,
    /// The pin this body hangs on; `None` for the root body (the first).
    pub pin: Option<Pin>,
}

impl Body {
    /// The one body of a rigid vehicle, named `body`, on no pin.
    pub fn rigid(mass: f64, pitch_inertia: f64, cog_x: f64, cog_height: f64) -> Self {
        Self {
            name: "body".into(),
            mass,
            pitch_inertia,
            cog_x,
            cog_height,
            pin: None,
        }
    }
}

/// A pin (a fifth wheel, a kingpin on its plate) joining a body to the body that carries it:
/// the two bodies' points at `x` move together vertically, their pitch angles are free.
#[derive(Debug, Clone, PartialEq)]
pub struct Pin {
    /// Name, unique among the vehicle's elements (such as `fifth_wheel`).
    pub name: String,
    /// Index of the carrying body in [`Vehicle::bodies`].
    pub carrier: usize,
    /// Position `x_k` behind the front axle, m; within the vehicle's length.
    pub x: f64,
    /// Height of the coupling above the road, m; > 0. Only the load transfer under a
    /// longitudinal acceleration uses it (the pin carries the towed bodies' inertia there).
    pub height: f64,
}

/// One axle: an unsprung mass on its tyre.
#[derive(Debug, Clone, PartialEq)]
pub struct Axle {
    /// Name, unique within the vehicle (such as `front`).
    pub name: String,
    /// Index of the body it belongs to in [`Vehicle::bodies`] (its suspension acts on that
    /// body).
    pub body: usize,
    /// Distance `x_i` behind the front axle, m; the first axle is at 0, then strictly increasing.
    pub x: f64,
    /// Unsprung mass `m_i` [m1V, m1m, m1H], kg; > 0.
    pub mass: f64,
    /// Tyre vertical stiffness `kt_i` [C1V, C1m, C1H], N/m; > 0 (all tyres of the axle together).
    pub tyre_stiffness: f64,
    /// Tyre vertical damping `ct_i`, N·s/m; >= 0 (the seed study uses 0).
    pub tyre_damping: f64,
    /// Loaded tyre radius `R`, m; > 0. Used by rolling contact only.
    pub tyre_radius: f64,
    /// The tyre's tandem elliptical cam (docs/physics.md section 10); used by envelope contact
    /// only, which needs it.
    pub cam: Option<Cam>,
}

/// What a suspension connects the body to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mount {
    /// A plain suspension on one axle (0-based index), acting at the body point above it.
    Axle(usize),
    /// A massless walking (balance) beam on two adjacent axles `j` and `j + 1`, pivoting at a
    /// trunnion midway between them and sharing its force equally.
    WalkingBeam(usize, usize),
}

/// A spring and damper between the body and a [`Mount`].
#[derive(Debug, Clone, PartialEq)]
pub struct Suspension {
    /// Name, unique among axles and suspensions (such as `tandem`).
    pub name: String,
    pub mount: Mount,
    /// Stiffness `k` [C2V, C2H], N/m; > 0.
    pub stiffness: f64,
    /// Damping `c` [d2V, d2H], N·s/m; >= 0.
    pub damping: f64,
}

/// Where a payload sits and how much the vehicle is rated to carry.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadBay {
    /// Index of the body that carries it in [`Vehicle::bodies`].
    pub body: usize,
    /// Payload centroid `x_p` behind the front axle, m; within the wheelbase.
    pub x: f64,
    /// Length `l_p` of the bed the payload is spread over uniformly, m; > 0.
    pub length: f64,
    /// Rated payload, kg; >= 0.
    pub rated: f64,
    /// Height of the payload's centroid above the road, m; > 0.
    pub cog_height: f64,
}

/// The driver's seat, where ride comfort is measured (docs/physics.md section 11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seat {
    /// Distance `x_s` of the seat behind the front axle, m (negative: ahead of it); from 2 m
    /// ahead of the front axle to the last axle of the root body, which carries it.
    pub x: f64,
}

/// How far ahead of the front axle a seat may sit, m (a cab-over's driver sits near it).
pub const SEAT_AHEAD_MAX: f64 = 2.0;

/// A pitch-plane vehicle, validated, in SI units. With a payload applied the body that carries
/// the payload bay holds the combined sprung mass (see [`Vehicle::with_payload`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    pub name: String,
    /// The sprung bodies: the root first, then every body that hangs on a pin.
    pub bodies: Vec<Body>,
    pub axles: Vec<Axle>,
    pub suspensions: Vec<Suspension>,
    pub payload_bay: PayloadBay,
    /// The driver's seat, for ride comfort; `None` when the vehicle file names none.
    pub seat: Option<Seat>,
    /// Payload carried, kg (0 for the curb vehicle).
    pub payload: f64,
}

/// Upper limits of a vehicle's values, far past any road vehicle (a 1 000 t body, a 100 t
/// axle, a 10 m high CoG): a value beyond one is a slip of the keyboard, whose results would
/// be nonsense marked `ok` (studies/README.md gives them with each key).
pub mod limits {
    /// A body's mass, a payload's rating, kg.
    pub const MASS: f64 = 1e6;
    /// An axle's mass, kg.
    pub const AXLE_MASS: f64 = 1e5;
    /// A body's pitch inertia, kg·m².
    pub const PITCH_INERTIA: f64 = 1e8;
    /// A stiffness, N/m.
    pub const STIFFNESS: f64 = 1e10;
    /// A damping, N·s/m.
    pub const DAMPING: f64 = 1e8;
    /// A height (a CoG's, a pin's), m.
    pub const HEIGHT: f64 = 10.0;
    /// A tyre's radius, m.
    pub const TYRE_RADIUS: f64 = 5.0;
    /// A length (a payload bed's, an axle's place behind the front axle), m.
    pub const LENGTH: f64 = 100.0;
}

/// `0 < value <= max`, finite.
fn positive(key: KeyPath, value: f64, max: f64) -> Result<(), ModelError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            key,
            value,
            range: format!("must be > 0 and at most {max:e}"),
        })
    }
}

/// `0 <= value <= max`, finite.
fn non_negative(key: KeyPath, value: f64, max: f64) -> Result<(), ModelError> {
    if value.is_finite() && value >= 0.0 && value <= max {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            key,
            value,
            range: format!("must be >= 0 and at most {max:e}"),
        })
    }
}

fn within(key: KeyPath, value: f64, lo: f64, hi: f64, what: &str) -> Result<(), ModelError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ModelError::OutOfRange {
            key,
            value,
            range: format!("{lo} <= value <= {hi} m ({what})"),
        })
    }
}

impl Vehicle {
    /// Number of axles `n`.
    pub fn n_axles(&self) -> usize {
        self.axles.len()
    }

    /// Number of degrees of freedom, `n + 1 + B` (the root body's bounce, each body's pitch,
    /// one per axle): `n + 2` for a rigid vehicle.
    pub fn n_dof(&self) -> usize {
        self.axles.len() + 1 + self.bodies.len()
    }

    /// Index of axle `i`'s coordinate in `q`, after the bodies' `1 + B`.
    pub fn axle_dof(&self, i: usize) -> usize {
        1 + self.bodies.len() + i
    }

    /// The name of each coordinate of `q`: `z_b`, `theta` and `z_<axle>` for a rigid vehicle;
    /// `z_<root>`, `theta_<body>` for each body and `z_<axle>` for several bodies.
    pub fn dof_names(&self) -> Vec<String> {
        let mut out = if self.is_articulated() {
            let mut v = vec![format!("z_{}", self.root().name)];
            v.extend(self.bodies.iter().map(|b| format!("theta_{}", b.name)));
            v
        } else {
            vec!["z_b".to_string(), "theta".to_string()]
        };
        out.extend(self.axles.iter().map(|a| format!("z_{}", a.name)));
        out
    }

    /// The root body (a rigid truck's body, a tractor).
    pub fn root(&self) -> &Body {
        &self.bodies[0]
    }

    /// Whether the vehicle has more than one body.
    pub fn is_articulated(&self) -> bool {
        self.bodies.len() > 1
    }

    /// Distance of the rearmost axle behind the front axle, m.
    pub fn wheelbase(&self) -> f64 {
        self.axles.last().map_or(0.0, |a| a.x)
    }

    /// Whole vehicle mass (sprung, unsprung and payload), kg.
    pub fn total_mass(&self) -> f64 {
        let sprung: f64 = self.bodies.iter().map(|b| b.mass).sum();
        sprung + self.axles.iter().map(|a| a.mass).sum::<f64>()
    }

    /// Distance of the whole vehicle's CoG behind the front axle, m.
    pub fn cog_x(&self) -> f64 {
        let sprung: f64 = self.bodies.iter().map(|b| b.mass * b.cog_x).sum();
        (sprung + self.axles.iter().map(|a| a.mass * a.x).sum::<f64>()) / self.total_mass()
    }

    /// Height of the whole vehicle's CoG, m: the curb vehicle's and the payload's combined by
    /// mass (docs/physics.md section 1, "Loads"). The curb vehicle's is its body's for a rigid
    /// vehicle, and the bodies' heights combined by their curb masses for several.
    pub fn cog_height(&self) -> f64 {
        let m = self.total_mass();
        let curb = m - self.payload;
        (curb * self.curb_cog_height() + self.payload * self.payload_bay.cog_height) / m
    }

    /// The curb vehicle's CoG height, m (see [`Vehicle::cog_height`]).
    fn curb_cog_height(&self) -> f64 {
        match self.bodies.as_slice() {
            [one] => one.cog_height,
            many => {
                let carrier = self.payload_bay.body;
                let curb = |k: usize, b: &Body| {
                    if k == carrier {
                        b.mass - self.payload
                    } else {
                        b.mass
                    }
                };
                let (mh, m) = many.iter().enumerate().fold((0.0, 0.0), |(mh, m), (k, b)| {
                    (mh + curb(k, b) * b.cog_height, m + curb(k, b))
                });
                mh / m
            }
        }
    }

    /// Checks every element against its physical range and the structure (axles in order, every
    /// axle carried by exactly one suspension, walking beams on adjacent axles).
    pub fn validate(&self) -> Result<(), ModelError> {
        let root = KeyPath::root();
        if self.axles.len() < 2 {
            return Err(ModelError::Invalid {
                key: root.key("axle"),
                reason: format!(
                    "a vehicle needs at least 2 axles, found {}",
                    self.axles.len()
                ),
            });
        }
        self.validate_axles()?;
        let wb = self.wheelbase();
        self.validate_bodies()?;
        let bay = root.key("payload");
        within(
            bay.key("x"),
            self.payload_bay.x,
            0.0,
            wb,
            "within the wheelbase",
        )?;
        positive(bay.key("length"), self.payload_bay.length, limits::LENGTH)?;
        non_negative(bay.key("rated"), self.payload_bay.rated, limits::MASS)?;
        positive(
            bay.key("cog_height"),
            self.payload_bay.cog_height,
            limits::HEIGHT,
        )?;
        if let Some(seat) = &self.seat {
            // The seat rides on the root body (the tractor of an articulated vehicle).
            let root_axles = self.axles.iter().filter(|a| a.body == 0);
            let last = root_axles.map(|a| a.x).fold(0.0, f64::max);
            within(
                root.key("seat").key("x"),
                seat.x,
                -SEAT_AHEAD_MAX,
                last,
                if self.bodies.len() > 1 {
                    "from 2 m ahead of the front axle to the root body's last axle"
                } else {
                    "from 2 m ahead of the front axle to the last axle"
                },
            )?;
        }
        self.validate_suspensions()
    }

    /// The key of body `k` in its file: `body` for a rigid vehicle's one table, `body[k]` for
    /// several.
    pub(super) fn body_key(&self, k: usize) -> KeyPath {
        let body = KeyPath::root().key("body");
        if self.is_articulated() {
            body.index(k)
        } else {
            body
        }
    }

    fn validate_bodies(&self) -> Result<(), ModelError> {
        let wb = self.wheelbase();
        for (k, b) in self.bodies.iter().enumerate() {
            let key = self.body_key(k);
            positive(key.key("mass"), b.mass, limits::MASS)?;
            positive(
                key.key("pitch_inertia"),
                b.pitch_inertia,
                limits::PITCH_INERTIA,
            )?;
            positive(key.key("cog_height"), b.cog_height, limits::HEIGHT)?;
            match (&b.pin, k) {
                (None, 0) => {}
                (Some(_), 0) => {
                    return Err(ModelError::Invalid {
                        key,
                        reason: "the first body is the root: it hangs on no pin".into(),
                    });
                }
                (None, _) => {
                    return Err(ModelError::Invalid {
                        key,
                        reason: format!(
                            "body `{}` is carried by no pin: every body after the first hangs \
                             on a pin of another body",
                            b.name
                        ),
                    });
                }
                (Some(pin), _) => {
                    let pkey = key.key("pin");
                    within(pkey.key("x"), pin.x, 0.0, wb, "within the wheelbase")?;
                    positive(pkey.key("height"), pin.height, limits::HEIGHT)?;
                    if pin.carrier >= self.bodies.len() || pin.carrier == k {
                        return Err(ModelError::Invalid {
                            key: pkey.key("on"),
                            reason: format!("body `{}` cannot carry itself", b.name),
                        });
                    }
                }
            }
        }
        self.check_pin_chain()?;
        for (k, b) in self.bodies.iter().enumerate() {
            let on_axles = self.axles.iter().any(|a| a.body == k);
            let carries = self
                .bodies
                .iter()
                .any(|o| o.pin.as_ref().is_some_and(|p| p.carrier == k));
            if !on_axles && b.pin.is_none() {
                return Err(ModelError::Invalid {
                    key: self.body_key(k),
                    reason: format!("body `{}` stands on no axle and hangs on no pin", b.name),
                });
            }
            // A pin is one support: with no axle under it and no body hung on it, nothing
            // holds the body's pitch (its stiffness matrix would be singular).
            if !on_axles && !carries && b.pin.is_some() {
                return Err(ModelError::Invalid {
                    key: self.body_key(k),
                    reason: format!(
                        "body `{}` hangs on its pin alone: nothing holds its pitch (give it an \
                         axle, or hang another body on it)",
                        b.name
                    ),
                });
            }
        }
        // After the structure: a body left with no axle of its own is named as such, not by
        // a CoG beyond the axles that remain.
        for (k, b) in self.bodies.iter().enumerate() {
            let key = self.body_key(k).key("cog_x");
            within(key, b.cog_x, 0.0, wb, "within the wheelbase")?;
        }
        Ok(())
    }

    /// Every chain of pins ends at the root: no body carries itself through others.
    fn check_pin_chain(&self) -> Result<(), ModelError> {
        for start in 0..self.bodies.len() {
            let mut k = start;
            for _ in 0..self.bodies.len() {
                match &self.bodies[k].pin {
                    None => break,
                    Some(pin) => k = pin.carrier,
                }
            }
            if self.bodies[k].pin.is_some() {
                return Err(ModelError::Invalid {
                    key: self.body_key(start).key("pin"),
                    reason: format!(
                        "the pins form a cycle through body `{}`: every chain of pins must end \
                         at the first body",
                        self.bodies[start].name
                    ),
                });
            }
        }
        Ok(())
    }

    fn validate_axles(&self) -> Result<(), ModelError> {
        let root = KeyPath::root();
        for (i, axle) in self.axles.iter().enumerate() {
            let p = root.key("axle").index(i);
            if i == 0 && axle.x != 0.0 {
                return Err(ModelError::OutOfRange {
                    key: p.key("x"),
                    value: axle.x,
                    range: "the first (front) axle is the origin: x = 0".into(),
                });
            }
            if i > 0 {
                let prev = self.axles[i - 1].x;
                if !(axle.x.is_finite() && axle.x > prev && axle.x <= limits::LENGTH) {
                    return Err(ModelError::OutOfRange {
                        key: p.key("x"),
                        value: axle.x,
                        range: format!(
                            "axles must be listed front to rear: {prev} m < x <= {} m (behind \
                             axle `{}`)",
                            limits::LENGTH,
                            self.axles[i - 1].name
                        ),
                    });
                }
            }
            if axle.body >= self.bodies.len() {
                return Err(ModelError::Invalid {
                    key: p.key("body"),
                    reason: format!("body index {} does not exist", axle.body),
                });
            }
            positive(p.key("mass"), axle.mass, limits::AXLE_MASS)?;
            positive(
                p.key("tyre_stiffness"),
                axle.tyre_stiffness,
                limits::STIFFNESS,
            )?;
            non_negative(p.key("tyre_damping"), axle.tyre_damping, limits::DAMPING)?;
            positive(p.key("tyre_radius"), axle.tyre_radius, limits::TYRE_RADIUS)?;
            if let Some(cam) = &axle.cam {
                cam.validate().map_err(|e| ModelError::OutOfRange {
                    key: p.key("cam").key(e.field()),
                    value: e.value(),
                    range: e.range().to_owned(),
                })?;
            }
        }
        Ok(())
    }

    fn validate_suspensions(&self) -> Result<(), ModelError> {
        let root = KeyPath::root();
        let mut carried_by: Vec<Option<usize>> = vec![None; self.axles.len()];
        for (s, susp) in self.suspensions.iter().enumerate() {
            let p = root.key("suspension").index(s);
            positive(p.key("stiffness"), susp.stiffness, limits::STIFFNESS)?;
            non_negative(p.key("damping"), susp.damping, limits::DAMPING)?;
            let axles = match susp.mount {
                Mount::Axle(i) => vec![i],
                Mount::WalkingBeam(j, k) => {
                    if k != j + 1 {
                        return Err(ModelError::Invalid {
                            key: p.key("axles"),
                            reason: "a walking beam rides on two adjacent axles".into(),
                        });
                    }
                    vec![j, k]
                }
            };
            for i in axles {
                if i >= self.axles.len() {
                    return Err(ModelError::Invalid {
                        key: p.key("axles"),
                        reason: format!("axle index {i} does not exist"),
                    });
                }
                if let Some(other) = carried_by[i] {
                    return Err(ModelError::Invalid {
                        key: p.key("axles"),
                        reason: format!(
                            "axle `{}` is already carried by suspension `{}`",
                            self.axles[i].name, self.suspensions[other].name
                        ),
                    });
                }
                carried_by[i] = Some(s);
            }
        }
        if let Some(i) = carried_by.iter().position(Option::is_none) {
            return Err(ModelError::Invalid {
                key: root.key("axle").index(i),
                reason: format!("axle `{}` is carried by no suspension", self.axles[i].name),
            });
        }
        Ok(())
    }

    /// The vehicle carrying a payload of `mass` kg (docs/physics.md section 1, "Loads"): the payload,
    /// spread uniformly over the bed with its centroid at `x_p`, joins the body that carries the
    /// bed:
    /// `m_b' = m_b + m_p`, `a' = (m_b·a + m_p·x_p)/m_b'`,
    /// `J' = J + m_b·(a - a')² + m_p·l_p²/12 + m_p·(x_p - a')²`.
    ///
    /// ```
    /// let v = speedbump::samples::sx3255dr434c();
    /// let laden = v.with_payload(1000.0);
    /// assert_eq!(laden.root().mass, v.root().mass + 1000.0);
    /// assert_eq!(laden.payload, 1000.0);
    /// ```
    pub fn with_payload(&self, mass: f64) -> Vehicle {
        let carrier = self.payload_bay.body;
        let b = &self.bodies[carrier];
        let bay = &self.payload_bay;
        let m = b.mass + mass;
        let a = (b.mass * b.cog_x + mass * bay.x) / m;
        let j = b.pitch_inertia
            + b.mass * (b.cog_x - a).powi(2)
            + mass * bay.length.powi(2) / 12.0
            + mass * (bay.x - a).powi(2);
        let mut v = self.clone();
        let body = &mut v.bodies[carrier];
        body.mass = m;
        body.cog_x = a;
        body.pitch_inertia = j;
        v.payload = self.payload + mass;
        v
    }
}
