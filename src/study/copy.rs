//! The resolved study as TOML (`results/<study>/study.toml`): what was run, with every list and
//! range expanded and every vehicle variant written out, so that a results folder says how it
//! was made. It is a record, not an input: it is not read back.

use toml::{Table, Value};

use super::Study;
use crate::model::{Body, Mount, Vehicle};
use crate::road::Profile;

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

fn table(entries: &[(&str, Value)]) -> Value {
    Value::Table(
        entries
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    )
}

/// `[body]` of a rigid vehicle as its file has it; `[[body]]` with names for several bodies.
fn bodies_value(v: &Vehicle) -> Value {
    let body = |b: &Body, named: bool| {
        let mut entries = Vec::new();
        if named {
            entries.push(("name", Value::String(b.name.clone())));
        }
        entries.extend([
            ("mass", Value::Float(b.mass)),
            ("pitch_inertia", Value::Float(b.pitch_inertia)),
            ("cog_x", Value::Float(b.cog_x)),
            ("cog_height", Value::Float(b.cog_height)),
        ]);
        table(&entries)
    };
    match v.bodies.as_slice() {
        [one] if one.name == "body" => body(one, false),
        many => Value::Array(many.iter().map(|b| body(b, true)).collect()),
    }
}

/// `[[pin]]`: each body after the first, on its carrier.
fn pins_value(v: &Vehicle) -> Value {
    let pins = v.bodies.iter().filter_map(|b| {
        let pin = b.pin.as_ref()?;
        Some(table(&[
            ("name", Value::String(pin.name.clone())),
            ("body", Value::String(b.name.clone())),
            ("on", Value::String(v.bodies[pin.carrier].name.clone())),
            ("x", Value::Float(pin.x)),
            ("height", Value::Float(pin.height)),
        ]))
    });
    Value::Array(pins.collect())
}

fn vehicle_table(v: &Vehicle, overrides: Table) -> Value {
    let axles = v
        .axles
        .iter()
        .map(|a| {
            let mut entries = vec![("name", Value::String(a.name.clone()))];
            if v.is_articulated() {
                entries.push(("body", Value::String(v.bodies[a.body].name.clone())));
            }
            entries.extend([
                ("x", Value::Float(a.x)),
                ("mass", Value::Float(a.mass)),
                ("tyre_stiffness", Value::Float(a.tyre_stiffness)),
                ("tyre_damping", Value::Float(a.tyre_damping)),
                ("tyre_radius", Value::Float(a.tyre_radius)),
            ]);
            if let Some(c) = a.cam {
                let cam = table(&[
                    ("a_e", Value::Float(c.a_e)),
                    ("b_e", Value::Float(c.b_e)),
                    ("c_e", Value::Float(c.c_e)),
                    ("l_s", Value::Float(c.l_s)),
                ]);
                entries.push(("cam", cam));
            }
            table(&entries)
        })
        .collect();
    let suspensions = v
        .suspensions
        .iter()
        .map(|s| {
            let (kind, axles) = match s.mount {
                Mount::Axle(i) => ("plain", vec![v.axles[i].name.clone()]),
                Mount::WalkingBeam(j, k) => (
                    "walking_beam",
                    vec![v.axles[j].name.clone(), v.axles[k].name.clone()],
                ),
            };
            table(&[
                ("name", Value::String(s.name.clone())),
                ("kind", Value::String(kind.into())),
                (
                    "axles",
                    Value::Array(axles.into_iter().map(Value::String).collect()),
                ),
                ("stiffness", Value::Float(s.stiffness)),
                ("damping", Value::Float(s.damping)),
            ])
        })
        .collect();
    let mut entries = vec![
        ("name", Value::String(v.name.clone())),
        ("overrides", Value::Table(overrides)),
        ("body", bodies_value(v)),
    ];
    if v.is_articulated() {
        entries.push(("pin", pins_value(v)));
    }
    let mut payload = Vec::new();
    if v.is_articulated() {
        let carrier = &v.bodies[v.payload_bay.body].name;
        payload.push(("body", Value::String(carrier.clone())));
    }
    payload.extend([
        ("x", Value::Float(v.payload_bay.x)),
        ("length", Value::Float(v.payload_bay.length)),
        ("rated", Value::Float(v.payload_bay.rated)),
        ("cog_height", Value::Float(v.payload_bay.cog_height)),
    ]);
    entries.extend([
        ("axle", Value::Array(axles)),
        ("suspension", Value::Array(suspensions)),
        ("payload", table(&payload)),
    ]);
    if let Some(seat) = v.seat {
        entries.push(("seat", table(&[("x", Value::Float(seat.x))])));
    }
    table(&entries)
}

