//! Unit-level properties of the controller on a settled Magneto: eq. 25, the phase timer, the
//! swing trajectory, the QP against clarabel, the second-order-cone variant, the fallback, bad
//! input, allocation, and random stance sets (proptest).

mod common;

use climb_core::cone::contact_wrench_cone_rows;
use climb_core::qp::{ClarabelQpSolver, QpSolver};
use climb_sim::Scene;
use common::{base_rotation, com_of, sim};
use nalgebra::{DVector, UnitQuaternion, Vector3};
use proptest::prelude::*;
use wbc_qp::{
    AdaptationRule, CoMReference, ContactsNotHeldPolicy, FallbackReason, FootContact, FootWeights,
    FrictionModel, Landing, PhaseDurations, PhaseEvent, QpWeights, RimFollow, StepPhase, StepTimer,
    SwingLegCom, SwingTrajectory, TickStatus, Wbc, WbcError, WbcInput, WbcSettings,
    adaptation_factor, capacity_weights, cosine_blend, foot_weights,
};

struct State {
    q: DVector<f64>,
    v: DVector<f64>,
    com: Vector3<f64>,
    base: UnitQuaternion<f64>,
    posture: DVector<f64>,
    swing: SwingTrajectory,
}

fn settled(settings: WbcSettings) -> (State, Wbc) {
    let mut s = sim(Scene::slope());
    let mut hold = s.pd_hold_here(20.0, 3.0);
    for _ in 0..300 {
        s.step_with(&mut hold).unwrap();
    }
    let q = s.q().clone();
    let v = s.v().clone();
    let spec = s.spec().clone();
    let model = s.model().clone();
    let act: Vec<usize> = spec
        .actuated
        .iter()
        .map(|&j| model.joints[j].idx_q)
        .collect();
    let posture = DVector::from_iterator(act.len(), act.iter().map(|&i| q[i]));
    let ar = spec.foot("AR").unwrap();
    let x = s.foot_pose(ar);
    let mut target = x;
    target.translation += base_rotation(&q) * Vector3::new(-0.1, 0.0, 0.0);
    let st = State {
        swing: SwingTrajectory::new(ar, x, target, 0.05, 0.25).unwrap(),
        com: com_of(&s),
        base: base_rotation(&q),
        q,
        v,
        posture,
    };
    (st, Wbc::new(model, spec, settings).unwrap())
}

impl State {
    fn input<'a>(&'a self, contacts: &'a [FootContact], swing_t: Option<f64>) -> WbcInput<'a> {
        WbcInput {
            q: &self.q,
            v: &self.v,
            contacts,
            com: CoMReference::hold(self.com),
            base_orientation: self.base,
            swing: swing_t.map(|t| self.swing.sample(t)),
            posture: Some(&self.posture),
        }
    }
}

fn swing_contacts(nf: usize, swing: usize) -> Vec<FootContact> {
    let mut c = vec![FootContact::stance(0.5, 70.0); nf];
    c[swing].stance = false;
    c[swing].magnet_on = false;
    c[swing].blend = 0.0;
    c
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-14 * (1.0 + b.abs()), "{a} != {b}");
}

#[test]
fn eq_25_paper_and_authors_rules() {
    let w = QpWeights::default();
    let mut contacts = vec![FootContact::stance(0.5, 70.0); 4];
    contacts[1].alpha_s = 3.0; // slipping
    contacts[2].load_sharing = false; // the moving foot in a transition
    let mut out = vec![FootWeights::default(); 4];
    foot_weights(&w, AdaptationRule::Paper, &contacts, &mut out);
    let a = 3.0;
    close(out[1].w_f[0], a * w.rf_tangential);
    close(out[1].w_f[1], a * w.rf_tangential);
    close(out[1].w_f[2], w.rf_normal / a);
    assert_eq!(out[1].w_f[3..], [w.rf_moment; 3]);
    for k in [0, 3] {
        close(out[k].w_f[0], w.rf_tangential / a);
        close(out[k].w_f[2], w.rf_normal * a);
    }
    close(out[2].w_f[0], w.rf_tangential); // a foot that shares no load is untouched
    close(out[1].w_x[0], w.xddot); // the paper rule leaves W_x alone
    // The authors' variant: a = min(alpha^2, cap), W_x,xy scaled too.
    foot_weights(
        &w,
        AdaptationRule::Authors { cap: 400.0 },
        &contacts,
        &mut out,
    );
    close(out[1].w_f[0], 9.0 * w.rf_tangential);
    close(out[1].w_f[2], w.rf_normal / 9.0);
    close(out[1].w_x[0], 9.0 * w.xddot);
    close(out[0].w_x[1], w.xddot / 9.0);
    assert_eq!(
        adaptation_factor(AdaptationRule::Authors { cap: 400.0 }, 30.0),
        400.0
    );
    // Off, or no slip: the nominal weights.
    foot_weights(&w, AdaptationRule::Off, &contacts, &mut out);
    assert_eq!(out[1].w_f, [1.0, 1.0, 0.1, 1.0, 1.0, 1.0]);
    contacts[1].alpha_s = 1.0;
    foot_weights(&w, AdaptationRule::Paper, &contacts, &mut out);
    assert_eq!(out[0].w_f, out[3].w_f);
    assert_eq!(out[1].w_f, [1.0, 1.0, 0.1, 1.0, 1.0, 1.0]);
    // The blend moves the normal weights between their contact and released values.
    contacts[2].blend = 0.0;
    foot_weights(&w, AdaptationRule::Paper, &contacts, &mut out);
    close(out[2].w_f[2], w.rf_normal_released);
    close(out[2].w_x[2], w.xddot_normal_released);
}

/// Friction-normalised tangential weights: `W_f,xy = w (mu_ref / mu)^2`, so that the
/// minimum-norm cost weighs friction usage; eq. 25 scales on top; a frictionless foot is capped
/// at 100^2; a bad reference is a typed error naming the field. In the closed loop the poor
/// foot's hold load drops from its cone's edge to half of it (docs/climbing.md section 11).
#[test]
fn friction_normalised_weights_weigh_friction_usage() {
    let w = QpWeights {
        friction_normalised: Some(0.5),
        ..QpWeights::default()
    };
    let mut contacts = vec![FootContact::stance(0.5, 70.0); 4];
    contacts[1].mu = 0.3;
    contacts[3].mu = 0.0;
    let mut out = vec![FootWeights::default(); 4];
    foot_weights(&w, AdaptationRule::Off, &contacts, &mut out);
    close(out[0].w_f[0], w.rf_tangential);
    close(out[1].w_f[0], w.rf_tangential * (0.5f64 / 0.3).powi(2));
    close(out[1].w_f[1], out[1].w_f[0]);
    close(out[1].w_f[2], w.rf_normal); // the normal and moment weights are untouched
    close(out[3].w_f[0], w.rf_tangential * 1e4);
    contacts[1].alpha_s = 2.0;
    foot_weights(&w, AdaptationRule::Paper, &contacts, &mut out);
    close(
        out[1].w_f[0],
        2.0 * w.rf_tangential * (0.5f64 / 0.3).powi(2),
    );
    rejects_bad_weights("weights.friction_normalised", &[0.0, -0.5, f64::NAN], |b| {
        QpWeights {
            friction_normalised: Some(b),
            ..QpWeights::default()
        }
    });
}

/// Each of `bad` in the weights `with` makes the settings a typed error naming `field`.
fn rejects_bad_weights(field: &str, bad: &[f64], with: impl Fn(f64) -> QpWeights) {
    for &b in bad {
        let s = WbcSettings {
            weights: with(b),
            ..WbcSettings::default()
        };
        let err = s.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{b}: {err}");
    }
}

