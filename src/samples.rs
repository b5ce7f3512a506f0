//! Known-answer samples shared by tests, benches and documentation examples, each with its
//! reference.
//!
//! - [`Oscillator`]: an undamped oscillator, whose matrix exponential is a rotation.
//! - [`QuarterCar`]: a sprung mass on a suspension over an unsprung mass on a tyre, with its
//!   closed-form natural frequencies and transmissibility.
//! - [`sx3255dr434c`]: the reference 6x4 dump truck of docs/physics.md section 7 (the same vehicle
//!   as `studies/vehicles/sx3255dr434c.toml`).
//! - [`type_b`]: the JT/T 713-2008 type-B arc bump of the seed study, A = 0.05 m, B = 0.38 m.
//!
//! References: docs/physics.md section 7; the seed study (JIFS 2018, doi 10.3233/JIFS-169402);
//! S. S. Rao, *Mechanical Vibrations*, 6th ed., 2017, sections 2.2 (free vibration) and 5.3
//! (two-degree-of-freedom systems); T. D. Gillespie, *Fundamentals of Vehicle Dynamics*, 1992,
//! chapter 5 (the quarter-car model).

use faer::{Mat, c64};

use crate::model::{Axle, Body, Mount, PayloadBay, Pin, Seat, Suspension, Vehicle};
use crate::road::{Cam, Contact, Profile, RoadPath};

/// An undamped oscillator `ẍ + ω²·x = 0` as `ẋ = A·x`, `x = [x, ẋ]`, `A = [[0, 1], [-ω², 0]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillator {
    /// Natural circular frequency `ω`, rad/s; > 0.
    pub omega: f64,
}

impl Oscillator {
    /// The state matrix `A`.
    pub fn a(&self) -> Mat<f64> {
        let w = self.omega;
        faer::mat![[0.0, 1.0], [-w * w, 0.0]]
    }

    /// `e^{A·t}` in closed form: `[[cos ωt, sin ωt/ω], [-ω·sin ωt, cos ωt]]`.
    ///
    /// ```
    /// use speedbump::samples::Oscillator;
    /// let o = Oscillator { omega: 3.0 };
    /// let e = speedbump::sim::expm::expm((o.a() * faer::Scale(0.4)).as_ref());
    /// let exact = o.exact(0.4);
    /// for r in 0..2 {
    ///     for c in 0..2 {
    ///         assert!((e[(r, c)] - exact[r][c]).abs() < 1e-14);
    ///     }
    /// }
    /// ```
    pub fn exact(&self, t: f64) -> [[f64; 2]; 2] {
        let w = self.omega;
        let (s, c) = (w * t).sin_cos();
        [[c, s / w], [-w * s, c]]
    }
}

/// A quarter car: a sprung mass `m_s` on a suspension spring `k_s` and damper `c_s` over an
/// unsprung mass `m_u` on a tyre spring `k_t`, driven by the road height `u` under the tyre.
/// Coordinates `q = [z_s, z_u]` from static equilibrium, positive upwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// `m_s`, kg.
    pub sprung_mass: f64,
    /// `m_u`, kg.
    pub unsprung_mass: f64,
    /// `k_s`, N/m.
    pub suspension_stiffness: f64,
    /// `c_s`, N·s/m.
    pub suspension_damping: f64,
    /// `k_t`, N/m.
    pub tyre_stiffness: f64,
}

impl QuarterCar {
    /// One corner of a laden truck's drive axle: `m_s` = 4 000 kg, `m_u` = 550 kg,
    /// `k_s` = 300 kN/m, `c_s` = 12 kN·s/m, `k_t` = 1.75 MN/m.
    pub fn truck_corner() -> Self {
        Self {
            sprung_mass: 4000.0,
            unsprung_mass: 550.0,
            suspension_stiffness: 300e3,
            suspension_damping: 12e3,
            tyre_stiffness: 1.75e6,
        }
    }

    /// `ẋ = A·x + B·u`, `x = [z_s, z_u, ż_s, ż_u]`, one input (the road height).
    pub fn state_space(&self) -> (Mat<f64>, Mat<f64>) {
        let (ms, mu) = (self.sprung_mass, self.unsprung_mass);
        let (ks, cs, kt) = (
            self.suspension_stiffness,
            self.suspension_damping,
            self.tyre_stiffness,
        );
        let a = faer::mat![
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-ks / ms, ks / ms, -cs / ms, cs / ms],
            [ks / mu, -(ks + kt) / mu, cs / mu, -cs / mu],
        ];
        let b = faer::mat![[0.0], [0.0], [0.0], [kt / mu]];
        (a, b)
    }

    /// The two undamped natural frequencies (body bounce, wheel hop), Hz, from
    /// `m_s·m_u·ω⁴ - (k_s·m_u + (k_s + k_t)·m_s)·ω² + k_s·k_t = 0`.
    pub fn natural_frequencies_hz(&self) -> (f64, f64) {
        let (ms, mu) = (self.sprung_mass, self.unsprung_mass);
        let (ks, kt) = (self.suspension_stiffness, self.tyre_stiffness);
        let b = ks * mu + (ks + kt) * ms;
        let root = (b * b - 4.0 * ms * mu * ks * kt).sqrt();
        let low = (b - root) / (2.0 * ms * mu);
        let high = (b + root) / (2.0 * ms * mu);
        let hz = |w2: f64| w2.sqrt() / std::f64::consts::TAU;
        (hz(low), hz(high))
    }

    /// The road-to-body transmissibility `|Z_s/U|` at `f` Hz: with `S = k_s + i·c_s·ω`,
    /// `Z_s/U = S·k_t / ((S - m_s·ω²)·(k_t + S - m_u·ω²) - S²)`.
    pub fn transmissibility(&self, f: f64) -> f64 {
        let w = std::f64::consts::TAU * f;
        let s = c64::new(self.suspension_stiffness, self.suspension_damping * w);
        let kt = c64::new(self.tyre_stiffness, 0.0);
        let ms = c64::new(self.sprung_mass * w * w, 0.0);
        let mu = c64::new(self.unsprung_mass * w * w, 0.0);
        (s * kt / ((s - ms) * (kt + s - mu) - s * s)).norm()
    }
}

