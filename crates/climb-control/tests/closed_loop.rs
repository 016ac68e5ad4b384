//! The controller in closed loop with `climb-sim` (a dev-dependency only): the sensor-to-
//! estimator conversion against the simulator's ground truth, the first-tick rule, the phase
//! sequence and the magnet switches (the whole-body controller as the body backend, the joint
//! PD hold for the sensing test).

mod common;

use centroidal_planner::PlanStatus;
use climb_control::{
    BodySettings, ClimbController, ClimbSettings, ControllerMode, GoalRule, InfeasibleStep, Stage,
    StepPhase,
};
use common::{Loop, slope_sim};
use contact_estimator::ContactParameters;

#[test]
fn pad_measurement_matches_the_simulators_ground_truth() {
    // A poor AR foot slides under the PD hold: compare the controller's J v and rotated F/T
    // reading with the simulator's true slip velocity and contact force (never read by it).
    // Settle with the paper's values first (the pads seat on the panel), then make AR poor.
    // The PD hold and gimbals without spring keep the sliding pad flat on the panel, so that
    // the pad centre slides with the contact points and the foot frame is the contact frame
    // the simulator reports in (with the spring the pad rocks on its rim by 1e-5 m/s).
    let sim = common::slope_sim_with_spring(&[], 0.0);
    let settings = ClimbSettings {
        mode: ControllerMode::None,
        steps: 0,
        body: BodySettings::JointPdHold,
        ..common::settings()
    };
    let mut l = Loop::new(sim, settings);
    let ar = l.sim.foot_index("AR").unwrap();
    for _ in 0..300 {
        l.step();
    }
    l.sim.set_foot_params(ar, 0.08, 5.0).unwrap();
    let mut compared = 0;
    let mut max_speed = 0.0f64;
    for _ in 0..400 {
        l.sense_and_control();
        let s = &l.sim.sensors().feet[ar];
        let m = l.ctl.report().feet[ar].measurement;
        if s.in_contact {
            let v_true = s.slip_velocity_C.norm();
            max_speed = max_speed.max(v_true);
            let v_xy = m.v_C.xy().norm();
            assert!(
                (v_xy - v_true).abs() <= 1e-6 + 1e-3 * v_true,
                "tangential speed {v_xy} vs true {v_true}"
            );
            let f_true = s.contact_wrench_C.linear;
            let f_z_true = f_true.z - s.magnet_pull;
            assert!((m.f_C.z - f_z_true).abs() <= 1e-6 + 1e-3 * f_z_true.abs());
            let ft = m.f_C.xy().norm();
            assert!((ft - f_true.xy().norm()).abs() <= 1e-6 + 1e-3 * ft);
            compared += 1;
        }
        l.integrate();
    }
    assert!(
        compared > 300,
        "the foot stayed in contact: {compared} ticks"
    );
    assert!(max_speed > 0.005, "the poor foot slid ({max_speed} m/s)");
}

#[test]
fn first_ticks_hold_with_every_magnet_on() {
    let settings = ClimbSettings {
        initial_hold: 0.2,
        ..common::settings()
    };
    let mut l = Loop::new(slope_sim(&[]), settings);
    for _ in 0..150 {
        l.step();
        let r = l.ctl.report();
        assert_eq!(r.stage, Stage::Settling);
        assert!(r.step.is_none() && r.phase.is_none());
        assert!(l.commands.magnet_on.iter().all(|&on| on));
        assert!(
            l.commands
                .tau
                .iter()
                .all(|t| t.is_finite() && t.abs() <= 5.0)
        );
        // The CoM reference is the CoM latched at the first tick.
        assert!((r.com_reference[0] - r.com).norm() < 5e-3);
    }
}