fn bump_table(b: &super::Bump) -> Value {
    let mut t = Table::new();
    t.insert("name".into(), Value::String(b.name.clone()));
    t.insert("kind".into(), Value::String(b.profile.kind().into()));
    t.insert("height".into(), Value::Float(b.profile.height()));
    t.insert("width".into(), Value::Float(b.profile.width()));
    match &b.profile {
        Profile::Trapezoid { ramp, .. } => {
            t.insert("ramp".into(), Value::Float(*ramp));
        }
        Profile::Polyline { points } => {
            let pts = points.iter().map(|(s, h)| floats(&[*s, *h])).collect();
            t.insert("points".into(), Value::Array(pts));
        }
        _ => {}
    }
    let contact = b.contact.name();
    t.insert("contact".into(), Value::String(contact.into()));
    Value::Table(t)
}

fn settings_table(study: &Study) -> Value {
    let s = &study.settings;
    table(&[
        ("dt", Value::Float(s.dt)),
        ("epsilon", Value::Float(s.epsilon)),
        ("criterion", Value::String(s.criterion.name())),
        ("max_horizon", Value::Float(s.max_horizon)),
        ("horizon_safety", Value::Float(s.horizon_safety)),
        ("decay", Value::String(s.decay.name().into())),
        ("comfort", Value::Boolean(study.comfort)),
    ])
}

/// The scale and its search, as the run weighed: the study file's `[scale]` keys with every
/// default filled in (the search grid is what `d_class` and a drawn study's `d_p` are on).
fn scale_table(s: &crate::sim::weigh::Scale) -> Value {
    let mut t = Table::new();
    t.insert("platform_length".into(), Value::Float(s.platform));
    if let Some(d) = s.planned {
        t.insert("planned_distance_m".into(), Value::Float(d));
    }
    t.insert("search_to".into(), Value::Float(s.d_max));
    t.insert("search_step".into(), Value::Float(s.d_step));
    t.insert("estimator".into(), Value::String("mean".into()));
    t.insert("class".into(), Value::String(s.class.clone()));
    for (key, limit) in [
        ("axle_limit_pct", s.axle_limit),
        ("group_limit_pct", s.group_limit),
    ] {
        if let Some(f) = limit {
            t.insert(key.into(), Value::Float(100.0 * f));
        }
    }
    Value::Table(t)
}

/// The rough road as resolved: its `G_d(n_0)`, waviness, band and approach (a class name
/// written as the class's `G_d(n_0)`).
fn road_table(r: &super::RoadSpec) -> Value {
    table(&[
        ("gd_n0", Value::Float(r.rough.gd_n0)),
        ("w", Value::Float(r.rough.w)),
        ("band", floats(&[r.rough.band.0, r.rough.band.1])),
        ("approach", Value::Float(r.approach)),
    ])
}

/// How the runs were drawn, and each drawn input with its law as the report describes it.
fn sampling_table(d: &super::drawn::Drawn) -> Value {
    let inputs = d
        .inputs
        .iter()
        .map(|i| Value::String(format!("{}: {}", i.target.column(), i.dist.describe())))
        .collect();
    table(&[
        ("method", Value::String(d.method.name().into())),
        ("n", Value::Integer(d.n as i64)),
        ("runs", Value::Integer(d.n_runs() as i64)),
        ("saltelli", Value::Boolean(d.is_saltelli())),
        ("seed", Value::Integer(d.seed as i64)),
        ("p", Value::Float(d.p)),
        ("random", Value::Array(inputs)),
    ])
}

/// The study's `[scale]`, `[road]` and `[sampling]`, those it has, into `doc`.
fn insert_weighing_road_and_draws(doc: &mut Table, study: &Study) {
    if let Some(scale) = &study.settings.scale {
        doc.insert("scale".into(), scale_table(scale));
    }
    if let Some(road) = &study.road {
        doc.insert("road".into(), road_table(road));
    }
    if let Some(drawn) = &study.drawn {
        doc.insert("sampling".into(), sampling_table(drawn));
    }
}

