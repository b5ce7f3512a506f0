//! The vehicle with some tyres off the road: one linear model per set of tyres in contact.
//!
//! A tyre pushes and never pulls. While it touches the road its total force is
//! `F_i = W_i + kt_i·(u_i - z_i) + ct_i·(u̇_i - ż_i)`; while it is off the road its spring and
//! damper are absent and its dynamic force is `-W_i` (the total is zero). For each set `S` of
//! tyres in contact the model is linear, `ẋ = A_S·x + B_S·w`, with the input
//! `w = [u_1..u_n, u̇_1..u̇_n, 1]`: the road under every tyre and a constant 1 that carries `-W_i`
//! of every tyre off the road. Each set gets its own exact first-order-hold discretisation at
//! `dt` and at `dt/2` (docs/physics.md section 3), built the first time the set occurs and
//! shared by every case of the plant.
//!
//! Whether tyre i is in contact is decided by two linear functions of the state and input,
//! the same in every set: its compression times its stiffness, `kt_i·δ_i = W_i + kt_i·(u_i - z_i)`,
//! and the force it would carry in contact, `F_i`. It is in contact while both are positive:
//! it leaves the road when `F_i` falls to 0, and lands again when both are positive once more.
//! With `ct_i = 0` both are the same (`F_i = kt_i·δ_i`): the tyre lands when its compression
//! rises back to 0. With `ct_i > 0` a tyre can leave the road still compressed (its damper
//! would have to pull): it then lands when the force it would carry turns positive again while
//! still compressed, or when its compression returns from below zero, whichever comes first.
//!
//! References: docs/physics.md section 10; D. Cebon, *Handbook of Vehicle-Road Interaction*,
//! 1999, chapter 8 (wheel hop and loss of contact).

use std::sync::OnceLock;

use faer::Mat;

use super::discretize::Discretized;
use super::kernel::{RowBlocks, row_major};
use crate::model::comfort::{FILTER_STATES, append_seat};
use crate::model::{Matrices, OutputMap, StateSpace, StaticLoads, Vehicle};

/// A set of tyres in contact, one bit per axle (bit i: axle i touches the road).
pub(crate) type Mask = u32;

/// The models of every set of tyres in contact, built on first use.
#[derive(Debug, Clone)]
pub(crate) struct ContactSets {
    pub(crate) vehicle: Vehicle,
    static_loads: Vec<f64>,
    dt: f64,
    /// The seat's lever `a - x_s`, when every set carries the comfort filter.
    seat_lever: Option<f64>,
    sets: Vec<OnceLock<ContactModel>>,
    /// Per tyre: `kt·δ` and `F` as `(row over x, row over w)`, row-major.
    pub events: Vec<[(Vec<f64>, Vec<f64>); 2]>,
    /// The rows of `events` in blocks of four tyres ([`RowBlocks`]), `(over x, over w)`: the
    /// compressions, then the forces in contact.
    pub event_blocks: [(RowBlocks, RowBlocks); 2],
}

/// One set of tyres in contact.
#[derive(Debug, Clone)]
pub(crate) struct ContactModel {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    /// At `dt` and at `dt/2`.
    pub disc: Discretized,
    pub half: Discretized,
    /// `A` and `B` row-major, for `ẋ = A·x + B·w`.
    pub a_rm: Vec<f64>,
    pub b_rm: Vec<f64>,
    /// `A`, `B` and the outputs' `y = Cy·x + Dy·w` (in the plant's order) in blocks of four
    /// rows, for the products of every step.
    pub blocks: ModelBlocks,
}

/// A contact model's matrices in blocks of four rows ([`RowBlocks`]): their products have the
/// bits of the row-by-row dot products.
#[derive(Debug, Clone)]
pub(crate) struct ModelBlocks {
    pub a: RowBlocks,
    pub b: RowBlocks,
    pub c: RowBlocks,
    pub d: RowBlocks,
}

/// Most axles a vehicle may have for the unilateral tyre law (one bit of a [`Mask`] each).
pub(crate) const MAX_AXLES: usize = 16;

impl ContactSets {
    /// The sets of `vehicle` (in its load state) at time step `dt`, none built yet; with a
    /// seat lever, each set carries the comfort filter (docs/physics.md section 11).
    pub(crate) fn new(
        vehicle: &Vehicle,
        static_loads: &StaticLoads,
        dt: f64,
        seat_lever: Option<f64>,
    ) -> Self {
        let n = vehicle.n_axles().min(MAX_AXLES);
        let nd = vehicle.n_dof();
        let nw = 2 * n + 1;
        let n_filter = if seat_lever.is_some() {
            FILTER_STATES
        } else {
            0
        };
        let events: Vec<[(Vec<f64>, Vec<f64>); 2]> = vehicle
            .axles
            .iter()
            .zip(&static_loads.tyre_force)
            .enumerate()
            .map(|(i, (a, w))| {
                let (kt, ct) = (a.tyre_stiffness, a.tyre_damping);
                let mut cx = vec![0.0; 2 * nd + n_filter];
                let mut dw = vec![0.0; nw];
                cx[vehicle.axle_dof(i)] = -kt;
                dw[i] = kt;
                dw[2 * n] = *w;
                let compression = (cx.clone(), dw.clone());
                cx[nd + vehicle.axle_dof(i)] = -ct;
                dw[n + i] = ct;
                [compression, (cx, dw)]
            })
            .collect();
        Self {
            vehicle: vehicle.clone(),
            static_loads: static_loads.tyre_force.clone(),
            dt,
            seat_lever,
            sets: (0..1usize << n).map(|_| OnceLock::new()).collect(),
            event_blocks: [0, 1].map(|f| event_rows(&events, f, 2 * nd + n_filter, nw)),
            events,
        }
    }

