#!/usr/bin/env python3
"""Deterministic STAND-IN for `predgait personalize` and `predgait simulate` — a test double.

It implements the two CLI contracts the study pipeline calls (issue 6: `personalize PARTICIPANT.toml
--out DIR`; issue 4: `simulate --model M.osim [--config SIM.toml] --speed V --guess G --mesh N
[--max-iter K] --out DIR`) and writes files of the documented shapes, but it solves nothing: the
"predicted" gait is a fixed analytic curve per model, so the study's store / resume / Slurm / report
logic can be tested in seconds. It is never used by `predgait study` unless a study's
`solver = [...]` names it.

Environment (all optional):
  STAND_IN_SECONDS         sleep this long in every simulate (to test interruption)
  STAND_IN_LOG             append "simulate <model> <guess> <out>" per call (to test resumption)
  STAND_IN_NOT_CONVERGED   comma-separated MODEL or PARTICIPANT/MODEL whose solves never converge
  STAND_IN_FAIL            comma-separated MODEL or PARTICIPANT/MODEL whose simulate exits with an error
  STAND_IN_NO_GEO          personalize as for a participant without a geometry model: each G variant's
                           files are those of the variant without G (G = GEN, WG = W, CG = C, WCG = WC)
  STAND_IN_3D              simulate a 3D model: kinematics.mot also holds hip_adduction_l/r and
                           hip_rotation_l/r (the seed's non-sagittal DOFs)
(PARTICIPANT is the name of the folder holding the model file, as `predgait study` lays it out.)
"""
import json, math, os, sys, time

MODELS = ["GEN", "W", "C", "G", "WC", "WG", "CG", "WCG"]


def opts(argv):
    o, pos, i = {}, [], 0
    while i < len(argv):
        if argv[i].startswith("--"):
            o[argv[i][2:]] = argv[i + 1]
            i += 2
        else:
            pos.append(argv[i])
            i += 1
    return o, pos


def personalize(argv):
    o, pos = opts(argv)
    if len(pos) != 1 or "out" not in o:
        sys.exit("stand-in personalize: usage: personalize PARTICIPANT.toml --out DIR")
    if not os.path.isfile(pos[0]):
        sys.exit(f"stand-in personalize: {pos[0]}: not found")
    os.makedirs(o["out"], exist_ok=True)
    no_geo = bool(os.environ.get("STAND_IN_NO_GEO"))
    for m in MODELS:
        content = (m.replace("G", "") or "GEN") if no_geo and m != "GEN" else m
        with open(os.path.join(o["out"], f"{m}.osim"), "w") as f:
            f.write(f"<!-- stand-in model {content}: not an OpenSim model -->\n")
    with open(os.path.join(o["out"], "personalization.json"), "w") as f:
        json.dump({"models": {m: {"muscles": {}, "coordinates": {}} for m in MODELS}, "changes": []}, f)


def write_mot(path, labels, rows, degrees):
    with open(path, "w") as f:
        f.write(f"stand-in\nversion=1\nnRows={len(rows)}\nnColumns={len(labels)}\ninDegrees={'yes' if degrees else 'no'}\nendheader\n")
        f.write("\t".join(labels) + "\n")
        for r in rows:
            f.write("\t".join(f"{x:.10f}" for x in r) + "\n")


def angles(phase, k, side_shift):
    """Clinical-ish joint angles (degrees) at gait phase (0 = this side's heel strike); k = model index."""
    w = 2 * math.pi * phase
    amp = 1.0 + 0.04 * k
    hip = 10 + amp * 22 * math.cos(w) + 0.8 * k + side_shift * math.sin(w)
    knee_flexion = 25 - amp * 20 * math.cos(w + 0.6) + 0.5 * k * math.sin(2 * w) + 4.0 * k + side_shift
    ankle = 2 + amp * 8 * math.sin(w) - 0.3 * k + 0.5 * side_shift * math.cos(w)
    return hip, -knee_flexion, ankle  # knee_angle is negative in flexion


