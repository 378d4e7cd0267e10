//! `predgait stats …`: the study's statistics as standalone commands.

use predgait_study::{shapley, ttest_paired, EightModels};
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand, Debug)]
pub enum StatsCommand {
    /// SPM{t} of A − B (paired) with random-field-theory inference, as spm1d's ttest_paired
    SpmPaired(SpmPairedArgs),
    /// Shapley values of the three impairments and their pair interactions
    Shapley(ShapleyArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct SpmPairedArgs {
    /// A: one row per observation, one column per node, comma-separated, no header
    #[arg(long, value_name = "A.csv")]
    pub a: PathBuf,
    /// B: as A, pairs in the same row order
    #[arg(long, value_name = "B.csv")]
    pub b: PathBuf,
    /// Significance level
    #[arg(long, value_name = "ALPHA", default_value_t = 0.05, value_parser = crate::cli::open_unit_interval, allow_negative_numbers = true)]
    pub alpha: f64,
    /// One-tailed inference (default: two-tailed)
    #[arg(long)]
    pub one_tailed: bool,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug, Clone)]
pub struct ShapleyArgs {
    /// JSON mapping GEN, W, C, G, WC, WG, CG, WCG to a number
    #[arg(long, value_name = "V.json")]
    pub values: PathBuf,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

pub fn run(command: &StatsCommand) -> Result<(), String> {
    match command {
        StatsCommand::SpmPaired(a) => spm_paired(a),
        StatsCommand::Shapley(a) => shapley_cmd(a),
    }
}

/// Rows of numbers from a comma-separated file without header.
fn read_csv(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split(',')
            .enumerate()
            .map(|(j, t)| {
                let v: f64 =
                    t.trim().parse().map_err(|_| format!("{file}:{}: column {}: expected a number, found '{}'", i + 1, j + 1, t.trim()))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(format!("{file}:{}: column {}: non-finite value", i + 1, j + 1))
                }
            })
            .collect::<Result<Vec<f64>, String>>()?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(format!("{file}: no data rows"));
    }
    Ok(rows)
}

fn spm_paired(args: &SpmPairedArgs) -> Result<(), String> {
    let a = read_csv(&args.a)?;
    let b = read_csv(&args.b)?;
    let alpha = args.alpha;
    let t = ttest_paired(&a, &b).map_err(|e| e.to_string())?;
    let inf = t.inference(alpha, !args.one_tailed).map_err(|e| e.to_string())?;
    let v = inf.to_json();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
    } else {
        println!("SPM{{t}} paired, df = {}, FWHM = {}, z* = {}", v["df"], v["fwhm"], v["zstar"]);
        println!("h0 rejected: {}", v["h0_rejected"]);
        for c in v["clusters"].as_array().into_iter().flatten() {
            println!("  cluster {} … {}: p = {}", c["endpoints"][0], c["endpoints"][1], c["p"]);
        }
    }
    Ok(())
}

fn shapley_cmd(args: &ShapleyArgs) -> Result<(), String> {
    let path = args.values.display();
    let text = std::fs::read_to_string(&args.values).map_err(|e| format!("{path}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{path}: invalid JSON: {e}"))?;
    let m = EightModels::from_json(&v).map_err(|e| format!("{path}: {e}"))?;
    let r = shapley(&m).to_json();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?);
    } else {
        println!("Shapley values: W {}  C {}  G {}", r["W"], r["C"], r["G"]);
        println!("pair interactions: WC {}  WG {}  CG {}", r["pairs"]["WC"], r["pairs"]["WG"], r["pairs"]["CG"]);
    }
    Ok(())
}
