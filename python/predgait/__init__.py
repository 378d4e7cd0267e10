"""predgait from Python: models, predictive simulation, personalization and the
study's statistics, through predgait's Rust library (no subprocess).

    import predgait
    model = predgait.Model("models/registry/gait9dof18musc.osim")
    result = predgait.simulate(model, speed=1.2, mesh=25, out="out/demo",
                               config="examples/demo-gait9.toml",
                               progress=print)
    result.summary["objective"], result.trajectories["kinematics"].columns

Errors raise predgait.PredgaitError (a RuntimeError) with the message the CLI
prints for the same input.
"""

import json
import os
import tempfile


def _pin_blas_kernels():
    """OpenBLAS's AVX2 kernels ("Haswell") on every machine that has AVX2
    and FMA, as the predgait CLI runs them: a solve's IPOPT path from a
    quasi-random guess depends on the kernels' rounding. OpenBLAS reads
    OPENBLAS_CORETYPE when the extension module loads it, so this runs before
    the imports (numpy's too, should it share the system's OpenBLAS); a
    value already set is kept."""
    if "OPENBLAS_CORETYPE" in os.environ:
        return
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        return
    if "avx2" in flags and "fma" in flags:
        os.environ["OPENBLAS_CORETYPE"] = "Haswell"


_pin_blas_kernels()

import numpy as np  # noqa: E402

from . import _native, stats  # noqa: E402
from ._native import PredgaitError

__all__ = ["Model", "simulate", "personalize", "Result", "Table", "PredgaitError", "stats"]


class Model:
    """An OpenSim model (.osim, 3.x or 4.x) as predgait reads it."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self._inspect = json.loads(_native.inspect(self.path))

    def inspect(self):
        """The fields of `predgait model inspect --json`: name, file, mass,
        coordinates, bodies, muscles, forces."""
        return json.loads(json.dumps(self._inspect))

    def eval(self, state=None, limit_torques="none"):
        """The fields of `predgait model eval --json` at `state`, a dict
        {"q": {coordinate: value}, "qdot": …, "qddot": …, "activation":
        {muscle: a}, "normalized_tendon_force": …,
        "normalized_tendon_force_derivative": …, "excitation": …,
        "actuator_activation": {name: a}} (missing entries: OpenSim's default
        state); limit_torques "predsim" adds PredSim's limit torques."""
        text = None if state is None else json.dumps(state)
        return json.loads(_native.eval(self.path, text, limit_torques))

    @property
    def name(self):
        return self._inspect["name"]

    @property
    def coordinates(self):
        return [c["name"] for c in self._inspect["coordinates"]]

    @property
    def muscles(self):
        return [m["name"] for m in self._inspect["muscles"]]

    def __repr__(self):
        return f"predgait.Model({self.path!r})"


class Table:
    """A .mot/.sto file: `time` (1-D array), `columns` (the labels after
    time) and `data` (rows × columns, SI units; degrees where the file says
    inDegrees=yes, as written)."""

    def __init__(self, path):
        with open(path) as f:
            lines = f.read().splitlines()
        end = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
        self.title = lines[0].strip()
        self.in_degrees = any(l.strip() == "inDegrees=yes" for l in lines[:end])
        labels = lines[end + 1].split("\t")
        values = np.array([[float(v) for v in l.split("\t")] for l in lines[end + 2 :] if l.strip()])
        self.time = values[:, 0]
        self.columns = labels[1:]
        self.data = values[:, 1:]

    def __getitem__(self, column):
        return self.data[:, self.columns.index(column)]

    def to_pandas(self):
        """A pandas DataFrame indexed by time (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.data, index=pd.Index(self.time, name="time"), columns=self.columns)


_TABLES = {
    "kinematics": "kinematics.mot",
    "grf": "grf.mot",
    "joint_torques": "joint_torques.sto",
    "speeds": "speeds.sto",
    "muscles": "muscles.sto",
}


class Result:
    """A simulation's outcome: `summary` (summary.json as a dict), `out` (the
    folder of its files) and `trajectories` (name → Table: kinematics, grf,
    joint_torques, speeds, muscles)."""

    def __init__(self, summary, out):
        self.summary = summary
        self.out = out
        self.trajectories = {k: Table(os.path.join(out, f)) for k, f in _TABLES.items() if os.path.exists(os.path.join(out, f))}

    @property
    def converged(self):
        return bool(self.summary["converged"])

    def to_pandas(self, name="kinematics"):
        """One of the trajectories as a pandas DataFrame."""
        return self.trajectories[name].to_pandas()

    def __repr__(self):
        s = self.summary
        return f"<predgait.Result {s['status']!r}, objective {s['objective']}, in {self.out}>"


def simulate(model, config=None, speed=None, guesses=None, mesh=None, max_iter=None, out=None, force=False, progress=None, cycles=None,
             personalization=None, variant=None, jobs=None, surrogate_cache=None):
    """Solve the predictive simulation (`predgait simulate`, in this process).

    model: a Model or a path; config: a SIM.toml; speed (m/s), mesh
    (intervals), max_iter over it; guesses: a list of "quasi-random", motion
    files or earlier results (folders or solution.bin); out: the folder the
    files go to (absent or empty, or replaced with force=True; a temporary
    folder when None, its trajectories read before it is removed);
    progress: a callable receiving each progress line (None: quiet);
    cycles: gait cycles written into the OpenSim files (default the
    config's output_cycles, 1); personalization, variant: a
    personalization.json of `personalize` and one of its models (GEN, W,
    C, G, WC, WG, CG, WCG), together; jobs: guesses solved at a time
    (in this process they take turns: IPOPT's MUMPS is not re-entrant);
    surrogate_cache: a folder where the muscle-geometry surrogates are
    fitted once and read by every run of the same geometry (default: out's
    .surrogates, for this run's solves only).
    Returns a Result; a run that ends without converging is a Result with
    summary["converged"] False.
    """
    path = model.path if isinstance(model, Model) else os.fspath(model)
    personalization = os.fspath(personalization) if personalization is not None else None
    guesses = [os.fspath(g) for g in guesses] if guesses is not None else None
    config = os.fspath(config) if config is not None else None
    surrogate_cache = os.fspath(surrogate_cache) if surrogate_cache is not None else None
    if out is None:
        with tempfile.TemporaryDirectory(prefix="predgait-") as tmp:
            target = os.path.join(tmp, "out")
            summary = json.loads(_native.simulate(path, target, config, speed, guesses, mesh, max_iter, force, progress, cycles, personalization, variant, jobs, surrogate_cache))
            result = Result(summary, target)
            result.out = None
            return result
    out = os.fspath(out)
    summary = json.loads(_native.simulate(path, out, config, speed, guesses, mesh, max_iter, force, progress, cycles, personalization, variant, jobs, surrogate_cache))
    return Result(summary, out)


def personalize(participant_toml, out):
    """`predgait personalize PARTICIPANT.toml --out DIR`: returns
    {"files": [...], "warnings": [...], "notes": [...]}."""
    return json.loads(_native.personalize(os.fspath(participant_toml), os.fspath(out)))