/// Capacity-normalised tangential weights: `W_f,xy <- W_f,xy (c_mean / c_k)^2` with
/// `c_k = mu_k max(F_c,z, floor)` over the stance feet only; equal capacities change nothing,
/// a foot of `mu = 0` is capped at 100^2, the normal and moment weights are untouched, and
/// with every capacity 0 nothing changes. A bad floor is a typed error naming the field.
#[test]
fn capacity_normalised_weights_weigh_the_friction_left() {
    let w = QpWeights::default();
    let mut contacts = vec![FootContact::stance(0.5, 70.0); 4];
    let mut out = vec![FootWeights::default(); 4];
    foot_weights(&w, AdaptationRule::Off, &contacts, &mut out);
    let nominal = out.clone();
    // The net normal reactions F_r,z = F_c,z - 70 N (the pads' pull).
    capacity_weights(&contacts, &[40.0 - 70.0; 4], 5.0, &mut out);
    assert_eq!(out, nominal, "equal capacities");
    // Foot 0 in tension (F_c,z 10 N), foot 1 of mu 0.3, foot 2 below the floor, foot 3 out of
    // the contact set (excluded from the mean, untouched).
    contacts[1].mu = 0.3;
    contacts[3].stance = false;
    let fz = [10.0 - 70.0, 50.0 - 70.0, 1.0 - 70.0, 1e6];
    let caps = [0.5 * 10.0, 0.3 * 50.0, 0.5 * 5.0];
    let mean = caps.iter().sum::<f64>() / 3.0;
    let mut out = nominal.clone();
    capacity_weights(&contacts, &fz, 5.0, &mut out);
    for k in 0..3 {
        let r = (mean / caps[k]).powi(2);
        close(out[k].w_f[0], nominal[k].w_f[0] * r);
        close(out[k].w_f[1], nominal[k].w_f[1] * r);
        assert_eq!(out[k].w_f[2..], nominal[k].w_f[2..]);
        assert_eq!(out[k].w_x, nominal[k].w_x);
    }
    assert_eq!(out[3], nominal[3]);
    // The tension-loaded pad (capacity 5 N against a mean of 7.5 N) weighs more than the
    // compressed one of lower friction (15 N).
    assert!(out[0].w_f[0] > out[1].w_f[0]);
    // A frictionless foot: capped at 100^2 of the mean's weight.
    contacts[2].mu = 0.0;
    let mut out = nominal.clone();
    capacity_weights(&contacts, &fz, 5.0, &mut out);
    let mean = (caps[0] + caps[1]) / 3.0;
    close(out[2].w_f[0], nominal[2].w_f[0] * 1e4);
    close(out[0].w_f[0], nominal[0].w_f[0] * (mean / caps[0]).powi(2));
    // Every stance capacity zero: unchanged, finite.
    for c in &mut contacts {
        c.mu = 0.0;
    }
    let mut out = nominal.clone();
    capacity_weights(&contacts, &fz, 5.0, &mut out);
    assert_eq!(out, nominal);
    rejects_bad_weights(
        "weights.capacity_normalised",
        &[0.0, -5.0, f64::NAN, f64::INFINITY],
        |b| QpWeights {
            capacity_normalised: Some(b),
            ..QpWeights::default()
        },
    );
}

/// In the controller the capacities come from the previous tick's QP reactions: each tick's
/// reported tangential weights are the nominal ones scaled by the capacities of the reactions
/// the tick before reported (`F_c,z = F_r,z + f_m`), and after `Wbc::reset` the first tick
/// takes every pad at its pull alone (`F_r,z = 0`).
#[test]
fn the_controller_normalises_by_the_last_ticks_capacities() {
    let floor = 5.0;
    let settings = WbcSettings {
        weights: QpWeights {
            capacity_normalised: Some(floor),
            ..QpWeights::default()
        },
        ..WbcSettings::default()
    };
    let (st, mut wbc) = settled(settings);
    let nf = wbc.n_feet();
    let mut contacts = vec![FootContact::stance(0.5, 70.0); nf];
    contacts[1].mu = 0.3;
    contacts[2].f_m = 20.0;
    let mut nominal = vec![FootWeights::default(); nf];
    foot_weights(
        &settings.weights,
        settings.adaptation,
        &contacts,
        &mut nominal,
    );
    let expected = |fz: &[f64]| {
        let mut w = nominal.clone();
        capacity_weights(&contacts, fz, floor, &mut w);
        w
    };
    let first = wbc
        .compute(&st.input(&contacts, None))
        .unwrap()
        .report
        .clone();
    assert_eq!(first.status, TickStatus::Solved);
    let pulls_alone = vec![0.0; nf];
    assert_eq!(first.weights, expected(&pulls_alone));
    let mut prev = first;
    for _ in 0..3 {
        let rep = wbc
            .compute(&st.input(&contacts, None))
            .unwrap()
            .report
            .clone();
        assert_eq!(rep.status, TickStatus::Solved);
        let fz: Vec<f64> = (0..nf).map(|k| prev.reaction[k][2]).collect();
        assert_eq!(rep.weights, expected(&fz));
        // The reactions are not zero: the scaling is not the first tick's.
        assert_ne!(rep.weights, expected(&pulls_alone));
        prev = rep;
    }
    wbc.reset();
    let rep = wbc
        .compute(&st.input(&contacts, None))
        .unwrap()
        .report
        .clone();
    assert_eq!(rep.weights, expected(&pulls_alone));
}

#[test]
fn magnet_released_at_swing_start_stays_on_through_the_pre_swing_transition() {
    let d = PhaseDurations::from_array([0.25, 0.05, 0.25, 0.15]);
    let mut t = StepTimer::new(d, 1, None)
        .unwrap()
        .with_magnet_release(wbc_qp::MagnetRelease::SwingStart);
    assert_eq!(t.magnet_release(), wbc_qp::MagnetRelease::SwingStart);
    let mut c = vec![FootContact::stance(0.5, 70.0); 4];
    for _ in 0..700 {
        t.write_contacts(&mut c).unwrap();
        let on = t.phase() != StepPhase::Swing;
        assert_eq!(c[1].magnet_on, on, "{} at {}", t.phase(), t.time_in_phase());
        if t.phase() == StepPhase::PreSwing {
            let s = t.phase_fraction();
            assert!((c[1].blend - (1.0 - cosine_blend(s))).abs() < 1e-15);
        }
        if t.advance(0.001, 0.0).unwrap() == PhaseEvent::StepDone {
            break;
        }
    }
    assert!(t.is_done());
}

/// Ticks of a step whose landed pad reports `tilt(k)` and `rate(k)` at tick `k` of the
/// post-swing transition.
fn ticks_with_tilt(
    t: &mut StepTimer,
    tilt: impl Fn(usize) -> f64,
    rate: impl Fn(usize) -> f64,
) -> (usize, usize) {
    let (mut n, mut post) = (0, 0);
    let mut c = vec![FootContact::stance(0.5, 70.0); 4];
    while !t.is_done() {
        t.write_contacts(&mut c).unwrap();
        if t.phase() == StepPhase::PostSwing {
            // The moving foot is a firm stance foot at the transition's end, and stays one
            // while the timer waits.
            assert!(c[1].stance && c[1].magnet_on);
            if t.is_seating() {
                assert_eq!(c[1].blend, 1.0);
                assert_eq!(t.time_in_phase(), 0.15);
                assert!((t.time_in_step() - 0.70).abs() < 1e-12);
            }
            post += 1;
        }
        let a = if t.phase() == StepPhase::PostSwing {
            tilt(post)
        } else {
            0.3
        };
        t.advance_with_tilt(0.001, 0.0, a, rate(post)).unwrap();
        n += 1;
        assert!(n < 5000);
    }
    (n, post)
}

/// Ticks of a step with a roll hold whose landed pad reports `tilt(k)` and `rate(k)` at tick
/// `k` of the post-swing transition (held ticks included): the step's ticks, its post-swing
/// ticks and how many of those the roll held. Checks the contact fields of every tick.
fn ticks_with_roll(
    t: &mut StepTimer,
    tilt: impl Fn(usize) -> f64,
    rate: impl Fn(usize) -> f64,
) -> (usize, usize, usize) {
    let (mut n, mut post, mut held) = (0, 0, 0);
    let mut c = vec![FootContact::stance(0.5, 70.0); 4];
    while !t.is_done() {
        t.write_contacts(&mut c).unwrap();
        if t.is_rolling() {
            // Out of the contact set with its magnet on, at the transition's first instant.
            assert!(!c[1].stance && c[1].magnet_on && !c[1].load_sharing);
            assert_eq!(t.phase(), StepPhase::PostSwing);
            assert!(t.time_in_phase() < 1e-12);
            assert!(c[1].blend < 1e-12);
            held += 1;
        } else if t.phase() == StepPhase::PostSwing {
            assert!(c[1].stance && c[1].magnet_on);
        }
        for other in [0, 2, 3] {
            assert!(c[other].stance && c[other].magnet_on && c[other].blend == 1.0);
        }
        let (a, r) = if t.phase() == StepPhase::PostSwing {
            post += 1;
            (tilt(post), rate(post))
        } else {
            (0.0, 0.0)
        };
        t.advance_with_tilt(0.001, 0.0, a, r).unwrap();
        n += 1;
        assert!(n < 5000);
    }
    (n, post, held)
}

#[test]
fn the_roll_hold_keeps_the_landed_pad_out_of_the_contact_set_while_it_rolls() {
    let d = PhaseDurations::from_array([0.25, 0.05, 0.25, 0.15]);
    let roll = wbc_qp::RollYield::default();
    let timer = || {
        StepTimer::new(d, 1, None)
            .unwrap()
            .with_roll_yield(roll)
            .unwrap()
    };
    assert_eq!(timer().roll_yield(), Some(roll));
    // A pad that lands flat: the plain timer's 700 ticks, none held.
    let mut t = timer();
    assert_eq!(ticks_with_roll(&mut t, |_| 0.0, |_| 2.0), (700, 150, 0));
    assert_eq!(t.roll_wait(), 0.0);
    // Tilted and turning for the first 60 post-swing readings: 60 ticks held at the
    // transition's first instant, then the whole transition.
    let mut t = timer();
    let (n, post, held) = ticks_with_roll(&mut t, |k| if k <= 60 { 0.4 } else { 0.001 }, |_| 2.0);
    assert_eq!((n, post, held), (760, 210, 60));
    assert!((t.roll_wait() - 0.060).abs() < 1e-9);
    // Tilted but at rest (a pad resting on a rim point): not held.
    let mut t = timer();
    assert_eq!(ticks_with_roll(&mut t, |_| 0.4, |_| 0.0), (700, 150, 0));
    // Still rolling at the timeout (0.3 s): released, and the hold never restarts.
    let mut t = timer();
    let (n, _, held) = ticks_with_roll(&mut t, |_| 0.4, |_| 2.0);
    assert_eq!((n, held), (1000, 300));
    // Once over, a pad that starts turning again is not held a second time.
    let mut t = timer();
    let (_, _, held) = ticks_with_roll(
        &mut t,
        |k| if (11..40).contains(&k) { 0.001 } else { 0.4 },
        |_| 2.0,
    );
    assert_eq!(held, 10);
    // Bad settings are typed errors naming the field.
    for bad in [
        wbc_qp::RollYield {
            admittance: 0.0,
            ..roll
        },
        wbc_qp::RollYield {
            admittance: f64::NAN,
            ..roll
        },
        wbc_qp::RollYield {
            until: wbc_qp::Seating {
                tilt: 0.0,
                ..roll.until
            },
            ..roll
        },
        wbc_qp::RollYield {
            until: wbc_qp::Seating {
                rate: -1.0,
                ..roll.until
            },
            ..roll
        },
        wbc_qp::RollYield {
            until: wbc_qp::Seating {
                timeout: f64::INFINITY,
                ..roll.until
            },
            ..roll
        },
    ] {
        let e = StepTimer::new(d, 1, None).unwrap().with_roll_yield(bad);
        assert!(
            matches!(e, Err(wbc_qp::WbcError::InvalidParameter { ref name, .. }) if name.starts_with("roll_yield.")),
            "{bad:?}: {e:?}"
        );
    }
}

