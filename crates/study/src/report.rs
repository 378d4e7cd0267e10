//! The study's outputs: `analysis/` (analysis.json and one CSV per table: every number of the report)
//! and `report/` (self-contained HTML per study and per participant, inline SVG, no scripts).
//! Plots follow clinical convention: x = 0–100 % of the gait cycle from heel strike, y = joint angle
//! in degrees with flexion, adduction, internal rotation and dorsiflexion positive.

use crate::analysis::{ModelResult, ParticipantAnalysis, SpmOutcome, StudyAnalysis, OUTCOMES};
use crate::dofs::{dof, Side, DOFS};
use crate::gait_cycle::CYCLE_NODES;
use crate::svg::{bar_chart, esc, LinePlot};
use crate::ShapleyResult;
use std::fmt::Write as _;
use std::path::Path;

/// One colour per model (GEN black, as the reference).
pub fn model_color(m: &str) -> &'static str {
    match m {
        "GEN" => "#000000",
        "W" => "#e41a1c",
        "C" => "#377eb8",
        "G" => "#4daf4a",
        "WC" => "#984ea3",
        "WG" => "#ff7f00",
        "CG" => "#a65628",
        _ => "#f781bf",
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "–".into())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Write `analysis/*.{json,csv}` and `report/*.html` under `out`. Returns the study report's path.
pub fn write_outputs(a: &StudyAnalysis, out: &Path) -> Result<std::path::PathBuf, String> {
    let adir = out.join("analysis");
    let rdir = out.join("report");
    for d in [&adir, &rdir] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    write(&adir.join("analysis.json"), &serde_json::to_string_pretty(&a.to_json()).map_err(|e| e.to_string())?)?;
    write_csvs(a, &adir)?;
    for p in &a.participants {
        // The id names the page; a plain name keeps it inside report/ (read_study checks the same).
        if !crate::participant::valid_id(&p.id) || p.id.eq_ignore_ascii_case("index") {
            return Err(format!("participant id '{}' cannot name a report page", p.id));
        }
        write(&rdir.join(format!("{}.html", p.id)), &participant_page(a, p))?;
    }
    let index = rdir.join("index.html");
    write(&index, &study_page(a))?;
    Ok(index)
}

