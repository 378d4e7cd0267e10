#!/usr/bin/env python3
"""Load the result files of `predgait simulate` in OpenSim 4.6 and run OpenSim's
inverse dynamics on them: the physics round trip of a predicted gait.

    python3 scripts/check_opensim_outputs.py OUT_DIR MODEL.osim [--skip-cycles K] [--window W]

0. Every .mot/.sto file loads as an OpenSim Storage and TimeSeriesTable.
1. kinematics.mot: every column is `time`, a model coordinate or
   `<muscle>/activation` of a model muscle (what the GUI animates and colours),
   and every unlocked coordinate has its column.
2. external_loads.xml: OpenSim's ExternalLoads reads it; every ExternalForce's
   body exists and its force, point and torque columns are in grf.mot, which
   OpenSim reads as a Storage.
3. InverseDynamicsTool on kinematics.mot with external_loads.xml, the model's own
   forces all disabled (muscles, contact spheres, limit forces, actuators: ID then
   gives M q̈ + C − G − Jᵀ F_ext, the generalized forces the multibody needs),
   no low-pass filter (lowpass_cutoff_frequency −1): OpenSim fits a quintic
   spline through the coordinates and differentiates it for q̇ and q̈.
   Its joint moments are compared with joint_torques.sto (predgait's muscle +
   passive + actuator generalized forces at the same samples), on the rows of
   cycles K+1 … (the spline's ends are left out; default K = 1 when the files
   hold more than one cycle), on all those rows and on those more than W samples
   (default 2) from a heel strike (a foot's vertical force rising through 20 N,
   the study's rule), where the impact's spike in q̈, one or two samples wide,
   is beyond what a spline through the samples can differentiate.
4. InverseDynamicsSolver at predgait's own q̇, q̈ (speeds.sto), no spline: the
   loads files' physics alone, every row.

Prints one JSON object (per coordinate RMS and largest difference, the largest
joint-moment amplitude, the rows compared) and exits 0; exits 1 when a file does
not load or a column is missing, 3 when the opensim module is missing.
"""

import json
import math
import os
import sys
import tempfile

try:
    import opensim as osim

    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log in the working folder
except ImportError:
    print("opensim python module not available")
    sys.exit(3)


def fail(msg):
    print(f"check_opensim_outputs: {msg}", file=sys.stderr)
    sys.exit(1)


def table(path):
    """A .mot/.sto file as (labels without time, times, rows)."""
    st = osim.Storage(path)
    labels = [st.getColumnLabels().get(i) for i in range(st.getColumnLabels().getSize())]
    times, rows = [], []
    for r in range(st.getSize()):
        v = st.getStateVector(r)
        times.append(v.getTime())
        d = v.getData()
        rows.append([d.get(i) for i in range(d.getSize())])
    return labels[1:], times, rows