#[test]
fn one_step_runs_the_four_phases_and_switches_the_moving_magnet() {
    let settings = ClimbSettings {
        initial_hold: 0.1,
        steps: 1,
        mode: ControllerMode::None,
        ..common::settings()
    };
    let mut l = Loop::new(slope_sim(&[]), settings);
    let ar = l.sim.foot_index("AR").unwrap();
    let mut phases = Vec::new();
    let mut planned = 0;
    let mut com_at_plan = None;
    let mut completed = Vec::new();
    let total = (l.ctl.scripted_duration() / 0.001).round() as usize + 20;
    for _ in 0..total {
        l.step();
        let r = l.ctl.report();
        planned += usize::from(r.planned);
        completed.extend(r.completed_step);
        assert!(
            r.body_status.is_some(),
            "the whole-body controller reports its outcome every tick"
        );
        assert!(!r.fallback, "no fallback on a known slope at {} s", r.time);
        if r.planned {
            com_at_plan = Some((r.com, r.com_goal));
        }
        if let Some(p) = r.phase {
            if phases.last() != Some(&p) {
                phases.push(p);
            }
            assert_eq!(r.moving_foot, Some(ar), "the script starts with AR");
            let magnet_off = matches!(p, StepPhase::PreSwing | StepPhase::Swing);
            assert_eq!(l.commands.magnet_on[ar], !magnet_off, "AR magnet in {p:?}");
            assert_eq!(r.feet[ar].stance, p != StepPhase::Swing);
            assert_eq!(r.swing.is_some(), p == StepPhase::Swing);
            assert!(r.plan_status.is_some(), "the step was planned");
            assert!(r.goal.is_some_and(|g| g.converged), "goal IK converged");
        }
        for (k, &on) in l.commands.magnet_on.iter().enumerate() {
            if k != ar {
                assert!(on, "stance magnets stay on");
            }
        }
    }
    assert_eq!(phases, StepPhase::ALL);
    assert_eq!(planned, 1);
    assert_eq!(completed, [0], "the step ends once");
    assert_eq!(l.ctl.report().stage, Stage::Done);
    // The goal configuration moves the CoM up the 1 rad slope: a 0.1 m step of one foot of
    // four moves it by roughly a quarter step, 0.1 sin(1) / 4 = 0.021 m in height.
    let (com0, goal) = com_at_plan.expect("planned");
    let dz = goal.z - com0.z;
    assert!((0.01..0.04).contains(&dz), "goal CoM rises by {dz} m");
}

/// The first plan of a step with a hopeless belief (BR, a stance foot of AR's step, believed
/// `mu` 0.05 with no magnet): executed as it is by default, shortened with
/// `InfeasibleStep::Shorten`, whose shorter plan moves the CoM goal less.
#[test]
fn an_infeasible_first_plan_is_executed_or_shortened() {
    let first_plan = |policy: InfeasibleStep| {
        let mut settings = ClimbSettings {
            initial_hold: 0.05,
            steps: 1,
            mode: ControllerMode::None,
            infeasible_step: policy,
            ..common::settings()
        };
        settings
            .assumed_feet
            .insert("BR".into(), ContactParameters { mu: 0.05, f_m: 0.0 });
        let mut l = Loop::new(slope_sim(&[]), settings);
        for _ in 0..200 {
            l.step();
            let r = l.ctl.report();
            if r.planned {
                return (r.plan_status, r.step_scale, (r.com_goal - r.com).norm());
            }
        }
        panic!("no plan in 0.2 s");
    };
    let (status, scale, reach) = first_plan(InfeasibleStep::Execute);
    assert!(
        matches!(status, Some(PlanStatus::Infeasible(_))),
        "the belief makes the full step infeasible: {status:?}"
    );
    assert_eq!(scale, 1.0);
    let (status_s, scale_s, reach_s) = first_plan(InfeasibleStep::Shorten {
        factor: 0.5,
        tries: 3,
    });
    assert!(
        [0.5, 0.25, 0.125].contains(&scale_s),
        "shortened by halves: {scale_s}"
    );
    // Every try before the last was infeasible, so a scale above the last one is a solved plan.
    if scale_s > 0.125 {
        assert_eq!(status_s, Some(PlanStatus::Solved));
    }
    assert!(reach_s < reach, "CoM goal {reach_s} m against {reach} m");
    // Bad policies are setting errors.
    for (factor, tries, field) in [
        (1.0, 2, "settings.infeasible_step.factor"),
        (f64::NAN, 2, "settings.infeasible_step.factor"),
        (0.5, 0, "settings.infeasible_step.tries"),
    ] {
        let settings = ClimbSettings {
            infeasible_step: InfeasibleStep::Shorten { factor, tries },
            ..common::settings()
        };
        let (model, spec) = common::model();
        let err = ClimbController::new(model, spec, settings).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
    }
}