fn write_csvs(a: &StudyAnalysis, dir: &Path) -> Result<(), String> {
    let mut m = String::from("participant,model,dof,side,rmsd_deg,pearson_r\n");
    let mut o = String::from("participant,model,outcome,value\n");
    let mut c = String::from("participant,source,dof,side,statistic");
    for i in 0..CYCLE_NODES {
        let _ = write!(c, ",p{i}");
    }
    c.push('\n');
    let mut sel = String::from(
        "participant,model,planned,finished,converged,best_solve,best_guess,best_objective,note,same_model_as,within_1_percent,\
         runner_up_solve,runner_up_excess_percent,runner_up_rmsd_sagittal_deg\n",
    );
    let curve_row = |c: &mut String, p: &str, src: &str, d: &str, s: Side, stat: &str, v: &[f64]| {
        let _ = write!(c, "{p},{src},{d},{},{stat}", s.name());
        for x in v {
            let _ = write!(c, ",{x}");
        }
        c.push('\n');
    };
    let mut sh = String::from("scope,outcome,term,value\n");
    let shapley_rows = |sh: &mut String, scope: &str, outcome: &str, s: &ShapleyResult| {
        for (t, v) in [("W", s.w), ("C", s.c), ("G", s.g), ("WC", s.pairs.wc), ("WG", s.pairs.wg), ("CG", s.pairs.cg)] {
            let _ = writeln!(sh, "{scope},{outcome},{t},{v}");
        }
    };
    for p in &a.participants {
        for x in &p.metrics {
            let _ = writeln!(m, "{},{},{},{},{},{}", p.id, x.model, x.dof, x.side.name(), x.rmsd, opt(x.r));
        }
        for (outc, by) in &p.outcomes {
            for (model, v) in by {
                let _ = writeln!(o, "{},{model},{outc},{v}", p.id);
            }
        }
        for ((d, s), ms) in &p.measured.curves {
            curve_row(&mut c, &p.id, "measured", d, *s, "mean", &ms.mean);
            if let Some(sd) = &ms.sd {
                curve_row(&mut c, &p.id, "measured", d, *s, "sd", sd);
            }
        }
        for mr in &p.models {
            if let Some(cv) = &mr.curves {
                for ((d, s), v) in cv {
                    curve_row(&mut c, &p.id, &mr.model, d, *s, "predicted", v);
                }
            }
            let b = mr.best.as_ref();
            let u = mr.runner_up.as_ref();
            let _ = writeln!(
                sel,
                "{},{},{},{},{},{},{},{},\"{}\",{},{},{},{},{}",
                p.id,
                mr.model,
                mr.planned,
                mr.finished,
                mr.converged,
                b.map(|b| b.solve.clone()).unwrap_or_default(),
                b.map(|b| b.guess_label.clone()).unwrap_or_default(),
                opt(b.map(|b| b.objective)),
                mr.note.clone().unwrap_or_default().replace('"', "'"),
                mr.same.as_ref().map(|a| a.same_as.clone()).unwrap_or_default(),
                b.map(|_| mr.within_spare.to_string()).unwrap_or_default(),
                u.map(|u| u.solve.clone()).unwrap_or_default(),
                opt(u.map(|u| u.excess_percent)),
                opt(u.and_then(|u| u.rmsd_sagittal_to_kept))
            );
        }
        for (outc, s) in &p.shapley {
            shapley_rows(&mut sh, &p.id, outc, s);
        }
    }
    for (outc, s) in &a.shapley {
        shapley_rows(&mut sh, "median", outc, s);
    }
    let mut su = String::from("model,outcome,n,median,q1,q3,iqr,diff_from_gen,iqr_diff_from_gen,beyond_mid\n");
    for s in &a.summary {
        let _ = writeln!(
            su,
            "{},{},{},{},{},{},{},{},{},{}",
            s.model,
            s.outcome,
            s.stats.n,
            s.stats.median,
            s.stats.q1,
            s.stats.q3,
            s.stats.iqr(),
            opt(s.diff_from_gen),
            opt(s.iqr_diff_from_gen),
            s.beyond_mid.map(|b| b.to_string()).unwrap_or_default()
        );
    }
    let mut spm = String::from("model,dof,n_pairs,n_participants,df,fwhm,zstar,h0_rejected,error");
    for i in 0..CYCLE_NODES {
        let _ = write!(spm, ",t{i}");
    }
    spm.push('\n');
    let mut cl = String::from("model,dof,cluster,start_percent,end_percent,p\n");
    for s in &a.spm {
        match &s.result {
            SpmOutcome::Computed(inf) => {
                let _ = write!(
                    spm,
                    "{},{},{},{},{},{},{},{},",
                    s.model, s.dof, s.n_pairs, s.n_participants, inf.df, inf.fwhm, inf.zstar, inf.h0_rejected
                );
                for t in &inf.t {
                    let _ = write!(spm, ",{t}");
                }
                spm.push('\n');
                for (i, c) in inf.clusters.iter().enumerate() {
                    let _ = writeln!(cl, "{},{},{i},{},{},{}", s.model, s.dof, c.endpoints[0], c.endpoints[1], c.p);
                }
            }
            SpmOutcome::Refused(e) | SpmOutcome::Failed(e) => {
                let _ = writeln!(spm, "{},{},{},{},,,,,\"{}\"", s.model, s.dof, s.n_pairs, s.n_participants, e.replace('"', "'"));
            }
        }
    }
    write(&dir.join("metrics.csv"), &m)?;
    write(&dir.join("outcomes.csv"), &o)?;
    write(&dir.join("curves.csv"), &c)?;
    write(&dir.join("selection.csv"), &sel)?;
    write(&dir.join("summary.csv"), &su)?;
    write(&dir.join("spm.csv"), &spm)?;
    write(&dir.join("spm_clusters.csv"), &cl)?;
    write(&dir.join("shapley.csv"), &sh)
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;max-width:1400px}table{border-collapse:collapse;margin:0.5em 0 1.5em}\
td,th{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}td.l,th.l{text-align:left}\
.flag{background:#ffe08a;font-weight:bold}.grid{display:flex;flex-wrap:wrap;gap:8px}.note{color:#a00}";

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head>\n<body>\n<h1>{}</h1>\n{body}\n</body></html>\n",
        esc(title),
        esc(title)
    )
}