def main():
    args = sys.argv[1:]
    skip, window = None, 2
    if "--skip-cycles" in args:
        i = args.index("--skip-cycles")
        skip = int(args[i + 1])
        del args[i : i + 2]
    if "--window" in args:
        i = args.index("--window")
        window = int(args[i + 1])
        del args[i : i + 2]
    if len(args) != 2:
        fail("usage: check_opensim_outputs.py OUT_DIR MODEL.osim [--skip-cycles K] [--window W]")
    out, model_path = (os.path.abspath(a) for a in args)
    kin, grf, xml, torques = (os.path.join(out, f) for f in ["kinematics.mot", "grf.mot", "external_loads.xml", "joint_torques.sto"])

    model = osim.Model(model_path)
    model.initSystem()
    coords = {c.getName(): c for c in model.getCoordinateSet()}
    muscles = set()
    forces = []
    for c in model.getComponentsList():
        f = osim.Force.safeDownCast(c)
        if f is not None:
            forces.append(f)
        m = osim.Muscle.safeDownCast(c)
        if m is not None:
            muscles.add(m.getName())

    # 0. Every table OpenSim reads, both ways (Storage, as the GUI and the
    # tools; TimeSeriesTable, as Moco and scripts), with matching sizes.
    for f in ["kinematics.mot", "grf.mot", "joint_torques.sto", "speeds.sto", "muscles.sto"]:
        path = os.path.join(out, f)
        st = osim.Storage(path)
        ts = osim.TimeSeriesTable(path)
        if ts.getNumRows() != st.getSize() or ts.getNumColumns() + 1 != st.getColumnLabels().getSize():
            fail(f"{path}: Storage and TimeSeriesTable read different sizes")

    # 1. The motion.
    klabels, ktimes, _ = table(kin)
    unknown = [l for l in klabels if l not in coords and not (l.endswith("/activation") and l[: -len("/activation")] in muscles)]
    if unknown:
        fail(f"{kin}: columns that are neither a coordinate nor a muscle's activation: {unknown[:5]}")
    missing = [n for n, c in coords.items() if not c.get_locked() and n not in klabels]
    if missing:
        fail(f"{kin}: no column for coordinate(s) {missing}")
    activations = sum(1 for l in klabels if l.endswith("/activation"))
    if activations != len(muscles):
        fail(f"{kin}: {activations} activation columns for {len(muscles)} muscles")

    # 2. The loads.
    loads = osim.ExternalLoads(xml, True)
    glabels, gtimes, grows = table(grf)
    bodies = {b.getName() for b in model.getBodySet()}
    n_forces = loads.getSize()
    if n_forces == 0:
        fail(f"{xml}: no ExternalForce")
    for i in range(n_forces):
        ef = loads.get(i)
        if ef.get_applied_to_body() not in bodies:
            fail(f"{xml}: {ef.getName()} applied to unknown body {ef.get_applied_to_body()}")
        for ident in [ef.get_force_identifier(), ef.get_point_identifier(), ef.get_torque_identifier()]:
            for d in "xyz":
                if ident + d not in glabels:
                    fail(f"{grf}: no column {ident + d} (named in {xml})")
    if abs(gtimes[0] - ktimes[0]) > 1e-9 or abs(gtimes[-1] - ktimes[-1]) > 1e-9:
        fail(f"{grf} spans {gtimes[0]}–{gtimes[-1]} s, {kin} {ktimes[0]}–{ktimes[-1]} s")

    # 3. Inverse dynamics with every model force disabled.
    for f in forces:
        f.set_appliesForce(False)
    model.initSystem()
    results = tempfile.mkdtemp(prefix="predgait-id-")
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(kin)
    tool.setExternalLoadsFileName(xml)
    tool.setLowpassCutoffFrequency(-1)
    tool.setStartTime(ktimes[0])
    tool.setEndTime(ktimes[-1])
    tool.setResultsDir(results)
    tool.setOutputGenForceFileName("inverse_dynamics.sto")
    ok = tool.run()  # the ExternalLoads' datafile is found beside it
    if not ok:
        fail("InverseDynamicsTool failed")
    ilabels, itimes, irows = table(os.path.join(results, "inverse_dynamics.sto"))
    tlabels, ttimes, trows = table(torques)

    cycles_meta = None
    with open(kin) as fh:
        head = fh.readline()
    # The title says "(N gait cycles)".
    if "gait cycle" in head:
        cycles_meta = int(head.rsplit("(", 1)[1].split()[0])
    n_cycles = cycles_meta or 1
    if skip is None:
        skip = 1 if n_cycles > 1 else 0
    duration = (ktimes[-1] - ktimes[0]) / n_cycles
    t_from = ktimes[0] + skip * duration - 1e-9

    # Heel strikes: sample indices where a foot's vertical force rises through 20 N.
    strikes = []
    for side in "rl":
        c = glabels.index(f"ground_force_{side}_vy")
        strikes += [k for k in range(1, len(grows)) if grows[k - 1][c] <= 20.0 < grows[k][c]]
    gindex = {round(t, 7): k for k, t in enumerate(gtimes)}
    report = {"rows_compared": 0, "cycles": n_cycles, "skipped_cycles": skip, "window": window, "coordinates": {}}
    tindex = {round(t, 7): r for t, r in zip(ttimes, trows)}
    pairs = []
    for t, r in zip(itimes, irows):
        if t < t_from:
            continue
        key = round(t, 7)
        if key not in tindex:
            fail(f"inverse dynamics at t = {t} has no row in {torques}")
        far = all(abs(gindex[key] - h) > window for h in strikes)
        pairs.append((r, tindex[key], far))
    report["rows_compared"] = len(pairs)
    report["rows_away_from_heel_strike"] = sum(1 for p in pairs if p[2])
    report["heel_strike_samples"] = sorted(strikes)
    for name, c in coords.items():
        if c.get_locked():
            continue
        kind = "force" if c.getMotionType() == 2 else "moment"
        label = f"{name}_{kind}"
        if label not in ilabels or label not in tlabels:
            fail(f"{label} missing in OpenSim's or predgait's generalized forces")
        i, j = ilabels.index(label), tlabels.index(label)
        diff = [a[i] - b[j] for a, b, _ in pairs]
        far = [a[i] - b[j] for a, b, f in pairs if f]
        rms = lambda d: math.sqrt(sum(x * x for x in d) / len(d)) if d else float("nan")
        report["coordinates"][name] = {
            "rms_difference": rms(diff),
            "max_difference": max(abs(d) for d in diff),
            "rms_difference_away_from_heel_strike": rms(far),
            "max_difference_away_from_heel_strike": max((abs(d) for d in far), default=float("nan")),
            "max_predgait": max(abs(b[j]) for _, b, _ in pairs),
            "max_opensim": max(abs(a[i]) for a, _, _ in pairs),
        }
    report["exact_kinematics"] = solver_round_trip(model_path, out, coords)
    print(json.dumps(report, indent=1))