def simulate(argv):
    o, pos = opts(argv)
    for k in ["model", "speed", "guess", "mesh", "out"]:
        if k not in o:
            sys.exit(f"stand-in simulate: missing --{k}")
    model = os.path.splitext(os.path.basename(o["model"]))[0]
    if model not in MODELS:
        sys.exit(f"stand-in simulate: model file {o['model']} is not one of {MODELS}")
    participant = os.path.basename(os.path.dirname(os.path.abspath(o["model"])))

    def listed(var):
        return any(e in (model, f"{participant}/{model}") for e in os.environ.get(var, "").split(","))

    if listed("STAND_IN_FAIL"):
        sys.exit(f"stand-in simulate: {model} fails (STAND_IN_FAIL)")
    time.sleep(float(os.environ.get("STAND_IN_SECONDS", "0")))
    k = MODELS.index(model)
    # A quasi-random solve of GEN writes its half-cycle first stage (mesh-10/) as predgait's "2d"
    # strategy does; another model's quasi-random solve starts from it.
    quasi = o["guess"] == "quasi-random" or os.path.basename(o["guess"].rstrip("/")) == "mesh-10"
    converged = not listed("STAND_IN_NOT_CONVERGED")
    # the data-informed guess reaches the lower cost, except for odd models
    objective = 1.0 + 0.1 * k + (0.05 if quasi != (k % 2 == 1) else 0.0)
    # GEN continued from another model's solve (solves/<participant>__<M>__g<i>) lands in a
    # neighbouring basin 0.02 lower, its hip flexed by M's index in degrees more.
    parts = os.path.basename(o["guess"].rstrip("/")).split("__")
    hip_shift = 0.0
    if model == "GEN" and len(parts) == 3 and parts[1] in MODELS and parts[1] != "GEN":
        objective -= 0.02
        hip_shift = float(MODELS.index(parts[1]))
    n = int(o["mesh"])
    speed = float(o["speed"])
    period = 1.1
    out = o["out"]
    os.makedirs(out, exist_ok=True)
    kin, grf = [], []
    for i in range(n + 1):
        t = period * i / n
        ph = i / n
        hr, kr, ar = angles((ph - 0.02) % 1.0, k, 0.0)
        hl, kl, al = angles((ph - 0.52) % 1.0, k, 1.5 + 0.2 * k)
        kin.append([t, -5.0, speed * t, 0.9, hl + hip_shift, hr + hip_shift, kl, kr, al, ar, 2.0])
        fr = 400.0 if 0.02 <= ph < 0.62 else 0.0
        fl = 400.0 if (ph >= 0.52 or ph < 0.12) else 0.0
        grf.append([t, 0.0, fr, 0.0, 0.0, fl, 0.0])
    labels = ["time", "pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_l", "hip_flexion_r", "knee_angle_l", "knee_angle_r",
              "ankle_angle_l", "ankle_angle_r", "lumbar_extension"]
    if os.environ.get("STAND_IN_3D"):
        for i, row in enumerate(kin):
            w = 2 * math.pi * i / n
            # hip adduction and rotation, left then right, per model (degrees)
            row += [2 + 6 * math.sin(w + 0.3 * k), 2 + 6 * math.sin(w + math.pi), -5 + 4 * math.cos(w) + k, -5 + 4 * math.cos(w + math.pi)]
        labels = labels + ["hip_adduction_l", "hip_adduction_r", "hip_rotation_l", "hip_rotation_r"]
    write_mot(os.path.join(out, "kinematics.mot"), labels, kin, True)
    write_mot(os.path.join(out, "grf.mot"), ["time", "ground_force_r_vx", "ground_force_r_vy", "ground_force_r_vz",
                                             "ground_force_l_vx", "ground_force_l_vy", "ground_force_l_vz"], grf, False)
    summary = {"converged": converged, "status": "Solve_Succeeded" if converged else "Maximum_Iterations_Exceeded",
               "iterations": 10 + k, "objective": objective, "cost_terms": {"stand_in": objective}, "speed": speed,
               "gait_cycle_duration": period, "stride_length": speed * period, "stance_percent": {"r": 60.0, "l": 60.0},
               "cost_of_transport": 3.0, "cost_of_transport_muscles": 2.0, "guess": o["guess"], "solve_seconds": 0.0, "evaluation_seconds": 0.0, "n_variables": 0, "n_constraints": 0}
    if o["guess"] == "quasi-random":
        os.makedirs(os.path.join(out, "mesh-10"), exist_ok=True)
        with open(os.path.join(out, "mesh-10", "solution.bin"), "w") as f:
            f.write(f"stand-in half-cycle solution of {o['model']}\n")
        summary["mesh_continuation"] = [{"mesh_intervals": 10, "half_cycle": True, "folder": "mesh-10",
                                         "status": "Solve_Succeeded", "iterations": 5, "solve_seconds": 0.0}]
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    # A placeholder for the primal-dual point a later solve may continue from.
    with open(os.path.join(out, "solution.bin"), "w") as f:
        f.write(f"stand-in solution of {o['model']} from {o['guess']}\n")
    log = os.environ.get("STAND_IN_LOG")
    if log:
        with open(log, "a") as f:
            f.write(f"simulate {participant} {model} {o['guess']} {out}\n")
    # predgait simulate's exit code for a solve that ran without converging.
    if not converged:
        sys.exit(3)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("stand-in: expected personalize or simulate")
    {"personalize": personalize, "simulate": simulate}.get(sys.argv[1], lambda a: sys.exit(f"stand-in: unknown command {sys.argv[1]}"))(sys.argv[2:])
