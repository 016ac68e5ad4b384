//! The replay page in a real browser (issue 14): headless Chromium opens the `replay.html` of a
//! short `climb --quick --replay` run from `file://`, and the test checks that
//! - the page reports no console errors or exceptions and fetches nothing but `file:`,
//!   `blob:` and `data:` URLs;
//! - the scene holds the scene's panels, Magneto's 16 links and 4 pads (`window.replay`);
//! - after seeking to a time when the poor foot (AR) slips, the screenshot is not blank (pixel
//!   variance) and the pixels at AR's pad are the slipping colour, while the pads in stance
//!   are not;
//! - play advances the time.
//!
//! Chromium is driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`, file
//! descriptors 3 and 4, set up by `sh`), so the test needs no crate beyond the bench's own.
//! The screenshot's pixels are decoded by the browser itself (the PNG is drawn on a 2-D
//! canvas) and analysed here. Without Chromium the test prints why and passes, unless
//! `SLIP_BENCH_BROWSER=require` (set by `.ci/run`, which installs Debian's `chromium`).
//! `CHROMIUM=/path` picks the browser. The screenshots are kept in `CARGO_TARGET_TMPDIR`;
//! `default_run_screenshot` runs the same checks on the default run (`climb --replay`, eight
//! steps, four controllers) and with `CLIMB_BLESS=1` writes its screenshot to
//! `docs/replay.png`.

mod replay_support;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use replay_support::{asset, bench, quick_run_with_replay};
use serde_json::{Value, json};

const WIDTH: u32 = 1400;
const HEIGHT: u32 = 900;

/// The Chromium binary, if any.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in ["chromium", "chromium-browser", "google-chrome", "chrome"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Chromium, or a skip (a failure with `SLIP_BENCH_BROWSER=require`).
fn chromium_or_skip(test: &str) -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        let msg = format!(
            "{test}: SKIPPED, no Chromium (install Debian's `chromium`, or set CHROMIUM=/path; \
             .ci/run installs it)"
        );
        assert!(
            std::env::var("SLIP_BENCH_BROWSER").as_deref() != Ok("require"),
            "{msg}, and SLIP_BENCH_BROWSER=require"
        );
        eprintln!("{msg}");
    }
    found
}

