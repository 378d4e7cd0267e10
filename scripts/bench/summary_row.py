"""The bench tables' reading of a solve's summary.json (predgait_formats::Summary)."""
import json


def read(path):
    """The summary as a dict, or None when the solve wrote none."""
    try:
        with open(path) as f:
            return json.load(f)
    except OSError:
        return None


def iterations_per_stage(s):
    """"10 + 25 + 100"-style iterations of the coarse stages and the problem's mesh; a guess ended
    on a coarse stage reports that stage's iterations, already in the list."""
    stages = [st["iterations"] for st in s.get("mesh_continuation", [])]
    if not s["status"].endswith("not solved)"):
        stages.append(s["iterations"])
    return " + ".join(map(str, stages))
