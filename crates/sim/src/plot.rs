//! The predicted joint angles as one self-contained SVG: a grid of the
//! study report's line plots (`predgait_study::svg::LinePlot`), one per
//! rotational coordinate, degrees against % gait cycle.

use predgait_study::svg::{esc, LinePlot};

/// Panel size of a `LinePlot` without legend (its fixed layout).
const PANEL: (f64, f64) = (420.0, 260.0);
const COLUMNS: usize = 3;

/// One panel per (coordinate name, angle in degrees at samples evenly spaced
/// over 0–100 % of the cycle).
pub fn joint_angles_svg(title: &str, curves: &[(String, Vec<f64>)]) -> String {
    let rows = curves.len().div_ceil(COLUMNS).max(1);
    let (width, height) = (PANEL.0 * COLUMNS as f64, 30.0 + PANEL.1 * rows as f64);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
        width / 2.0,
        esc(title)
    );
    for (k, (name, y)) in curves.iter().enumerate() {
        let x: Vec<f64> = (0..y.len()).map(|i| 100.0 * i as f64 / (y.len().max(2) - 1) as f64).collect();
        let mut plot = LinePlot::new(name, "% gait cycle", "deg", (0.0, 100.0));
        plot.line(&x, y, "#1f5fa8", false, 1.8, "");
        let (px, py) = ((k % COLUMNS) as f64 * PANEL.0, 30.0 + (k / COLUMNS) as f64 * PANEL.1);
        s += &format!("<g class=\"panel\" transform=\"translate({px},{py})\">{}</g>\n", plot.render());
    }
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_panel_per_coordinate_with_every_sample() {
        let curves = vec![
            ("hip_flexion_r".to_string(), (0..101).map(|i| 30.0 * (i as f64 / 100.0 * std::f64::consts::TAU).cos()).collect()),
            ("knee_angle_r".to_string(), (0..101).map(|i| -60.0 * (i as f64 / 100.0 * std::f64::consts::PI).sin()).collect::<Vec<f64>>()),
        ];
        let svg = joint_angles_svg("test <model>", &curves);
        assert_eq!(svg.matches("<polyline").count(), 2, "{svg}");
        assert!(svg.contains("hip_flexion_r") && svg.contains("test &lt;model&gt;"));
        assert_eq!(svg.matches("<g class=\"panel\"").count(), 2);
        // 101 points in the first curve.
        let first = svg.split("<polyline").nth(1).unwrap().split("points=\"").nth(1).unwrap().split('"').next().unwrap();
        assert_eq!(first.split_whitespace().count(), 101);
    }
}