/// A headless Chromium driven over `--remote-debugging-pipe`.
struct Browser {
    child: Child,
    to_browser: ChildStdin,
    from_browser: Receiver<Value>,
    next_id: u64,
    session: Option<String>,
    /// Events received so far (console calls, exceptions, log entries, requests).
    events: Vec<Value>,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn launch(exe: &Path) -> Self {
        let profile = tempfile::tempdir().expect("a profile directory");
        let log = std::fs::File::create(
            Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay-chromium.log"),
        )
        .expect("the browser log");
        // fd 3: the browser reads commands (our stdin pipe); fd 4: it writes replies (our
        // stdout pipe).
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(r#"exec "$0" "$@" 3<&0 4>&1 0</dev/null 1>&2"#)
            .arg(exe)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--enable-unsafe-swiftshader",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                "--force-device-scale-factor=1",
                &format!("--window-size={WIDTH},{HEIGHT}"),
                &format!("--user-data-dir={}", profile.path().display()),
                "--remote-debugging-pipe",
                "about:blank",
            ])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(log))
            .spawn()
            .expect("Chromium starts");
        let to_browser = child.stdin.take().expect("stdin");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            let mut buf = Vec::new();
            while let Ok(n) = r.read_until(0, &mut buf) {
                if n == 0 {
                    break;
                }
                if buf.last() == Some(&0) {
                    buf.pop();
                }
                if let Ok(v) = serde_json::from_slice::<Value>(&buf) {
                    if tx.send(v).is_err() {
                        break;
                    }
                }
                buf.clear();
            }
        });
        Self {
            child,
            to_browser,
            from_browser: rx,
            next_id: 1,
            session: None,
            events: Vec::new(),
            _profile: profile,
        }
    }

    /// Sends `method` and waits for its reply (60 s), keeping the events that arrive.
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        let mut bytes = serde_json::to_vec(&msg).expect("JSON");
        bytes.push(0);
        self.to_browser
            .write_all(&bytes)
            .and_then(|()| self.to_browser.flush())
            .expect("the browser reads its pipe");
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.from_browser.recv_timeout(left) {
                Ok(v) if v["id"] == json!(id) => {
                    assert!(v.get("error").is_none(), "{method} failed: {}", v["error"]);
                    return v["result"].clone();
                }
                Ok(v) => self.events.push(v),
                Err(RecvTimeoutError::Timeout) => panic!("{method}: no reply in 60 s"),
                Err(RecvTimeoutError::Disconnected) => panic!("{method}: the browser exited"),
            }
        }
    }

    /// Evaluates `expr` in the page (awaiting a promise) and returns its value.
    fn eval(&mut self, expr: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
        );
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expr}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    /// Opens `url` in a new page with the console, log and network reported.
    fn open(&mut self, url: &str) {
        let target = self.call("Target.createTarget", json!({"url": "about:blank"}));
        let attached = self.call(
            "Target.attachToTarget",
            json!({"targetId": target["targetId"], "flatten": true}),
        );
        self.session = Some(
            attached["sessionId"]
                .as_str()
                .expect("a session")
                .to_string(),
        );
        for domain in [
            "Runtime.enable",
            "Log.enable",
            "Page.enable",
            "Network.enable",
        ] {
            self.call(domain, json!({}));
        }
        self.call(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": false}),
        );
        self.call("Page.navigate", json!({"url": url}));
    }

    /// Drains the events that arrived without a call.
    fn drain(&mut self) {
        while let Ok(v) = self.from_browser.try_recv() {
            self.events.push(v);
        }
    }

    /// Console errors, exceptions and error log entries so far.
    fn errors(&mut self) -> Vec<String> {
        self.drain();
        self.events
            .iter()
            .filter_map(|e| match e["method"].as_str()? {
                "Runtime.consoleAPICalled"
                    if matches!(e["params"]["type"].as_str(), Some("error" | "assert")) =>
                {
                    Some(format!("console.error: {}", e["params"]["args"]))
                }
                "Runtime.exceptionThrown" => {
                    Some(format!("exception: {}", e["params"]["exceptionDetails"]))
                }
                "Log.entryAdded" if e["params"]["entry"]["level"] == "error" => {
                    Some(format!("log: {}", e["params"]["entry"]))
                }
                _ => None,
            })
            .collect()
    }

    /// URLs the page requested.
    fn requests(&mut self) -> Vec<String> {
        self.drain();
        self.events
            .iter()
            .filter(|e| e["method"] == "Network.requestWillBeSent")
            .filter_map(|e| e["params"]["request"]["url"].as_str().map(String::from))
            .collect()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in s.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' | b'\n' | b'\r' => continue,
            _ => panic!("not base64: {c}"),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

/// An RGBA screenshot.
struct Image {
    w: usize,
    h: usize,
    rgba: Vec<u8>,
}

impl Image {
    fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 4 * (y * self.w + x);
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }

    /// Standard deviation of the luminance over the rectangle, in 0..255.
    fn luminance_std(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let (mut s, mut s2, mut n) = (0.0, 0.0, 0.0);
        for y in y0..y1 {
            for x in x0..x1 {
                let [r, g, b] = self.px(x, y);
                let l = 0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b);
                s += l;
                s2 += l * l;
                n += 1.0;
            }
        }
        (s2 / n - (s / n).powi(2)).max(0.0).sqrt()
    }

    /// Of the pixels inside `rim` (a convex outline, page px) shrunk by `shrink` about
    /// its centroid: how many, and the fraction whose channels are all within `tol` of `rgb`.
    fn fraction_in(&self, rim: &[(f64, f64)], shrink: f64, rgb: [u8; 3], tol: u8) -> (f64, usize) {
        let n = rim.len() as f64;
        let (cx, cy) = rim
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
        let poly: Vec<(f64, f64)> = rim
            .iter()
            .map(|p| (cx + shrink * (p.0 - cx), cy + shrink * (p.1 - cy)))
            .collect();
        let inside = |x: f64, y: f64| {
            // Even-odd rule.
            let mut c = false;
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                    c = !c;
                }
            }
            c
        };
        let (x0, x1) = poly
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.0), h.max(p.0)));
        let (y0, y1) = poly
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p.1), h.max(p.1)));
        let (mut hit, mut count) = (0usize, 0usize);
        for y in (y0.floor().max(0.0) as usize)..=(y1.ceil() as usize).min(self.h - 1) {
            for x in (x0.floor().max(0.0) as usize)..=(x1.ceil() as usize).min(self.w - 1) {
                if !inside(x as f64 + 0.5, y as f64 + 0.5) {
                    continue;
                }
                count += 1;
                let p = self.px(x, y);
                if (0..3).all(|k| p[k].abs_diff(rgb[k]) <= tol) {
                    hit += 1;
                }
            }
        }
        (
            if count == 0 {
                0.0
            } else {
                hit as f64 / count as f64
            },
            count,
        )
    }
}

