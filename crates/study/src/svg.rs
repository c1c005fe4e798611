//! A minimal SVG line chart (panels side by side) for the study's plots.

use std::fmt::Write as _;

/// Panel size in SVG user units.
const PANEL: (f64, f64) = (360.0, 260.0);
/// Margins: left, right, top, bottom.
const MARGIN: (f64, f64, f64, f64) = (56.0, 16.0, 30.0, 44.0);
/// Series colours.
const COLOURS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];

/// One series of a panel: a name and its points.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points, drawn in order.
    pub points: Vec<(f64, f64)>,
}

/// One panel: title, axis labels, the y range from 0 and the series.
pub struct Panel {
    /// Title.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Upper end of the y axis.
    pub y_max: f64,
    /// The series.
    pub series: Vec<Series>,
}

/// The SVG text of panels side by side, x from 0 to the largest x of every panel.
pub fn chart(panels: &[Panel]) -> String {
    let (w, h) = PANEL;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{h}" font-family="sans-serif" font-size="11">"#,
        w * panels.len() as f64
    );
    for (k, p) in panels.iter().enumerate() {
        panel(&mut s, p, k as f64 * w);
    }
    s.push_str("</svg>\n");
    s
}

fn panel(s: &mut String, p: &Panel, x0: f64) {
    let (w, h) = PANEL;
    let (ml, mr, mt, mb) = MARGIN;
    let x_max = p
        .series
        .iter()
        .flat_map(|q| q.points.iter().map(|v| v.0))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let y_max = p.y_max.max(f64::MIN_POSITIVE);
    let px = |x: f64| x0 + ml + (w - ml - mr) * x / x_max;
    let py = |y: f64| h - mb - (h - mt - mb) * (y / y_max).clamp(0.0, 1.05);
    let _ = writeln!(
        s,
        r##"<rect x="{}" y="{mt}" width="{}" height="{}" fill="none" stroke="#444"/>"##,
        x0 + ml,
        w - ml - mr,
        h - mt - mb
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="18" text-anchor="middle" font-size="12">{}</text>"#,
        x0 + w / 2.0,
        p.title
    );
    for t in 0..=4 {
        let (xv, yv) = (x_max * t as f64 / 4.0, y_max * t as f64 / 4.0);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
            px(xv),
            h - mb + 14.0,
            short(xv),
            x0 + ml - 4.0,
            py(yv) + 4.0,
            short(yv)
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text><text transform="translate({:.1},{:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        x0 + ml + (w - ml - mr) / 2.0,
        h - 8.0,
        p.x_label,
        x0 + 14.0,
        mt + (h - mt - mb) / 2.0,
        p.y_label
    );
    for (i, q) in p.series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let pts: Vec<String> = q
            .points
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="1.8"/>"#,
            pts.join(" ")
        );
        for pt in &pts {
            let (a, b) = pt.split_once(',').unwrap_or(("0", "0"));
            let _ = writeln!(s, r#"<circle cx="{a}" cy="{b}" r="2.6" fill="{c}"/>"#);
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" fill="{c}">{}</text>"#,
            x0 + ml + 8.0,
            mt + 14.0 + 13.0 * i as f64,
            q.name
        );
    }
}

/// A tick label: up to 3 significant digits.
fn short(v: f64) -> String {
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t.is_empty() { "0".into() } else { t.into() }
}
