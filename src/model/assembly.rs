//! Assembly of the equations of motion and the state-space model.
//!
//! With `q = [z_b, theta, z_1, ..., z_n]` and every suspension deflection linear in `q`,
//! `d_s = D_s·q` (docs/physics.md section 1):
//! - plain suspension on axle i: `d = z_b + (a - x_i)·theta - z_i`;
//! - walking beam on axles j, j+1 with trunnion `x_t`: `d = z_b + (a - x_t)·theta - (z_j + z_{j+1})/2`;
//!
//! `K = Σ k_s·D_s·D_sᵀ + Σ kt_i·e_i·e_iᵀ`, `C` likewise, `M = diag(m_b, J, m_1, ..., m_n)`, and
//! `M·q̈ + C·q̇ + K·q = Σ e_i·(kt_i·u_i + ct_i·u̇_i)`. In state space, `x = [q; q̇]`,
//! `w = [u; u̇]`: `ẋ = A·x + B·w` with `A = [[0, I], [-M⁻¹K, -M⁻¹C]]`,
//! `B = [[0, 0], [M⁻¹Kt, M⁻¹Ct]]`. Outputs are `y = Cy·x + Dy·w`.
//!
//! Several bodies joined by pins (docs/physics.md section 13): `q = [z_1, θ_1, θ_2, ..., θ_B,
//! z_axle_1, ...]`, each further body's bounce fixed by its pin at `x_k` on its carrier `p`,
//! `z_c = z_p + (a_p - x_k)·θ_p - (a_c - x_k)·θ_c`. The bodies' own coordinates are
//! `r = [z_1, θ_1, ..., z_B, θ_B] = L·q` ([`BodyMap`]); a suspension's body point is its body's
//! rows of `L`, `M = Lᵀ·diag(m_1, J_1, ...)·L + diag(axle masses)` (no longer diagonal: its
//! bodies' block is solved, not divided), and gravity acts as `Lᵀ·[-g·m_1, 0, ...]`. One body
//! is `L = I`, and every number is then computed exactly as before.
//!
//! References: the seed study (JIFS 2018, doi 10.3233/JIFS-169402), eqs. 12-20.

use faer::Mat;

use super::vehicle::{Mount, Vehicle};

/// The bodies' coordinates in terms of `q`: `r = L·q`, `r = [z_1, θ_1, z_2, θ_2, ...]`, and the
/// point of each body at a given `x`.
#[derive(Debug, Clone)]
pub struct BodyMap {
    /// `L`, `2B × n_dof`.
    pub l: Mat<f64>,
    /// Each body's CoG, m behind the front axle.
    cog_x: Vec<f64>,
}

impl BodyMap {
    /// The map of vehicle `v`'s bodies (each pin's chain ends at the root: validated).
    pub fn new(v: &Vehicle) -> Self {
        let nb = v.bodies.len();
        let mut l = Mat::<f64>::zeros(2 * nb, v.n_dof());
        let mut done = vec![false; nb];
        l[(0, 0)] = 1.0;
        l[(1, 1)] = 1.0;
        done[0] = true;
        for k in 1..nb {
            l[(2 * k + 1, 1 + k)] = 1.0;
        }
        // Each body's bounce once its carrier's is known: at most B - 1 passes down the chains.
        while done.iter().any(|d| !d) {
            for (k, b) in v.bodies.iter().enumerate() {
                let Some(pin) = b.pin.as_ref().filter(|p| !done[k] && done[p.carrier]) else {
                    continue;
                };
                let p = pin.carrier;
                let (ap, ac) = (v.bodies[p].cog_x, b.cog_x);
                for c in 0..l.ncols() {
                    l[(2 * k, c)] = l[(2 * p, c)] + (ap - pin.x) * l[(2 * p + 1, c)]
                        - (ac - pin.x) * l[(2 * k + 1, c)];
                }
                done[k] = true;
            }
        }
        Self {
            l,
            cog_x: v.bodies.iter().map(|b| b.cog_x).collect(),
        }
    }

