//! summary.json, the outcome of `predgait simulate`: IPOPT's status, the
//! objective and its terms, the gait's figures, timings, and — for a run of
//! several guesses or a mesh continuation — the outcome of each. Written by
//! predgait-sim, read by the study (and by any solver standing in for
//! `predgait simulate` in a study, which writes the same fields).
//!
//! A number that is not finite (a NaN objective) is written as `null` and
//! read back as NaN.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The exit code of `predgait simulate` (and of a solver standing in for it)
/// for a run that ended without converging: its results are written, with
/// `converged: false` here. Errors exit 2, a converged run 0.
pub const NOT_CONVERGED_EXIT: i32 = 3;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// IPOPT ended with "Optimal Solution Found" (or an acceptable point).
    pub converged: bool,
    /// IPOPT's status.
    pub status: String,
    pub iterations: i64,
    #[serde(with = "nullable")]
    pub objective: f64,
    /// Each cost term's contribution to the objective.
    #[serde(default)]
    pub cost_terms: BTreeMap<String, f64>,
    /// m/s.
    pub speed: f64,
    /// One full gait cycle (s), also for a half-cycle problem.
    #[serde(with = "nullable")]
    pub gait_cycle_duration: f64,
    /// m.
    #[serde(with = "nullable")]
    pub stride_length: f64,
    /// Stance as % of the cycle per side (vertical GRF above 20 N).
    pub stance_percent: Sides,
    /// J/(kg·m), basal rate included.
    #[serde(with = "nullable")]
    pub cost_of_transport: f64,
    /// J/(kg·m), muscles only.
    #[serde(default = "nan", with = "nullable")]
    pub cost_of_transport_muscles: f64,
    pub solve_seconds: f64,
    #[serde(default)]
    pub evaluation_seconds: f64,
    pub n_variables: usize,
    pub n_constraints: usize,
    /// The guess as given (quasi-random, a motion file, an earlier solution).
    #[serde(default)]
    pub guess: String,
    /// The factor on the objective handed to IPOPT.
    #[serde(default = "one")]
    pub objective_scaling: f64,
    /// The subject scale factors of the cost (seed eq. 2–3): s₁ on the
    /// metabolic term, s₄ on the passive-torque term; 1 for the generic
    /// model and in summaries written before they were reported.
    #[serde(default = "one")]
    pub s1: f64,
    #[serde(default = "one")]
    pub s4: f64,
    /// Not converged: where the Lagrangian's gradient is largest.
    #[serde(default)]
    pub largest_dual_residuals: Vec<DualResidual>,
    /// The coarse stages solved first (mesh continuation), in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mesh_continuation: Vec<StageOutcome>,
    /// The stages' and this solve's seconds together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total_solve_seconds: Option<f64>,
    /// Several guesses: the one whose solution this is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selected_guess: Option<String>,
    /// Several guesses: each one's outcome.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub guesses: Vec<GuessOutcome>,
    /// The OpenBLAS kernels the solve's linear algebra ran on (e.g.
    /// "Haswell"); the path from a quasi-random guess may differ between
    /// kernels (predgait_ipopt::reproducible).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blas_kernels: Option<String>,
}

/// Right and left (NaN, written as `null`, for a solve with no solution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sides {
    #[serde(with = "nullable")]
    pub r: f64,
    #[serde(with = "nullable")]
    pub l: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DualResidual {
    pub variable: String,
    pub residual: f64,
}

/// A coarse stage of a mesh continuation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageOutcome {
    pub mesh_intervals: usize,
    /// The stage solved a half gait cycle (mirrored into a full one for the
    /// next stage).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub half_cycle: bool,
    /// Relative to the run's folder (`mesh-N`).
    pub folder: String,
    pub status: String,
    pub iterations: i64,
    pub solve_seconds: f64,
}

/// One guess of a run of several.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuessOutcome {
    pub guess: String,
    /// Relative to the run's folder (`guess-K`).
    pub folder: String,
    pub converged: bool,
    pub status: String,
    #[serde(with = "nullable")]
    pub objective: f64,
    pub iterations: i64,
}