/// An axle on 12.00R20 tyres, with the cam the preset's vehicle file derives for them (cam
/// spacing `l_s`, m) and the file's tyre damping, 3 kN·s/m.
fn axle(name: &str, x: f64, mass: f64, kt: f64, l_s: f64) -> Axle {
    Axle {
        name: name.into(),
        x,
        mass,
        tyre_stiffness: kt,
        tyre_damping: 3.0e3,
        tyre_radius: 0.53,
        cam: Some(Cam {
            a_e: 0.6506,
            b_e: 0.6423,
            c_e: 1.7359,
            l_s,
        }),
        body: 0,
    }
}

/// The vehicle with the seed study's tyres: no tyre damping (`ct = 0`).
pub fn paper_tyres(mut v: Vehicle) -> Vehicle {
    for a in &mut v.axles {
        a.tyre_damping = 0.0;
    }
    v
}

/// The reference 6x4 dump truck, curb (no payload), of docs/physics.md section 7, with its
/// damped tyres and their cams; [`paper_tyres`] gives the seed study's undamped tyres. Laden with its rated 12 500 kg its axle
/// loads are about 7.0 t + 18.0 t.
pub fn sx3255dr434c() -> Vehicle {
    Vehicle {
        name: "sx3255dr434c".into(),
        bodies: vec![Body::rigid(9650.0, 29550.0, 2.487, 1.0)],
        axles: vec![
            axle("front", 0.0, 650.0, 1.75e6, 0.3303),
            axle("middle", 4.30, 1100.0, 3.5e6, 0.2665),
            axle("rear", 5.70, 1100.0, 3.5e6, 0.2665),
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
            body: 0,
            x: 4.40,
            length: 5.6,
            rated: 12500.0,
            cog_height: 2.0,
        },
        seat: Some(Seat { x: 0.2 }),
        payload: 0.0,
    }
}

/// A plain suspension on axle `i`: stiffness `k` (N/m), damping `c` (N·s/m).
fn plain(name: &str, i: usize, k: f64, c: f64) -> Suspension {
    Suspension {
        name: name.into(),
        mount: Mount::Axle(i),
        stiffness: k,
        damping: c,
    }
}

/// The reference 40 t tractor-semitrailer of docs/physics.md section 13, curb: a 4x2 tractor
/// and a three-axle semitrailer on a fifth wheel at 3.00 m, every axle on a plain suspension
/// (`studies/vehicles/tractor_semitrailer.toml` with its sources). Laden with its rated
/// 23 200 kg it weighs 40 000 kg, its static axle loads 6 823.3, 11 771.4, 7 062.4, 7 135.1 and
/// 7 207.7 kg.
pub fn tractor_semitrailer() -> Vehicle {
    let axle = |name: &str, body: usize, x: f64, mass: f64, kt: f64, tyre: (f64, f64, Cam)| Axle {
        name: name.into(),
        body,
        x,
        mass,
        tyre_stiffness: kt,
        tyre_damping: 3.0e3,
        tyre_radius: tyre.0,
        cam: Some(Cam {
            l_s: tyre.1,
            ..tyre.2
        }),
    };
    // 315/80R22.5 on the tractor, 385/65R22.5 on the semitrailer (the vehicle file's cams).
    let tractor_cam = Cam {
        a_e: 0.6223,
        b_e: 0.6144,
        c_e: 1.7359,
        l_s: 0.0,
    };
    let trailer_cam = Cam {
        a_e: 0.6199,
        b_e: 0.6121,
        c_e: 1.7359,
        l_s: 0.0,
    };
    let trailer = (0.511, 0.2589, trailer_cam);
    Vehicle {
        name: "tractor_semitrailer".into(),
        bodies: vec![
            Body {
                name: "tractor".into(),
                ..Body::rigid(7000.0, 15_000.0, 1.40, 1.1)
            },
            Body {
                name: "semitrailer".into(),
                pin: Some(Pin {
                    name: "fifth_wheel".into(),
                    carrier: 0,
                    x: 3.00,
                    height: 1.15,
                }),
                ..Body::rigid(6000.0, 80_000.0, 8.50, 1.3)
            },
        ],
        axles: vec![
            axle("steer", 0, 0.0, 600.0, 1.75e6, (0.500, 0.3188, tractor_cam)),
            axle(
                "drive",
                0,
                3.70,
                1100.0,
                3.5e6,
                (0.505, 0.2968, tractor_cam),
            ),
            axle("trailer1", 1, 10.60, 700.0, 2.8e6, trailer),
            axle("trailer2", 1, 11.91, 700.0, 2.8e6, trailer),
            axle("trailer3", 1, 13.22, 700.0, 2.8e6, trailer),
        ],
        suspensions: vec![
            plain("steer_suspension", 0, 400e3, 20e3),
            plain("drive_suspension", 1, 800e3, 30e3),
            plain("trailer1_suspension", 2, 400e3, 20e3),
            plain("trailer2_suspension", 3, 400e3, 20e3),
            plain("trailer3_suspension", 4, 400e3, 20e3),
        ],
        payload_bay: PayloadBay {
            body: 1,
            x: 9.00,
            length: 12.0,
            rated: 23_200.0,
            cog_height: 2.0,
        },
        seat: Some(Seat { x: 0.2 }),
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
