//! Acceptance policy (authors' rules): consistency window, bounds, significance, re-plan.

use contact_estimator::{
    AcceptanceGate, AcceptanceSettings, ContactParameters, Decision, ReplanRule,
};

fn p(mu: f64, f_m: f64) -> ContactParameters {
    ContactParameters { mu, f_m }
}

#[test]
fn needs_consistent_history_then_accepts_with_replan() {
    let mut g = AcceptanceGate::try_new(AcceptanceSettings::default()).unwrap();
    let mut assumed = p(0.5, 50.0);
    // 10 consecutive changes < 0.01 need 11 estimates.
    for i in 0..10 {
        let d = g.evaluate(p(0.3 + 0.001 * i as f64, 20.0), &mut assumed);
        assert_eq!(d, Decision::NotConsistent, "estimate {i}");
    }
    let d = g.evaluate(p(0.31, 20.0), &mut assumed);
    assert_eq!(
        d,
        Decision::Accepted {
            parameters: p(0.31, 20.0),
            replan: true
        }
    );
    assert_eq!(assumed, p(0.31, 20.0));
    // Now close to the assumed values: nothing to write.
    assert_eq!(
        g.evaluate(p(0.312, 22.0), &mut assumed),
        Decision::NoSignificantChange
    );
    // A jump breaks consistency for 10 more updates.
    assert_eq!(
        g.evaluate(p(0.4, 22.0), &mut assumed),
        Decision::NotConsistent
    );
    for _ in 0..9 {
        assert_eq!(
            g.evaluate(p(0.4, 22.0), &mut assumed),
            Decision::NotConsistent
        );
    }
    // dmu = 0.09 < 0.1: accepted without re-plan.
    assert_eq!(
        g.evaluate(p(0.4, 22.0), &mut assumed),
        Decision::Accepted {
            parameters: p(0.4, 22.0),
            replan: false
        }
    );
}

#[test]
fn rejects_out_of_range_and_applies_replan_rule() {
    let settings = AcceptanceSettings {
        consistency_updates: 1,
        ..Default::default()
    };
    let mut g = AcceptanceGate::try_new(settings).unwrap();
    let mut assumed = p(0.5, 50.0);
    g.evaluate(p(0.8, 50.0), &mut assumed);
    assert_eq!(
        g.evaluate(p(0.8, 50.0), &mut assumed),
        Decision::OutOfRange { mu: 0.8 }
    );
    g.evaluate(p(0.05, 50.0), &mut assumed);
    assert_eq!(
        g.evaluate(p(0.05, 50.0), &mut assumed),
        Decision::OutOfRange { mu: 0.05 }
    );
    assert_eq!(assumed, p(0.5, 50.0));
    // Big mu change, small f_m change: "both" rule does not re-plan, "either" does.
    let mut a1 = p(0.5, 50.0);
    let mut g1 = AcceptanceGate::try_new(settings).unwrap();
    g1.evaluate(p(0.3, 45.0), &mut a1);
    assert_eq!(
        g1.evaluate(p(0.3, 45.0), &mut a1),
        Decision::Accepted {
            parameters: p(0.3, 45.0),
            replan: false
        }
    );
    let mut a2 = p(0.5, 50.0);
    let mut g2 = AcceptanceGate::try_new(AcceptanceSettings {
        replan_rule: ReplanRule::Either,
        ..settings
    })
    .unwrap();
    g2.evaluate(p(0.3, 45.0), &mut a2);
    assert_eq!(
        g2.evaluate(p(0.3, 45.0), &mut a2),
        Decision::Accepted {
            parameters: p(0.3, 45.0),
            replan: true
        }
    );
    // Reset forgets the history.
    g2.reset();
    assert_eq!(g2.evaluate(p(0.3, 45.0), &mut a2), Decision::NotConsistent);
}
