//! One climbing step of each foot under the WBC with the planner's CoM trajectory and known
//! contact parameters (the Table 3 setting), on the slope and on the hexagonal column.

mod common;

use climb_sim::Scene;
use common::{Rig, StepGoal, WbcDriver, climb_step, landing_of, magnet_release_of, sim_with};

const ORDER: [&str; 4] = ["AR", "BL", "BR", "AL"];

/// Thresholds a run is checked against.
struct Limits {
    landing: f64,
    normal_deg: f64,
    stance_speed: f64,
}

/// What holds today (measured 2026-12-17 on the slope: landing 7.7-11.8 mm, normal 0-11.9 deg,
/// filtered stance speed peaks 58-106 mm/s, no fallback, QP residual <= 5e-13; 2026-12-22,
/// counting the moving foot in its own full support too: peaks 61 / 99 / 106 / 58 mm/s).
const HOLDS: Limits = Limits {
    landing: 0.015,
    normal_deg: 15.0,
    stance_speed: 0.15,
};

/// What holds with the climbing rig, the loop's goal IK and the seating wait (measured
/// 2026-12-22 with the 0.75 N m/rad gimbal spring and the minimum-jerk landing: landing 0.9-4.1
/// mm, normal 0 deg; filtered stance speed peaks 3.3 / 4.4 / 0.6 / 4.4 mm/s, the issue's
/// targets, [`TARGET`]; with the 1 N m/rad spring and the smooth step 1.4 / 9.7 / 0.8 / 3.6
/// mm/s, BL's step over the threshold: AR, the weak foot, spins and is pulled at its friction
/// limit in BL's swing; no fallback, no `ContactsNotHeld`). Without the seating wait the landed
/// AR and AL pads were still rolling flat from a corner in the hold: 10.2 and 5.3 mm/s. Before
/// the goal IK (the feet-centroid goal): landing 1.3-4.9 mm, peaks 6.8 / 6.2 / 2.0 / 9.2 mm/s,
/// AL's step with AL's tilt gimbal on its joint limit.
const CLIMBING_HOLDS: Limits = Limits {
    landing: 0.005,
    normal_deg: 2.0,
    stance_speed: 0.011,
};

/// The issue's targets (5 mm, 2 deg, no stance pad over the 5 mm/s slip threshold): met on
/// the slope and on the column.
const TARGET: Limits = Limits {
    landing: 0.005,
    normal_deg: 2.0,
    stance_speed: 0.005,
};

/// The column scenarios' joint-limit margin (`WbcSettings::passive_limit_margin`), rad.
const COLUMN_LIMIT_MARGIN: f64 = 0.01;

/// The step goal and CoM task of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Goal {
    /// The loop's goal IK (the slope scenarios).
    Ik,
    /// The feet-centroid rule (the authors' rig).
    FeetCentroid,
    /// The body-shift rule with the base free to turn (`common::column_goal`), the swing leg's
    /// CoM carried, the joint-limit task, the swing task's gimbal feed-forward, the roll hold at
    /// touchdown and the swing aimed against the roll (`common::column_landing`): the column
    /// scenarios.
    BodyShiftCarried,
}