fn outcome_label(o: &str) -> &'static str {
    match o {
        "rmsd_sagittal" => "RMSD sagittal (°)",
        "rmsd_non_sagittal" => "RMSD non-sagittal (°)",
        "r_sagittal" => "r sagittal",
        _ => "r non-sagittal",
    }
}

fn shapley_section(title: &str, map: &std::collections::BTreeMap<&'static str, ShapleyResult>) -> String {
    if map.is_empty() {
        return format!("<h2>{}</h2><p class=\"note\">Shapley values need all eight models with a converged solution.</p>", esc(title));
    }
    let mut s = format!(
        "<h2>{}</h2><p>Main effects (Shapley values; they sum to WCG − GEN) and pair interaction indices.</p><div class=\"grid\">",
        esc(title)
    );
    for (o, r) in map {
        let unit = if o.starts_with("rmsd") { "°" } else { "" };
        let bars: Vec<(String, f64)> = [("W", r.w), ("C", r.c), ("G", r.g), ("WC", r.pairs.wc), ("WG", r.pairs.wg), ("CG", r.pairs.cg)]
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect();
        s += &bar_chart(outcome_label(o), unit, &bars);
    }
    s + "</div>"
}

fn gait_x() -> Vec<f64> {
    (0..CYCLE_NODES).map(|i| i as f64 * 100.0 / (CYCLE_NODES - 1) as f64).collect()
}

/// Predicted curves of every model on the measured mean ± SD band, one plot per DOF and side.
fn kinematics_plots(p: &ParticipantAnalysis) -> String {
    let x = gait_x();
    let mut s = String::from("<div class=\"grid\">");
    for d in p.measured.dofs() {
        for side in Side::BOTH {
            let Some(meas) = p.measured.curves.get(&(d.key, side)) else { continue };
            let mut plot = LinePlot::new(&format!("{} ({})", d.label, side.name()), "gait cycle (%)", "angle (°)", (0.0, 100.0));
            match &meas.sd {
                Some(sd) => {
                    let lo: Vec<f64> = meas.mean.iter().zip(sd).map(|(m, s)| m - s).collect();
                    let hi: Vec<f64> = meas.mean.iter().zip(sd).map(|(m, s)| m + s).collect();
                    plot.band(&x, &lo, &hi, "#999999", &format!("measured ± SD (n={})", meas.n_strides));
                    plot.line(&x, &meas.mean, "#666666", true, 1.5, "");
                }
                None => plot.line(&x, &meas.mean, "#666666", true, 1.5, "measured (1 stride)"),
            }
            for mr in &p.models {
                if let Some(c) = mr.curves.as_ref().and_then(|c| c.get(&(d.key, side))) {
                    plot.line(&x, c, model_color(&mr.model), false, if mr.model == "GEN" { 2.0 } else { 1.3 }, &model_label(mr));
                }
            }
            s += &plot.render();
        }
    }
    s + "</div>"
}

/// The seed's DOFs no gait trial measures, or nothing.
fn not_measured_note(p: &ParticipantAnalysis) -> String {
    let missing = p.measured.not_measured();
    if missing.is_empty() {
        return String::new();
    }
    let names: Vec<String> = missing.iter().map(|d| format!("{} ({}_l/_r)", d.label, d.coordinate)).collect();
    format!(
        "<p id=\"not-measured\">Not measured: {} — no gait trial holds these coordinates, so they have no \
         agreement metrics, and an outcome over a plane with no measured DOF is left out (never zero).</p>",
        esc(&names.join(", "))
    )
}

/// A model's name, with the model it is the same as: "G (= GEN)".
fn model_label(m: &ModelResult) -> String {
    match &m.same {
        Some(a) => format!("{} (= {})", m.model, a.same_as),
        None => m.model.clone(),
    }
}

/// The participant's variants that are the same model as another, or nothing.
fn same_models(p: &ParticipantAnalysis) -> String {
    let same: Vec<String> = p.models.iter().filter_map(|m| m.same.as_ref()).map(|a| format!("<li>{}</li>", esc(&a.describe()))).collect();
    if same.is_empty() {
        return String::new();
    }
    format!(
        "<h2>Variants that are the same model</h2><p id=\"same-models\">Identical model files and personalization: each was solved once, \
         and its results stand under every name.</p><ul>{}</ul>",
        same.concat()
    )
}