#[test]
#[allow(non_snake_case)]
fn the_roll_reference_yields_along_the_sensed_force_in_world_axes() {
    use climb_core::spatial::Se3;
    use nalgebra::{Rotation3, Vector3};
    let roll = wbc_qp::RollYield {
        admittance: 0.002,
        ..wbc_qp::RollYield::default()
    };
    let R = *Rotation3::from_euler_angles(0.3, -0.5, 1.1).matrix();
    let X = Se3::new(R, Vector3::new(0.1, -0.2, 0.3));
    let f = Vector3::new(-28.0, -13.0, -15.0);
    let r = roll.reference(2, &X, &f);
    assert_eq!(r.foot, 2);
    assert_eq!(r.pose, X);
    assert!((r.linear_velocity - 0.002 * (R * f)).norm() < 1e-15);
    // The yield speed is the admittance times the force, whatever the pad's orientation.
    assert!((r.linear_velocity.norm() - 0.002 * f.norm()).abs() < 1e-15);
    assert_eq!(r.angular_velocity, Vector3::zeros());
    assert_eq!(r.linear_acceleration, Vector3::zeros());
    assert_eq!(r.angular_acceleration, Vector3::zeros());
    // A non-finite reading holds the pad where it is instead of passing NaN on.
    let r = roll.reference(2, &X, &Vector3::new(f64::NAN, 0.0, 1.0));
    assert_eq!(r.linear_velocity, Vector3::zeros());
}

#[test]
fn the_seating_wait_holds_the_step_until_the_pad_lies_flat() {
    let d = PhaseDurations::from_array([0.25, 0.05, 0.25, 0.15]);
    let seating = wbc_qp::Seating::default();
    let timer = || {
        StepTimer::new(d, 1, None)
            .unwrap()
            .with_seating(seating)
            .unwrap()
    };
    // Seated before the transition's end: exactly the plain timer's 700 ticks.
    let mut t = timer();
    assert_eq!(ticks_with_tilt(&mut t, |_| 0.0, |_| 3.0), (700, 150));
    assert!(!t.ended_unseated() && t.seating_wait() == 0.0);
    // Seated 80 ticks after the transition's end (the pad's tilt falls below 1 deg at tick
    // 230 of the transition): 80 more ticks, all at the transition's last instant.
    let mut t = timer();
    let (n, post) = ticks_with_tilt(&mut t, |k| if k < 230 { 0.3 } else { 0.001 }, |_| 3.0);
    assert_eq!((n, post), (780, 230));
    assert!(!t.ended_unseated());
    assert!((t.seating_wait() - 0.080).abs() < 1e-9);
    // Never seated: the wait ends with the timeout (0.3 s), and says so.
    let mut t = timer();
    assert_eq!(ticks_with_tilt(&mut t, |_| 0.3, |_| 3.0), (1000, 450));
    assert!(t.ended_unseated());
    // Tilted but no longer turning from tick 200 (a pad resting on a face the target did not
    // expect): seated as it lies.
    let mut t = timer();
    let (n, post) = ticks_with_tilt(&mut t, |_| 0.3, |k| if k < 200 { 3.0 } else { 0.01 });
    assert_eq!((n, post), (750, 200));
    assert!(!t.ended_unseated());
    // The plain `advance` sees a seated pad.
    let mut t = timer();
    let mut n = 0;
    while t.advance(0.001, 0.0).unwrap() != PhaseEvent::StepDone {
        n += 1;
    }
    assert_eq!(n + 1, 700);
    // Bad settings and a bad tilt are typed errors naming the item.
    for bad in [
        wbc_qp::Seating {
            tilt: 0.0,
            ..seating
        },
        wbc_qp::Seating {
            tilt: f64::NAN,
            ..seating
        },
        wbc_qp::Seating {
            timeout: -1.0,
            ..seating
        },
        wbc_qp::Seating {
            rate: f64::NAN,
            ..seating
        },
    ] {
        let e = StepTimer::new(d, 1, None).unwrap().with_seating(bad);
        assert!(
            matches!(e, Err(wbc_qp::WbcError::InvalidParameter { ref name, .. }) if name.starts_with("seating."))
        );
    }
    let mut t = timer();
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        assert!(matches!(
            t.advance_with_tilt(0.001, 0.0, bad, 1.0),
            Err(wbc_qp::WbcError::InvalidParameter { ref name, .. }) if name == "pad_tilt"
        ));
        assert!(matches!(
            t.advance_with_tilt(0.001, 0.0, 0.1, bad),
            Err(wbc_qp::WbcError::InvalidParameter { ref name, .. }) if name == "tilt_rate"
        ));
    }
}

#[test]
fn phase_timer_runs_the_four_phases_with_the_authors_blends() {
    let d = PhaseDurations::from_array([0.25, 0.05, 0.25, 0.15]);
    let mut t = StepTimer::new(d, 1, None).unwrap();
    let mut c = vec![FootContact::stance(0.5, 70.0); 4];
    let mut entered = Vec::new();
    let mut ticks = [0usize; 4];
    let mut done = false;
    for _ in 0..1000 {
        t.write_contacts(&mut c).unwrap();
        ticks[t.phase().index()] += 1;
        match t.phase() {
            StepPhase::FullSupport => assert!(c[1].stance && c[1].magnet_on && c[1].blend == 1.0),
            StepPhase::PreSwing => {
                assert!(c[1].stance && !c[1].magnet_on && !c[1].load_sharing);
                let s = t.phase_fraction();
                assert!((c[1].blend - (1.0 - cosine_blend(s))).abs() < 1e-15);
            }
            StepPhase::Swing => assert!(!c[1].stance && !c[1].magnet_on),
            StepPhase::PostSwing => assert!(c[1].stance && c[1].magnet_on),
        }
        assert!(c[0].stance && c[0].magnet_on && c[0].blend == 1.0);
        match t.advance(0.001, 0.0).unwrap() {
            PhaseEvent::Entered(p) => entered.push(p),
            PhaseEvent::StepDone => {
                done = true;
                break;
            }
            PhaseEvent::None => {}
        }
    }
    assert!(done);
    assert_eq!(
        entered,
        [StepPhase::PreSwing, StepPhase::Swing, StepPhase::PostSwing]
    );
    assert_eq!(ticks, [250, 50, 250, 150]);
    // Early touchdown ends the swing on the force sensor after the given fraction.
    let mut t = StepTimer::new(d, 1, Some(wbc_qp::EarlyTouchdown::default())).unwrap();
    for _ in 0..300 {
        t.advance(0.001, 0.0).unwrap();
    }
    assert_eq!(t.phase(), StepPhase::Swing);
    assert_eq!(
        t.advance(0.001, 50.0).unwrap(),
        PhaseEvent::None,
        "too early in the swing"
    );
    for _ in 0..124 {
        t.advance(0.001, 0.0).unwrap();
    }
    assert_eq!(
        t.advance(0.001, 50.0).unwrap(),
        PhaseEvent::Entered(StepPhase::PostSwing)
    );
    assert!(t.touched_down_early());
    assert!(StepTimer::new(PhaseDurations::from_array([0.25, 0.0, 0.25, 0.1]), 0, None).is_err());
    assert!(
        StepTimer::new(d, 9, None)
            .unwrap()
            .write_contacts(&mut c)
            .is_err()
    );
}

