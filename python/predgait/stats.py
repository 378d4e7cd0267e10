"""The study's statistics, as `predgait stats … --json` returns them."""

import json

import numpy as np

from . import _native


def spm_paired(a, b, alpha=0.05, two_tailed=True):
    """SPM{t} paired t-test of A − B with random-field-theory inference
    (spm1d 0.4's ttest_paired(A, B).inference(alpha, two_tailed)): a and b
    are (observations × nodes) arrays, pairs in the same row order. Returns
    {"t", "df", "fwhm", "resels", "zstar", "clusters", "h0_rejected"}."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return json.loads(_native.spm_paired(a.tolist(), b.tolist(), float(alpha), bool(two_tailed)))


def shapley(values):
    """Shapley values of W, C, G and the pair interaction indices from the
    eight models' values (a dict GEN, W, C, G, WC, WG, CG, WCG → number).
    Returns {"W", "C", "G", "pairs": {"WC", "WG", "CG"}}."""
    return json.loads(_native.shapley(json.dumps({k: float(v) for k, v in dict(values).items()})))