    /// The row of `q` that gives the vertical displacement of body `b`'s point at `x`:
    /// `z_b + (a_b - x)·θ_b`.
    pub fn point(&self, b: usize, x: f64) -> Vec<f64> {
        let lever = self.cog_x[b] - x;
        (0..self.l.ncols())
            .map(|c| self.l[(2 * b, c)] + lever * self.l[(2 * b + 1, c)])
            .collect()
    }
}

/// The second-order model `M·q̈ + C·q̇ + K·q = Kt·u + Ct·u̇`.
#[derive(Debug, Clone)]
pub struct Matrices {
    /// Diagonal of `M`: `[m_b, J, m_1, ..., m_n]` for one body (then `M` itself).
    pub mass: Vec<f64>,
    /// `M`, in full: block-diagonal, its bodies' block full when bodies are joined by pins.
    pub mass_matrix: Mat<f64>,
    /// The generalised force of gravity on every coordinate, N or N·m.
    pub gravity: Vec<f64>,
    /// Number of bodies `B`.
    pub n_bodies: usize,
    /// The bodies' coordinates, `r = L·q`.
    pub bodies: BodyMap,
    pub stiffness: Mat<f64>,
    pub damping: Mat<f64>,
    /// Tyre stiffnesses `kt_i`, N/m.
    pub tyre_stiffness: Vec<f64>,
    /// Tyre dampings `ct_i`, N·s/m.
    pub tyre_damping: Vec<f64>,
    /// Deflection rows `D_s` (one row per suspension), so that `d = D·q`.
    pub deflection: Mat<f64>,
}

/// The body point a suspension acts at, m behind the front axle.
fn mount_x(v: &Vehicle, mount: Mount) -> f64 {
    match mount {
        Mount::Axle(i) => v.axles[i].x,
        Mount::WalkingBeam(j, k) => 0.5 * (v.axles[j].x + v.axles[k].x),
    }
}

/// The body a suspension acts on: its axles'.
fn mount_body(v: &Vehicle, mount: Mount) -> usize {
    match mount {
        Mount::Axle(i) | Mount::WalkingBeam(i, _) => v.axles[i].body,
    }
}

impl Matrices {
    /// Assembles `M`, `C`, `K` from the vehicle's elements.
    pub fn new(v: &Vehicle) -> Self {
        let ndof = v.n_dof();
        let ns = v.suspensions.len();
        let bodies = BodyMap::new(v);
        let mut deflection = Mat::<f64>::zeros(ns, ndof);
        for (s, susp) in v.suspensions.iter().enumerate() {
            let point = bodies.point(mount_body(v, susp.mount), mount_x(v, susp.mount));
            for (c, p) in point.iter().enumerate() {
                deflection[(s, c)] = *p;
            }
            match susp.mount {
                Mount::Axle(i) => deflection[(s, v.axle_dof(i))] = -1.0,
                Mount::WalkingBeam(j, k) => {
                    deflection[(s, v.axle_dof(j))] = -0.5;
                    deflection[(s, v.axle_dof(k))] = -0.5;
                }
            }
        }
        let mut stiffness = Mat::<f64>::zeros(ndof, ndof);
        let mut damping = Mat::<f64>::zeros(ndof, ndof);
        for (s, susp) in v.suspensions.iter().enumerate() {
            for r in 0..ndof {
                for c in 0..ndof {
                    let dd = deflection[(s, r)] * deflection[(s, c)];
                    stiffness[(r, c)] += susp.stiffness * dd;
                    damping[(r, c)] += susp.damping * dd;
                }
            }
        }
        for (i, axle) in v.axles.iter().enumerate() {
            let d = v.axle_dof(i);
            stiffness[(d, d)] += axle.tyre_stiffness;
            damping[(d, d)] += axle.tyre_damping;
        }
        let (mass_matrix, gravity) = mass_and_gravity(v, &bodies);
        let mass = (0..ndof).map(|r| mass_matrix[(r, r)]).collect();
        Self {
            mass,
            mass_matrix,
            gravity,
            n_bodies: v.bodies.len(),
            bodies,
            stiffness,
            damping,
            tyre_stiffness: v.axles.iter().map(|x| x.tyre_stiffness).collect(),
            tyre_damping: v.axles.iter().map(|x| x.tyre_damping).collect(),
            deflection,
        }
    }