#[test]
fn swing_trajectory_lifts_moves_and_sets_down() {
    let (st, _) = settled(WbcSettings::default());
    let tr = &st.swing;
    let (a, b) = (tr.sample(0.0), tr.sample(tr.duration()));
    assert!((a.pose.translation - tr.start().translation).norm() < 1e-12);
    assert!((b.pose.translation - tr.target().translation).norm() < 1e-12);
    assert!(a.linear_velocity.norm() < 1e-12 && b.linear_velocity.norm() < 1e-12);
    assert!(b.angular_velocity.norm() < 1e-12);
    let n = tr.target().rotation.column(2).into_owned();
    let mid = tr.sample(0.5 * tr.duration());
    let lift =
        (mid.pose.translation - 0.5 * (tr.start().translation + tr.target().translation)).dot(&n);
    assert!(
        (lift - 0.05).abs() < 1e-12,
        "mid point raised by the swing height"
    );
    // Velocity is the derivative of position (central difference).
    let h = 1e-6;
    for t in [0.03, 0.1, 0.2] {
        let d = (tr.sample(t + h).pose.translation - tr.sample(t - h).pose.translation) / (2.0 * h);
        assert!((d - tr.sample(t).linear_velocity).norm() < 1e-6);
    }
    assert!(SwingTrajectory::new(0, *tr.start(), *tr.target(), -0.1, 0.25).is_err());
    assert!(SwingTrajectory::new(0, *tr.start(), *tr.target(), 0.05, 0.0).is_err());
}

/// The minimum-jerk tangential step: the same path and end points as the smooth step, its
/// tangential acceleration zero at lift-off and where the tangential motion ends (the smooth
/// step's jumps by `6 d / T^2` there), and the derivatives consistent.
#[test]
fn a_minimum_jerk_landing_starts_and_ends_its_tangential_motion_without_an_acceleration_jump() {
    let (st, _) = settled(WbcSettings::default());
    let (start, target) = (*st.swing.start(), *st.swing.target());
    let smooth = Landing {
        approach_speed: 0.2,
        approach_height: 0.01,
        ..Landing::default()
    };
    let jerk = Landing {
        minimum_jerk: true,
        ..smooth
    };
    let ts = 0.25;
    let a = SwingTrajectory::with_landing(1, start, target, 0.05, ts, smooth).unwrap();
    let b = SwingTrajectory::with_landing(1, start, target, 0.05, ts, jerk).unwrap();
    let n = target.rotation.column(2).into_owned();
    let tangential = |v: Vector3<f64>| v - n * n.dot(&v);
    let d = tangential(target.translation - start.translation).norm();
    assert!(d > 0.05, "a step of {d} m");
    let t_end = 0.8 * ts;
    for (t, smooth_jump) in [(0.0, true), (t_end - 1e-9, true)] {
        let ja = tangential(a.sample(t).linear_acceleration).norm();
        let jb = tangential(b.sample(t).linear_acceleration).norm();
        assert!(
            jb < 1e-6,
            "minimum-jerk tangential acceleration {jb} at {t}"
        );
        if smooth_jump {
            assert!(
                (ja - 6.0 * d / (t_end * t_end)).abs() < 1e-6 * ja,
                "smooth step {ja} at {t}"
            );
        }
    }
    // The same normal profile, end point and half-way point (both steps are symmetric).
    for t in [0.0, 0.05, 0.5 * t_end, t_end, 0.22, ts] {
        let (pa, pb) = (a.sample(t).pose.translation, b.sample(t).pose.translation);
        assert!((n.dot(&(pa - pb))).abs() < 1e-12, "normal at {t}");
        if t == 0.0 || t >= t_end || (t - 0.5 * t_end).abs() < 1e-15 {
            assert!((pa - pb).norm() < 1e-12, "position at {t}");
        }
    }
    let h = 1e-6;
    for t in [0.03, 0.1, 0.15, 0.19] {
        let v = |t: f64| b.sample(t).linear_velocity;
        let p = |t: f64| b.sample(t).pose.translation;
        assert!(
            ((p(t + h) - p(t - h)) / (2.0 * h) - v(t)).norm() < 1e-6,
            "v at {t}"
        );
        let acc = (v(t + h) - v(t - h)) / (2.0 * h);
        assert!(
            (acc - b.sample(t).linear_acceleration).norm() < 1e-4,
            "a at {t}"
        );
    }
}

/// The landing shape: at rest at lift-off; the tangential motion done at
/// `tangential_fraction * T_s` (and the pad at the target's tangential position from then on);
/// on the panel at `T_s` moving into it at `approach_speed`; pressing on to `press_depth`, then at
/// rest; velocity and acceleration the derivatives of the position; bad settings rejected.
#[test]
fn landing_swing_finishes_the_tangential_motion_first_and_sets_down_slowly() {
    let (st, _) = settled(WbcSettings::default());
    let (start, target) = (*st.swing.start(), *st.swing.target());
    let landing = Landing {
        tangential_fraction: 0.8,
        approach_speed: 0.1,
        press_depth: 0.01,
        approach_height: 0.0,
        minimum_jerk: false,
        rim: None,
    };
    let ts = 0.25;
    let tr = SwingTrajectory::with_landing(1, start, target, 0.05, ts, landing).unwrap();
    let n = target.rotation.column(2).into_owned();
    let tangential = |p: Vector3<f64>| {
        let d = p - target.translation;
        d - n * n.dot(&d)
    };
    let normal = |p: Vector3<f64>| n.dot(&(p - target.translation));
    let a = tr.sample(0.0);
    assert!((a.pose.translation - start.translation).norm() < 1e-12);
    assert!(a.linear_velocity.norm() < 1e-12);
    for t in [0.2, 0.21, 0.23, 0.25] {
        let r = tr.sample(t);
        assert!(tangential(r.pose.translation).norm() < 1e-12, "t = {t}");
        let v = r.linear_velocity;
        assert!((v - n * n.dot(&v)).norm() < 1e-12, "t = {t}");
    }
    assert!(tangential(tr.sample(0.1).pose.translation).norm() > 1e-3);
    let end = tr.sample(ts);
    assert!(normal(end.pose.translation).abs() < 1e-12);
    assert!((n.dot(&end.linear_velocity) + 0.1).abs() < 1e-12);
    // Above the panel until the end, and the swing height at the middle.
    for i in 1..250 {
        let t = f64::from(i) * 1e-3;
        assert!(normal(tr.sample(t).pose.translation) > 0.0, "t = {t}");
    }
    let mid = normal(tr.sample(0.5 * ts).pose.translation) - normal(start.translation).max(0.0);
    assert!((mid - 0.05).abs() < 1e-12, "mid height {mid}");
    // Pressing in after the swing: 0.1 m/s down to 0.01 m, then at rest.
    let r = tr.sample(ts + 0.05);
    assert!((normal(r.pose.translation) + 0.005).abs() < 1e-12);
    assert!((n.dot(&r.linear_velocity) + 0.1).abs() < 1e-12);
    let r = tr.sample(ts + 0.2);
    assert!((normal(r.pose.translation) + 0.01).abs() < 1e-12);
    assert!(r.linear_velocity.norm() < 1e-12);
    // Derivatives (central differences) inside the pieces.
    let h = 1e-6;
    for t in [0.03, 0.1, 0.15, 0.19, 0.22, 0.24] {
        let p = |t: f64| tr.sample(t).pose.translation;
        let v = |t: f64| tr.sample(t).linear_velocity;
        assert!(
            ((p(t + h) - p(t - h)) / (2.0 * h) - v(t)).norm() < 1e-6,
            "v at {t}"
        );
        let acc = (v(t + h) - v(t - h)) / (2.0 * h);
        assert!(
            (acc - tr.sample(t).linear_acceleration).norm() < 1e-4,
            "a at {t}"
        );
    }
    for bad in [
        Landing {
            tangential_fraction: 0.0,
            ..landing
        },
        Landing {
            tangential_fraction: 1.5,
            ..landing
        },
        Landing {
            approach_speed: -0.1,
            ..landing
        },
        Landing {
            press_depth: f64::NAN,
            ..landing
        },
    ] {
        assert!(SwingTrajectory::with_landing(1, start, target, 0.05, ts, bad).is_err());
    }
    assert!(SwingTrajectory::with_landing(1, start, target, 0.05, 0.0, landing).is_err());
}

