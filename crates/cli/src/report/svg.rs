//! Inline SVG charts of the report: a histogram and published ranges with a value.

use std::fmt::Write;

use super::html::{esc, num};

/// A published range and the predicted value (none when it could not be assessed).
#[derive(Debug)]
pub struct RangeBar {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub value: Option<f64>,
}

/// Bars of `counts` over equal bins from `lo` to `hi`, with axis labels and counts.
pub fn bars(counts: &[usize], lo: f64, hi: f64, xlabel: &str) -> String {
    let bins = counts.len().max(1);
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let (w, h, left, bottom, pad) = (640.0, 300.0, 50.0, 50.0, 15.0);
    let (pw, ph) = (w - left - pad, h - bottom - pad);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<figure><svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"{}\">",
        esc(xlabel)
    );
    let _ = writeln!(
        s,
        "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>"
    );
    for (i, &c) in counts.iter().enumerate() {
        let bh = ph * c as f64 / top as f64;
        let x = left + pw * i as f64 / bins as f64;
        let centre = lo + (hi - lo) * (i as f64 + 0.5) / bins as f64;
        let fill = if centre <= 0.0 { "#b3261e" } else { "#2a6f97" };
        let _ = writeln!(
            s,
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"{fill}\"><title>{c}</title></rect>",
            pad + ph - bh,
            pw / bins as f64 - 1.0
        );
        if c > 0 {
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{c}</text>",
                x + pw / bins as f64 / 2.0,
                pad + ph - bh - 2.0
            );
        }
    }
    axes(&mut s, left, pad, pw, ph);
    for k in 0..=4 {
        let v = lo + (hi - lo) * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
            left + pw * f64::from(k) / 4.0,
            pad + ph + 15.0,
            num(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
        left + pw / 2.0,
        h - 10.0,
        esc(xlabel)
    );
    let _ = writeln!(
        s,
        "<text x=\"14\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1})\">elements (largest bin {top})</text>",
        pad + ph / 2.0,
        pad + ph / 2.0
    );
    let _ = writeln!(
        s,
        "</svg><figcaption>{} values; red bins: inverted or degenerate (&lt;= 0)</figcaption></figure>",
        counts.iter().sum::<usize>()
    );
    s
}

fn axes(s: &mut String, left: f64, top: f64, pw: f64, ph: f64) {
    let _ = writeln!(
        s,
        "<path d=\"M{left} {top} V{:.1} H{:.1}\" stroke=\"#333\" fill=\"none\"/>",
        top + ph,
        left + pw
    );
}

/// Horizontal bars of published ranges with a dot at each value, on one common axis.
pub fn range_chart(bars: &[RangeBar]) -> String {
    let lo = bars
        .iter()
        .flat_map(|b| [b.lo, b.value.unwrap_or(b.lo)])
        .fold(0.0_f64, f64::min);
    let hi = bars
        .iter()
        .flat_map(|b| [b.hi, b.value.unwrap_or(b.hi)])
        .fold(1.0_f64, f64::max)
        * 1.05;
    let (left, pad, row) = (90.0, 20.0, 28.0);
    let (w, h) = (640.0, pad * 2.0 + row * bars.len() as f64 + 20.0);
    let pw = w - left - pad;
    let x = |v: f64| left + pw * (v - lo) / (hi - lo);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<figure><svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"ratios against their published ranges\">"
    );
    for (i, b) in bars.iter().enumerate() {
        let y = pad + row * i as f64;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"end\">{}</text>",
            left - 8.0,
            y + 15.0,
            esc(&b.name)
        );
        let _ = writeln!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"14\" fill=\"#cfe3ef\" stroke=\"#2a6f97\"/>",
            x(b.lo),
            y + 4.0,
            (x(b.hi) - x(b.lo)).max(1.0)
        );
        if let Some(v) = b.value {
            let inside = (b.lo..=b.hi).contains(&v);
            let fill = if inside { "#11722b" } else { "#b3261e" };
            let _ = writeln!(
                s,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"6\" fill=\"{fill}\"><title>{}</title></circle>",
                x(v),
                y + 11.0,
                num(v)
            );
        } else {
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" fill=\"#666\">not assessed</text>",
                x(b.hi) + 6.0,
                y + 15.0
            );
        }
    }
    let base = pad + row * bars.len() as f64 + 4.0;
    for k in 0..=4 {
        let v = lo + (hi - lo) * f64::from(k) / 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
            x(v),
            base + 12.0,
            num((v * 100.0).round() / 100.0)
        );
    }
    let _ = writeln!(
        s,
        "<path d=\"M{left} {base:.1} H{:.1}\" stroke=\"#333\" fill=\"none\"/>",
        left + pw
    );
    s.push_str("</svg></figure>\n");
    s
}
