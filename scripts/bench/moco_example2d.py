#!/usr/bin/env python3
# Run:  python3 scripts/bench/moco_example2d.py [--data DIR] [--out FILE]
#       extra: [--mesh N] [--max-iter N] [--only tracking|predictive|both] [--log FILE]
#       smoke test (seconds, not a benchmark): ... --mesh 5 --max-iter 3
"""Wall time and IPOPT iterations of OpenSim Moco on its own 2-D walking example.

The formulation is taken from OpenSim Moco's "example2DWalking" (C++ original
by Antoine Falisse, OpenSim/Examples/Moco/example2DWalking/example2DWalking.cpp;
Python port by Brian Umberger, Bindings/Python/examples/Moco/example2DWalking/
example2DWalking.py in opensim-core, Apache-2.0).  It is re-expressed here so
that the numbers can sit next to predgait's in the benchmark table; no example
output files are written.

Problems (half a gait cycle, one step, mirrored by the symmetry goal):

  tracking    MocoTrack of referenceCoordinates.sto (6 Hz low-pass, positions
              and their derivatives tracked, weight 1, tracked states used as
              the guess), t in [0, 0.47008941] s; goals: the default
              control_effort goal re-weighted to 10, a MocoPeriodicityGoal that
              maps every _r state on its _l twin (and back), every unsided
              coordinate state on itself except pelvis_tx/value, and the
              /lumbarAct control on itself; a MocoContactTrackingGoal (weight 1)
              of referenceGRF.sto via the Right_GRF/Left_GRF ExternalLoads,
              with the error projected on the x-y plane.
  predictive  MocoStudy from the tracking solution as guess: the same symmetry
              goal, MocoAverageSpeedGoal 1.2 m/s, MocoControlGoal weight 10,
              exponent 3, divided by displacement; t0 = 0, tf in [0.4, 0.6] s.

Both share the example's state bounds and solver settings: MocoCasADiSolver,
IPOPT, convergence and constraint tolerance 1e-4, --mesh intervals (example:
50), --max-iter iterations (example: 1000).  Deviation for benchmarking: the
solver runs single-threaded (set_parallel(0), OMP/BLAS threads 1) so that the
time is comparable with predgait's and does not take cores from other jobs.

Measured per problem: wall seconds around study.solve() (includes CasADi's
function construction), Moco's own solver duration, setup seconds (model
processing and problem building), IPOPT iterations, success, status,
objective, mesh intervals.  If the tracking solve fails, its solution is
unsealed and still used as the predictive guess (as Moco requires for failed
solutions), and the JSON records that.

Output: one markdown table row per problem on stdout and a JSON file (--out).
Moco's and IPOPT's console output goes to --log (default: next to --out).
Exits 0 with a line "SKIP ..." when the data folder is missing.
"""

import argparse
import contextlib
import json
import math
import os
import platform
import sys
import tempfile
import time

# Single-threaded linear algebra; must be set before the OpenSim libraries load.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("OPENSIM_MOCO_PARALLEL", "0")

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
DEFAULT_DATA = os.path.normpath(os.path.join(REPO, "..", "shared", "data", "moco2d"))
DEFAULT_OUT = os.path.join("out", "moco_example2d.json")
INPUTS = ("2D_gait.osim", "referenceCoordinates.sto", "referenceGRF.sto")

TRACK_T1 = 0.47008941          # end time of the reference half cycle [s]
PRED_TF_BOUNDS = (0.4, 0.6)    # predictive final-time bounds [s]
SPEED = 1.2                    # predictive average speed [m/s]
TOL = 1e-4                     # IPOPT convergence and constraint tolerance
W_EFFORT, W_STATES, W_GRF = 10.0, 1.0, 1.0

DEG = math.pi / 180.0
# Coordinate value bounds shared by both problems (example's "Bounds").
BOUNDS = {
    "/jointset/groundPelvis/pelvis_tilt/value": (-20 * DEG, -10 * DEG),
    "/jointset/groundPelvis/pelvis_tx/value": (0.0, 1.0),
    "/jointset/groundPelvis/pelvis_ty/value": (0.75, 1.25),
    "/jointset/hip_l/hip_flexion_l/value": (-10 * DEG, 60 * DEG),
    "/jointset/hip_r/hip_flexion_r/value": (-10 * DEG, 60 * DEG),
    "/jointset/knee_l/knee_angle_l/value": (-50 * DEG, 0.0),
    "/jointset/knee_r/knee_angle_r/value": (-50 * DEG, 0.0),
    "/jointset/ankle_l/ankle_angle_l/value": (-15 * DEG, 25 * DEG),
    "/jointset/ankle_r/ankle_angle_r/value": (-15 * DEG, 25 * DEG),
    "/jointset/lumbar/lumbar/value": (0.0, 20 * DEG),
}

FOOT_SPHERES = {"Right_GRF": ("contactHeel_r", "contactFront_r"),
                "Left_GRF": ("contactHeel_l", "contactFront_l")}