def solver_round_trip(model_path, out, coords):
    """OpenSim's InverseDynamicsSolver at every sample: q from kinematics.mot,
    q̇ and q̈ from speeds.sto (predgait's own, no spline), the loads of
    external_loads.xml applied as model components, every other force
    disabled; compared with joint_torques.sto's muscle + passive + actuator
    total (`max_difference`) and with that plus the dynamics' residual, i.e.
    predgait's own inverse dynamics under its contact forces
    (`max_difference_to_inverse_dynamics`, the same at a converged solution).
    The files' physics alone: centre of pressure, torque, body and sign
    conventions, mirroring."""
    model = osim.Model(model_path)
    for c in model.getComponentsList():
        f = osim.Force.safeDownCast(c)
        if f is not None:
            f.set_appliesForce(False)
    # The loads' datafile (grf.mot) is found beside the XML file.
    loads = osim.ExternalLoads(os.path.join(out, "external_loads.xml"), True)
    model.addModelComponent(loads)
    state = model.initSystem()
    names = list(coords)
    cs = {c.getName(): c for c in model.getCoordinateSet()}
    # Mobility index of each coordinate (the solver works in mobility order).
    mobility = {}
    for n in names:
        for m in names:
            cs[m].setSpeedValue(state, 0.0)
        cs[n].setSpeedValue(state, 1.0)
        u = state.getU()
        mobility[n] = [i for i in range(u.size()) if abs(u.get(i) - 1.0) < 1e-12][0]
    klabels, ktimes, krows = table(os.path.join(out, "kinematics.mot"))
    slabels, stimes, srows = table(os.path.join(out, "speeds.sto"))
    tlabels, ttimes, trows = table(os.path.join(out, "joint_torques.sto"))
    solver = osim.InverseDynamicsSolver(model)
    worst = {n: 0.0 for n in names if not cs[n].get_locked()}
    worst_id = dict(worst)
    amplitude = dict(worst)
    for k, t in enumerate(ktimes):
        state.setTime(t)
        udot = osim.Vector(state.getNU(), 0.0)
        for n in names:
            c = cs[n]
            q = krows[k][klabels.index(n)]
            if c.getMotionType() != 2:
                q = math.radians(q)  # kinematics.mot is in degrees
            c.setValue(state, q, False)
        for n in names:
            cs[n].setSpeedValue(state, srows[k][slabels.index(n + "/speed")])
            udot.set(mobility[n], srows[k][slabels.index(n + "/acceleration")])
        model.realizeVelocity(state)
        tau = solver.solve(state, udot)
        for n in worst:
            kind = "force" if cs[n].getMotionType() == 2 else "moment"
            mine = trows[k][tlabels.index(f"{n}_{kind}")]
            residual = trows[k][tlabels.index(f"{n}_residual")]
            worst[n] = max(worst[n], abs(tau.get(mobility[n]) - mine))
            worst_id[n] = max(worst_id[n], abs(tau.get(mobility[n]) - mine - residual))
            amplitude[n] = max(amplitude[n], abs(mine))
    return {
        "rows_compared": len(ktimes),
        "max_difference": worst,
        "max_difference_to_inverse_dynamics": worst_id,
        "max_predgait": amplitude,
    }


if __name__ == "__main__":
    main()