fn rim(pad: &Value) -> Vec<(f64, f64)> {
    pad["rim"]
        .as_array()
        .expect("the pad's rim")
        .iter()
        .map(|p| (p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
        .collect()
}

fn hex(c: &Value) -> [u8; 3] {
    let s = c.as_str().expect("a colour").trim_start_matches('#');
    let v = u32::from_str_radix(s, 16).expect("hex colour");
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// A screenshot of the page, decoded by the browser: the PNG (also written to `png_out`) is
/// drawn on a 2-D canvas and its pixels read back.
fn screenshot(b: &mut Browser, png_out: &Path) -> Image {
    let shot = b.call("Page.captureScreenshot", json!({"format": "png"}));
    let data = shot["data"].as_str().expect("PNG data").to_string();
    std::fs::write(png_out, base64_decode(&data)).expect("the screenshot is written");
    let v = b.eval(&format!(
        r#"(async () => {{
            const img = new Image();
            img.src = 'data:image/png;base64,{data}';
            await img.decode();
            const c = document.createElement('canvas');
            c.width = img.naturalWidth; c.height = img.naturalHeight;
            const ctx = c.getContext('2d');
            ctx.drawImage(img, 0, 0);
            const d = ctx.getImageData(0, 0, c.width, c.height).data;
            let s = '';
            for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
            return {{ w: c.width, h: c.height, rgba: btoa(s) }};
        }})()"#
    ));
    let img = Image {
        w: v["w"].as_u64().expect("width") as usize,
        h: v["h"].as_u64().expect("height") as usize,
        rgba: base64_decode(v["rgba"].as_str().expect("pixels")),
    };
    assert_eq!(img.rgba.len(), 4 * img.w * img.h);
    img
}

/// A time in the middle of the longest slip of `foot` in `run/replay.csv`.
fn slip_time(run: &Path, foot: &str) -> f64 {
    let mut r = csv::Reader::from_path(run.join("replay.csv")).expect("replay.csv");
    let h = r.headers().expect("header").clone();
    let col = |name: &str| h.iter().position(|x| x == name).expect("column");
    let (ct, cs) = (col("t_s"), col(&format!("{foot}_state")));
    let rows: Vec<(f64, bool)> = r
        .records()
        .map(|x| {
            let x = x.expect("row");
            (x[ct].parse().expect("t"), &x[cs] == "slipping")
        })
        .collect();
    let (mut best, mut start) = ((0, 0), None);
    for (i, &(_, s)) in rows.iter().chain([(0.0, false)].iter()).enumerate() {
        match (s, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                if i - a > best.1 - best.0 {
                    best = (a, i);
                }
                start = None;
            }
            _ => {}
        }
    }
    assert!(best.1 > best.0, "{foot} never slips in {}", run.display());
    rows[(best.0 + best.1) / 2].0
}