GRF_XML = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="30000">
  <ExternalLoads name="referenceGRF">
    <objects>
{forces}
    </objects>
    <groups />
    <datafile>{datafile}</datafile>
  </ExternalLoads>
</OpenSimDocument>
"""
GRF_FORCE = """      <ExternalForce name="{name}">
        <applied_to_body>calcn_{side}</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>ground_force_{side}_v</force_identifier>
        <point_identifier>ground_force_{side}_p</point_identifier>
        <torque_identifier>ground_torque_{side}_</torque_identifier>
      </ExternalForce>"""


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", default=DEFAULT_DATA,
                   help="folder with 2D_gait.osim, referenceCoordinates.sto, "
                        "referenceGRF.sto (default: %(default)s)")
    p.add_argument("--out", default=DEFAULT_OUT, help="JSON output (default: %(default)s)")
    p.add_argument("--log", default=None,
                   help="Moco/IPOPT console log (default: OUT with .log suffix)")
    p.add_argument("--mesh", type=int, default=50, help="mesh intervals (default: 50)")
    p.add_argument("--max-iter", type=int, default=1000,
                   help="IPOPT max iterations (default: 1000)")
    p.add_argument("--only", choices=("tracking", "predictive", "both"), default="both",
                   help="predictive alone starts from the solver's default guess")
    return p.parse_args()


@contextlib.contextmanager
def fd_redirect(path):
    """Send the process' stdout/stderr file descriptors (C++ and IPOPT printing
    included) to `path` for the duration of the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = (os.dup(1), os.dup(2))
    with open(path, "a") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def mirror(name):
    """Swap the side suffixes of a state path (_r <-> _l)."""
    return name.replace("_r", "\0").replace("_l", "_r").replace("\0", "_l")


def add_symmetry(osim, problem, model_file):
    """Left-right symmetry between the initial and final time of one step."""
    goal = osim.MocoPeriodicityGoal("symmetryGoal")
    problem.addGoal(goal)
    model = osim.Model(model_file)
    model.initSystem()
    names = model.getStateVariableNames()
    n_pairs = 0
    for i in range(names.getSize()):
        s = names.get(i)
        sided = "_r" in s or "_l" in s
        if sided and (s.startswith("/jointset") or s.endswith("/activation")):
            goal.addStatePair(osim.MocoPeriodicityGoalPair(s, mirror(s)))
            n_pairs += 1
        elif (s.startswith("/jointset") and not sided
              and not s.endswith("pelvis_tx/value")):
            goal.addStatePair(osim.MocoPeriodicityGoalPair(s))
            n_pairs += 1
    goal.addControlPair(osim.MocoPeriodicityGoalPair("/lumbarAct"))
    return n_pairs + 1


def set_bounds(problem):
    for path, (lo, hi) in BOUNDS.items():
        problem.setStateInfo(path, [lo, hi])


def configure(osim, solver, args):
    solver.set_num_mesh_intervals(args.mesh)
    solver.set_verbosity(2)
    solver.set_optim_solver("ipopt")
    solver.set_optim_convergence_tolerance(TOL)
    solver.set_optim_constraint_tolerance(TOL)
    solver.set_optim_max_iterations(args.max_iter)
    solver.set_parallel(0)


def build_tracking(osim, data, workdir, args):
    model_file = os.path.join(data, "2D_gait.osim")
    track = osim.MocoTrack()
    track.setName("gaitTracking")
    track.setModel(osim.ModelProcessor(model_file))
    ref = osim.TableProcessor(os.path.join(data, "referenceCoordinates.sto"))
    ref.append(osim.TabOpLowPassFilter(6))
    track.setStatesReference(ref)
    track.set_states_global_tracking_weight(W_STATES)
    track.set_allow_unused_references(True)
    track.set_track_reference_position_derivatives(True)
    track.set_apply_tracked_states_to_guess(True)
    # The filter resamples the slightly non-uniform time column, so the
    # filtered table ends ~7e-8 s before the example's final time, which
    # OpenSim 4.6's MocoTrack rejects; clip to the filtered end.
    t_end = ref.process().getIndependentColumn()[-1]
    track.set_initial_time(0.0)
    track.set_final_time(min(TRACK_T1, t_end))
    study = track.initialize()
    problem = study.updProblem()

    n_pairs = add_symmetry(osim, problem, model_file)
    osim.MocoControlGoal.safeDownCast(problem.updGoal("control_effort")).setWeight(W_EFFORT)

    # ExternalLoads description of the reference GRF, written at run time and
    # pointing at the data file in place (the data are never copied).
    xml = os.path.join(workdir, "referenceGRF.xml")
    forces = "\n".join(GRF_FORCE.format(name=n, side=n[0].lower())
                       for n in FOOT_SPHERES)
    with open(xml, "w") as f:
        f.write(GRF_XML.format(forces=forces,
                               datafile=os.path.join(os.path.abspath(data),
                                                     "referenceGRF.sto")))
    contact = osim.MocoContactTrackingGoal("contact", W_GRF)
    contact.setExternalLoadsFile(xml)
    for group, spheres in FOOT_SPHERES.items():
        vec = osim.StdVectorString()
        for s in spheres:
            vec.append(s)
        contact.addContactGroup(vec, group)
    contact.setProjection("plane")
    contact.setProjectionVector(osim.Vec3(0, 0, 1))
    problem.addGoal(contact)

    set_bounds(problem)
    # MocoTrack already installed a MocoCasADiSolver (with the tracked-states
    # guess); only its settings are changed.
    solver = osim.MocoCasADiSolver.safeDownCast(study.updSolver())
    configure(osim, solver, args)
    return study, solver, n_pairs


