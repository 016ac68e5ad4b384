//! Assembles the replay page: one HTML file with the data, three.js and the page's script and
//! style inline, nothing fetched.
//!
//! The vendored three.js modules (`crates/slip-bench/vendor/three/`, MIT) sit unmodified in
//! `<script type="text/plain">` elements; the page's module script turns them into `blob:`
//! modules (rewriting their import specifiers to those blob URLs) and imports them, which
//! works from `file://`. The data is one `<script type="application/json">` element.

use anyhow::bail;

use super::document::ReplayDoc;

/// The vendored three.js version.
pub const THREE_VERSION: &str = "0.185.0";

const TEMPLATE: &str = include_str!("page/page.html");
const CSS: &str = include_str!("page/replay.css");
const APP: &str = include_str!("page/replay.js");
const THREE_CORE: &str = include_str!("../../vendor/three/three.core.min.js");
const THREE_MODULE: &str = include_str!("../../vendor/three/three.module.min.js");
const THREE_ORBIT: &str = include_str!("../../vendor/three/OrbitControls.js");

/// Whether `text` can sit inside a `<script>` element unchanged: no `</script` and no `<!--`
/// (which would end the element or switch the parser into its escaped states).
fn script_safe(text: &str) -> bool {
    let lower = text.to_ascii_lowercase();
    !lower.contains("</script") && !lower.contains("<!--")
}

/// Escapes text for an HTML text node or attribute.
fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The JSON of `doc`, safe inside a `<script>` element: every `<` (only possible inside
/// strings) is written as `\u003c`.
///
/// # Errors
/// Serialisation errors (none expected: the document has no maps with non-string keys).
pub fn data_json(doc: &ReplayDoc) -> anyhow::Result<String> {
    Ok(serde_json::to_string(doc)?.replace('<', "\\u003c"))
}

/// The page of `doc`.
///
/// # Errors
/// An embedded source would break out of its `<script>` element (a vendored file updated
/// without checking), or the data does not serialise.
pub fn page(doc: &ReplayDoc) -> anyhow::Result<String> {
    let data = data_json(doc)?;
    let parts: [(&str, &str, bool); 8] = [
        ("@THREE_VERSION@", THREE_VERSION, false),
        ("@TITLE@", &doc.title, false),
        ("@CSS@", CSS, true),
        ("@DATA@", &data, true),
        ("@THREE_CORE@", THREE_CORE, true),
        ("@THREE_MODULE@", THREE_MODULE, true),
        ("@THREE_ORBIT@", THREE_ORBIT, true),
        ("@APP@", APP, true),
    ];
    let mut out = String::with_capacity(
        TEMPLATE.len() + parts.iter().map(|(_, v, _)| v.len()).sum::<usize>() + 64,
    );
    let mut rest = TEMPLATE;
    for (marker, value, raw) in parts {
        let Some((head, tail)) = rest.split_once(marker) else {
            bail!("the replay template has no {marker} after the previous marker");
        };
        out.push_str(head);
        if raw {
            if !script_safe(value) {
                bail!("the replay's {marker} text contains `</script` or `<!--`");
            }
            out.push_str(value);
        } else {
            out.push_str(&escape_html(value));
        }
        rest = tail;
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vendored_sources_fit_in_script_elements() {
        for (name, text) in [
            ("three.core.min.js", THREE_CORE),
            ("three.module.min.js", THREE_MODULE),
            ("OrbitControls.js", THREE_ORBIT),
            ("replay.js", APP),
            ("replay.css", CSS),
        ] {
            assert!(script_safe(text), "{name}");
        }
        // The import specifiers the page rewrites are there.
        assert!(THREE_MODULE.contains("\"./three.core.min.js\""));
        assert!(THREE_ORBIT.contains("'three'"));
        // The vendored core is the version the page states.
        assert!(THREE_CORE.contains(&format!("const t=\"{}\"", &THREE_VERSION[2..5])));
    }

    #[test]
    fn unsafe_text_is_detected() {
        assert!(!script_safe("a</SCRIPT>b"));
        assert!(!script_safe("x <!-- y"));
        assert!(script_safe("a < b && c > d"));
        assert_eq!(escape_html("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}