fn metrics_table(a: &StudyAnalysis, p: &ParticipantAnalysis) -> String {
    let cols: Vec<(&str, Side)> =
        DOFS.iter().flat_map(|d| Side::BOTH.map(|s| (d.key, s))).filter(|k| p.measured.curves.contains_key(k)).collect();
    let mut s = String::from("<table><tr><th class=\"l\">model</th>");
    for (d, side) in &cols {
        let _ = write!(s, "<th>{} {}<br>RMSD (°) / r</th>", esc(dof(d).map_or(*d, |x| x.label)), side.suffix().to_uppercase());
    }
    for o in OUTCOMES {
        let _ = write!(s, "<th>{}</th>", outcome_label(o));
    }
    s += "</tr>";
    for m in &a.models {
        let label = p.models.iter().find(|r| r.model == *m).map_or(m.clone(), model_label);
        let _ = write!(s, "<tr><td class=\"l\">{}</td>", esc(&label));
        for (d, side) in &cols {
            match p.metrics.iter().find(|x| x.model == *m && x.dof == *d && x.side == *side) {
                Some(x) => {
                    let _ = write!(s, "<td>{:.2} / {}</td>", x.rmsd, fmt(x.r, 3));
                }
                None => s += "<td>–</td>",
            }
        }
        for o in OUTCOMES {
            let v = p.outcomes.get(o).and_then(|b| b.get(m)).copied();
            let _ = write!(s, "<td>{}</td>", fmt(v, if o.starts_with("rmsd") { 2 } else { 3 }));
        }
        s += "</tr>";
    }
    s + "</table>"
}

fn selection_table(p: &ParticipantAnalysis) -> String {
    let mut s = String::from("<table><tr><th class=\"l\">model</th><th>solves finished / planned</th><th>converged</th><th class=\"l\">kept (lowest cost)</th><th>objective</th><th>within 1 %</th><th class=\"l\">next lowest: cost above, sagittal RMSD to the kept gait</th><th class=\"l\">note</th></tr>");
    for mr in &p.models {
        let next = mr.runner_up.as_ref().map(|u| {
            let gait = u.rmsd_sagittal_to_kept.map_or("gait not read".to_string(), |d| format!("{d:.1}°"));
            esc(&format!("{} (guess {}): +{:.2} %, {gait}", u.solve, u.guess_label, u.excess_percent))
        });
        let _ = write!(
            s,
            "<tr><td class=\"l\">{}</td><td>{} / {}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td class=\"l note\">{}</td></tr>",
            esc(&model_label(mr)),
            mr.finished,
            mr.planned,
            mr.converged,
            mr.best.as_ref().map(|b| esc(&format!("{} (guess {})", b.solve, b.guess_label))).unwrap_or_else(|| "–".into()),
            fmt(mr.best.as_ref().map(|b| b.objective), 5),
            mr.best.as_ref().map_or("–".into(), |_| mr.within_spare.to_string()),
            next.unwrap_or_else(|| "–".into()),
            esc(mr.note.as_deref().unwrap_or(""))
        );
    }
    s + "</table>"
}

/// Where the measured gait comes from: events and their sources per trial, strides used and
/// rejected, the speed simulated and the one measured.
fn measured_section(p: &ParticipantAnalysis) -> String {
    let mut s = String::from("<h2>Measured gait</h2>");
    let measured = match p.measured_speed {
        Some(v) => format!("measured from the PSIS markers: {:.3} m/s over {} strides ({:.2} s)", v.speed, v.strides, v.seconds),
        None => "not measured (no marker trial)".into(),
    };
    let _ = write!(s, "<p>Speed simulated: {:.3} m/s; {}.</p>", p.speed, esc(&measured));
    s += "<table><tr><th class=\"l\">trial</th><th class=\"l\">side</th><th class=\"l\">events from</th><th class=\"l\">heel strikes (s)</th><th class=\"l\">toe offs (s)</th><th>strides used</th></tr>";
    let times = |v: &[f64]| v.iter().map(|t| format!("{t:.2}")).collect::<Vec<_>>().join(", ");
    for (i, t) in p.trials.iter().enumerate() {
        for side in Side::BOTH {
            let Some(src) = t.source(side) else { continue };
            let used = p.measured.used.iter().filter(|x| x.trial == i && x.side == side).count();
            let _ = write!(
                s,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{used}</td></tr>",
                esc(&t.file.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()),
                side.name(),
                esc(&t.markers.as_ref().map_or(src.name().to_string(), |m| format!("{} ({})", src.name(), m.file_name().map(|f| f.to_string_lossy()).unwrap_or_default()))),
                times(t.heel_strikes(side)),
                times(&t.toe_offs[crate::marker_events::side_index(side)]),
            );
        }
    }
    s += "</table>";
    if !p.measured.rejected.is_empty() || !p.notes.is_empty() {
        s += "<p>Strides not used, and notes:</p><ul>";
        for r in p.measured.rejected.iter().chain(&p.notes) {
            let _ = write!(s, "<li class=\"note\">{}</li>", esc(r));
        }
        s += "</ul>";
    }
    s
}