/// The `[optimize]` section as the optimiser ran it, every default filled in, under the input's
/// keys: the bounds of each dimension, the crossing speeds (or the critical speed's margin),
/// the constraints, the solver and its budget, the objective, the decay criterion and the
/// robust band.
fn optimize_table(o: &super::spec::DesignSpec) -> Value {
    use super::spec::{DesignMethod, DesignSpeeds, Objective};
    let mut t = Table::new();
    t.insert("kind".into(), Value::String(o.kind.name().into()));
    t.insert("contact".into(), Value::String(o.contact.name().into()));
    for (name, (lo, hi)) in o.kind.dimensions().iter().zip(&o.bounds) {
        let b = table(&[("min", Value::Float(*lo)), ("max", Value::Float(*hi))]);
        t.insert((*name).into(), b);
    }
    match &o.speeds {
        DesignSpeeds::Speeds(v) => t.insert("speeds_kmh".into(), floats(v)),
        DesignSpeeds::Critical { margin } => {
            t.insert("critical_margin".into(), Value::Float(*margin));
            t.insert("speeds_kmh".into(), Value::String("critical".into()))
        }
    };
    let objective = match o.objective {
        Objective::Distance => "distance",
        Objective::DClass => "d_class",
        Objective::Vdv => "vdv",
    };
    t.insert("objective".into(), Value::String(objective.into()));
    t.insert("decay".into(), Value::String(o.decay.name().into()));
    t.insert("constraints".into(), constraints_table(o));
    let solver = match &o.method {
        DesignMethod::ParticleSwarm {
            particles,
            iterations,
            seed,
        } => table(&[
            ("method", Value::String("particle_swarm".into())),
            ("particles", Value::Integer(*particles as i64)),
            ("iterations", Value::Integer(*iterations as i64)),
            ("seed", Value::Integer(*seed as i64)),
        ]),
        DesignMethod::GridNelderMead { grid, iterations } => table(&[
            ("method", Value::String("grid_nelder_mead".into())),
            ("grid", Value::Integer(*grid as i64)),
            ("iterations", Value::Integer(*iterations as i64)),
        ]),
    };
    t.insert("solver".into(), solver);
    if let Some(r) = &o.robust {
        let mut rt = Table::new();
        rt.insert("speed_band".into(), Value::Float(r.speed_band));
        rt.insert("speed_points".into(), Value::Integer(r.speed_points as i64));
        for (name, tol) in o.kind.dimensions().iter().zip(&r.tolerances) {
            rt.insert(format!("{name}_tolerance"), Value::Float(*tol));
        }
        t.insert("robust".into(), Value::Table(rt));
    }
    Value::Table(t)
}

/// `[optimize.constraints]` under the input's keys: each switch as it ran, and each limit it
/// set.
fn constraints_table(o: &super::spec::DesignSpec) -> Value {
    let c = &o.constraints;
    let mut t = Table::new();
    t.insert("no_jump".into(), Value::Boolean(c.no_jump));
    t.insert(
        "enforcement".into(),
        Value::Boolean(c.enforcement_kmh.is_some()),
    );
    t.insert("comfort".into(), Value::Boolean(c.comfort_ms2.is_some()));
    t.insert("no_lift_off".into(), Value::Boolean(c.no_lift_off));
    for (key, limit) in [
        ("scale_speed_kmh", c.enforcement_kmh),
        ("max_body_acc_ms2", c.comfort_ms2),
        ("max_airborne_s", c.max_airborne_s),
        ("max_vdv_ms175", c.max_vdv_ms175),
        ("max_mtvv_ms2", c.max_mtvv_ms2),
        ("max_seat_aw_peak_ms2", c.max_seat_aw_peak_ms2),
        ("max_distance_m", c.max_distance_m),
        ("max_d_class_m", o.max_d_class_m),
    ] {
        if let Some(x) = limit {
            t.insert(key.into(), Value::Float(x));
        }
    }
    Value::Table(t)
}

/// The `[sensitivity]` section as the screening ran it, every default filled in.
fn sensitivity_table(s: &super::spec::SensitivitySpec) -> Value {
    use super::spec::SensitivityMethod;
    let mut t = Table::new();
    t.insert("case".into(), Value::Integer(s.case as i64));
    t.insert("step".into(), Value::Float(s.step));
    t.insert("decay".into(), Value::String(s.decay.name().into()));
    t.insert(
        "smoothness_tolerance".into(),
        Value::Float(s.smoothness_tolerance),
    );
    match &s.method {
        SensitivityMethod::OneAtATime => {
            t.insert("method".into(), Value::String("one_at_a_time".into()));
        }
        SensitivityMethod::Morris {
            trajectories,
            levels,
            seed,
        } => {
            t.insert("method".into(), Value::String("morris".into()));
            t.insert("trajectories".into(), Value::Integer(*trajectories as i64));
            t.insert("levels".into(), Value::Integer(*levels as i64));
            t.insert("seed".into(), Value::Integer(*seed as i64));
        }
    }
    Value::Table(t)
}

/// The traffic's shares as the analysis weighed the cases: each vehicle variant's share in
/// each load state, normalised to 1 (a file's share split over its variants, docs/physics.md
/// section 13).
fn traffic_table(t: &super::Traffic) -> Value {
    let rows = t.share.iter().map(|r| floats(r)).collect();
    table(&[
        ("order", Value::String("vehicle variant, then load".into())),
        ("share", Value::Array(rows)),
    ])
}