    /// Number of degrees of freedom.
    pub fn n_dof(&self) -> usize {
        self.mass.len()
    }

    /// Index of axle `i`'s coordinate in `q`.
    pub fn axle_dof(&self, i: usize) -> usize {
        1 + self.n_bodies + i
    }

    /// Number of axles (road inputs).
    pub fn n_axles(&self) -> usize {
        self.tyre_stiffness.len()
    }
}

/// `M` and the generalised force of gravity: `Lᵀ·diag(m_k, J_k)·L` and `Lᵀ·[-g·m_k, 0]` in the
/// bodies' block (gravity acts through each CoG: no pitch moment), `m_i` and `-g·m_i` on each
/// axle.
fn mass_and_gravity(v: &Vehicle, bodies: &BodyMap) -> (Mat<f64>, Vec<f64>) {
    let nd = v.n_dof();
    let mut m = Mat::<f64>::zeros(nd, nd);
    let mut gravity = vec![0.0; nd];
    // With one body `L = I`: every product below is by 1 or 0, so `M` and `f_g` come out exactly
    // `diag(m_b, J)` and `[-g·m_b, 0]`.
    let l = &bodies.l;
    let inertia: Vec<f64> = v
        .bodies
        .iter()
        .flat_map(|b| [b.mass, b.pitch_inertia])
        .collect();
    let weight: Vec<f64> = v
        .bodies
        .iter()
        .flat_map(|b| [-crate::G * b.mass, 0.0])
        .collect();
    for r in 0..l.ncols() {
        for c in 0..l.ncols() {
            m[(r, c)] = (0..l.nrows())
                .map(|k| l[(k, r)] * inertia[k] * l[(k, c)])
                .sum();
        }
        gravity[r] = (0..l.nrows()).map(|k| l[(k, r)] * weight[k]).sum();
    }
    for (i, a) in v.axles.iter().enumerate() {
        let d = v.axle_dof(i);
        m[(d, d)] = a.mass;
        gravity[d] = -crate::G * a.mass;
    }
    (m, gravity)
}

/// The first-order model `ẋ = A·x + B·w`, `x = [q; q̇]`, `w = [u; u̇]`.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
}

impl StateSpace {
    /// `A` and `B` from the second-order matrices.
    pub fn new(m: &Matrices) -> Self {
        if m.n_bodies > 1 {
            return Self::coupled(m);
        }
        let nd = m.n_dof();
        let na = m.n_axles();
        let mut a = Mat::<f64>::zeros(2 * nd, 2 * nd);
        let mut b = Mat::<f64>::zeros(2 * nd, 2 * na);
        for r in 0..nd {
            a[(r, nd + r)] = 1.0;
            let inv_m = 1.0 / m.mass[r];
            for c in 0..nd {
                a[(nd + r, c)] = -m.stiffness[(r, c)] * inv_m;
                a[(nd + r, nd + c)] = -m.damping[(r, c)] * inv_m;
            }
        }
        for i in 0..na {
            let r = m.axle_dof(i);
            b[(nd + r, i)] = m.tyre_stiffness[i] / m.mass[r];
            b[(nd + r, na + i)] = m.tyre_damping[i] / m.mass[r];
        }
        Self { a, b }
    }