    /// Static load of tyre i, N.
    pub(crate) fn static_load(&self, i: usize) -> f64 {
        self.static_loads[i]
    }

    /// Every tyre in contact.
    pub(crate) fn all(&self) -> Mask {
        ((1u64 << self.vehicle.n_axles()) - 1) as Mask
    }

    /// The model of the set `mask`, built the first time it is asked for.
    pub(crate) fn model(&self, mask: Mask) -> &ContactModel {
        self.sets[mask as usize].get_or_init(|| self.build(mask))
    }

    fn build(&self, mask: Mask) -> ContactModel {
        let mut v = self.vehicle.clone();
        for (i, a) in v.axles.iter_mut().enumerate() {
            if mask & (1 << i) == 0 {
                a.tyre_stiffness = 0.0;
                a.tyre_damping = 0.0;
            }
        }
        let m = Matrices::new(&v);
        let ss = StateSpace::new(&m);
        let outputs = OutputMap::new(&m, &ss);
        let (n, nd) = (v.n_axles(), v.n_dof());
        let nw = 2 * n + 1;
        // The constant input carries -W_i onto every axle off the road, and into its tyre force.
        let mut b = Mat::<f64>::zeros(2 * nd, nw);
        let mut d = Mat::<f64>::zeros(outputs.signals.len(), nw);
        for c in 0..2 * n {
            for r in 0..2 * nd {
                b[(r, c)] = ss.b[(r, c)];
            }
            for r in 0..outputs.signals.len() {
                d[(r, c)] = outputs.d[(r, c)];
            }
        }
        let tyre_rows = outputs.tyre_rows();
        for i in (0..n).filter(|i| mask & (1 << i) == 0) {
            let dof = v.axle_dof(i);
            let lift = -self.static_loads[i] / m.mass[dof];
            b[(nd + dof, 2 * n)] = lift;
            d[(dof, 2 * n)] = lift;
            d[(tyre_rows[i], 2 * n)] = -self.static_loads[i];
        }
        let (a, b, c, d) = match self.seat_lever {
            None => (ss.a, b, outputs.c, d),
            Some(lever) => {
                let aug = append_seat(&ss.a, &b, &outputs.c, &d, nd, lever);
                (aug.a, aug.b, aug.c, aug.d)
            }
        };
        let disc = Discretized::new(a.as_ref(), b.as_ref(), self.dt);
        let half = Discretized::new(a.as_ref(), b.as_ref(), 0.5 * self.dt);
        let (a_rm, b_rm) = (row_major(a.as_ref()), row_major(b.as_ref()));
        let (c_rm, d_rm) = (row_major(c.as_ref()), row_major(d.as_ref()));
        let blocks = ModelBlocks {
            a: RowBlocks::new(&a_rm, a.nrows(), a.ncols()),
            b: RowBlocks::new(&b_rm, b.nrows(), b.ncols()),
            c: RowBlocks::new(&c_rm, c.nrows(), c.ncols()),
            d: RowBlocks::new(&d_rm, d.nrows(), d.ncols()),
        };
        ContactModel {
            a_rm,
            b_rm,
            blocks,
            a,
            b,
            disc,
            half,
        }
    }
}

/// Contact function `f` of every tyre in `events` in blocks of four rows: `(over x, over w)`.
fn event_rows(
    events: &[[(Vec<f64>, Vec<f64>); 2]],
    f: usize,
    nx: usize,
    nw: usize,
) -> (RowBlocks, RowBlocks) {
    let cx: Vec<f64> = events.iter().flat_map(|e| e[f].0.iter().copied()).collect();
    let dw: Vec<f64> = events.iter().flat_map(|e| e[f].1.iter().copied()).collect();
    (
        RowBlocks::new(&cx, events.len(), nx),
        RowBlocks::new(&dw, events.len(), nw),
    )
}

impl ContactModel {
    /// The exact discretisation over a step of `h` seconds (a matrix exponential: for the
    /// fractions of a step on which a switch is located).
    pub(crate) fn over(&self, h: f64) -> Discretized {
        Discretized::new(self.a.as_ref(), self.b.as_ref(), h)
    }
}