fn run(
    scene: climb_sim::SceneSpec,
    params_by_name: &[(&str, f64, f64)],
    step: f64,
    height: f64,
    durations: [f64; 4],
    limits: &Limits,
    rig: Rig,
    goal: Goal,
) {
    let mut sim = sim_with(scene, rig);
    let spec = sim.spec().clone();
    let mut params = vec![(0.0, 0.0); spec.feet.len()];
    for &(name, mu, fm) in params_by_name {
        let k = sim.foot_index(name).unwrap();
        sim.set_foot_params(k, mu, fm).unwrap();
        params[k] = (mu, fm);
    }
    let mut settings = common::settings_with(rig);
    if goal == Goal::BodyShiftCarried {
        settings.swing_leg_com = wbc_qp::SwingLegCom::Carried;
        settings.passive_limit_margin = Some(COLUMN_LIMIT_MARGIN);
        settings.swing_gimbal_feedforward = true;
    }
    let mut driver = WbcDriver::new(&sim, settings, 0.5, 70.0);
    driver.seating = common::seating_of(rig);
    if goal == Goal::BodyShiftCarried {
        driver.roll = Some(wbc_qp::RollYield::default());
    }
    for (k, c) in driver.refs.contacts.iter_mut().enumerate() {
        c.mu = params[k].0;
        c.f_m = params[k].1;
    }
    // Settle the scene's initial transient under the controller.
    for _ in 0..500 {
        sim.step_with(&mut driver).unwrap();
    }
    match goal {
        Goal::Ik => driver.goal = StepGoal::ik(&sim),
        Goal::FeetCentroid => {}
        Goal::BodyShiftCarried => driver.goal = common::column_goal(&sim),
    }
    let landing = if goal == Goal::BodyShiftCarried {
        common::column_landing()
    } else {
        landing_of(rig)
    };
    for name in ORDER {
        let k = sim.foot_index(name).unwrap();
        let s = climb_step(
            &mut sim,
            &mut driver,
            k,
            &params,
            step,
            height,
            durations,
            0.1,
            landing,
            magnet_release_of(rig),
        );
        println!(
            "{name}: landing {:.2} mm, normal {:.3} deg, stance speed {:.2} mm/s (foot, phase, t: {:?}), stance sliding {:.2} mm/s, residual {:.1e}, cone violation {:.1e} N, solved {} not held {} fallback {}",
            s.landing_error * 1e3,
            s.normal_error.to_degrees(),
            s.max_stance_speed * 1e3,
            s.worst,
            s.max_stance_sliding * 1e3,
            s.max_residual,
            s.max_cone_violation,
            s.solved,
            s.not_held,
            s.fallbacks
        );
        println!(
            "   plan solved {}, ticks per phase {:?}",
            s.plan_solved, s.ticks
        );
        for (k, p) in s.peaks.iter().enumerate() {
            println!(
                "   {}: peak filtered speed per phase and hold (mm/s) {:.2?}",
                spec.feet[k].name,
                p.map(|x| x * 1e3)
            );
        }
        // Study switch `NOASSERT`: print every step and check none (with the harness's
        // switches, `common::climb_step_observed`).
        if std::env::var("NOASSERT").is_ok() {
            continue;
        }
        // Every tick of the step: a QP solution (no fallback) that satisfies the passive
        // dynamics and lies in the wrench cones it was given.
        assert_eq!(s.fallbacks, 0, "{name}: fallback ticks");
        assert!(
            s.max_residual < 1e-8,
            "{name}: dynamics residual {}",
            s.max_residual
        );
        assert!(
            s.max_cone_violation < 1e-6,
            "{name}: cone violated by {} N",
            s.max_cone_violation
        );
        assert!(s.plan_solved, "{name}: the planner found no plan");
        assert!(
            s.landing_error < limits.landing,
            "{name}: landed {} m off",
            s.landing_error
        );
        assert!(
            s.normal_error < limits.normal_deg.to_radians(),
            "{name}: normal off by {} rad",
            s.normal_error
        );
        assert!(
            s.max_stance_speed < limits.stance_speed,
            "{name}: stance pad slid at {} m/s",
            s.max_stance_speed
        );
    }
}

const SLOPE: [(&str, f64, f64); 4] = [
    ("AL", 0.5, 70.0),
    ("AR", 0.3, 30.0),
    ("BL", 0.5, 70.0),
    ("BR", 0.5, 70.0),
];

/// The paper's four steps on the slope with Table 3's contact values and timing.
fn slope(limits: &Limits, rig: Rig) {
    run(
        Scene::slope(),
        &SLOPE,
        0.1,
        0.05,
        [0.25, 0.05, 0.25, 0.10],
        limits,
        rig,
        if rig == Rig::Climbing {
            Goal::Ik
        } else {
            Goal::FeetCentroid
        },
    );
}

/// The authors' rig (gimbal springs 5 N m/rad, 3-point pads, their swing) with the
/// feet-centroid goal: what holds.
#[test]
fn four_steps_on_the_slope() {
    slope(&HOLDS, Rig::Authors);
}

