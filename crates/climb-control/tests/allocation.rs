//! The controller's tick does not allocate: the hold, the ticks that plan a step (goal IK,
//! planner), the phases, the estimator on a slipping foot and its steady-slide rule.

mod common;

use climb_control::{ClimbSettings, ControllerMode};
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
    // The paper's unknown-slope setting: AR is poor, so it slips and the estimator runs.
    let sim = slope_sim(&[("AR", 0.3, 20.0)]);
    let settings = ClimbSettings {
        mode: ControllerMode::Both,
        initial_hold: 0.1,
        steps: 3,
        ..ClimbSettings::default()
    };
    let mut l = Loop::new(sim, settings);
    let ticks = (l.ctl.scripted_duration() / 0.001) as usize + 50;
    let mut allocations = 0;
    let mut planned = 0;
    for _ in 0..ticks {
        l.sim.step1().unwrap();
        fill(&l.sim, &mut l.readings);
        let (ctl, readings, commands) = (&mut l.ctl, &l.readings, &mut l.commands);
        let info = allocation_counter::measure(|| {
            ctl.tick(readings, commands).unwrap();
        });
        allocations += info.count_total;
        planned += usize::from(l.ctl.report().planned);
        l.integrate();
    }
    assert_eq!(planned, 3, "the measured ticks include the planning ticks");
    assert_eq!(allocations, 0);
}
