//! The two decay criteria (docs/physics.md sections 6 and 12): the seed study's last crossing of
//! the band, a staircase in every parameter, and the envelope of the free response, continuous
//! in every parameter, never earlier, and proven inside the band after it.

mod common;

use speedbump::model::Signal;
use speedbump::samples::{paper_tyres, sx3255dr434c, type_b};
use speedbump::sim::{DecayCriterion, Plant, Workspace, run_case};

/// The seed study's model: laden preset, undamped tyres, type B under point contact, linear
/// tyres (the measurements quoted in docs/physics.md section 12 were made on it).
fn paper_case(tandem_damping: f64) -> (Plant, Vec<speedbump::road::RoadPath>) {
    let mut v = paper_tyres(sx3255dr434c()).with_payload(12_500.0);
    v.suspensions[1].damping = tandem_damping;
    (Plant::new(v, 1e-3).unwrap(), vec![type_b(); 3])
}

/// Both distances of one crossing, m.
fn distances(plant: &Plant, paths: &[speedbump::road::RoadPath], kmh: f64) -> (f64, f64) {
    let r = run_case(
        plant,
        paths,
        kmh / 3.6,
        &common::linear(),
        &mut Workspace::default(),
    );
    let by = |c| r.distance_by(c, Signal::BodyAcc).unwrap();
    (by(DecayCriterion::Crossing), by(DecayCriterion::Envelope))
}

/// Steps between neighbours larger than `limit`, as (index, step).
fn steps_over(d: &[f64], limit: f64) -> Vec<(usize, f64)> {
    d.windows(2)
        .enumerate()
        .map(|(k, w)| (k, w[1] - w[0]))
        .filter(|(_, s)| s.abs() > limit)
        .collect()
}

/// Speed from 3.0 to 4.2 km/h in 0.01 km/h steps (121 points). The crossing distance has the
/// six jumps docs/physics.md section 12 quotes, one between 3.59 and 3.60 km/h (9.83 to
/// 9.62 m); the envelope distance moves by no more than twice what a distance proportional to
/// speed would, `2·d·Δv/v` (the envelope time itself changes slowly with speed): 0.06 m here,
/// a fifth of the smallest jump.
#[test]
fn envelope_distance_is_continuous_in_speed() {
    let (plant, paths) = paper_case(30e3);
    let speeds: Vec<f64> = (0..=120).map(|k| 3.0 + 0.01 * k as f64).collect();
    let (crossing, envelope): (Vec<f64>, Vec<f64>) =
        speeds.iter().map(|v| distances(&plant, &paths, *v)).unzip();
    let jumps = steps_over(&crossing, 0.15);
    assert_eq!(jumps.len(), 6, "{jumps:?}");
    let at = |kmh: f64| speeds.iter().position(|v| (v - kmh).abs() < 1e-9).unwrap();
    let k = at(3.59);
    assert!((crossing[k] - 9.83).abs() < 0.005 && (crossing[k + 1] - 9.62).abs() < 0.005);
    for (k, w) in envelope.windows(2).enumerate() {
        let bound = 2.0 * w[1].max(w[0]) * 0.01 / speeds[k];
        assert!(
            (w[1] - w[0]).abs() <= bound,
            "{} km/h: {:?} > {bound}",
            speeds[k],
            w
        );
    }
}

/// Tandem damping from 27 to 33 kN·s/m in 0.05 kN·s/m steps at 3.6 km/h: the crossing distance
/// drops by 2 % between 29.80 and 29.85 kN·s/m (9.83 to 9.62 m, docs/physics.md section 12);
/// the envelope distance moves by less than 0.2 % per step (a damping step is 0.17 %).
#[test]
fn envelope_distance_is_continuous_in_damping() {
    let c: Vec<f64> = (0..=120).map(|k| 27e3 + 50.0 * k as f64).collect();
    let (crossing, envelope): (Vec<f64>, Vec<f64>) = c
        .iter()
        .map(|c| {
            let (plant, paths) = paper_case(*c);
            distances(&plant, &paths, 3.6)
        })
        .unzip();
    let k = c.iter().position(|x| (x - 29.80e3).abs() < 1e-6).unwrap();
    assert!((crossing[k] - 9.83).abs() < 0.005, "{}", crossing[k]);
    assert!(
        (crossing[k + 1] - 9.62).abs() < 0.005,
        "{}",
        crossing[k + 1]
    );
    assert!(!steps_over(&crossing, 0.15).is_empty());
    for w in envelope.windows(2) {
        assert!((w[1] - w[0]).abs() <= 2e-3 * w[0], "{w:?}");
    }
}