impl Summary {
    /// Read `path` (a summary.json).
    pub fn read(path: &Path) -> Result<Summary, crate::FormatError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| crate::FormatError::new(&file, "", e.to_string()))?;
        crate::FormatError::from_json(&text, &file)
    }

    /// Write `path` (pretty-printed JSON).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, serde_json::to_string_pretty(self).expect("a summary is JSON-representable"))
    }

    /// The summary of a solve that ended without a solution to report (a
    /// solver process killed before it wrote one): not converged, `status`
    /// saying why, every figure of the solution NaN (`null`) and no
    /// iterations or problem size known.
    pub fn without_solution(status: String, speed: f64, guess: String, solve_seconds: f64) -> Summary {
        Summary {
            converged: false,
            status,
            iterations: 0,
            objective: f64::NAN,
            cost_terms: BTreeMap::new(),
            speed,
            gait_cycle_duration: f64::NAN,
            stride_length: f64::NAN,
            stance_percent: Sides { r: f64::NAN, l: f64::NAN },
            cost_of_transport: f64::NAN,
            cost_of_transport_muscles: f64::NAN,
            solve_seconds,
            evaluation_seconds: 0.0,
            n_variables: 0,
            n_constraints: 0,
            guess,
            objective_scaling: 1.0,
            s1: 1.0,
            s4: 1.0,
            largest_dual_residuals: Vec::new(),
            mesh_continuation: Vec::new(),
            total_solve_seconds: None,
            selected_guess: None,
            guesses: Vec::new(),
            blas_kernels: None,
        }
    }

    /// The seed's rule among several solves: the converged one with the
    /// lowest objective; if none converged, the lowest objective of all.
    /// None for an empty list.
    pub fn select<'a>(summaries: impl IntoIterator<Item = &'a Summary>) -> Option<usize> {
        let all: Vec<&Summary> = summaries.into_iter().collect();
        let any_converged = all.iter().any(|s| s.converged);
        let cost = |s: &Summary| if s.objective.is_nan() { f64::INFINITY } else { s.objective };
        (0..all.len()).filter(|&i| !any_converged || all[i].converged).min_by(|&a, &b| cost(all[a]).total_cmp(&cost(all[b])))
    }
}

fn nan() -> f64 {
    f64::NAN
}

fn one() -> f64 {
    1.0
}

/// f64 as a JSON number, or `null` where it is not finite.
mod nullable {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(converged: bool, objective: f64) -> Summary {
        Summary {
            converged,
            status: "Solve_Succeeded".into(),
            iterations: 10,
            objective,
            cost_terms: BTreeMap::from([("metabolic_energy".to_string(), 1.5)]),
            speed: 1.2,
            gait_cycle_duration: 1.1,
            stride_length: 1.32,
            stance_percent: Sides { r: 60.0, l: 61.0 },
            cost_of_transport: 3.2,
            cost_of_transport_muscles: 2.1,
            solve_seconds: 5.0,
            evaluation_seconds: 1.0,
            n_variables: 100,
            n_constraints: 90,
            guess: "quasi-random".into(),
            objective_scaling: 1.0,
            s1: 1.0,
            s4: 1.0,
            largest_dual_residuals: Vec::new(),
            mesh_continuation: Vec::new(),
            total_solve_seconds: None,
            selected_guess: None,
            guesses: Vec::new(),
            blas_kernels: None,
        }
    }

    #[test]
    fn lowest_cost_converged_solution_is_selected() {
        let s = [summary(true, 3.0), summary(false, 1.0), summary(true, 2.0)];
        assert_eq!(Summary::select(&s), Some(2));
        let s = [summary(true, 3.0), summary(false, 1.0)];
        assert_eq!(Summary::select(&s), Some(0));
        let s = [summary(false, 3.0), summary(false, 1.0)];
        assert_eq!(Summary::select(&s), Some(1));
        let s = [summary(false, f64::NAN), summary(false, 7.0)];
        assert_eq!(Summary::select(&s), Some(1));
        assert_eq!(Summary::select(&[]), None);
    }

    #[test]
    fn a_nan_objective_is_written_as_null_and_read_back_as_nan() {
        let text = serde_json::to_string(&summary(false, f64::NAN)).unwrap();
        assert!(text.contains("\"objective\":null"), "{text}");
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert!(back.objective.is_nan());
        let mut s = summary(true, 2.5);
        s.guesses.push(GuessOutcome {
            guess: "a.mot".into(),
            folder: "out/guess-1".into(),
            converged: true,
            status: "Solve_Succeeded".into(),
            objective: 2.5,
            iterations: 3,
        });
        let back: Summary = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn a_summary_without_a_solution_is_written_with_nulls_and_read_back() {
        let s = Summary::without_solution("Stalled: killed".into(), 1.2, "quasi-random".into(), 130.0);
        let text = serde_json::to_string(&s).unwrap();
        assert!(text.contains("\"stance_percent\":{\"r\":null,\"l\":null}"), "{text}");
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert!(!back.converged && back.objective.is_nan() && back.stance_percent.r.is_nan() && back.cost_of_transport.is_nan());
        assert_eq!((back.status.as_str(), back.solve_seconds, back.speed), ("Stalled: killed", 130.0, 1.2));
        // Not converged and no objective: never selected over a solve with one.
        assert_eq!(Summary::select(&[back, summary(false, 7.0)]), Some(1));
    }

    #[test]
    fn a_summary_written_before_the_scale_factors_reads_them_as_one() {
        let mut v = serde_json::to_value(summary(true, 2.0)).unwrap();
        let o = v.as_object_mut().unwrap();
        assert_eq!((o.remove("s1"), o.remove("s4")), (Some(1.0.into()), Some(1.0.into())));
        let back: Summary = serde_json::from_value(v).unwrap();
        assert_eq!((back.s1, back.s4), (1.0, 1.0));
    }

    #[test]
    fn a_summary_without_its_required_fields_is_refused() {
        let e = serde_json::from_str::<Summary>("{\"converged\": true}").unwrap_err().to_string();
        assert!(e.contains("missing field"), "{e}");
    }
}