fn participant_page(a: &StudyAnalysis, p: &ParticipantAnalysis) -> String {
    let mut b = format!("<p><a href=\"index.html\">study {}</a></p>", esc(&a.name));
    b += "<h2>Solutions kept</h2>";
    b += &selection_table(p);
    b += &same_models(p);
    b += &measured_section(p);
    b += "<h2>Kinematics: predicted (lines) on measured mean ± SD (grey)</h2>";
    b += &kinematics_plots(p);
    b += &not_measured_note(p);
    b += "<h2>Agreement with the measured mean</h2>";
    b += &metrics_table(a, p);
    b += &shapley_section("Contributions of impairments (Shapley)", &p.shapley);
    page(&format!("{} — {}", a.name, p.id), &b)
}

fn summary_table(a: &StudyAnalysis) -> String {
    let mut s = String::from("<table><tr><th class=\"l\">model</th>");
    for o in OUTCOMES {
        let _ = write!(s, "<th>{}<br>median [IQR] (Δ GEN)</th>", outcome_label(o));
    }
    s += "</tr>";
    for m in &a.models {
        let _ = write!(s, "<tr><td class=\"l\">{m}</td>");
        for o in OUTCOMES {
            match a.summary.iter().find(|x| x.model == *m && x.outcome == o) {
                Some(x) => {
                    let d = if o.starts_with("rmsd") { 2 } else { 3 };
                    let cls = if x.beyond_mid == Some(true) { " class=\"flag\"" } else { "" };
                    let _ = write!(
                        s,
                        "<td{cls}>{:.d$} [{:.d$}, {:.d$}]{}</td>",
                        x.stats.median,
                        x.stats.q1,
                        x.stats.q3,
                        x.diff_from_gen.map(|v| format!(" ({v:+.d$})")).unwrap_or_default()
                    );
                }
                None => s += "<td>–</td>",
            }
        }
        s += "</tr>";
    }
    s + "</table>"
}