/// `seating_alpha_gate`: while the landed AR pad seats in its post-swing transition, the body
/// request carries `alpha_s = 1` for it although its estimator reports a faster rate; without
/// the gate the request passes that rate on (weight adaptation from the seating motion).
#[test]
fn the_seating_alpha_gate_holds_the_landed_feet_rate_at_one() {
    let run = |gate: bool| {
        let settings = ClimbSettings {
            initial_hold: 0.1,
            steps: 1,
            mode: ControllerMode::Weights,
            seating_alpha_gate: gate,
            ..common::settings()
        };
        let mut l = Loop::new(slope_sim(&[]), settings);
        let ar = l.sim.foot_index("AR").unwrap();
        let (mut seating_ticks, mut fast, mut max_request) = (0, 0, 0.0f64);
        let total = (l.ctl.scripted_duration() / 0.001).round() as usize;
        for _ in 0..total {
            l.step();
            let r = l.ctl.report();
            if r.phase == Some(StepPhase::PostSwing) {
                seating_ticks += 1;
                fast += usize::from(r.feet[ar].alpha_s > 1.0);
                max_request = max_request.max(l.ctl.body_request().feet[ar].alpha_s);
            }
        }
        (seating_ticks, fast, max_request)
    };
    let (ticks, fast, request) = run(true);
    assert!(
        ticks > 0 && fast > 0,
        "{ticks} post-swing ticks, {fast} with alpha_s > 1"
    );
    assert_eq!(request, 1.0, "gated request");
    let (_, fast_off, request_off) = run(false);
    assert!(
        fast_off > 0 && request_off > 1.0,
        "ungated request {request_off}"
    );
}

/// `GoalRule::FeetCentroid`: no goal IK; the step's CoM goal is the CoM moved by the feet's mean
/// displacement, a quarter of AR's 0.1 m step up the slope (the IK's goal moves it by a
/// different amount).
#[test]
fn the_body_shift_goal_is_the_com_of_the_shifted_body() {
    // The first plan of a one-step run under `rule` with the whole-body controller's CoM task
    // `leg`: the measured CoM, the CoM goal, the goal IK's status.
    let run = |rule: GoalRule, leg: wbc_qp::SwingLegCom| {
        let base = common::settings();
        let BodySettings::Wbc(ws) = base.body else {
            unreachable!()
        };
        let settings = ClimbSettings {
            initial_hold: 0.1,
            steps: 1,
            mode: ControllerMode::None,
            goal_rule: rule,
            body: BodySettings::Wbc(wbc_qp::WbcSettings {
                swing_leg_com: leg,
                ..ws
            }),
            ..base
        };
        first_plan(settings)
    };
    let up = nalgebra::Vector3::new(-(1f64.cos()), 0.0, 1f64.sin());
    let (com, goal, status, used) = run(GoalRule::BodyShift, wbc_qp::SwingLegCom::Compensated);
    assert!(status.is_some_and(|g| !g.numerical_failure), "{status:?}");
    assert!(used);
    let d = goal - com;
    // The base moves a quarter step (0.025 m) up the slope with the legs' mass partly left
    // at the pads, and the moved leg's own mass a full step: the CoM goal moves up the slope,
    // by other than the feet-centroid rule's quarter step.
    assert!(d.dot(&up) > 0.005, "CoM goal moves {d:?}");
    assert!((d.dot(&up) - 0.025).abs() > 1e-3, "{d:?}");
    // Carried: the goal less the moved leg's own shift, which is up the slope.
    let (com_c, goal_c, _, _) = run(GoalRule::BodyShift, wbc_qp::SwingLegCom::Carried);
    assert!((com_c - com).norm() < 1e-9, "same start");
    let dc = goal_c - com_c;
    assert!(
        dc.dot(&up) > 0.0 && dc.dot(&up) < d.dot(&up) - 1e-3,
        "{dc:?} vs {d:?}"
    );
}