/// Opens `page`, waits for `window.replay`, checks the counts, seeks to a slip of the poor
/// foot of the first run and checks the screenshot (written to `png`).
fn check_page(exe: &Path, page: &Path, first_run: &Path, png: &Path) {
    let expected_panels = climb_sim::Scene::from_json_file(asset("assets/scenes/slope.json"))
        .expect("scene")
        .panels
        .len();
    let mut b = Browser::launch(exe);
    let url = format!(
        "file://{}",
        page.canonicalize().expect("page path").display()
    );
    b.open(&url);
    let deadline = Instant::now() + Duration::from_secs(90);
    loop {
        let ready = b.eval("Boolean(window.replay && window.replay.ready)");
        if ready == json!(true) {
            break;
        }
        let errors = b.errors();
        assert!(errors.is_empty(), "the page failed to load: {errors:?}");
        assert!(
            Instant::now() < deadline,
            "window.replay not ready after 90 s"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let info = b.eval(
        "({counts: replay.counts, runs: replay.controllers.map((_, k) => replay.countsOf(k)), \
          colors: replay.colors, poor: replay.poorFoot, controllers: replay.controllers, \
          three: replay.threeRevision, duration: replay.duration})",
    );
    assert_eq!(info["three"], "185");
    assert_eq!(info["poor"], "AR");
    assert_eq!(
        info["controllers"],
        json!(["none", "estimation", "weights", "both"])
    );
    for c in std::iter::once(&info["counts"]).chain(info["runs"].as_array().expect("runs")) {
        assert_eq!(c["panels"], json!(expected_panels), "{c}");
        assert_eq!(c["links"], json!(16), "{c}");
        assert_eq!(c["pads"], json!(4), "{c}");
    }
    // Seek to the middle of the poor foot's longest slip in the first run (`none`).
    let t = slip_time(first_run, "AR");
    let st = b.eval(&format!(
        "(async () => {{ const s = replay.seek({t}); \
           await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))); \
           return {{ state: s, pads: Object.fromEntries(replay.feet.map((f) => [f, replay.padScreen(f)])) }}; }})()"
    ));
    assert_eq!(st["state"]["controller"], "none");
    assert_eq!(
        st["state"]["feet"]["AR"]["state"], "slipping",
        "{}",
        st["state"]
    );
    let img = screenshot(&mut b, png);
    assert_eq!((img.w, img.h), (WIDTH as usize, HEIGHT as usize));
    // Not blank: the 3-D view (left of the side panel, above the timeline) varies.
    let view = b.eval(
        "(() => { const r = document.getElementById('canvas').getBoundingClientRect(); \
           return [r.left, r.top, r.right, r.bottom]; })()",
    );
    let v: Vec<usize> = view
        .as_array()
        .expect("rect")
        .iter()
        .map(|x| x.as_f64().expect("px") as usize)
        .collect();
    let std = img.luminance_std(v[0], v[1], v[2].min(img.w), v[3].min(img.h));
    assert!(
        std > 8.0,
        "the 3-D view is (nearly) uniform: luminance std {std:.2}"
    );
    let slipping = hex(&info["colors"]["slipping"]);
    let stance = hex(&info["colors"]["stance"]);
    let ar = &st["pads"]["AR"];
    let (x, y, r) = (
        ar["x"].as_f64().expect("x"),
        ar["y"].as_f64().expect("y"),
        ar["r"].as_f64().expect("r"),
    );
    assert!(
        x > v[0] as f64 && x < v[2] as f64 && y > v[1] as f64 && y < v[3] as f64,
        "AR's pad projects outside the view: {ar}"
    );
    assert!(r >= 3.0, "AR's pad is too small on screen to check: {ar}");
    // The pad's disk, less its anti-aliased edge; parts of it are hidden by its own rod and
    // force arrow, so a fraction of it, not all, shows the state colour.
    let (hit, n) = img.fraction_in(&rim(ar), 0.85, slipping, 24);
    assert!(
        n >= 50 && hit >= 0.25,
        "only {:.0} % of {n} pixels of AR's pad {ar} are the slipping colour {slipping:?}",
        100.0 * hit
    );
    eprintln!(
        "AR's pad: {:.0} % of {n} pixels slipping-coloured",
        100.0 * hit
    );
    // The colour follows the state: the pads in stance at this time are not slipping-coloured.
    for (foot, s) in st["state"]["feet"].as_object().expect("feet") {
        if s["state"] == "stance" {
            let p = &st["pads"][foot];
            let (bad, m) = img.fraction_in(&rim(p), 0.85, slipping, 24);
            let (good, _) = img.fraction_in(&rim(p), 0.85, stance, 24);
            eprintln!(
                "{foot} (stance): {:.0} % stance-, {:.0} % slipping-coloured of {m}",
                100.0 * good,
                100.0 * bad
            );
            assert!(
                bad < 0.02 && good >= 0.25,
                "{foot} in stance: {bad} slipping, {good} of {m} stance"
            );
        }
    }
    // Play at 4x advances the time, pause stops it. Polled: a loaded machine (two browsers and
    // a build) can hold back the page's animation frames for well over the 600 ms that an
    // idle one needs.
    let t0 = b.eval("(replay.seek(0), replay.setSpeed(4), replay.play(), replay.state().t)");
    let t0 = t0.as_f64().expect("t");
    let start = Instant::now();
    let mut t1 = t0;
    while t1 <= t0 && start.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(200));
        t1 = b.eval("replay.state().t").as_f64().expect("t");
    }
    b.eval("(replay.pause(), true)");
    assert!(t1 > t0, "play did not advance in 20 s: {t0} -> {t1}");
    // The side-by-side layout renders every run.
    b.eval("(replay.setLayout('grid'), true)");
    let errors = b.errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
    assert_eq!(b.eval("replay.errors.length"), json!(0));
    let foreign: Vec<String> = b
        .requests()
        .into_iter()
        .filter(|u| !(u.starts_with("file:") || u.starts_with("blob:") || u.starts_with("data:")))
        .collect();
    assert!(foreign.is_empty(), "the page fetched {foreign:?}");
}

