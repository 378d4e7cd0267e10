//! A self-contained SVG of predicted joint angles over the gait cycle: one
//! small panel per rotational coordinate, degrees against % gait cycle.

/// One curve per panel: (coordinate name, angle in degrees at each sample);
/// samples are evenly spaced over 0–100 % of the cycle.
pub fn joint_angles_svg(title: &str, curves: &[(String, Vec<f64>)]) -> String {
    const COLS: usize = 3;
    const W: f64 = 300.0;
    const H: f64 = 190.0;
    const LEFT: f64 = 48.0;
    const RIGHT: f64 = 12.0;
    const TOP: f64 = 26.0;
    const BOTTOM: f64 = 34.0;
    let rows = curves.len().div_ceil(COLS).max(1);
    let (width, height) = (W * COLS as f64, H * rows as f64 + 30.0);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
        width / 2.0,
        escape(title)
    );
    for (k, (name, y)) in curves.iter().enumerate() {
        let (x0, y0) = ((k % COLS) as f64 * W, 30.0 + (k / COLS) as f64 * H);
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let (lo, hi) = axis_range(y);
        let px = |i: usize| x0 + LEFT + pw * i as f64 / (y.len().max(2) - 1) as f64;
        let py = |v: f64| y0 + TOP + ph * (hi - v) / (hi - lo);
        s += &format!(
            "<g><text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{} (deg)</text>\n<rect x=\"{}\" y=\"{}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#888\"/>\n",
            x0 + LEFT + pw / 2.0,
            y0 + TOP - 8.0,
            escape(name),
            x0 + LEFT,
            y0 + TOP
        );
        for t in 0..=4 {
            let v = lo + (hi - lo) * t as f64 / 4.0;
            let yy = py(v);
            s += &format!(
                "<line x1=\"{}\" x2=\"{}\" y1=\"{yy:.1}\" y2=\"{yy:.1}\" stroke=\"#eee\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>\n",
                x0 + LEFT,
                x0 + LEFT + pw,
                x0 + LEFT - 4.0,
                yy + 4.0,
                tick_label(v)
            );
        }
        for t in 0..=4 {
            let xx = x0 + LEFT + pw * t as f64 / 4.0;
            s += &format!("<text x=\"{xx:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", y0 + TOP + ph + 14.0, 25 * t);
        }
        s += &format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">% gait cycle</text>\n", x0 + LEFT + pw / 2.0, y0 + TOP + ph + 28.0);
        if lo <= 0.0 && hi >= 0.0 {
            let (xa, xb, yz) = (x0 + LEFT, x0 + LEFT + pw, py(0.0));
            s += &format!("<line x1=\"{xa:.1}\" x2=\"{xb:.1}\" y1=\"{yz:.1}\" y2=\"{yz:.1}\" stroke=\"#bbb\" stroke-dasharray=\"3,3\"/>\n");
        }
        let pts: Vec<String> = y.iter().enumerate().map(|(i, &v)| format!("{:.1},{:.1}", px(i), py(v))).collect();
        s += &format!("<polyline fill=\"none\" stroke=\"#1f5fa8\" stroke-width=\"1.8\" points=\"{}\"/></g>\n", pts.join(" "));
    }
    s += "</svg>\n";
    s
}

/// A y range with some margin that always has positive width.
fn axis_range(y: &[f64]) -> (f64, f64) {
    let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1.0);
    ((lo - pad).floor(), (hi + pad).ceil())
}

fn tick_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        format!("{v:.1}")
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_polyline_per_coordinate_with_every_sample() {
        let curves = vec![
            ("hip_flexion_r".to_string(), (0..101).map(|i| 30.0 * (i as f64 / 100.0 * std::f64::consts::TAU).cos()).collect()),
            ("knee_angle_r".to_string(), (0..101).map(|i| -60.0 * (i as f64 / 100.0 * std::f64::consts::PI).sin()).collect::<Vec<f64>>()),
        ];
        let svg = joint_angles_svg("test <model>", &curves);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("hip_flexion_r (deg)") && svg.contains("test &lt;model&gt;"));
        // 101 points in each polyline.
        let first = svg.split("points=\"").nth(1).unwrap().split('"').next().unwrap();
        assert_eq!(first.split(' ').count(), 101);
        // The y axis spans the data: -30 and 30 map inside the panel.
        assert_eq!(axis_range(&[-30.0, 30.0]), (-35.0, 35.0));
    }
}