/// `GoalRule::TurnedBodyShift` on the column: the goal's base turns where the joints' 0.06 rad
/// margin needs it (the stance tilt gimbals start at 0.37-0.40 rad against 0.419), and the
/// base orientation reference sent to the body goes from the run's start orientation to the
/// goal's over the full support, smoothly (no tick turns it by more than the smooth step's
/// steepest slope allows), and stays there; under `GoalRule::BodyShift` it stays the start
/// orientation.
#[test]
fn the_turned_body_shift_turns_the_base_reference_over_the_full_support() {
    let run = |rule: GoalRule| {
        let base = common::settings();
        let BodySettings::Wbc(ws) = base.body else {
            unreachable!()
        };
        let settings = ClimbSettings {
            initial_hold: 0.2,
            steps: 1,
            mode: ControllerMode::None,
            goal_rule: rule,
            goal: climb_control::GoalSettings {
                limit_margin: 0.06,
                ..climb_control::GoalSettings::default()
            },
            body: BodySettings::Wbc(wbc_qp::WbcSettings {
                passive_stiffness: 0.75,
                swing_leg_com: wbc_qp::SwingLegCom::Carried,
                passive_limit_margin: Some(0.01),
                ..ws
            }),
            ..base
        };
        let t_full = settings.script.durations[0];
        let mut l = Loop::new(common::column_sim(0.75), settings);
        let mut refs = Vec::new();
        let mut start = None;
        loop {
            l.step();
            let r = l.ctl.report();
            if r.planned {
                assert!(r.goal.is_some_and(|g| !g.numerical_failure), "{:?}", r.goal);
                assert!(r.goal_used);
                start = Some(r.time);
            }
            if let Some(t0) = start {
                refs.push((r.time - t0, r.base_orientation_reference));
                if r.time - t0 > t_full + 0.05 {
                    return (refs, t_full);
                }
            } else {
                refs.push((-1.0, r.base_orientation_reference));
            }
        }
    };
    let (refs, t_full) = run(GoalRule::TurnedBodyShift);
    let first = refs[0].1;
    assert!(refs.iter().take_while(|r| r.0 < 0.0).all(|r| r.1 == first));
    let end = refs.last().unwrap().1;
    let turn = first.angle_to(&end);
    assert!(
        turn > 0.5f64.to_radians() && turn < 0.2,
        "turned {turn} rad"
    );
    // Held once the full support is over.
    for r in refs.iter().filter(|r| r.0 >= t_full + 1e-9) {
        assert!(r.1.angle_to(&end) < 1e-12, "{} s", r.0);
    }
    // The smooth step's slope is at most 1.5 / t_full: per 1 ms tick at most 1.5e-3 / t_full
    // of the turn (and a little for the tick's time quantisation).
    for w in refs.windows(2) {
        assert!(
            w[0].1.angle_to(&w[1].1) <= 1.5e-3 / t_full * turn * 1.01 + 1e-12,
            "jump at {} s",
            w[1].0
        );
    }
    let (fixed, _) = run(GoalRule::BodyShift);
    assert!(fixed.iter().all(|r| r.1 == fixed[0].1));
}

/// The first plan of a run on the slope under `settings`: the measured CoM, the CoM goal, the
/// goal IK's status and whether the goals came from its configuration.
fn first_plan(
    settings: ClimbSettings,
) -> (
    nalgebra::Vector3<f64>,
    nalgebra::Vector3<f64>,
    Option<wbc_qp::GoalStatus>,
    bool,
) {
    let mut l = Loop::new(slope_sim(&[]), settings);
    loop {
        l.step();
        let r = l.ctl.report();
        if r.planned {
            return (r.com, r.com_goal, r.goal, r.goal_used);
        }
    }
}

#[test]
fn the_feet_centroid_goal_moves_the_com_by_a_quarter_step() {
    let run = |rule: GoalRule| {
        let settings = ClimbSettings {
            initial_hold: 0.1,
            steps: 1,
            mode: ControllerMode::None,
            goal_rule: rule,
            ..common::settings()
        };
        first_plan(settings)
    };
    let (com, goal, status, used) = run(GoalRule::FeetCentroid);
    assert!(status.is_none(), "no goal IK: {status:?}");
    assert!(!used);
    let up = nalgebra::Vector3::new(-(1f64.cos()), 0.0, 1f64.sin());
    let d = goal - com;
    assert!((d.dot(&up) - 0.025).abs() < 1e-3, "CoM goal moves {d:?}");
    assert!(
        (d - up * d.dot(&up)).norm() < 1e-3,
        "along the slope: {d:?}"
    );
    let (com_ik, goal_ik, status_ik, used_ik) = run(GoalRule::Ik);
    assert!(status_ik.is_some_and(|g| g.converged), "{status_ik:?}");
    assert!(used_ik);
    assert!(
        ((goal_ik - com_ik) - d).norm() > 1e-3,
        "the IK's goal differs"
    );
}
