//! Runs `examples/plan_step.rs` (its `run`, the whole of its `main`) and checks what it prints
//! against the properties of a plan: solved, the CoM starts at `p_a` and ends at rest at `p_b`,
//! `beta = alpha / gamma`, a unit `d`, every margin of a solved plan non-negative, no force for
//! the swing foot in the swing phase.
#![allow(missing_docs)]

#[allow(dead_code)]
#[path = "../examples/plan_step.rs"]
mod plan_step;

use centroidal_planner::StepProblem;

fn field<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(": ")))
        .unwrap_or_else(|| panic!("no `{key}` in:\n{text}"))
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect()
}

#[test]
fn plan_step_on_the_paper_steps() {
    for step in ["flat_slope_BR", "hexagonal_AR"] {
        let path = format!(
            "{}/../../assets/steps/{step}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let problem = StepProblem::from_file(&path).unwrap();
        let mut out = Vec::new();
        plan_step::run(&path, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(field(&text, "status"), "solved", "{text}");
        assert_eq!(field(&text, "feet"), "4");
        let swing = field(&text, "swing foot").to_owned();
        assert_eq!(swing, problem.feet[problem.swing_foot].name);
        let alpha = numbers(field(&text, "alpha"))[0];
        let beta = numbers(field(&text, "beta"))[0];
        let gamma = numbers(field(&text, "gamma"))[0];
        assert!(
            alpha > 0.0 && beta < 0.0,
            "{step}: the paper's moving steps"
        );
        assert!(
            (beta * gamma - alpha).abs() < 1e-5,
            "{step}: alpha = gamma beta"
        );
        let d = numbers(field(&text, "d"));
        assert!((d.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() < 1e-5);
        let end = numbers(field(&text, "end time"))[0];
        assert!((end - problem.durations.total()).abs() < 1e-6);
        let com: Vec<Vec<f64>> = text
            .lines()
            .filter(|l| l.starts_with("com at "))
            .map(|l| numbers(l.split_once(": ").unwrap().1))
            .collect();
        assert_eq!(com.len(), 3);
        for i in 0..3 {
            assert!(
                (com[0][i] - problem.com_initial[i]).abs() < 1e-6,
                "{step} start"
            );
            assert!(
                (com[2][i] - problem.com_goal[i]).abs() < 1e-6,
                "{step} goal"
            );
            assert!(com[2][3 + i].abs() < 1e-6, "{step}: at rest at the end");
        }
        assert!(text.contains("phase swing") || text.contains("phase post_swing"));
        let feet: Vec<&str> = text.lines().filter(|l| l.starts_with("foot ")).collect();
        assert_eq!(feet.len(), 4);
        for l in feet {
            // pre-swing, swing, post-swing: a number or `none`.
            let margins: Vec<Option<f64>> = l
                .split("margins ")
                .nth(1)
                .unwrap()
                .split_whitespace()
                .map(|w| w.parse().ok())
                .collect();
            assert_eq!(margins.len(), 3, "{l}");
            // The QP constrains swing and post-swing (the pre-swing piece is only reported:
            // docs/planner.md, section 4).
            for m in margins[1..].iter().flatten() {
                assert!(*m >= -1e-9, "{step}: {l}");
            }
            assert!(
                margins[2].is_some(),
                "every foot is in contact after the swing: {l}"
            );
            if l.starts_with(&format!("foot {swing}:")) {
                assert!(l.contains("force mid-swing none"), "{l}");
                assert!(
                    margins[1].is_none(),
                    "no swing margin for the swing foot: {l}"
                );
            } else {
                assert!(!l.contains("none"), "{l}");
            }
        }
    }
}

#[test]
fn plan_step_names_a_missing_file() {
    let mut out = Vec::new();
    let e = plan_step::run("no/such/step.json", &mut out).unwrap_err();
    assert!(e.to_string().contains("no/such/step.json"), "{e}");
}
