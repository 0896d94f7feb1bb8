//! The HTML of a report: escaping, tables, embedded pictures and the page around them.
//!
//! Everything is inline (CSS, PNGs as base64 data URIs, SVG charts), so the file opens in
//! any browser without a network or the files beside it.

use std::fmt::Write;
use std::path::Path;

use base64::Engine;
use serde_json::Value;

/// The PNG file signature.
const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;\
margin:0 auto;max-width:1100px;padding:1em 2em;color:#1d232a;line-height:1.45}\
h1{font-size:1.6em;border-bottom:2px solid #2a6f97;padding-bottom:.2em}\
h2{font-size:1.3em;margin-top:1.6em;color:#2a6f97;border-bottom:1px solid #ccd}\
h3{font-size:1.05em;margin-top:1.2em}\
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.9em}\
th,td{border:1px solid #c8ccd4;padding:.2em .55em;text-align:left;vertical-align:top}\
th{background:#eef2f6}td.num{text-align:right;font-variant-numeric:tabular-nums}\
code{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.9em;background:#f3f4f6;padding:0 .2em}\
figure{display:inline-block;margin:.5em 1em 1em 0;vertical-align:top;max-width:100%}\
figure img{max-width:520px;width:100%;border:1px solid #c8ccd4}\
figcaption{font-size:.85em;color:#444;max-width:520px}\
.inside{color:#11722b;font-weight:600}.outside{color:#b3261e;font-weight:600}\
.warnings{background:#fff4e5;border:1px solid #f0b45b;padding:.5em 1em}\
.none{color:#11722b}.muted{color:#666;font-size:.85em}";

/// Escapes text for HTML content and attribute values. A scheme such as `http:` in the
/// text is written with an entity for its colon, so the file holds no URL.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out.replace("http:", "http&#58;")
        .replace("https:", "https&#58;")
}

/// A number for a table: integers as they are, others with 4 significant decimals.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v.fract() == 0.0 && v.abs() < 1e15 {
        // -0 as 0
        return format!("{:.0}", v + 0.0);
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let digits = (4 - a.log10().floor() as i32).clamp(0, 7) as usize;
        let s = format!("{v:.digits$}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    } else {
        format!("{v:.4e}")
    }
}

/// A JSON object as `key: value; ...` (any other value as [`text`]).
pub fn pairs(v: &Value) -> String {
    match v.as_object() {
        Some(map) => map
            .iter()
            .map(|(k, x)| format!("{k}: {}", text(x)))
            .collect::<Vec<_>>()
            .join("; "),
        None => text(v),
    }
}

/// A JSON value as one line of text (strings without quotes, numbers by [`num`]).
pub fn text(v: &Value) -> String {
    match v {
        Value::Null => "n/a".into(),
        Value::String(s) => s.clone(),
        Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), num),
        Value::Array(a) if a.iter().all(|x| x.is_number()) => {
            let items: Vec<String> = a.iter().map(text).collect();
            format!("({})", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The HTML of one report, built section by section.
#[derive(Debug, Default)]
pub struct Page {
    body: String,
    /// How far below the top headings go: 1 inside a demo stage (its h2 becomes h3).
    pub depth: usize,
    /// Warnings from the results and the report itself, shown in one place at the top.
    pub warnings: Vec<String>,
}

impl Page {
    /// Appends raw HTML.
    pub fn raw(&mut self, html: &str) {
        self.body.push_str(html);
    }

    pub fn h2(&mut self, title: &str) {
        let n = 2 + self.depth;
        let _ = writeln!(self.body, "<h{n}>{}</h{n}>", esc(title));
    }

    pub fn h3(&mut self, title: &str) {
        let n = (3 + self.depth).min(6);
        let _ = writeln!(self.body, "<h{n}>{}</h{n}>", esc(title));
    }

    pub fn para(&mut self, s: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", esc(s));
    }

    /// A two-column table of names and values (rows whose value is null are left out).
    pub fn facts(&mut self, rows: &[(&str, String)]) {
        self.body.push_str("<table><tbody>\n");
        for (k, v) in rows {
            let _ = writeln!(self.body, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
        }
        self.body.push_str("</tbody></table>\n");
    }

    /// The non-null entries of a JSON object, as a facts table (nested values on one line).
    pub fn object(&mut self, v: &Value) {
        let Some(map) = v.as_object() else { return };
        let rows: Vec<(&str, String)> = map
            .iter()
            .filter(|(_, x)| !x.is_null())
            .map(|(k, x)| (k.as_str(), text(x)))
            .collect();
        if !rows.is_empty() {
            self.facts(&rows);
        }
    }

    /// A table with a header row; each cell is text (escaped here) and a cell class.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<(String, &str)>]) {
        self.body.push_str("<table><thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", esc(h));
        }
        self.body.push_str("</tr></thead><tbody>\n");
        for row in rows {
            self.body.push_str("<tr>");
            for (cell, class) in row {
                if class.is_empty() {
                    let _ = write!(self.body, "<td>{}</td>", esc(cell));
                } else {
                    let _ = write!(self.body, "<td class=\"{class}\">{}</td>", esc(cell));
                }
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody></table>\n");
    }

    /// Embeds the PNG `dir/name` with a caption; a missing or unreadable picture becomes a
    /// warning (`label` names it there, e.g. `surgery/after_front.png`).
    pub fn picture(&mut self, dir: &Path, name: &str, label: &str, caption: &str) {
        let path = dir.join(name);
        match std::fs::read(&path) {
            Ok(bytes) if bytes.starts_with(PNG_SIGNATURE) => {
                let data = base64::engine::general_purpose::STANDARD.encode(&bytes);
                let _ = writeln!(
                    self.body,
                    "<figure><img alt=\"{}\" src=\"data:image/png;base64,{data}\">\
                     <figcaption><b>{}</b>: {}</figcaption></figure>",
                    esc(caption),
                    esc(label),
                    esc(caption)
                );
            }
            Ok(_) => self.warnings.push(format!(
                "report: {label} is not a PNG picture; it is left out"
            )),
            Err(_) => self
                .warnings
                .push(format!("report: the picture {label} is missing")),
        }
    }

    /// The finished document: head, the run's warnings, then the sections.
    pub fn finish(self, title: &str) -> String {
        let mut s = String::with_capacity(self.body.len() + 4096);
        s.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        s.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        let _ = writeln!(s, "<title>{}</title>", esc(title));
        let _ = writeln!(s, "<style>{CSS}</style>\n</head>\n<body>");
        let _ = writeln!(s, "<h1>{}</h1>", esc(title));
        s.push_str("<h2 id=\"warnings\">Warnings</h2>\n");
        if self.warnings.is_empty() {
            s.push_str(
                "<p class=\"none\">None: the results and the report raised no warning.</p>\n",
            );
        } else {
            s.push_str("<div class=\"warnings\"><ul>\n");
            for w in &self.warnings {
                let _ = writeln!(s, "<li>{}</li>", esc(w));
            }
            s.push_str("</ul></div>\n");
        }
        s.push_str(&self.body);
        s.push_str("<p class=\"muted\">Written by maxillo ");
        s.push_str(env!("CARGO_PKG_VERSION"));
        s.push_str(
            "; one self-contained file (pictures embedded), nothing loaded from elsewhere.</p>\n",
        );
        s.push_str("</body>\n</html>\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_and_numbers() {
        assert_eq!(esc("<a href='x'>&"), "&lt;a href=&#39;x&#39;&gt;&amp;");
        assert!(!esc("see https://example.org").contains("https:"));
        assert_eq!(num(5.0), "5");
        assert_eq!(num(0.97692290), "0.97692");
        assert_eq!(num(0.8), "0.8");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(-67.0000000001), "-67");
        assert_eq!(num(123.456789), "123.46");
        assert_eq!(num(1.2e-5), "1.2000e-5");
    }
}