    /// `A` and `B` for bodies joined by pins: `M` is not diagonal, so `M⁻¹K`, `M⁻¹C` and
    /// `M⁻¹Kt` are solved by one LU factorisation of `M` (symmetric positive definite).
    fn coupled(m: &Matrices) -> Self {
        use faer::linalg::solvers::Solve;
        let nd = m.n_dof();
        let na = m.n_axles();
        let mut rhs = Mat::<f64>::zeros(nd, 2 * nd + 2 * na);
        for r in 0..nd {
            for c in 0..nd {
                rhs[(r, c)] = -m.stiffness[(r, c)];
                rhs[(r, nd + c)] = -m.damping[(r, c)];
            }
        }
        for i in 0..na {
            let r = m.axle_dof(i);
            rhs[(r, 2 * nd + i)] = m.tyre_stiffness[i];
            rhs[(r, 2 * nd + na + i)] = m.tyre_damping[i];
        }
        let sol = m.mass_matrix.partial_piv_lu().solve(&rhs);
        let mut a = Mat::<f64>::zeros(2 * nd, 2 * nd);
        let mut b = Mat::<f64>::zeros(2 * nd, 2 * na);
        for r in 0..nd {
            a[(r, nd + r)] = 1.0;
            for c in 0..2 * nd {
                a[(nd + r, c)] = sol[(r, c)];
            }
            for c in 0..2 * na {
                b[(nd + r, c)] = sol[(r, 2 * nd + c)];
            }
        }
        Self { a, b }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs (`2n`: road heights then their rates).
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
}

/// A reported signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Body vertical acceleration at the CoG, `z̈_b`, m/s² (the root body's: a rigid truck's, a
    /// tractor's).
    BodyAcc,
    /// Pitch angular acceleration `θ̈`, rad/s² (the root body's).
    PitchAcc,
    /// Vertical acceleration at the CoG of body k (0-based, k >= 1: a body after the root),
    /// m/s².
    BodyAccOf(usize),
    /// Pitch angular acceleration of body k (0-based, k >= 1), rad/s².
    PitchAccOf(usize),
    /// Vertical acceleration of axle i (0-based), m/s².
    AxleAcc(usize),
    /// Dynamic tyre force of axle i (0-based), compression positive, N:
    /// `kt_i·(u_i - z_i) + ct_i·(u̇_i - ż_i)`; the total adds the static load `W_i`.
    TyreForce(usize),
    /// Deflection of suspension s (0-based) from static, extension positive, m.
    Deflection(usize),
    /// Vertical acceleration of the seat base, `a_s = z̈_b + (a - x_s)·θ̈`, m/s² (comfort
    /// plants only, docs/physics.md section 11).
    SeatAcc,
    /// The seat acceleration weighted by ISO 2631-1's Wk, `a_w`, m/s² (comfort plants only).
    SeatWeighted,
}

impl Signal {
    /// Name as used in settings and column names: `body`, `pitch`, `axle1`, `tyre_force_axle1`,
    /// `deflection1` (1-based, front first).
    pub fn name(&self) -> String {
        match self {
            Signal::BodyAcc => "body".into(),
            Signal::PitchAcc => "pitch".into(),
            Signal::BodyAccOf(k) => format!("body{}", k + 1),
            Signal::PitchAccOf(k) => format!("pitch{}", k + 1),
            Signal::AxleAcc(i) => format!("axle{}", i + 1),
            Signal::TyreForce(i) => format!("tyre_force_axle{}", i + 1),
            Signal::Deflection(s) => format!("deflection{}", s + 1),
            Signal::SeatAcc => "seat".into(),
            Signal::SeatWeighted => "seat_weighted".into(),
        }
    }

    /// SI unit of the signal.
    pub fn unit(&self) -> &'static str {
        match self {
            Signal::BodyAcc
            | Signal::BodyAccOf(_)
            | Signal::AxleAcc(_)
            | Signal::SeatAcc
            | Signal::SeatWeighted => "m/s²",
            Signal::PitchAcc | Signal::PitchAccOf(_) => "rad/s²",
            Signal::TyreForce(_) => "N",
            Signal::Deflection(_) => "m",
        }
    }

    /// The accelerations whose peaks a case reports for a vehicle of `n_bodies` bodies and
    /// `n_axles` axles, in the order of the summary's columns: the root body's bounce and
    /// pitch, each axle's, then each further body's bounce and pitch (docs/physics.md
    /// section 13).
    ///
    /// ```
    /// use speedbump::model::Signal;
    /// let names: Vec<String> = Signal::peaks_of(2, 2).iter().map(Signal::name).collect();
    /// assert_eq!(names, ["body", "pitch", "axle1", "axle2", "body2", "pitch2"]);
    /// ```
    pub fn peaks_of(n_bodies: usize, n_axles: usize) -> Vec<Signal> {
        let mut signals = vec![Signal::BodyAcc, Signal::PitchAcc];
        signals.extend((0..n_axles).map(Signal::AxleAcc));
        for k in 1..n_bodies {
            signals.extend([Signal::BodyAccOf(k), Signal::PitchAccOf(k)]);
        }
        signals
    }

    /// Whether the signal is one of the accelerations of the degrees of freedom.
    pub fn is_acceleration(&self) -> bool {
        matches!(
            self,
            Signal::BodyAcc
                | Signal::PitchAcc
                | Signal::BodyAccOf(_)
                | Signal::PitchAccOf(_)
                | Signal::AxleAcc(_)
        )
    }
}

