"""The Python package against the CLI's contracts and the spm1d fixtures
(`pip install .` first; run with `python -m pytest python/tests`)."""

import json
import os

import numpy as np
import pytest

import predgait

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
MODEL = os.path.join(ROOT, "models", "registry", "gait9dof18musc.osim")


def test_model_inspect_has_the_clis_fields():
    m = predgait.Model(MODEL)
    d = m.inspect()
    assert set(d) == {"name", "file", "mass", "coordinates", "bodies", "muscles", "forces"}
    assert len(m.muscles) == 18 and "soleus_r" in m.muscles
    assert "pelvis_tx" in m.coordinates
    c = d["coordinates"][0]
    assert set(c) == {"name", "default", "range", "motion_type", "locked", "clamped", "joint"}
    mu = d["muscles"][0]
    assert {"max_isometric_force", "optimal_fiber_length", "tendon_slack_length", "spanned_coordinates"} <= set(mu)


def test_a_missing_model_raises_with_the_file_named():
    with pytest.raises(predgait.PredgaitError, match="nope.osim"):
        predgait.Model("nope.osim")


def test_shapley_values_sum_to_the_full_effect():
    v = {"GEN": 10.0, "W": 12.0, "C": 15.0, "G": 11.0, "WC": 18.0, "WG": 13.5, "CG": 16.0, "WCG": 21.0}
    r = predgait.stats.shapley(v)
    assert r["W"] + r["C"] + r["G"] == pytest.approx(v["WCG"] - v["GEN"], abs=1e-12)
    # I_WC = ½[(v(WC) − v(W) − v(C) + v(∅)) + (v(WCG) − v(WG) − v(CG) + v(G))]
    i_wc = 0.5 * ((18.0 - 12.0 - 15.0 + 10.0) + (21.0 - 13.5 - 16.0 + 11.0))
    assert r["pairs"]["WC"] == pytest.approx(i_wc, abs=1e-12)
    with pytest.raises(predgait.PredgaitError, match="WCG"):
        predgait.stats.shapley({k: x for k, x in v.items() if k != "WCG"})


def test_spm_paired_equals_spm1d():
    fixtures = json.load(open(os.path.join(ROOT, "fixtures", "spm", "spm_cases.json")))
    for case in fixtures["cases"][:3]:
        for inf in case["inferences"]:
            r = predgait.stats.spm_paired(np.array(case["A"]), np.array(case["B"]), inf["alpha"], inf["two_tailed"])
            assert np.allclose(r["t"], case["t"], rtol=1e-10, atol=1e-12), case["name"]
            assert r["zstar"] == pytest.approx(inf["zstar"], rel=1e-8)
            assert r["h0_rejected"] == inf["h0_rejected"]
            assert len(r["clusters"]) == len(inf["clusters"])


def test_simulate_returns_the_summary_and_trajectories(tmp_path):
    lines = []
    out = tmp_path / "out"
    r = predgait.simulate(predgait.Model(MODEL), speed=1.2, mesh=4, max_iter=3, out=out, progress=lines.append)
    assert not r.converged and r.summary["iterations"] == 3
    assert r.summary["status"] == "Maximum Number of Iterations Exceeded"
    assert any("variables" in l for l in lines), lines
    k = r.trajectories["kinematics"]
    assert k.in_degrees and k.data.shape == (5, len(k.columns))
    assert "pelvis_tx" in k.columns and "soleus_r/activation" in k.columns
    g = r.trajectories["grf"]
    assert g["ground_force_r_vy"].shape == (5,)
    assert (out / "summary.json").is_file() and (out / "external_loads.xml").is_file()
    # OpenBLAS's kernels as the CLI pins them (predgait's import set
    # OPENBLAS_CORETYPE, or it was set before), named in the summary.
    core = os.environ.get("OPENBLAS_CORETYPE")
    if core is not None:
        assert r.summary["blas_kernels"].lower() == core.lower()
    # The files agree with what was returned.
    assert json.load(open(out / "summary.json"))["objective"] == pytest.approx(r.summary["objective"], rel=1e-15)
    # A non-empty folder is refused, as by the CLI.
    with pytest.raises(predgait.PredgaitError, match="not empty|--force|force"):
        predgait.simulate(MODEL, mesh=4, max_iter=1, out=out)


def test_runs_of_one_geometry_share_the_surrogate_cache(tmp_path):
    cache = tmp_path / "surrogates"
    lines = []
    a = predgait.simulate(MODEL, speed=1.2, mesh=4, max_iter=2, out=tmp_path / "a", surrogate_cache=cache, progress=lines.append)
    assert any("surrogates fitted and stored in" in l for l in lines), lines
    files = list(cache.iterdir())
    assert len(files) == 1 and files[0].suffix == ".json"
    lines.clear()
    b = predgait.simulate(MODEL, speed=1.2, mesh=4, max_iter=2, out=tmp_path / "b", surrogate_cache=cache, progress=lines.append)
    assert any("surrogates read from" in l for l in lines), lines
    # The same fit read back: the same iterates.
    assert b.summary["objective"] == a.summary["objective"]
    # Without a cache folder, the run keeps its own in its output folder.
    predgait.simulate(MODEL, speed=1.2, mesh=4, max_iter=0, out=tmp_path / "c")
    assert len(list((tmp_path / "c" / ".surrogates").iterdir())) == 1


