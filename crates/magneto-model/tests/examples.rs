//! Runs `examples/model_tour.rs` (its `run`, the whole of its `main`) and checks what it
//! prints: the tour keeps working, through the public API only.
#![allow(missing_docs)]

#[allow(dead_code)]
#[path = "../examples/model_tour.rs"]
mod model_tour;

/// The value after `key: ` in the tour's output.
fn field<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(": ")))
        .unwrap_or_else(|| panic!("no `{key}` in:\n{text}"))
}

fn number(text: &str, key: &str) -> f64 {
    let v = field(text, key);
    v.split_whitespace().next().unwrap().parse().unwrap()
}

fn tour(path: &str) -> String {
    let mut out = Vec::new();
    model_tour::run(path, &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

#[test]
fn model_tour_on_magneto() {
    let text = tour(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/magneto.urdf"
    ));
    assert_eq!(field(&text, "robot"), "magneto");
    assert_eq!(field(&text, "nq nv"), "31 30");
    assert_eq!(
        field(&text, "load warnings"),
        "0",
        "our asset loads cleanly"
    );
    let mass = number(&text, "mass");
    assert!((mass - 6.179).abs() < 1e-3, "{mass}");
    assert_eq!(field(&text, "base position"), "0.1000 0.0000 0.3000");
    // Four feet, at distinct places within a metre of the base.
    let feet: Vec<&str> = text.lines().filter(|l| l.starts_with("foot ")).collect();
    assert_eq!(feet.len(), 4, "{text}");
    for l in &feet {
        let p: Vec<f64> = l
            .split(": ")
            .nth(1)
            .unwrap()
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let d = ((p[0] - 0.1).powi(2) + p[1].powi(2) + (p[2] - 0.3).powi(2)).sqrt();
        assert!(d > 0.05 && d < 1.0, "{l}");
    }
    // First-order finite difference with h = 1e-6: error O(h).
    assert!(
        number(&text, "jacobian vs finite difference") < 1e-5,
        "{text}"
    );
    assert!(number(&text, "M symmetric") < 1e-12, "{text}");
    assert!((number(&text, "M[0][0] (total mass)") - mass).abs() < 1e-6);
    assert!(
        number(&text, "aba residual |M ddq + nle - tau|") < 1e-9,
        "{text}"
    );
    assert_eq!(field(&text, "random q within limits"), "true");
}

#[test]
fn model_tour_reports_a_missing_file_by_name() {
    let mut out = Vec::new();
    let e = model_tour::run("no/such/robot.urdf", &mut out).unwrap_err();
    assert!(e.to_string().contains("no/such/robot.urdf"), "{e}");
}