/// Output map `y = Cy·x + Dy·w` for every [`Signal`], in the order of [`OutputMap::signals`]:
/// the accelerations of `q` (`n + 2` for one body), the `n` tyre forces, the suspension
/// deflections, then each further body's bounce acceleration.
#[derive(Debug, Clone)]
pub struct OutputMap {
    pub signals: Vec<Signal>,
    pub c: Mat<f64>,
    pub d: Mat<f64>,
}

impl OutputMap {
    /// The signals of a vehicle with `n_bodies` bodies, `n_axles` axles and `n_suspensions`
    /// suspensions, in output order: the accelerations of `q` (root bounce and pitch, each
    /// further body's pitch, each axle), the tyre forces, the suspension deflections, and each
    /// further body's bounce.
    pub fn signals(n_bodies: usize, n_axles: usize, n_suspensions: usize) -> Vec<Signal> {
        let mut signals = vec![Signal::BodyAcc, Signal::PitchAcc];
        signals.extend((1..n_bodies).map(Signal::PitchAccOf));
        signals.extend((0..n_axles).map(Signal::AxleAcc));
        signals.extend((0..n_axles).map(Signal::TyreForce));
        signals.extend((0..n_suspensions).map(Signal::Deflection));
        signals.extend((1..n_bodies).map(Signal::BodyAccOf));
        signals
    }

    /// Accelerations `q̈ = M⁻¹·(-K·q - C·q̇ + Kt·u + Ct·u̇)` are the lower rows of `[A | B]`.
    pub fn new(m: &Matrices, ss: &StateSpace) -> Self {
        let nd = m.n_dof();
        let na = m.n_axles();
        let ns = m.deflection.nrows();
        let signals = Self::signals(m.n_bodies, na, ns);
        let ny = signals.len();
        let mut c = Mat::<f64>::zeros(ny, 2 * nd);
        let mut d = Mat::<f64>::zeros(ny, 2 * na);
        for r in 0..nd {
            for k in 0..2 * nd {
                c[(r, k)] = ss.a[(nd + r, k)];
            }
            for k in 0..2 * na {
                d[(r, k)] = ss.b[(nd + r, k)];
            }
        }
        for i in 0..na {
            let row = nd + i;
            let dof = m.axle_dof(i);
            c[(row, dof)] = -m.tyre_stiffness[i];
            c[(row, nd + dof)] = -m.tyre_damping[i];
            d[(row, i)] = m.tyre_stiffness[i];
            d[(row, na + i)] = m.tyre_damping[i];
        }
        for s in 0..ns {
            for k in 0..nd {
                c[(nd + na + s, k)] = m.deflection[(s, k)];
            }
        }
        // A further body's bounce is its row of `L` applied to the accelerations of `q`.
        for k in 1..m.n_bodies {
            let row = nd + na + ns + (k - 1);
            for j in 0..nd {
                let lj = m.bodies.l[(2 * k, j)];
                if lj == 0.0 {
                    continue;
                }
                for col in 0..2 * nd {
                    c[(row, col)] += lj * c[(j, col)];
                }
                for col in 0..2 * na {
                    d[(row, col)] += lj * d[(j, col)];
                }
            }
        }
        Self { signals, c, d }
    }

    /// Row of a signal in `y`.
    pub fn row(&self, signal: Signal) -> Option<usize> {
        self.signals.iter().position(|s| *s == signal)
    }

    /// Rows of the tyre forces, front axle first.
    pub fn tyre_rows(&self) -> Vec<usize> {
        self.signals
            .iter()
            .enumerate()
            .filter_map(|(r, s)| matches!(s, Signal::TyreForce(_)).then_some(r))
            .collect()
    }
}