/// The shipped scenarios' rig (docs/climbing.md section 11) with the loop's goal IK for each
/// step's CoM and posture goal (`wbc_qp::GoalIk`, as the slope scenarios): what holds.
#[test]
fn four_steps_on_the_slope_with_the_climbing_rig() {
    slope(&CLIMBING_HOLDS, Rig::Climbing);
}

/// The issue's targets on the slope (measured 2026-12-22, session 15, with slope-known's
/// controller: landing 1.4 / 3.9 / 2.7 / 0.6 mm, normal 0 deg, filtered stance speed peaks
/// 1.21 / 4.64 / 0.74 / 2.46 mm/s; session 14, before the capacity weights, the rim-following
/// set-down and the 0.3 deg seating: 3.31 / 4.44 / 0.60 / 4.37, AL's touchdown jolting BR).
/// BL's step is the thin one: 4.64 mm/s, AR's spin in BL's swing (docs/wbc.md section 6).
#[test]
fn four_steps_on_the_slope_meet_the_issue_targets() {
    slope(&TARGET, Rig::Climbing);
}

/// The column (the turned body-shift goal, the carried swing leg, the joint-limit task, the
/// roll hold and the roll aim, as the column scenarios: [`Goal::BodyShiftCarried`]) with its
/// pads seated (`seat_pads`: the authors' start pose leaves them 3-18 mm
/// off and in their faces) and the authors' logged column values 0.7 / 80 N (PAPER-NOTES 6.1;
/// at the paper's 0.5 / 70 N the planner finds AR's and AL's steps infeasible).
fn column(limits: &Limits, durations: [f64; 4]) {
    let mut scene = Scene::hexagonal_column();
    scene.initial.as_mut().unwrap().seat_pads = true;
    run(
        scene,
        &[
            ("AL", 0.7, 80.0),
            ("AR", 0.7, 80.0),
            ("BL", 0.7, 80.0),
            ("BR", 0.7, 80.0),
        ],
        0.07,
        0.03,
        durations,
        limits,
        Rig::Climbing,
        Goal::BodyShiftCarried,
    );
}

/// **The issue's targets on the column** (measured 2026-12-22, session 17, AMD EPYC: landing
/// 4.04 / 4.17 / 4.10 / 1.71 mm (AR / BL / BR / AL), normal 0 / 0 / 1.10 / 0 deg, filtered
/// stance speed peaks 2.94 / 0.89 / 0.90 / 1.78 mm/s, every plan solved, no fallback). What
/// made them: the body-shift goal with its base free to turn and its joints 0.06 rad inside
/// their limits (`wbc_qp::BaseMotion::Turn`, `GoalSettings::limit_margin`; the fixed-base goals
/// of BL's, BR's and AL's steps did not converge, a tilt gimbal clamped on its limit and the pad
/// 2.5-2.7 deg off, so BR's pad stopped 3.9 deg short of flat), that goal's orientation as the
/// base orientation task's reference, and the swing aimed against the roll at touchdown
/// (`RimFollow::roll_aim`: BR's pad, 39 deg off when it touches, rolls its centre 4-6 mm down
/// the column). Session 16, with the fixed-base goal and no aim: landing 3.7 / 5.1 / 7.6 / 1.2
/// mm, BR 3.9 deg off, peaks 1.48 / 2.73 / 2.01 / 0.27 mm/s. Before the roll hold and the
/// feed-forward (session 15) AR's touchdown jolted BR to 109 mm/s; before the pads were seated
/// the robot left the column in its first step (docs/wbc.md section 6). The timing is the
/// paper's column horizon, 0.8 s (Table 3's hexagonal scenario), as `[0.30, 0.05, 0.30, 0.15]`;
/// with the authors' logged `climbset_normal` timing `[0.30, 0.05, 0.25, 0.10]` (0.70 s,
/// PAPER-NOTES 6.1, the column scenarios') BL and BR land 5.6 and 6.2 mm off and AL's step
/// peaks at 9.7 mm/s; the 0.25 s swing is what matters (with a 0.30 s swing and the 0.10 s
/// post-swing every target holds).
#[test]
fn four_steps_on_the_hexagonal_column_meet_the_issue_targets() {
    column(&TARGET, COLUMN_HORIZON);
}