def build_predictive(osim, data, guess, args):
    model_file = os.path.join(data, "2D_gait.osim")
    study = osim.MocoStudy()
    study.setName("gaitPrediction")
    problem = study.updProblem()
    problem.setModelProcessor(osim.ModelProcessor(model_file))

    n_pairs = add_symmetry(osim, problem, model_file)
    speed = osim.MocoAverageSpeedGoal("speed")
    speed.set_desired_average_speed(SPEED)
    problem.addGoal(speed)
    effort = osim.MocoControlGoal("effort", W_EFFORT)
    effort.setExponent(3)
    effort.setDivideByDisplacement(True)
    problem.addGoal(effort)

    problem.setTimeBounds(osim.MocoInitialBounds(0.0),
                          osim.MocoFinalBounds(*PRED_TF_BOUNDS))
    set_bounds(problem)

    solver = study.initCasADiSolver()
    configure(osim, solver, args)
    if guess is not None:
        solver.setGuess(guess)
    return study, solver, n_pairs


def run(osim, name, build, log):
    """Build and solve one problem; return (solution, result dict)."""
    t0 = time.perf_counter()
    with fd_redirect(log):
        study, solver, n_pairs = build()
        t1 = time.perf_counter()
        c1 = time.process_time()
        solution = study.solve()
        t2 = time.perf_counter()
        c2 = time.process_time()
    ok = bool(solution.success())
    if solution.isSealed():
        solution.unseal()     # failed solutions are sealed; unseal to read/reuse
    res = {
        "problem": name,
        "wall_s": round(t2 - t1, 3),
        # CPU seconds of the solve: comparable across machine load (one thread).
        "cpu_s": round(c2 - c1, 3),
        "solver_duration_s": round(float(solution.getSolverDuration()), 3),
        "setup_s": round(t1 - t0, 3),
        "ipopt_iterations": int(solution.getNumIterations()),
        "success": ok,
        "status": str(solution.getStatus()),
        "objective": float(solution.getObjective()),
        "mesh_intervals": int(solver.get_num_mesh_intervals()),
        "max_iterations": int(solver.get_optim_max_iterations()),
        "tolerance": TOL,
        "final_time_s": float(solution.getFinalTime()),
        "symmetry_pairs": n_pairs,
    }
    return solution, res


def main():
    args = parse_args()
    data = os.path.abspath(args.data)
    missing = [f for f in INPUTS if not os.path.isfile(os.path.join(data, f))]
    if missing:
        print(f"SKIP moco_example2d: {', '.join(missing)} not found in {data}")
        return 0

    import opensim as osim

    out = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    log = os.path.abspath(args.log or os.path.splitext(out)[0] + ".log")
    open(log, "w").close()

    results = []
    tracking_solution = None
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="moco2d_") as work:
        os.chdir(work)        # anything Moco writes by itself lands here
        try:
            if args.only in ("tracking", "both"):
                tracking_solution, res = run(
                    osim, "tracking",
                    lambda: build_tracking(osim, data, work, args), log)
                results.append(res)
            if args.only in ("predictive", "both"):
                guess = tracking_solution
                _, res = run(
                    osim, "predictive",
                    lambda: build_predictive(osim, data, guess, args), log)
                res["guess"] = ("tracking solution" + ("" if results[0]["success"]
                                                       else " (failed, unsealed)")
                                if guess is not None else "solver default")
                results.append(res)
        finally:
            os.chdir(cwd)

    doc = {
        "benchmark": "OpenSim Moco example2DWalking (tracking -> predictive)",
        "opensim_version": osim.GetVersion() if hasattr(osim, "GetVersion") else osim.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "threads": {"moco_parallel": 0,
                    "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS")},
        "data": data,
        "log": log,
        "args": {"mesh": args.mesh, "max_iter": args.max_iter, "only": args.only},
        "problems": results,
    }
    with open(out, "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")

    print("| problem | mesh | wall [s] | CPU [s] | IPOPT iter | success | status | objective |")
    print("|---|---:|---:|---:|---:|---|---|---:|")
    for r in results:
        print(f"| moco {r['problem']} | {r['mesh_intervals']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | "
              f"{r['ipopt_iterations']} | {'yes' if r['success'] else 'no'} | "
              f"{r['status']} | {r['objective']:.6g} |")
    print(f"wrote {out} (solver log: {log})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