/// The approach height: the pad centre is `approach_height` above the panel at `T_a = T_s -
/// approach_height / approach_speed` and descends from there at exactly `approach_speed` onto
/// the panel at `T_s`; the profile is C1 at `T_a` (a continuous velocity), the apex stays at
/// `T_s / 2` with the swing height, and an approach that takes half the swing or more is
/// rejected, naming the field.
#[test]
fn approach_height_descends_the_last_millimetres_at_the_approach_speed() {
    let (st, _) = settled(WbcSettings::default());
    let (start, target) = (*st.swing.start(), *st.swing.target());
    let landing = Landing {
        tangential_fraction: 0.8,
        approach_speed: 0.2,
        press_depth: 0.01,
        approach_height: 0.01,
        minimum_jerk: false,
        rim: None,
    };
    let ts = 0.25;
    let t_a = ts - 0.01 / 0.2;
    let tr = SwingTrajectory::with_landing(1, start, target, 0.05, ts, landing).unwrap();
    let n = target.rotation.column(2).into_owned();
    let normal = |t: f64| n.dot(&(tr.sample(t).pose.translation - target.translation));
    let normal_speed = |t: f64| n.dot(&tr.sample(t).linear_velocity);
    assert!((normal(t_a) - 0.01).abs() < 1e-12, "{}", normal(t_a));
    for t in [t_a, t_a + 0.01, t_a + 0.03, ts - 1e-9] {
        assert!((normal_speed(t) + 0.2).abs() < 1e-12, "t = {t}");
        assert!(
            (normal(t) - (0.01 - 0.2 * (t - t_a))).abs() < 1e-12,
            "t = {t}"
        );
    }
    assert!(normal(ts).abs() < 1e-12);
    // C1 at the start of the approach: the lower piece ends at the approach speed.
    let h = 1e-9;
    assert!((normal_speed(t_a - h) - normal_speed(t_a + h)).abs() < 1e-6);
    assert!((normal(t_a - h) - normal(t_a + h)).abs() < 1e-9);
    // Above the approach height from the apex to T_a, the swing height at the apex.
    for i in 125..200 {
        let t = f64::from(i) * 1e-3;
        assert!(normal(t) > 0.01 - 1e-12, "t = {t}");
    }
    let mid = normal(0.5 * ts) - n.dot(&(start.translation - target.translation)).max(0.0);
    assert!((mid - 0.05).abs() < 1e-12, "mid height {mid}");
    // Pressing in after the swing, then at rest at the press depth.
    assert!((normal(ts + 0.025) + 0.005).abs() < 1e-12);
    assert!((normal(ts + 0.2) + 0.01).abs() < 1e-12);
    assert!(tr.sample(ts + 0.2).linear_velocity.norm() < 1e-12);
    // 0.1 m at 0.2 m/s is 0.5 s, longer than half the 0.25 s swing.
    let long = Landing {
        approach_height: 0.1,
        ..landing
    };
    assert!(long.validate().is_ok());
    for r in [
        long.validate_for(ts).unwrap_err(),
        SwingTrajectory::with_landing(1, start, target, 0.05, ts, long).unwrap_err(),
        Landing {
            approach_speed: 0.0,
            ..landing
        }
        .validate()
        .unwrap_err(),
        Landing {
            approach_height: -1e-3,
            ..landing
        }
        .validate()
        .unwrap_err(),
    ] {
        assert!(r.to_string().contains("landing.approach_"), "{r}");
    }
}

/// The rim-following set-down: a pad flat on the target's plane has no drop (the reference is
/// `sample`'s); a pad tilted by `theta` about its `x` axis hangs `b sin(theta)` below its centre
/// (about both axes, `a |sin| + b |sin|`, checked against the deepest of the four corners), and
/// the reference centre is raised along the normal by the smooth-step blend of that drop from
/// `from T_s` to the approach's start and by all of it from there on, its velocity and
/// acceleration untouched. Without `rim` the method is `sample`. A `from` outside `[0, 1)`, one
/// at or after the approach's start, or a bad half-size is a typed error naming the field.
#[test]
fn the_rim_following_set_down_lifts_the_reference_by_the_rims_drop() {
    let (st, _) = settled(WbcSettings::default());
    let (start, target) = (*st.swing.start(), *st.swing.target());
    let rim = RimFollow::new(0.6, [0.02, 0.03]);
    let landing = rim_landing(rim);
    let ts = 0.25;
    let t_a = ts - 0.01 / 0.2;
    let tr = SwingTrajectory::with_landing(1, start, target, 0.05, ts, landing).unwrap();
    let plain = SwingTrajectory::with_landing(
        1,
        start,
        target,
        0.05,
        ts,
        Landing {
            rim: None,
            ..landing
        },
    )
    .unwrap();
    let n = target.rotation.column(2).into_owned();
    let r_g = target.rotation;
    for i in 0..=300 {
        let t = f64::from(i) * 1e-3;
        assert_eq!(
            tr.sample_following_rim(t, &r_g),
            tr.sample(t),
            "flat, t = {t}"
        );
        assert_eq!(plain.sample_following_rim(t, &r_g), plain.sample(t));
    }
    let tilt = |ax: f64, ay: f64| {
        r_g * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), ax).into_inner()
            * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), ay).into_inner()
    };
    let deepest = |r: &nalgebra::Matrix3<f64>| {
        [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .iter()
            .map(|&(sx, sy)| -(r * Vector3::new(sx * 0.02, sy * 0.03, 0.0)).dot(&n))
            .fold(0.0f64, f64::max)
    };
    let r = tilt(0.3, 0.0);
    close(rim.drop_below_centre(&r, &n), 0.03 * 0.3f64.sin());
    for (ax, ay) in [(0.3, 0.0), (-0.2, 0.4), (0.5, -0.1), (0.0, 0.0)] {
        let r = tilt(ax, ay);
        assert!((rim.drop_below_centre(&r, &n) - deepest(&r)).abs() < 1e-15);
    }
    let r = tilt(-0.2, 0.4);
    let d = rim.drop_below_centre(&r, &n);
    assert!(d > 0.005);
    for i in 0..=300 {
        let t = f64::from(i) * 1e-3;
        let a = tr.sample_following_rim(t, &r);
        let b = tr.sample(t);
        let x = ((t - 0.6 * ts) / (t_a - 0.6 * ts)).clamp(0.0, 1.0);
        let w = x * x * (3.0 - 2.0 * x);
        let lift = a.pose.translation - b.pose.translation;
        assert!((lift - n * (w * d)).norm() < 1e-15, "t = {t}");
        assert_eq!(a.linear_velocity, b.linear_velocity);
        assert_eq!(a.linear_acceleration, b.linear_acceleration);
        assert_eq!(a.pose.rotation, b.pose.rotation);
        if t <= 0.6 * ts {
            assert_eq!(a, b, "before the blend, t = {t}");
        }
        if t >= t_a {
            assert!((lift.dot(&n) - d).abs() < 1e-15, "the whole drop, t = {t}");
        }
    }
    for (bad, field) in [
        (RimFollow { from: 1.0, ..rim }, "landing.rim.from"),
        (RimFollow { from: -0.1, ..rim }, "landing.rim.from"),
        (RimFollow { from: 0.85, ..rim }, "landing.rim.from"),
        (
            RimFollow {
                half_size: [0.02, f64::NAN],
                ..rim
            },
            "landing.rim.half_size",
        ),
    ] {
        let l = Landing {
            rim: Some(bad),
            ..landing
        };
        let e = SwingTrajectory::with_landing(1, start, target, 0.05, ts, l).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}

/// The climbing rig's set-down (0.2 m/s from 10 mm, minimum jerk) following `rim`.
fn rim_landing(rim: RimFollow) -> Landing {
    Landing {
        approach_speed: 0.2,
        approach_height: 0.01,
        minimum_jerk: true,
        rim: Some(rim),
        ..Landing::default()
    }
}

/// The roll aim (`RimFollow::roll_aim`): `roll_shift` is where a tilted pad's centre goes when
/// it rolls flat about its lowest corner, checked as a rigid motion (the corner stays, the
/// centre ends on the panel's plane through the corner at the corner's distance, the pad's
/// normal on the panel's) against the deepest of the four corners, and is zero for a flat pad;
/// with `Some(f)` the reference centre moves by minus the in-plane part of the shift, blended in
/// by the smooth step over `[0, f T_s]`, on top of the rim's lift, nothing else changed. An
/// `f` outside `(0, 1]` is a typed error naming the field.
#[test]
fn the_roll_aim_moves_the_reference_against_the_rolls_shift() {
    let (st, _) = settled(WbcSettings::default());
    let (start, target) = (*st.swing.start(), *st.swing.target());
    let rim = RimFollow::new(0.6, [0.02, 0.03]);
    let aimed = RimFollow {
        roll_aim: Some(0.5),
        ..rim
    };
    let ts = 0.25;
    let tr = SwingTrajectory::with_landing(1, start, target, 0.05, ts, rim_landing(aimed)).unwrap();
    let plain =
        SwingTrajectory::with_landing(1, start, target, 0.05, ts, rim_landing(rim)).unwrap();
    let n = target.rotation.column(2).into_owned();
    let r_g = target.rotation;
    let tilt = |ax: f64, ay: f64| {
        r_g * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), ax).into_inner()
            * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), ay).into_inner()
    };
    assert_eq!(aimed.roll_shift(&r_g, &n), Vector3::zeros());
    for (ax, ay) in [(0.3, 0.0), (-0.2, 0.4), (0.5, -0.1), (0.0, -0.7)] {
        let r = tilt(ax, ay);
        // The deepest corner, in the foot frame, and the centre relative to it (world).
        let corner = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .iter()
            .map(|&(sx, sy)| Vector3::new(sx * 0.02, sy * 0.03, 0.0))
            .max_by(|a, b| (-(r * a).dot(&n)).total_cmp(&-(r * b).dot(&n)))
            .unwrap();
        let from_corner = -(r * corner);
        let moved = from_corner + aimed.roll_shift(&r, &n);
        // On the plane through the corner, as far from it as before: rolled about it.
        assert!(moved.dot(&n).abs() < 1e-15, "({ax}, {ay})");
        close(moved.norm(), from_corner.norm());
        // By the smallest rotation that takes the pad's normal onto the panel's (nalgebra's).
        let r_s = nalgebra::Rotation3::rotation_between(&r.column(2).into_owned(), &n).unwrap();
        assert!((r_s * from_corner - moved).norm() < 1e-15, "({ax}, {ay})");
        assert!(aimed.roll_shift(&r, &n).norm() > 1e-4, "({ax}, {ay})");
    }
    // A pad facing away from its panel cannot roll onto it.
    let away = tilt(std::f64::consts::PI, 0.0);
    assert_eq!(aimed.roll_shift(&away, &n), Vector3::zeros());
    let r = tilt(-0.2, 0.4);
    let d = aimed.roll_shift(&r, &n);
    let d_plane = d - n * n.dot(&d);
    for i in 0..=300 {
        let t = f64::from(i) * 1e-3;
        let a = tr.sample_following_rim(t, &r);
        let b = plain.sample_following_rim(t, &r);
        let x = (t / (0.5 * ts)).clamp(0.0, 1.0);
        let w = x * x * (3.0 - 2.0 * x);
        assert!(
            (a.pose.translation - b.pose.translation + w * d_plane).norm() < 1e-15,
            "t = {t}"
        );
        assert_eq!(a.linear_velocity, b.linear_velocity);
        assert_eq!(a.linear_acceleration, b.linear_acceleration);
        assert_eq!(a.pose.rotation, b.pose.rotation);
        // A flat pad has nothing to roll.
        assert_eq!(tr.sample_following_rim(t, &r_g), tr.sample(t));
    }
    for f in [0.0, -0.1, 1.5, f64::NAN] {
        let bad = RimFollow {
            roll_aim: Some(f),
            ..rim
        };
        let e = SwingTrajectory::with_landing(1, start, target, 0.05, ts, rim_landing(bad))
            .unwrap_err();
        assert!(e.to_string().contains("landing.rim.roll_aim"), "{e}");
    }
}

