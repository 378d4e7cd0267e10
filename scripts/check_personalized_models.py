#!/usr/bin/env python3
"""Check the models written by `predgait personalize` with OpenSim 4.6.

    python3 scripts/check_personalized_models.py OUT_DIR [--mass KG]
                                                 [--length-scale S --source INPUT.osim]

For every model of OUT_DIR/personalization.json (files OUT_DIR/*_<VARIANT>.osim):
load it with opensim.Model (+ initSystem), and compare every muscle's
max_isometric_force, optimal_fiber_length and tendon_slack_length as OpenSim
reads them with the JSON (exactly: predgait writes round-trip decimal
numbers); with --mass, also Model.getTotalMass against KG (relative 1e-12);
with --length-scale, OpenSim's MTU lengths and marker positions (in ground)
of the GEN model against S times those of INPUT.osim, at the default pose
and at 3 postures (every rotational coordinate at 20/50/80 % of its range,
translations 0), relative 1e-9.
Prints one line per model and "OK" at the end; exits 1 on any mismatch or
load failure, 3 when the opensim module is missing.
"""

import glob
import json
import os
import sys

try:
    import opensim as osim
    osim.Logger.setLevelString("error")
except ImportError:
    print("opensim python module not available")
    sys.exit(3)


def geometry(path, frac):
    m = osim.Model(path)
    s = m.initSystem()
    cs = m.getCoordinateSet()
    for i in range(cs.getSize()):
        c = cs.get(i)
        rot = c.getMotionType() == 1  # Rotational
        if frac is None:
            v = c.getDefaultValue() if rot else 0.0
        else:
            v = c.getRangeMin() + frac * (c.getRangeMax() - c.getRangeMin()) if rot else 0.0
        c.setValue(s, v, False)
    m.realizePosition(s)
    ms, mk = m.getMuscles(), m.getMarkerSet()
    lengths = {ms.get(i).getName(): ms.get(i).getLength(s) for i in range(ms.getSize())}
    markers = {}
    for i in range(mk.getSize()):
        p = mk.get(i).getLocationInGround(s)
        markers[mk.get(i).getName()] = [p.get(0), p.get(1), p.get(2)]
    return lengths, markers


def check_lengths(src, gen, scale):
    bad, worst, n = [], 0.0, 0
    for frac in [None, 0.2, 0.5, 0.8]:
        (la, ma), (lb, mb) = geometry(src, frac), geometry(gen, frac)
        for k in la:
            d = abs(lb[k] - scale * la[k]) / (scale * la[k])
            worst, n = max(worst, d), n + 1
        for k in ma:
            for x, y in zip(ma[k], mb[k]):
                d = abs(y - scale * x) / max(1e-3, abs(scale * x))
                worst, n = max(worst, d), n + 1
    print(f"GEN geometry vs {scale} x input: {n} MTU lengths and marker coordinates, max relative difference {worst:.2e}")
    if worst > 1e-9:
        bad.append(f"length scaling: relative difference {worst:.2e} > 1e-9")
    return bad


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        sys.exit(2)
    out = args[0]
    mass = float(args[args.index("--mass") + 1]) if "--mass" in args else None
    pj = json.load(open(os.path.join(out, "personalization.json")))
    bad = []
    for variant, spec in pj["models"].items():
        files = glob.glob(os.path.join(out, f"*_{variant}.osim"))
        files = [f for f in files if os.path.basename(f).rsplit("_", 1)[1] == f"{variant}.osim"]
        if len(files) != 1:
            bad.append(f"{variant}: expected one *_{variant}.osim, found {files}")
            continue
        try:
            m = osim.Model(files[0])
            m.initSystem()
        except Exception as e:  # noqa: BLE001 (report any OpenSim failure)
            bad.append(f"{variant}: OpenSim cannot load {files[0]}: {e}")
            continue
        ms = m.getMuscles()
        names = [ms.get(i).getName() for i in range(ms.getSize())]
        if sorted(names) != sorted(spec["muscles"]):
            bad.append(f"{variant}: muscles differ from personalization.json")
        n = 0
        for name in names:
            mu = ms.get(name)
            ref = spec["muscles"][name]
            for key, val in [("max_isometric_force", mu.getMaxIsometricForce()),
                             ("optimal_fiber_length", mu.getOptimalFiberLength()),
                             ("tendon_slack_length", mu.getTendonSlackLength())]:
                n += 1
                if val != ref[key]:
                    bad.append(f"{variant}: {name}.{key}: OpenSim reads {val!r}, JSON has {ref[key]!r}")
        line = f"{variant}: {os.path.basename(files[0])} loads; {n} muscle parameters equal"
        if mass is not None:
            tm = m.getTotalMass(m.initSystem())
            if abs(tm - mass) > 1e-12 * mass:
                bad.append(f"{variant}: total mass {tm!r} != {mass!r}")
            line += f"; total mass {tm:.12g} kg"
        print(line)
    if "--length-scale" in args:
        scale = float(args[args.index("--length-scale") + 1])
        src = args[args.index("--source") + 1]
        gen = glob.glob(os.path.join(out, "*_GEN.osim"))[0]
        bad += check_lengths(src, gen, scale)
    if bad:
        print("\n".join(bad))
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