fn spm_section(a: &StudyAnalysis) -> String {
    // One statement for every test refused, instead of a plot that would suggest a verdict.
    let refused: Vec<String> = a
        .spm
        .iter()
        .filter(|r| matches!(r.result, SpmOutcome::Refused(_)))
        .map(|r| {
            format!("{} GEN vs {} ({} participants, {} pairs)", dof(r.dof).map_or(r.dof, |d| d.label), r.model, r.n_participants, r.n_pairs)
        })
        .collect();
    if !refused.is_empty() && refused.len() == a.spm.len() {
        let most = a.spm.iter().map(|r| r.n_participants).max().unwrap_or(0);
        return format!(
            "<h2>SPM1D: GEN vs each model</h2><p class=\"note\" id=\"spm-refused\">No SPM1D test: at most {most} participant{} with both \
             solutions per DOF, too few for a verdict (at least {} are needed: the legs of one child are not independent samples{}). \
             The curves and RMSD / r per participant stand without one.</p>",
            if most == 1 { "" } else { "s" },
            a.spm_min_participants,
            if most == 1 { ", and one child's pairs are its two legs, df = 1" } else { "" }
        );
    }
    let mut s = format!(
        "<h2>SPM1D: GEN vs each model</h2><p>Paired t-test, two-tailed, α = {}, on |simulated − measured mean| per DOF with left and right legs pooled \
         (A = GEN, B = model: t &gt; 0 where the model is closer to the measurement). Dashed: critical threshold ±t*; shaded: supra-threshold clusters.</p><div class=\"grid\">",
        a.alpha
    );
    if !refused.is_empty() {
        let _ = write!(
            s,
            "<p class=\"note\" id=\"spm-refused\">Not tested (fewer than {} participants): {}.</p>",
            a.spm_min_participants,
            esc(&refused.join("; "))
        );
    }
    let x = gait_x();
    for r in &a.spm {
        let title = format!("{} — GEN vs {}", dof(r.dof).map_or(r.dof, |d| d.label), r.model);
        match &r.result {
            SpmOutcome::Computed(inf) => {
                let mut plot = LinePlot::new(&title, "gait cycle (%)", "SPM{t}", (0.0, 100.0));
                let scale = 100.0 / (CYCLE_NODES - 1) as f64;
                for c in &inf.clusters {
                    plot.xspan(c.endpoints[0] * scale, c.endpoints[1] * scale, "#ff9900");
                }
                // a threshold far beyond the field (few pairs, e.g. df = 1) would flatten SPM{t}: say so instead
                let tmax = inf.t.iter().fold(0.0f64, |m, t| m.max(t.abs()));
                let on_scale = inf.zstar <= 3.0 * tmax.max(1.0);
                if on_scale {
                    plot.hline(inf.zstar, "#c00", true);
                    plot.hline(-inf.zstar, "#c00", true);
                }
                let label = format!("SPM{{t}}, t* = ±{:.2}{}", inf.zstar, if on_scale { "" } else { " (off scale)" });
                plot.line(&x, &inf.t, "#000", false, 1.5, &label);
                s += "<div>";
                s += &plot.render();
                if inf.clusters.is_empty() {
                    s += "<p>no supra-threshold cluster</p>";
                }
                for c in &inf.clusters {
                    let _ = write!(s, "<p>cluster {:.1}–{:.1} %: p = {:.4}</p>", c.endpoints[0] * scale, c.endpoints[1] * scale, c.p);
                }
                s += "</div>";
            }
            SpmOutcome::Refused(_) => {}
            SpmOutcome::Failed(e) => {
                let _ =
                    write!(s, "<div><h3>{}</h3><p class=\"note\">not computed ({} pairs): {}</p></div>", esc(&title), r.n_pairs, esc(e));
            }
        }
    }
    s + "</div>"
}

fn study_page(a: &StudyAnalysis) -> String {
    let mut b = String::from("<h2>Participants</h2><ul>");
    for p in &a.participants {
        let _ = write!(b, "<li><a href=\"{}.html\">{}</a>", esc(&p.id), esc(&p.id));
        let missing: Vec<String> = p
            .models
            .iter()
            .filter(|m| m.curves.is_none())
            .map(|m| format!("{}: {}", m.model, m.note.clone().unwrap_or_default()))
            .collect();
        if !missing.is_empty() {
            let _ = write!(b, " <span class=\"note\">({})</span>", esc(&missing.join("; ")));
        }
        let same: Vec<String> = p.models.iter().filter_map(|m| m.same.as_ref()).map(|a| format!("{} = {}", a.model, a.same_as)).collect();
        if !same.is_empty() {
            let _ = write!(b, " — same models, solved once: {}", esc(&same.join(", ")));
        }
        b += "</li>";
    }
    b += "</ul><h2>Agreement across participants</h2>";
    let _ = write!(
        b,
        "<p>Median [IQR] across participants of the mean RMSD and Pearson r over sagittal (hip flexion, knee flexion, ankle dorsiflexion) and \
         non-sagittal (hip adduction, rotation) DOFs; highlighted: difference from GEN of at least the minimal important difference \
         ({}° RMSD, {} r).</p>",
        crate::agreement::MID_RMSD_DEG,
        crate::agreement::MID_R
    );
    b += &summary_table(a);
    b += &spm_section(a);
    b += &shapley_section("Contributions of impairments (Shapley, on the medians)", &a.shapley);
    b += "<p>Every number is in ../analysis/ (analysis.json, metrics.csv, outcomes.csv, summary.csv, spm.csv, spm_clusters.csv, shapley.csv, curves.csv, selection.csv).</p>";
    page(&format!("Study {}", a.name), &b)
}