def test_simulate_without_out_and_to_pandas():
    r = predgait.simulate(MODEL, speed=1.2, mesh=4, max_iter=1, cycles=2)
    # Two cycles of 4 intervals, the joining sample once.
    assert r.out is None and r.trajectories["joint_torques"].data.shape[0] == 9
    assert r.trajectories["kinematics"].title.endswith("(2 gait cycles)")
    pd = pytest.importorskip("pandas")
    df = r.to_pandas("kinematics")
    assert isinstance(df, pd.DataFrame) and df.index.name == "time"


def test_bad_config_raises_the_clis_message(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[simulation]\nmesh_intervalls = 10\n")
    with pytest.raises(predgait.PredgaitError, match="mesh_intervalls"):
        predgait.simulate(MODEL, config=cfg, out=tmp_path / "o")
    with pytest.raises(predgait.PredgaitError, match="speed"):
        predgait.simulate(MODEL, speed=-1.0, out=tmp_path / "o")


def _built_cli():
    """The predgait binary of this checkout (PREDGAIT_BIN, or the one cargo built)."""
    for p in [os.environ.get("PREDGAIT_BIN"), os.path.join(ROOT, "target", "release", "predgait"), os.path.join(ROOT, "target", "debug", "predgait")]:
        if p and os.path.isfile(p):
            return p
    return None


def test_inspect_equals_the_clis_json():
    import subprocess

    cli = _built_cli()
    if cli is None:
        pytest.skip("no predgait binary built (cargo build -p predgait, or PREDGAIT_BIN)")
    text = subprocess.run([cli, "model", "inspect", MODEL, "--json"], check=True, capture_output=True, text=True).stdout
    assert predgait.Model(MODEL).inspect() == json.loads(text)


def test_personalize_writes_the_eight_models(tmp_path):
    model = os.path.join(ROOT, "..", "shared", "models", "cp", "BCN_CP1_PredSim.osim")
    if not os.path.exists(model):
        pytest.skip("../shared/models/cp/BCN_CP1_PredSim.osim absent")
    exam = os.path.join(ROOT, "fixtures", "personalize", "exam.toml")
    part = tmp_path / "participant.toml"
    part.write_text(f'[participant]\nid = "FIX"\nmodel = "{os.path.abspath(model)}"\nmass = 64.7\nspeed = 1.124\nexam = "{os.path.abspath(exam)}"\n')
    r = predgait.personalize(part, tmp_path / "out")
    names = sorted(os.path.basename(f) for f in r["files"] if f.endswith(".osim"))
    assert names == sorted(f"FIX_{v}.osim" for v in ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"])
    assert (tmp_path / "out" / "personalization.json").is_file()
    # A variant simulated with its personalization (as --personalization/--variant).
    w = tmp_path / "out" / "FIX_W.osim"
    p = tmp_path / "out" / "personalization.json"
    res = predgait.simulate(w, mesh=4, max_iter=0, personalization=p, variant="W", out=tmp_path / "sim")
    assert res.summary["converged"] is False and res.summary["iterations"] == 0
    with pytest.raises(predgait.PredgaitError, match="together"):
        predgait.simulate(w, mesh=4, max_iter=0, variant="W", out=tmp_path / "sim2")
    with pytest.raises(predgait.PredgaitError, match="XYZ"):
        predgait.simulate(w, mesh=4, max_iter=0, personalization=p, variant="XYZ", out=tmp_path / "sim3")
    with pytest.raises(predgait.PredgaitError, match="participant.toml"):
        bad = tmp_path / "bad" / "participant.toml"
        bad.parent.mkdir()
        bad.write_text('[participant]\nid = "FIX"\n')
        predgait.personalize(bad, tmp_path / "out2")


def test_eval_equals_the_clis_json(tmp_path):
    import subprocess

    m = predgait.Model(MODEL)
    state = {"q": {"knee_angle_r": -0.5, "hip_flexion_r": 0.3}, "qdot": {"knee_angle_r": 1.0}, "activation": {"soleus_r": 0.4}}
    r = m.eval(state, limit_torques="predsim")
    assert {"generalized_forces", "muscles", "bodies", "total_metabolic_rate", "contact_forces", "passive_torques", "actuators"} <= set(r)
    assert r["muscles"]["soleus_r"]["tendon_force"] > 0
    with pytest.raises(predgait.PredgaitError, match="unknown coordinate 'knee'"):
        m.eval({"q": {"knee": 1.0}})
    with pytest.raises(predgait.PredgaitError, match="limit_torques"):
        m.eval(limit_torques="opensim")
    cli = _built_cli()
    if cli is None:
        pytest.skip("no predgait binary built (cargo build -p predgait, or PREDGAIT_BIN)")
    f = tmp_path / "state.json"
    f.write_text(json.dumps(state))
    text = subprocess.run([cli, "model", "eval", MODEL, "--state", str(f), "--limit-torques", "predsim", "--json"], check=True, capture_output=True, text=True).stdout
    assert r == json.loads(text)
