//! Minimal inline-SVG charts for the report: line plots with bands and shaded intervals, bar charts.
//! Plain strings, no scripts, so the report is a self-contained file.

/// Escape text for HTML/SVG.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A "nice" axis range and tick step covering `[lo, hi]`.
fn nice_range(lo: f64, hi: f64) -> (f64, f64, f64) {
    let (lo, hi) = if hi - lo < 1e-9 { (lo - 1.0, hi + 1.0) } else { (lo, hi) };
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    ((lo / step).floor() * step, (hi / step).ceil() * step, step)
}

fn num(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

enum Item {
    Band { x: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>, color: String },
    Line { x: Vec<f64>, y: Vec<f64>, color: String, dash: bool, width: f64 },
    HLine { y: f64, color: String, dash: bool },
    XSpan { x0: f64, x1: f64, color: String },
}

/// A line plot in data coordinates.
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_range: (f64, f64),
    items: Vec<Item>,
    legend: Vec<(String, String, bool)>,
}

const W: f64 = 420.0;
const H: f64 = 260.0;
const ML: f64 = 52.0;
const MR: f64 = 12.0;
const MT: f64 = 26.0;
const MB: f64 = 40.0;

impl LinePlot {
    pub fn new(title: &str, x_label: &str, y_label: &str, x_range: (f64, f64)) -> Self {
        LinePlot { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), x_range, items: vec![], legend: vec![] }
    }

    pub fn band(&mut self, x: &[f64], lo: &[f64], hi: &[f64], color: &str, label: &str) {
        self.items.push(Item::Band { x: x.to_vec(), lo: lo.to_vec(), hi: hi.to_vec(), color: color.into() });
        self.legend.push((label.into(), color.into(), false));
    }

    pub fn line(&mut self, x: &[f64], y: &[f64], color: &str, dash: bool, width: f64, label: &str) {
        self.items.push(Item::Line { x: x.to_vec(), y: y.to_vec(), color: color.into(), dash, width });
        if !label.is_empty() {
            self.legend.push((label.into(), color.into(), dash));
        }
    }

    pub fn hline(&mut self, y: f64, color: &str, dash: bool) {
        self.items.push(Item::HLine { y, color: color.into(), dash });
    }

    pub fn xspan(&mut self, x0: f64, x1: f64, color: &str) {
        self.items.push(Item::XSpan { x0, x1, color: color.into() });
    }

    fn y_extent(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut take = |v: f64| {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        for it in &self.items {
            match it {
                Item::Band { lo: l, hi: h, .. } => l.iter().chain(h).for_each(|v| take(*v)),
                Item::Line { y, .. } => y.iter().for_each(|v| take(*v)),
                Item::HLine { y, .. } => take(*y),
                Item::XSpan { .. } => {}
            }
        }
        if lo > hi {
            (0.0, 1.0)
        } else {
            (lo, hi)
        }
    }

    /// The chart as an `<svg>` element.
    pub fn render(&self) -> String {
        let (y0, y1, ystep) = {
            let (a, b) = self.y_extent();
            nice_range(a, b)
        };
        let (x0, x1) = self.x_range;
        let px = |x: f64| ML + (x - x0) / (x1 - x0) * (W - ML - MR);
        let py = |y: f64| MT + (y1 - y) / (y1 - y0) * (H - MT - MB);
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"chart\" width=\"{W}\" height=\"{}\" viewBox=\"0 0 {W} {}\" font-family=\"sans-serif\" font-size=\"11\">",
            H + 16.0 * self.legend.len().div_ceil(3) as f64,
            H + 16.0 * self.legend.len().div_ceil(3) as f64
        );
        s += &format!(
            "<text x=\"{}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{}</text>",
            W / 2.0,
            esc(&self.title)
        );
        // grid and axes
        let mut y = y0;
        while y <= y1 + 1e-9 * ystep {
            s += &format!("<line x1=\"{ML}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>", W - MR, py(y), py(y));
            s += &format!("<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>", ML - 4.0, py(y) + 4.0, num(y));
            y += ystep;
        }
        let xstep = nice_range(x0, x1).2;
        let mut x = x0;
        while x <= x1 + 1e-9 {
            s += &format!("<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>", px(x), H - MB + 14.0, num(x));
            x += xstep;
        }
        s += &format!("<rect x=\"{ML}\" y=\"{MT}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>", W - ML - MR, H - MT - MB);
        if y0 < 0.0 && y1 > 0.0 {
            s += &format!("<line x1=\"{ML}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#888\"/>", W - MR, py(0.0), py(0.0));
        }
        s += &format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", (ML + W - MR) / 2.0, H - 8.0, esc(&self.x_label));
        s += &format!(
            "<text transform=\"translate(13,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            (MT + H - MB) / 2.0,
            esc(&self.y_label)
        );
        for it in &self.items {
            match it {
                Item::XSpan { x0: a, x1: b, color } => {
                    s += &format!(
                        "<rect class=\"cluster\" x=\"{:.1}\" y=\"{MT}\" width=\"{:.1}\" height=\"{}\" fill=\"{color}\" fill-opacity=\"0.25\"/>",
                        px(*a),
                        (px(*b) - px(*a)).max(1.0),
                        H - MT - MB
                    );
                }
                Item::Band { x, lo, hi, color } => {
                    let mut pts: Vec<String> = x.iter().zip(hi).map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y))).collect();
                    pts.extend(x.iter().zip(lo).rev().map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y))));
                    s += &format!(
                        "<polygon class=\"band\" points=\"{}\" fill=\"{color}\" fill-opacity=\"0.35\" stroke=\"none\"/>",
                        pts.join(" ")
                    );
                }
                Item::Line { x, y, color, dash, width } => {
                    let pts: Vec<String> = x.iter().zip(y).map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y))).collect();
                    s += &format!(
                        "<polyline class=\"curve\" points=\"{}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"{width}\"{}/>",
                        pts.join(" "),
                        if *dash { " stroke-dasharray=\"5,3\"" } else { "" }
                    );
                }
                Item::HLine { y, color, dash } => {
                    s += &format!(
                        "<line class=\"threshold\" x1=\"{ML}\" x2=\"{}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"{color}\"{}/>",
                        W - MR,
                        py(*y),
                        py(*y),
                        if *dash { " stroke-dasharray=\"5,3\"" } else { "" }
                    );
                }
            }
        }
        for (i, (label, color, dash)) in self.legend.iter().enumerate() {
            let (lx, ly) = (ML + (i % 3) as f64 * 125.0, H + 4.0 + 16.0 * (i / 3) as f64);
            s += &format!(
                "<line x1=\"{lx}\" x2=\"{}\" y1=\"{ly}\" y2=\"{ly}\" stroke=\"{color}\" stroke-width=\"3\"{}/><text x=\"{}\" y=\"{}\">{}</text>",
                lx + 18.0,
                if *dash { " stroke-dasharray=\"4,2\"" } else { "" },
                lx + 22.0,
                ly + 4.0,
                esc(label)
            );
        }
        s + "</svg>"
    }
}

