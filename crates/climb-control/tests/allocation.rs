//! The controller's tick does not allocate: the hold, the ticks that plan a step (goal IK,
//! planner), the phases, the estimator on a slipping foot and its steady-slide rule.

mod common;

use climb_control::{BodySettings, ClimbSettings, ControllerMode, GoalRule};
use common::{Loop, fill, slope_sim};

#[test]
fn the_counter_counts() {
    let info = allocation_counter::measure(|| {
        std::hint::black_box(vec![1.0f64; 15]);
    });
    assert_eq!(info.count_total, 1);
}

#[test]
fn tick_does_not_allocate() {
    assert_eq!(count_allocations(common::settings()), 0);
}

/// The column scenarios' step goal and CoM task (`GoalRule::BodyShift`,
/// `SwingLegCom::Carried`): their planning ticks do not allocate either.
#[test]
fn tick_does_not_allocate_with_the_body_shift_goal_and_the_carried_leg() {
    count_allocations(ClimbSettings {
        goal_rule: GoalRule::BodyShift,
        ..with_wbc(|ws| wbc_qp::WbcSettings {
            swing_leg_com: wbc_qp::SwingLegCom::Carried,
            ..ws
        })
    });
}

/// `slope-known`'s controller options: the capacity-normalised weights and the rim-following
/// set-down (the rim sampled from the measured pad every swing tick).
#[test]
fn tick_does_not_allocate_with_the_capacity_weights_and_the_rim_following_landing() {
    count_allocations(ClimbSettings {
        landing: Some(wbc_qp::Landing {
            approach_speed: 0.2,
            approach_height: 0.01,
            minimum_jerk: true,
            rim: Some(wbc_qp::RimFollow::new(0.6, [0.02, 0.02])),
            ..wbc_qp::Landing::default()
        }),
        ..with_wbc(|ws| wbc_qp::WbcSettings {
            weights: wbc_qp::QpWeights {
                capacity_normalised: Some(5.0),
                ..ws.weights
            },
            ..ws
        })
    });
}

/// The column scenarios' roll hold at touchdown and swing-task gimbal feed-forward (here on
/// the slope, where the landed pads also meet their panels tilted and roll): the rolling ticks,
/// with the F/T wrench as the controller's known load, do not allocate.
#[test]
fn tick_does_not_allocate_while_the_landed_pad_rolls() {
    let rolling = count_allocations(ClimbSettings {
        roll_yield: Some(wbc_qp::RollYield::default()),
        ..with_wbc(|ws| wbc_qp::WbcSettings {
            swing_gimbal_feedforward: true,
            ..ws
        })
    });
    assert!(rolling > 0, "no tick held a rolling pad");
}

/// The test settings with their whole-body controller's settings edited by `edit`.
fn with_wbc(edit: impl FnOnce(wbc_qp::WbcSettings) -> wbc_qp::WbcSettings) -> ClimbSettings {
    let base = common::settings();
    let BodySettings::Wbc(ws) = base.body else {
        unreachable!("the test settings use the WBC")
    };
    ClimbSettings {
        body: BodySettings::Wbc(edit(ws)),
        ..base
    }
}

/// Counts the allocations of every tick of a three-step climb with `base`'s options (it must
/// be none) and returns how many ticks held a rolling pad ([`climb_control::TickReport::rolling`]).
fn count_allocations(base: ClimbSettings) -> usize {
    // The paper's unknown-slope setting: AR is poor, so it slips and the estimator runs.
    let sim = slope_sim(&[("AR", 0.3, 20.0)]);
    let settings = ClimbSettings {
        mode: ControllerMode::Both,
        initial_hold: 0.1,
        steps: 3,
        ..base
    };
    // faer's matrix product (the whole-body QP's Hessian) allocates a 4 MiB packing buffer
    // once per thread, on the first product of the process's thread (measured: one
    // allocation on the first tick of the first controller, none on the first tick of a
    // second one). Warm the thread with a throwaway controller's first tick; the measured
    // controller's every tick, its first included, is then counted.
    let mut warm = Loop::new(slope_sim(&[]), settings.clone());
    warm.sense_and_control();
    let mut l = Loop::new(sim, settings);
    let ticks = (l.ctl.scripted_duration() / 0.001) as usize + 50;
    let mut allocations = 0;
    let mut planned = 0;
    let mut rolling = 0;
    let mut first = None;
    for i in 0..ticks {
        l.sim.step1().unwrap();
        fill(&l.sim, &mut l.readings);
        let (ctl, readings, commands) = (&mut l.ctl, &l.readings, &mut l.commands);
        let info = allocation_counter::measure(|| {
            ctl.tick(readings, commands).unwrap();
        });
        allocations += info.count_total;
        if info.count_total > 0 && first.is_none() {
            let r = l.ctl.report();
            first = Some((i, r.stage, r.phase));
        }
        planned += usize::from(l.ctl.report().planned);
        rolling += usize::from(l.ctl.report().rolling);
        l.integrate();
    }
    assert_eq!(planned, 3, "the measured ticks include the planning ticks");
    assert_eq!(
        allocations, 0,
        "first allocating tick (index, stage, phase): {first:?}"
    );
    rolling
}
