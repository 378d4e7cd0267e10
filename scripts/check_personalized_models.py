#!/usr/bin/env python3
"""Check the models written by `predgait personalize` with OpenSim 4.6.

    python3 scripts/check_personalized_models.py OUT_DIR [--mass KG]

For every model of OUT_DIR/personalization.json (files OUT_DIR/*_<VARIANT>.osim):
load it with opensim.Model (+ initSystem), and compare every muscle's
max_isometric_force, optimal_fiber_length and tendon_slack_length as OpenSim
reads them with the JSON (exactly: predgait writes round-trip decimal
numbers); with --mass, also Model.getTotalMass against KG (relative 1e-12).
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
    if bad:
        print("\n".join(bad))
        sys.exit(1)
    print("OK")


if __name__ == "__main__":
    main()