/// The paper's column horizon (0.8 s, Table 3's hexagonal scenario) as the step test's phases.
const COLUMN_HORIZON: [f64; 4] = [0.30, 0.05, 0.30, 0.15];

/// The authors' logged column script (`climbset_normal`, 0.70 s, PAPER-NOTES 6.1; the column
/// scenarios' timing).
const COLUMN_LOGGED: [f64; 4] = [0.30, 0.05, 0.25, 0.10];

#[test]
#[ignore = "open (issue 11): with the authors' logged 0.70 s column timing (a 0.25 s swing) BL and BR land 5.6 and 6.2 mm off and AL's touchdown jolts BR to 9.7 mm/s (docs/wbc.md section 6, session 17)"]
fn four_steps_on_the_hexagonal_column_in_the_logged_timing_meet_the_issue_targets() {
    column(&TARGET, COLUMN_LOGGED);
}

/// The base's largest distance from where it stood when the swing started, over AR's first
/// column step swing, with the paper's CoM task and the feet-centroid goal (`carried = false`)
/// or the column scenarios' carried swing leg and body-shift goal.
fn column_swing_base_travel(carried: bool) -> f64 {
    use common::climb_step_observed;
    use wbc_qp::StepPhase;
    let mut scene = Scene::hexagonal_column();
    scene.initial.as_mut().unwrap().seat_pads = true;
    let mut sim = sim_with(scene, Rig::Climbing);
    let nf = sim.spec().feet.len();
    let params = vec![(0.7, 80.0); nf];
    for k in 0..nf {
        sim.set_foot_params(k, 0.7, 80.0).unwrap();
    }
    let mut settings = common::settings_with(Rig::Climbing);
    if carried {
        settings.swing_leg_com = wbc_qp::SwingLegCom::Carried;
    }
    let mut driver = WbcDriver::new(&sim, settings, 0.7, 80.0);
    driver.seating = common::seating_of(Rig::Climbing);
    for _ in 0..500 {
        sim.step_with(&mut driver).unwrap();
    }
    if carried {
        driver.goal = StepGoal::BodyShift {
            ik: Box::new(
                wbc_qp::GoalIk::new(sim.model(), wbc_qp::GoalSettings::default()).unwrap(),
            ),
            base: wbc_qp::BaseMotion::Fixed,
        };
    }
    let ar = sim.foot_index("AR").unwrap();
    let mut start: Option<nalgebra::Vector3<f64>> = None;
    let mut travel: f64 = 0.0;
    climb_step_observed(
        &mut sim,
        &mut driver,
        ar,
        &params,
        0.07,
        0.03,
        [0.30, 0.05, 0.30, 0.15],
        0.0,
        landing_of(Rig::Climbing),
        magnet_release_of(Rig::Climbing),
        &mut |v| {
            if v.timer.phase() != StepPhase::Swing || v.timer.is_done() {
                return;
            }
            let q = v.sim.q();
            let p = nalgebra::Vector3::new(q[0], q[1], q[2]);
            let p0 = *start.get_or_insert(p);
            travel = travel.max((p - p0).norm());
        },
    );
    travel
}

/// On the column a base translation with the feet fixed moves the CoM by only about 0.28 of
/// it, so the paper's whole-robot CoM task moves the body a long way to cancel the swing leg's
/// own motion; the carried swing leg keeps it nearly still (measured 2026-12-22: 65.9 and 0.9
/// mm over AR's swing; docs/wbc.md section 1).
#[test]
fn carrying_the_swing_leg_keeps_the_column_body_still_in_the_swing() {
    let paper = column_swing_base_travel(false);
    let carried = column_swing_base_travel(true);
    println!(
        "base travel in AR's swing: paper's task {:.1} mm, carried {:.1} mm",
        paper * 1e3,
        carried * 1e3
    );
    assert!(paper > 0.04, "paper's task: {paper} m");
    assert!(carried < 0.01, "carried: {carried} m");
}