#[test]
fn dense_qp_agrees_with_clarabel_and_satisfies_the_dynamics() {
    let (st, mut wbc) = settled(WbcSettings::default());
    let nf = wbc.n_feet();
    let ar = st.swing.foot();
    for (contacts, t) in [
        (vec![FootContact::stance(0.5, 70.0); nf], None),
        (swing_contacts(nf, ar), Some(0.1)),
    ] {
        let input = st.input(&contacts, t);
        let out = wbc.compute(&input).unwrap().clone();
        assert!(out.report.status.is_applied(), "{:?}", out.report.status);
        assert!(out.report.dynamics_residual < 1e-8);
        let nc = wbc.last_contact_count().unwrap();
        let (p, y) = wbc.last_qp(nc).unwrap();
        let mut yc = DVector::zeros(p.n());
        let mut cl = ClarabelQpSolver::new();
        let o = cl.solve(p, &mut yc).unwrap();
        assert!(o.status.is_solved());
        let scale = 1.0 + y.amax();
        assert!(
            (y - &yc).amax() < 1e-5 * scale,
            "dense vs clarabel: {}",
            (y - &yc).amax()
        );
        assert!((p.objective(y) - o.objective).abs() < 1e-7 * (1.0 + o.objective.abs()));
        println!(
            "n_c {nc}: size {:?}, {} iterations",
            out.report.qp_size, out.report.qp_iterations
        );
    }
}

/// `M qdd + b` by an independent RNEA (plus the joint damping the QP models), for the
/// passive-coordinate rows.
fn passive_rows_residual(
    wbc: &Wbc,
    st: &State,
    qdd: &DVector<f64>,
    contacts: &[FootContact],
    reaction: &[[f64; 6]],
    external: Option<(usize, [f64; 6])>,
) -> f64 {
    use magneto_model::{Data, ReferenceFrame, forward_kinematics, frame_jacobian, rnea};
    use nalgebra::Matrix6xX;
    let model = wbc.model();
    let spec = wbc.spec();
    let mut data = Data::new(model);
    let mut lhs = rnea(model, &mut data, &st.q, &st.v, qdd, None)
        .unwrap()
        .clone();
    for i in 0..model.nv {
        lhs[i] += model.damping[i] * st.v[i];
    }
    forward_kinematics(model, &mut data, &st.q).unwrap();
    let mut jac = Matrix6xX::zeros(model.nv);
    let mut load = |k: usize, w: &[f64; 6], lhs: &mut DVector<f64>| {
        frame_jacobian(
            model,
            &data,
            spec.feet[k].frame,
            ReferenceFrame::Local,
            &mut jac,
        )
        .unwrap();
        let w = nalgebra::Vector6::from_column_slice(w);
        *lhs -= jac.transpose() * w;
    };
    for (k, c) in contacts.iter().enumerate() {
        if c.stance {
            load(k, &reaction[k], &mut lhs);
        }
    }
    if let Some((k, w)) = external {
        load(k, &w, &mut lhs);
    }
    let mut rows: Vec<usize> = (0..6).collect();
    rows.extend(spec.passive_v_indices(model));
    rows.iter().map(|&i| lhs[i].abs()).fold(0.0, f64::max)
}

/// With the gimbal feed-forward the swing leg's joint rates change by exactly what cancels the
/// free gimbals' share of the pad-centre velocity: `J_a (qd_ff - qd) = -J_p v_p` (world axes
/// at the pad centre); nothing else changes, and a foot with a known load keeps the plain
/// reference.
#[test]
#[allow(non_snake_case)]
fn the_gimbal_feedforward_cancels_the_free_gimbals_share_of_the_swing_pad_velocity() {
    use magneto_model::{Data, ReferenceFrame, forward_kinematics, frame_jacobian};
    // The carried swing leg: no task above the swing foot's uses the swing leg.
    let settings = WbcSettings {
        swing_leg_com: wbc_qp::SwingLegCom::Carried,
        ..WbcSettings::default()
    };
    let (mut st, mut plain) = settled(settings);
    let model = plain.model().clone();
    let spec = plain.spec().clone();
    let mut ff = Wbc::new(
        model.clone(),
        spec.clone(),
        WbcSettings {
            swing_gimbal_feedforward: true,
            ..settings
        },
    )
    .unwrap();
    let ar = st.swing.foot();
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &st.q).unwrap();
    let mut J = nalgebra::Matrix6xX::zeros(model.nv);
    frame_jacobian(
        &model,
        &data,
        spec.feet[ar].frame,
        ReferenceFrame::LocalWorldAligned,
        &mut J,
    )
    .unwrap();
    // AR's gimbals: the passive joints that move its pad; turn them at a few rad/s.
    let gimbals: Vec<usize> = spec
        .passive
        .iter()
        .map(|&j| model.joints[j].idx_v)
        .filter(|&iv| J.column(iv).norm() > 0.0)
        .collect();
    assert_eq!(gimbals.len(), 3);
    for (&iv, w) in gimbals.iter().zip([0.8, -1.2, 0.5]) {
        st.v[iv] = w;
    }
    let contacts = swing_contacts(plain.n_feet(), ar);
    // The actuated joints' desired rates of one swing tick.
    let rates = |wbc: &mut Wbc| {
        wbc.compute(&st.input(&contacts, Some(0.1)))
            .unwrap()
            .qdot_des
            .clone()
    };
    let a = rates(&mut plain);
    let b = rates(&mut ff);
    let mut lhs = Vector3::zeros();
    let mut moved_other_legs: f64 = 0.0;
    for (k, &j) in spec.actuated.iter().enumerate() {
        let iv = model.joints[j].idx_v;
        let col = J.fixed_view::<3, 1>(0, iv).into_owned();
        if col.norm() > 0.0 {
            lhs += col * (b[k] - a[k]);
        } else {
            moved_other_legs = moved_other_legs.max((b[k] - a[k]).abs());
        }
    }
    let mut rhs = Vector3::zeros();
    for &iv in &gimbals {
        rhs -= J.fixed_view::<3, 1>(0, iv) * st.v[iv];
    }
    assert!(rhs.norm() > 0.01, "the gimbals barely move the pad: {rhs}");
    assert!(
        (lhs - rhs).norm() < 1e-9 * rhs.norm(),
        "J_a dqd = {lhs}, -J_p v_p = {rhs}"
    );
    assert!(
        moved_other_legs < 1e-12,
        "other legs moved by {moved_other_legs}"
    );
    // A foot with a known load (a landed pad rolling flat) keeps the plain reference.
    ff.set_external_wrench(ar, Some([0.0; 6])).unwrap();
    plain.set_external_wrench(ar, Some([0.0; 6])).unwrap();
    assert!((rates(&mut ff) - rates(&mut plain)).amax() < 1e-12);
}

