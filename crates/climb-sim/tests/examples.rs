//! Runs `examples/slope_hold.rs` (its `run`, the whole of its `main`) and checks what it
//! prints: feet in contact from the start, the nominal hold does not drift, the weak foot
//! slides while the others hold.
#![allow(missing_docs)]

#[allow(dead_code)]
#[path = "../examples/slope_hold.rs"]
mod slope_hold;

/// `(foot, drift m, in contact)` of each foot line of `case`.
fn feet(text: &str, case: &str) -> Vec<(String, f64, bool)> {
    text.lines()
        .filter_map(|l| l.strip_prefix(&format!("{case}: foot ")))
        .map(|rest| {
            let (name, rest) = rest.split_once(": drift ").unwrap();
            let (drift, rest) = rest.split_once(" m, since t = 0 ").unwrap();
            let rest = rest.split_once(" m, in contact ").unwrap().1;
            let contact = rest.split(',').next().unwrap();
            (
                name.to_owned(),
                drift.parse().unwrap(),
                contact.parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn slope_hold_holds_and_the_weak_foot_slides() {
    let mut out = Vec::new();
    slope_hold::run(500, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    for case in ["nominal", "weak AR"] {
        assert!(
            text.contains(&format!("{case}: feet in contact at t = 0: 4")),
            "{text}"
        );
        assert!(text.contains(&format!("{case}: time: 0.500 s")), "{text}");
    }
    let nominal = feet(&text, "nominal");
    assert_eq!(nominal.len(), 4, "{text}");
    for (name, drift, contact) in &nominal {
        // Magnets on, mu 0.5: once settled, every pad sticks.
        assert!(
            *contact && *drift < 1e-6,
            "nominal {name}: {drift} {contact}"
        );
    }
    let weak = feet(&text, "weak AR");
    let ar = weak.iter().find(|f| f.0 == "AR").unwrap();
    let worst_other = weak
        .iter()
        .filter(|f| f.0 != "AR")
        .map(|f| f.1)
        .fold(0.0, f64::max);
    assert!(ar.1 > 10.0 * worst_other.max(1e-4), "{text}");
}
