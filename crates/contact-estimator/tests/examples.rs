//! Runs `examples/slip_event.rs` (its `run`, the whole of its `main`) and checks what it
//! prints: the slip is detected within the debounce of its start and its end, the foot that
//! stands still never slips, and on this noise-free slip law both estimators recover the truth.
#![allow(missing_docs)]

#[allow(dead_code)]
#[path = "../examples/slip_event.rs"]
mod slip_event;

fn field<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(": ")))
        .unwrap_or_else(|| panic!("no `{key}` in:\n{text}"))
}

/// `(mu, f_m)` from `mu X f_m Y N`.
fn params(s: &str) -> (f64, f64) {
    let w: Vec<&str> = s.split_whitespace().collect();
    assert_eq!((w[0], w[2]), ("mu", "f_m"), "{s}");
    (w[1].parse().unwrap(), w[3].parse().unwrap())
}

#[test]
fn slip_event_is_detected_and_estimated() {
    let mut out = Vec::new();
    slip_event::run(&mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let onset: usize = field(&text, "AR slip onset tick").parse().unwrap();
    let end: usize = field(&text, "AR slip end tick").parse().unwrap();
    // Detection lags by the velocity filter and the debounce only (a few ticks).
    assert!(
        onset > slip_event::SLIDE_START && onset <= slip_event::SLIDE_START + 20,
        "{text}"
    );
    assert!(
        end > slip_event::SLIDE_END && end <= slip_event::SLIDE_END + 30,
        "{text}"
    );
    assert_eq!(field(&text, "AL slipped"), "false");
    let alpha: f64 = field(&text, "AR max alpha_s").parse().unwrap();
    assert!(alpha > 1.0, "{text}");
    let updates: usize = field(&text, "AR kalman updates").parse().unwrap();
    assert!(updates > 200, "{text}");
    let (mu, f_m) = (slip_event::MU, slip_event::F_M);
    for (key, tol) in [
        ("AR least-squares estimate", 1e-4),
        ("AR kalman estimate", 1e-3),
        ("AR assumed after the event", 1e-2),
    ] {
        let (m, f) = params(field(&text, key));
        assert!(
            (m - mu).abs() <= tol * mu && (f - f_m).abs() <= tol * f_m,
            "{key}: {m} {f}"
        );
    }
}