/// A horizontal bar chart of labelled values (positive right, negative left of zero).
pub fn bar_chart(title: &str, unit: &str, bars: &[(String, f64)]) -> String {
    let row = 22.0;
    let h = MT + row * bars.len() as f64 + 24.0;
    let (lo, hi, _) = nice_range(bars.iter().map(|b| b.1).fold(0.0, f64::min), bars.iter().map(|b| b.1).fold(0.0, f64::max));
    let (l, r) = (70.0, W - 60.0);
    let px = |x: f64| l + (x - lo) / (hi - lo) * (r - l);
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"bars\" width=\"{W}\" height=\"{h}\" viewBox=\"0 0 {W} {h}\" font-family=\"sans-serif\" font-size=\"11\">");
    s += &format!("<text x=\"{}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{}</text>", W / 2.0, esc(title));
    for (i, (label, v)) in bars.iter().enumerate() {
        let y = MT + row * i as f64;
        let (a, b) = (px(0.0).min(px(*v)), px(0.0).max(px(*v)));
        let color = if *v >= 0.0 { "#c0504d" } else { "#4f81bd" };
        s += &format!("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>", l - 6.0, y + 14.0, esc(label));
        s += &format!(
            "<rect class=\"bar\" x=\"{a:.1}\" y=\"{y:.1}\" width=\"{:.1}\" height=\"{}\" fill=\"{color}\"/>",
            (b - a).max(0.5),
            row - 6.0
        );
        s += &format!("<text x=\"{:.1}\" y=\"{}\">{}</text>", b + 4.0, y + 14.0, esc(&format!("{v:.3} {unit}")));
    }
    s += &format!("<line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{MT}\" y2=\"{}\" stroke=\"#444\"/>", px(0.0), px(0.0), h - 20.0);
    s += &format!(
        "<text x=\"{l}\" y=\"{}\">{}</text><text x=\"{r}\" y=\"{}\" text-anchor=\"end\">{}</text>",
        h - 6.0,
        num(lo),
        h - 6.0,
        num(hi)
    );
    s + "</svg>"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ranges_cover_the_data() {
        let (a, b, s) = nice_range(-3.2, 41.0);
        assert!(a <= -3.2 && b >= 41.0 && s > 0.0);
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