/// On every case of the shipped studies (every 7th of the grid), the envelope time is never
/// earlier than the crossing time, and after it every sample of the signal is inside its band.
#[test]
fn envelope_is_never_earlier_and_the_signal_stays_in_the_band_after_it() {
    for (name, every) in [
        ("paper", 1),
        ("sweep", 3),
        ("bumps", 1),
        ("damping", 3),
        ("grid", 7),
    ] {
        let study = common::study_file(name);
        let mut checked = 0;
        for case in study.cases().iter().step_by(every) {
            let (plant, paths, mut s) = common::case_setup(&study, case);
            s.keep_series = true;
            s.scale = None;
            let r = run_case(
                &plant,
                &paths,
                case.speed_kmh / 3.6,
                &s,
                &mut Workspace::default(),
            );
            let series = r.series.as_ref().unwrap();
            for (row, sig) in r.signals.iter().enumerate() {
                let (Ok(tc), Ok(te)) = (&sig.decay_crossing, &sig.decay_envelope) else {
                    continue;
                };
                assert!(
                    te + 1e-9 >= *tc,
                    "{name} case {}: {}",
                    case.index,
                    sig.signal.name()
                );
                let band = s.epsilon * sig.peak;
                for (t, y) in series.time.iter().zip(&series.outputs[row]) {
                    if *t > *te + 1e-9 {
                        assert!(
                            y.abs() <= band * (1.0 + 1e-9),
                            "{name} case {}: {} at {t}",
                            case.index,
                            sig.signal.name()
                        );
                    }
                }
                checked += 1;
            }
        }
        assert!(checked > 0, "{name}");
    }
}

/// One damped mode: the free response of `ẍ + 2ζω·ẋ + ω²·x = 0` from `x = 1, ẋ = 0` is
/// `x(t) = Re(α·e^{λt})` with `|α| = 1/sqrt(1 - ζ²)` and peak 1 at t = 0, so its envelope falls to
/// `ε` at `ln(|α|/ε)/(ζ·ω)` (docs/physics.md section 12). The engine's bound, built from the
/// eigen-decomposition, and its envelope give that time to 1e-9 relative.
#[test]
fn envelope_time_of_one_damped_mode_is_its_closed_form() {
    use faer::{Mat, c64};
    use speedbump::sim::bound::ModalBound;
    use speedbump::sim::decay_bound::DecayBound;
    for (omega, zeta, eps) in [
        (9.4f64, 0.05f64, 0.05),
        (2.0 * std::f64::consts::PI, 0.3, 0.01),
    ] {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let lambda = vec![c64::new(-zeta * omega, wd), c64::new(-zeta * omega, -wd)];
        // Eigenvectors [1, λ] of the companion matrix [[0, 1], [-ω², -2ζω]].
        let v = Mat::<c64>::from_fn(2, 2, |r, c| {
            if r == 0 {
                c64::new(1.0, 0.0)
            } else {
                lambda[c]
            }
        });
        let cy = Mat::<f64>::from_fn(1, 2, |_, c| if c == 0 { 1.0 } else { 0.0 });
        let bound = ModalBound::new(lambda, v.as_ref(), cy.as_ref());
        let z = bound.modal_coordinates(&[1.0, 0.0]);
        let tau = DecayBound(&bound.terms(0, &z)).falls_to(eps).unwrap();
        let alpha = 1.0 / (1.0 - zeta * zeta).sqrt();
        let want = (alpha / eps).ln() / (zeta * omega);
        assert!((tau - want).abs() <= 1e-9 * want, "{tau} vs {want}");
    }
}