/// The study's `[optimize]`, `[sensitivity]` and traffic shares, those it has, into `doc`.
fn insert_analyses(doc: &mut Table, study: &Study) {
    if let Some(o) = &study.optimize {
        doc.insert("optimize".into(), optimize_table(o));
    }
    if let Some(s) = &study.sensitivity {
        doc.insert("sensitivity".into(), sensitivity_table(s));
    }
    if let Some(t) = &study.traffic {
        doc.insert("traffic".into(), traffic_table(t));
    }
}

/// The models, each with the keys it sets and its tyre law.
fn models_array(study: &Study) -> Value {
    let models = study
        .models
        .iter()
        .map(|m| {
            let mut t = Table::new();
            t.insert("name".into(), Value::String(m.name.clone()));
            if let Some(c) = m.contact {
                t.insert("contact".into(), Value::String(c.name().into()));
            }
            t.insert("tyre".into(), Value::String(m.tyre.name().into()));
            if let Some(ct) = m.tyre_damping {
                t.insert("tyre_damping".into(), Value::Float(ct));
            }
            Value::Table(t)
        })
        .collect();
    Value::Array(models)
}

/// The speeds and the load states into `doc`. A drawn speed or payload is each case's own, in
/// the summary: the record says so rather than give the bounds or the empty load the run holds
/// in their place.
fn insert_speeds_and_loads(doc: &mut Table, study: &Study) {
    let by_draw = || Value::String("drawn, case by case: see [sampling] and the summary".into());
    if study.draws(&super::drawn::Target::Speed) {
        doc.insert("speeds_kmh".into(), by_draw());
    } else {
        doc.insert("speeds_kmh".into(), floats(&study.speeds_kmh));
    }
    let loads = study
        .loads
        .iter()
        .map(|l| {
            let kg: Vec<f64> = study.vehicles.iter().map(|v| l.payload.kg(v)).collect();
            let payload = if study.draws_payload() {
                ("payload", by_draw())
            } else {
                ("payload_kg_per_vehicle_variant", floats(&kg))
            };
            table(&[("name", Value::String(l.name.clone())), payload])
        })
        .collect();
    doc.insert("load".into(), Value::Array(loads));
}

/// The resolved study as TOML text, headed by a comment saying how to reproduce it.
pub fn resolved_toml(study: &Study) -> String {
    let mut doc = Table::new();
    doc.insert("name".into(), Value::String(study.name.clone()));
    doc.insert(
        "description".into(),
        Value::String(study.description.clone()),
    );
    doc.insert(
        "source".into(),
        Value::String(study.file.display().to_string()),
    );
    doc.insert("cases".into(), Value::Integer(study.n_cases() as i64));
    doc.insert(
        "expansion".into(),
        Value::String("vehicle variant, load, model, bump variant, speed (fastest)".into()),
    );
    insert_speeds_and_loads(&mut doc, study);
    doc.insert("settings".into(), settings_table(study));
    insert_weighing_road_and_draws(&mut doc, study);
    insert_analyses(&mut doc, study);
    doc.insert("model".into(), models_array(study));
    doc.insert(
        "bump".into(),
        Value::Array(study.bumps.iter().map(bump_table).collect()),
    );
    let vehicles = study
        .vehicles
        .iter()
        .zip(&study.param_values)
        .map(|(v, values)| {
            let o: Table = study
                .params
                .iter()
                .zip(values)
                .map(|(p, x)| (p.clone(), Value::Float(*x)))
                .collect();
            vehicle_table(v, o)
        })
        .collect::<Vec<Value>>();
    let series = study
        .series_cases
        .iter()
        .map(|c| Value::Integer(*c as i64))
        .collect();
    doc.insert("series_cases".into(), Value::Array(series));
    // Each vehicle variant on its own and appended (the `[[vehicle]]` tables come last): the
    // serialiser's cost grows faster than the document, and a study may have thousands.
    let mut body = toml::to_string(&doc).unwrap_or_else(|e| format!("# not serialisable: {e}\n"));
    for v in vehicles {
        let mut one = Table::new();
        one.insert("vehicle".into(), Value::Array(vec![v]));
        body.push('\n');
        body.push_str(
            &toml::to_string(&one).unwrap_or_else(|e| format!("# not serialisable: {e}\n")),
        );
    }
    format!(
        "# The study as resolved and run: lists and ranges expanded, vehicle variants written out.\n\
         # A record of the run, not an input file. Reproduce with:\n\
         #   speedbump study {}\n\n{body}",
        study.file.display()
    )
}