#[test]
fn a_known_wrench_on_a_foot_out_of_the_contact_set_enters_the_dynamics() {
    let (st, mut wbc) = settled(WbcSettings::default());
    let nf = wbc.n_feet();
    let ar = st.swing.foot();
    let contacts = swing_contacts(nf, ar);
    let input = st.input(&contacts, Some(0.1));
    // Without a load, and with one: the QP's passive rows hold with the load included.
    let w = [-12.0, 8.0, -20.0, 0.3, -0.2, 0.05];
    let plain = wbc.compute(&input).unwrap().report.clone();
    assert!(plain.status.is_applied());
    let r0 = passive_rows_residual(&wbc, &st, &plain.qdd, &contacts, &plain.reaction, None);
    assert!(r0 < 1e-8, "no load: residual {r0}");
    wbc.set_external_wrench(ar, Some(w)).unwrap();
    let loaded = wbc.compute(&input).unwrap().report.clone();
    assert!(loaded.status.is_applied());
    let r1 = passive_rows_residual(
        &wbc,
        &st,
        &loaded.qdd,
        &contacts,
        &loaded.reaction,
        Some((ar, w)),
    );
    assert!(r1 < 1e-8, "load: residual {r1}");
    // The stance pads take the load: their net force changes by about the load's force.
    let wrong = passive_rows_residual(&wbc, &st, &loaded.qdd, &contacts, &loaded.reaction, None);
    assert!(wrong > 1.0, "the load changed nothing ({wrong})");
    // Ignored while the foot is in stance, and cleared by None.
    let stance = vec![FootContact::stance(0.5, 70.0); nf];
    let a = wbc
        .compute(&st.input(&stance, None))
        .unwrap()
        .tau_ff
        .clone();
    wbc.set_external_wrench(ar, None).unwrap();
    let b = wbc
        .compute(&st.input(&stance, None))
        .unwrap()
        .tau_ff
        .clone();
    assert!((a - b).amax() < 1e-9);
    // Bad input.
    assert!(matches!(
        wbc.set_external_wrench(nf, Some(w)),
        Err(WbcError::UnknownFoot { .. })
    ));
    assert!(matches!(
        wbc.set_external_wrench(ar, Some([0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0])),
        Err(WbcError::NonFinite { index: 1, .. })
    ));
}

#[test]
fn the_joint_limit_task_drives_a_stance_gimbal_back_inside_its_margin() {
    use magneto_model::{Data, ReferenceFrame, forward_kinematics, frame_jacobian};
    use nalgebra::Matrix6xX;
    let margin = 0.02;
    let (mut st, mut wbc) = settled(WbcSettings {
        passive_limit_margin: Some(margin),
        ..WbcSettings::default()
    });
    let model = wbc.model().clone();
    let spec = wbc.spec().clone();
    let nf = wbc.n_feet();
    let stance = vec![FootContact::stance(0.5, 70.0); nf];
    // No gimbal near a limit on the settled slope: no row.
    let r = wbc
        .compute(&st.input(&stance, None))
        .unwrap()
        .report
        .clone();
    assert_eq!(r.limit_rows, 0);
    assert_eq!(r.limit_task, wbc_qp::TaskOutcome::default());
    // Put AL's tilt gimbal 5 mrad from its upper limit (the contact task holds the pads where
    // they now are).
    let j = spec
        .passive
        .iter()
        .copied()
        .find(|&j| model.joints[j].name == "AL_foot_joint_2")
        .unwrap();
    let (iq, iv) = (model.joints[j].idx_q, model.joints[j].idx_v);
    let hi = model.upper_position_limit[iq];
    st.q[iq] = hi - 0.005;
    let r = wbc
        .compute(&st.input(&stance, None))
        .unwrap()
        .report
        .clone();
    assert_eq!(r.limit_rows, 1);
    // One row, served in full, one dimension less for the CoM and the tasks below it.
    assert_eq!((r.limit_task.rank, r.limit_task.dropped), (1, 0));
    assert_eq!(r.limit_task.null_space + 1, r.tasks[0].null_space);
    let dq = wbc.kinematic_increment().clone();
    // The increment takes it to the margin exactly, and the higher-priority contact task
    // still holds every pad (J_c dq = 0).
    assert!((dq[iv] - (-(margin - 0.005))).abs() < 1e-9, "{}", dq[iv]);
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &st.q).unwrap();
    let mut jac = Matrix6xX::zeros(model.nv);
    for k in 0..nf {
        frame_jacobian(
            &model,
            &data,
            spec.feet[k].frame,
            ReferenceFrame::Local,
            &mut jac,
        )
        .unwrap();
        assert!(
            (&jac * &dq).amax() < 1e-9,
            "pad {k} moved: {}",
            (&jac * &dq).amax()
        );
    }
    // Bad settings.
    for m in [0.0, -0.01, f64::NAN] {
        assert!(matches!(
            Wbc::new(
                model.clone(),
                spec.clone(),
                WbcSettings {
                    passive_limit_margin: Some(m),
                    ..WbcSettings::default()
                }
            ),
            Err(WbcError::InvalidParameter { .. })
        ));
    }
}

#[test]
fn the_carried_swing_leg_com_offset_is_the_legs_own_shift() {
    use magneto_model::{Data, center_of_mass};
    let settings = WbcSettings {
        swing_leg_com: SwingLegCom::Carried,
        ..WbcSettings::default()
    };
    let (st, mut wbc) = settled(settings);
    let nf = wbc.n_feet();
    let ar = st.swing.foot();
    let contacts = swing_contacts(nf, ar);
    let model = wbc.model().clone();
    let spec = wbc.spec().clone();
    let mut data = Data::new(&model);
    // The first swing tick captures the leg: no offset yet.
    let r = wbc
        .compute(&st.input(&contacts, Some(0.1)))
        .unwrap()
        .report
        .clone();
    assert!(r.com_offset.norm() < 1e-12, "{:?}", r.com_offset);
    // Move only AR's leg joints (base and other legs fixed): the offset is the whole CoM
    // change, which the leg alone made.
    let mut moved = State {
        q: st.q.clone(),
        v: st.v.clone(),
        com: st.com,
        base: st.base,
        posture: st.posture.clone(),
        swing: st.swing,
    };
    let leg: Vec<usize> = spec
        .actuated
        .iter()
        .chain(&spec.passive)
        .filter(|&&j| {
            let parent = model.frames[spec.feet[ar].frame].parent;
            j <= parent && parent < model.subtree_end[j]
        })
        .map(|&j| model.joints[j].idx_q)
        .collect();
    assert_eq!(leg.len(), 6);
    for (n, &i) in leg.iter().enumerate() {
        moved.q[i] += 0.05 * (n as f64 + 1.0);
    }
    let c0 = center_of_mass(&model, &mut data, &st.q).unwrap();
    let c1 = center_of_mass(&model, &mut data, &moved.q).unwrap();
    let r = wbc
        .compute(&moved.input(&contacts, Some(0.12)))
        .unwrap()
        .report
        .clone();
    assert!(
        (r.com_offset - (c1 - c0)).norm() < 1e-12,
        "{:?} vs {:?}",
        r.com_offset,
        c1 - c0
    );
    assert!((c1 - c0).norm() > 1e-3);
    // goal::carried_com of that configuration is the start CoM; of the start itself, its CoM.
    let g = wbc_qp::goal::carried_com(&model, &spec, ar, &st.q, &moved.q, &mut data).unwrap();
    assert!((g - c0).norm() < 1e-12);
    let g0 = wbc_qp::goal::carried_com(&model, &spec, ar, &st.q, &st.q, &mut data).unwrap();
    assert!((g0 - c0).norm() < 1e-12);
    // The swing ends: the offset stays frozen, in stance too, until cleared.
    let stance = vec![FootContact::stance(0.5, 70.0); nf];
    let r = wbc
        .compute(&moved.input(&stance, None))
        .unwrap()
        .report
        .clone();
    assert!((r.com_offset - (c1 - c0)).norm() < 1e-12);
    assert_eq!(wbc.com_offset(), r.com_offset);
    wbc.clear_com_offset();
    assert_eq!(wbc.com_offset(), Vector3::zeros());
    // The paper's task: never an offset.
    let (st2, mut plain) = settled(WbcSettings::default());
    plain.compute(&st2.input(&contacts, Some(0.1))).unwrap();
    let r = plain
        .compute(&moved.input(&contacts, Some(0.12)))
        .unwrap()
        .report
        .clone();
    assert_eq!(r.com_offset, Vector3::zeros());
    // Bad input.
    assert!(matches!(
        wbc_qp::goal::carried_com(&model, &spec, nf, &st.q, &st.q, &mut data),
        Err(WbcError::UnknownFoot { .. })
    ));
    assert!(matches!(
        wbc_qp::goal::carried_com(&model, &spec, ar, &st.q, &DVector::zeros(3), &mut data),
        Err(WbcError::DimensionMismatch { .. })
    ));
}

#[test]
fn second_order_cone_variant_stays_inside_the_exact_cone() {
    let settings = WbcSettings {
        friction: FrictionModel::SecondOrderCone,
        ..WbcSettings::default()
    };
    let (st, mut wbc) = settled(settings);
    let nf = wbc.n_feet();
    // A low belief makes friction bind.
    let contacts = vec![FootContact::stance(0.2, 10.0); nf];
    let out = wbc.compute(&st.input(&contacts, None)).unwrap();
    assert!(out.report.status.is_applied(), "{:?}", out.report.status);
    assert!(out.report.dynamics_residual < 1e-6);
    for (k, c) in contacts.iter().enumerate() {
        let f = out.report.reaction[k];
        let fz = f[2] + c.pull();
        assert!(
            f[0].hypot(f[1]) <= c.mu * fz + 1e-6,
            "foot {k}: outside the cone"
        );
    }
}

