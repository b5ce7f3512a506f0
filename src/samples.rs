//! Known-answer samples shared by tests, benches and documentation examples.
//!
//! - [`sx3255dr434c`]: the reference 6x4 dump truck of MODEL.md section 7 (the same vehicle as
//!   `studies/vehicles/sx3255dr434c.toml`).
//! - [`type_b`]: the JT/T 713-2008 type-B arc bump of the seed study, A = 0.05 m, B = 0.38 m.
//!
//! References: MODEL.md section 7; the seed study (JIFS 2018, doi 10.3233/JIFS-169402).

use crate::model::{Axle, Body, Mount, PayloadBay, Suspension, Vehicle};
use crate::road::{Contact, Profile, RoadPath};

fn axle(name: &str, x: f64, mass: f64, kt: f64) -> Axle {
    Axle {
        name: name.into(),
        x,
        mass,
        tyre_stiffness: kt,
        tyre_damping: 0.0,
        tyre_radius: 0.53,
    }
}

/// The reference 6x4 dump truck, curb (no payload). Laden with its rated 12 500 kg its axle
/// loads are about 7.0 t + 18.0 t.
pub fn sx3255dr434c() -> Vehicle {
    Vehicle {
        name: "sx3255dr434c".into(),
        body: Body {
            mass: 9650.0,
            pitch_inertia: 29550.0,
            cog_x: 2.487,
            cog_height: 1.0,
        },
        axles: vec![
            axle("front", 0.0, 650.0, 1.75e6),
            axle("middle", 4.30, 1100.0, 3.5e6),
            axle("rear", 5.70, 1100.0, 3.5e6),
        ],
        suspensions: vec![
            Suspension {
                name: "front_suspension".into(),
                mount: Mount::Axle(0),
                stiffness: 600e3,
                damping: 24e3,
            },
            Suspension {
                name: "tandem".into(),
                mount: Mount::WalkingBeam(1, 2),
                stiffness: 2.6e6,
                damping: 30e3,
            },
        ],
        payload_bay: PayloadBay {
            x: 4.40,
            length: 5.6,
            rated: 12500.0,
            cog_height: 2.0,
        },
        payload: 0.0,
    }
}

/// The seed study's bump: JT/T 713-2008 type B, arc of height 0.05 m and width 0.38 m, under
/// point contact.
pub fn type_b() -> RoadPath {
    RoadPath::new(
        Profile::Arc {
            height: 0.05,
            width: 0.38,
        },
        Contact::Point,
    )
    .expect("type B is a valid arc")
}