#[test]
fn replay_page_in_headless_chromium() {
    let Some(exe) = chromium_or_skip("replay_page_in_headless_chromium") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let page = quick_run_with_replay(dir.path());
    let png = Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay-quick.png");
    check_page(&exe, &page, &dir.path().join("none"), &png);
    eprintln!("screenshot: {}", png.display());
}

/// The default run (`slip-bench climb --replay`: slope-unknown, eight steps, four
/// controllers), checked like the quick one, its screenshot kept in `docs/replay.png`.
/// The issue's test proper: the default run (`climb --replay`, eight steps, four controllers)
/// opened in Chromium, with every check of `check_page`. About 10 s in a debug build today,
/// because every run ends at its contact loss; runs that climb all eight steps take longer.
/// The screenshot goes to `CARGO_TARGET_TMPDIR`; with `CLIMB_BLESS=1` it replaces
/// `docs/replay.png` (the README's picture).
#[test]
fn default_run_screenshot() {
    let Some(exe) = chromium_or_skip("default_run_screenshot") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let out = bench()
        .args(["climb", "--replay", "--out"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    let page = dir.path().join("replay.html");
    let size = std::fs::metadata(&page).expect("the page").len();
    eprintln!("default run's replay.html: {size} bytes");
    let shot = if std::env::var_os("CLIMB_BLESS").is_some_and(|v| v == "1") {
        asset("docs/replay.png")
    } else {
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("default-run-replay.png")
    };
    check_page(&exe, &page, &dir.path().join("none"), &shot);
}