#[test]
fn impossible_friction_is_reported_and_falls_back_on_request() {
    for policy in [
        ContactsNotHeldPolicy::BestEffort,
        ContactsNotHeldPolicy::Fallback,
    ] {
        let settings = WbcSettings {
            contacts_not_held: policy,
            ..WbcSettings::default()
        };
        let (st, mut wbc) = settled(settings);
        let nf = wbc.n_feet();
        // A good tick first, then mu = 0 on every foot on the 1 rad slope.
        let good = vec![FootContact::stance(0.5, 70.0); nf];
        let tau_good = wbc.compute(&st.input(&good, None)).unwrap().tau_ff.clone();
        let zero = vec![FootContact::stance(0.0, 70.0); nf];
        let out = wbc.compute(&st.input(&zero, None)).unwrap();
        assert!(
            out.tau_ff
                .iter()
                .chain(&out.q_des)
                .chain(&out.qdot_des)
                .all(|x| x.is_finite())
        );
        match (policy, out.report.status) {
            (
                ContactsNotHeldPolicy::BestEffort,
                TickStatus::ContactsNotHeld { acceleration, .. },
            ) => {
                assert!(acceleration > 5.0);
            }
            (
                ContactsNotHeldPolicy::Fallback,
                TickStatus::Fallback(FallbackReason::ContactsNotHeld { .. }),
            ) => {
                assert_eq!(
                    out.tau_ff, tau_good,
                    "the fallback holds the last solved torques"
                );
                assert!(out.qdot_des.iter().all(|v| *v == 0.0));
            }
            (p, s) => panic!("{p:?}: unexpected {s:?}"),
        }
        // A normal-force limit far below what holding the robot needs.
        let (st, mut wbc) = settled(WbcSettings {
            max_normal_force: 0.5,
            max_normal_force_released: 0.1,
            contacts_not_held: policy,
            ..WbcSettings::default()
        });
        let out = wbc.compute(&st.input(&good, None)).unwrap();
        assert!(
            !matches!(out.report.status, TickStatus::Solved),
            "{policy:?}: a 0.5 N limit cannot hold Magneto: {:?}",
            out.report.status
        );
        assert!(out.tau_ff.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let (st, mut wbc) = settled(WbcSettings::default());
    let nf = wbc.n_feet();
    let good = vec![FootContact::stance(0.5, 70.0); nf];
    let mut q = st.q.clone();
    q[9] = f64::NAN;
    let input = WbcInput {
        q: &q,
        ..st.input(&good, None)
    };
    assert!(matches!(
        wbc.compute(&input),
        Err(WbcError::NonFinite {
            what: "q",
            index: 9
        })
    ));
    let short = DVector::zeros(5);
    let input = WbcInput {
        v: &short,
        ..st.input(&good, None)
    };
    assert!(matches!(
        wbc.compute(&input),
        Err(WbcError::DimensionMismatch { what: "v", .. })
    ));
    let input = st.input(&good[..3], None);
    assert!(matches!(
        wbc.compute(&input),
        Err(WbcError::DimensionMismatch { .. })
    ));
    for (field, bad) in [
        ("mu", -0.1),
        ("f_m", -1.0),
        ("mu", f64::NAN),
        ("alpha_s", 0.5),
        ("blend", 1.5),
    ] {
        let mut c = good.clone();
        match field {
            "mu" => c[2].mu = bad,
            "f_m" => c[2].f_m = bad,
            "alpha_s" => c[2].alpha_s = bad,
            _ => c[2].blend = bad,
        }
        match wbc.compute(&st.input(&c, None)) {
            Err(WbcError::InvalidParameter { name, .. }) => {
                assert_eq!(name, format!("contacts[2].{field}"))
            }
            other => panic!("{field} = {bad}: {other:?}"),
        }
    }
    // A swing reference for a foot that is in stance, or one the robot lacks.
    assert!(matches!(
        wbc.compute(&st.input(&good, Some(0.1))),
        Err(WbcError::InvalidParameter { .. })
    ));
    let mut sw = st.swing.sample(0.1);
    sw.foot = 17;
    let c = swing_contacts(nf, st.swing.foot());
    let input = WbcInput {
        swing: Some(sw),
        ..st.input(&c, None)
    };
    assert!(matches!(
        wbc.compute(&input),
        Err(WbcError::UnknownFoot { .. })
    ));
    assert!(matches!(
        wbc.foot_index("XX"),
        Err(WbcError::UnknownFoot { .. })
    ));
    let posture = DVector::zeros(3);
    let input = WbcInput {
        posture: Some(&posture),
        ..st.input(&good, None)
    };
    assert!(matches!(
        wbc.compute(&input),
        Err(WbcError::DimensionMismatch {
            what: "posture",
            ..
        })
    ));
    // Bad settings.
    for s in [
        WbcSettings {
            torque_limit: -1.0,
            ..WbcSettings::default()
        },
        WbcSettings {
            kp: f64::NAN,
            ..WbcSettings::default()
        },
        WbcSettings {
            adaptation: AdaptationRule::Authors { cap: 0.5 },
            ..WbcSettings::default()
        },
        WbcSettings {
            pad_yaw_stiffness: Some(-1.0),
            ..WbcSettings::default()
        },
        WbcSettings {
            pad_yaw_stiffness: Some(f64::NAN),
            ..WbcSettings::default()
        },
    ] {
        assert!(wbc.set_settings(s).is_err());
    }
}

#[test]
fn the_tick_does_not_allocate() {
    let (st, mut wbc) = settled(WbcSettings::default());
    let nf = wbc.n_feet();
    let full = vec![FootContact::stance(0.5, 70.0); nf];
    let mut sw = swing_contacts(nf, st.swing.foot());
    sw[0].alpha_s = 2.0;
    // Warm up both contact counts, then count.
    wbc.compute(&st.input(&full, None)).unwrap();
    wbc.compute(&st.input(&sw, Some(0.1))).unwrap();
    // Twenty full-support and swing ticks.
    let ticks = |wbc: &mut Wbc| {
        for i in 0..20 {
            wbc.compute(&st.input(&full, None)).unwrap();
            wbc.compute(&st.input(&sw, Some(0.01 * i as f64))).unwrap();
        }
    };
    let info = allocation_counter::measure(|| ticks(&mut wbc));
    assert_eq!(info.count_total, 0, "allocations in the tick");
    // The carried swing leg and a known load on the swing foot.
    wbc.set_settings(WbcSettings {
        swing_leg_com: SwingLegCom::Carried,
        ..WbcSettings::default()
    })
    .unwrap();
    wbc.set_external_wrench(st.swing.foot(), Some([1.0, 2.0, -3.0, 0.0, 0.1, 0.0]))
        .unwrap();
    wbc.compute(&st.input(&sw, Some(0.1))).unwrap();
    let info = allocation_counter::measure(|| ticks(&mut wbc));
    assert_eq!(info.count_total, 0, "allocations in the carried tick");
    // The joint-limit task with rows (a margin wide enough to take every tilt gimbal).
    wbc.set_settings(WbcSettings {
        passive_limit_margin: Some(0.45),
        ..WbcSettings::default()
    })
    .unwrap();
    assert!(
        wbc.compute(&st.input(&full, None))
            .unwrap()
            .report
            .limit_rows
            > 0
    );
    let info = allocation_counter::measure(|| ticks(&mut wbc));
    assert_eq!(
        info.count_total, 0,
        "allocations in the tick with the joint-limit task"
    );
    // Capacity-normalised weights.
    wbc.set_settings(WbcSettings {
        weights: QpWeights {
            capacity_normalised: Some(5.0),
            ..QpWeights::default()
        },
        ..WbcSettings::default()
    })
    .unwrap();
    wbc.compute(&st.input(&full, None)).unwrap();
    let info = allocation_counter::measure(|| ticks(&mut wbc));
    assert_eq!(
        info.count_total, 0,
        "allocations in the capacity-normalised tick"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    /// Random stance sets and beliefs: every applied tick keeps the reaction wrenches it was
    /// given inside their wrench cones and the torques inside the limits.
    #[test]
    fn solved_ticks_respect_friction_and_torque_limits(
        swing in proptest::option::of(0usize..4),
        mus in proptest::collection::vec(0.05f64..1.0, 4),
        fms in proptest::collection::vec(0.0f64..100.0, 4),
        alphas in proptest::collection::vec(1.0f64..4.0, 4),
    ) {
        let (st, mut wbc) = settled(WbcSettings::default());
        let mut contacts: Vec<FootContact> = (0..4).map(|k| FootContact { alpha_s: alphas[k], ..FootContact::stance(mus[k], fms[k]) }).collect();
        let mut swing_t = None;
        if let Some(s) = swing {
            contacts[s].stance = false;
            contacts[s].magnet_on = false;
            contacts[s].blend = 0.0;
            let mut x = st.swing.sample(0.1);
            x.foot = s;
            x.pose = common::foot_pose_of(&wbc, &st.q, s);
            swing_t = Some(x);
        }
        let input = WbcInput { swing: swing_t, ..st.input(&contacts, None) };
        let out = wbc.compute(&input).unwrap();
        prop_assert!(out.tau_ff.iter().all(|t| t.is_finite() && t.abs() <= 5.0));
        if out.report.status.is_applied() {
            prop_assert!(out.report.dynamics_residual < 1e-7);
            for (k, c) in contacts.iter().enumerate() {
                if !c.stance { continue; }
                let mut w = out.report.reaction[k];
                w[2] += c.pull();
                for row in contact_wrench_cone_rows(c.mu, 0.02, 0.02) {
                    let s: f64 = row.iter().zip(&w).map(|(a, b)| a * b).sum();
                    prop_assert!(s >= -1e-6, "foot {} row violated by {}", k, -s);
                }
            }
        }
    }
}
