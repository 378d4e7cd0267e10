//! Errors of the statistics module. Every failure is reported as a value; nothing here panics on bad input.

use std::fmt;

/// Which of the two paired data sets an input error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sample {
    /// The first argument of [`crate::spm::ttest_paired`] (the minuend, e.g. the simulation).
    A,
    /// The second argument (the subtrahend, e.g. the measurement).
    B,
}

impl fmt::Display for Sample {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sample::A => "A",
            Sample::B => "B",
        })
    }
}

/// Errors of [`crate::spm`] and [`crate::shapley`](mod@crate::shapley).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A paired t-test needs at least two pairs (one residual degree of freedom).
    #[error("paired t-test needs at least 2 pairs (rows), got {pairs}")]
    TooFewPairs { pairs: usize },
    /// A and B have different numbers of rows (observations) or columns (nodes).
    #[error(
        "A and B must have the same shape (rows = paired observations, columns = nodes): \
         A is {a_rows}×{a_nodes}, B is {b_rows}×{b_nodes}"
    )]
    ShapeMismatch { a_rows: usize, a_nodes: usize, b_rows: usize, b_nodes: usize },
    /// A row whose length differs from the first row of the same sample.
    #[error("ragged rows: row {row} of {sample} has {len} nodes, row 0 has {expected}")]
    RaggedRow { sample: Sample, row: usize, len: usize, expected: usize },
    /// A 1D field needs at least two nodes (spm1d treats one node as a 0D test).
    #[error("a 1D SPM needs at least 2 nodes per curve, got {nodes}")]
    TooFewNodes { nodes: usize },
    /// NaN or ±∞ in the data.
    #[error("non-finite value {value} in {sample} at row {row}, node {node}")]
    NonFinite { sample: Sample, row: usize, node: usize, value: f64 },
    /// All paired differences A − B are equal at these nodes (zero variance), so the t statistic is
    /// undefined there and the smoothness estimate breaks down (spm1d refuses such data as well).
    /// `nodes.len() == n_nodes` means zero variance at every node.
    #[error("{}", zero_variance(.nodes, *.n_nodes))]
    ZeroVariance { nodes: Vec<usize>, n_nodes: usize },
    /// The significance level must be finite, positive and (after halving for two-tailed tests) below 0.5.
    #[error(
        "invalid alpha {alpha} ({}): need 0 < alpha < {}",
        if *.two_tailed { "two-tailed" } else { "one-tailed" },
        if *.two_tailed { "1" } else { "0.5" }
    )]
    InvalidAlpha { alpha: f64, two_tailed: bool },
    /// The critical-threshold search produced a non-finite value (should not happen for valid input).
    #[error("the RFT critical threshold for alpha = {alpha} is not finite")]
    NoThreshold { alpha: f64 },
    /// A model key (GEN, W, C, G, WC, WG, CG, WCG) is missing from the Shapley input.
    #[error("missing model value \"{key}\" (need GEN, W, C, G, WC, WG, CG, WCG)")]
    MissingKey { key: &'static str },
    /// A key that is not one of the eight model names.
    #[error("unknown model key \"{key}\" (expected GEN, W, C, G, WC, WG, CG, WCG)")]
    UnknownKey { key: String },
    /// A model value that is NaN or ±∞ (or not a number at all in JSON input).
    #[error("model value \"{key}\": {detail}")]
    InvalidValue { key: String, detail: String },
    /// The Shapley input JSON is not an object.
    #[error("Shapley input must be a JSON object {{\"GEN\": x, \"W\": x, …, \"WCG\": x}}")]
    NotAnObject,
}

fn fmt_nodes(nodes: &[usize]) -> String {
    const SHOW: usize = 20;
    let mut s: Vec<String> = nodes.iter().take(SHOW).map(|n| n.to_string()).collect();
    if nodes.len() > SHOW {
        s.push(format!("… ({} more)", nodes.len() - SHOW));
    }
    s.join(", ")
}

/// The message of [`StatsError::ZeroVariance`].
fn zero_variance(nodes: &[usize], n_nodes: usize) -> String {
    if nodes.len() == n_nodes {
        format!(
            "the paired differences A − B have zero variance at every node (all {n_nodes} nodes): \
             each node's differences are identical across the pairs, so the t statistic and \
             the field smoothness are undefined"
        )
    } else {
        format!(
            "the paired differences A − B have zero variance at {} of {n_nodes} nodes (nodes {}): \
             the differences are identical across the pairs there, so the t statistic is undefined \
             and the smoothness (FWHM) estimate breaks down; spm1d rejects such data too \
             (crop or mask those nodes)",
            nodes.len(),
            fmt_nodes(nodes)
        )
    }
}
