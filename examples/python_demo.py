"""predgait from Python: inspect a model, solve a short predictive simulation,
read its trajectories, and the study's statistics.

    pip install .                      # builds predgait's extension (maturin)
    python examples/python_demo.py     # from the project root

The solve is the README demo's problem on a coarse mesh, stopped early (a
few seconds); raise mesh and max_iter for a converged gait.
"""

import numpy as np

import predgait

model = predgait.Model("models/registry/gait9dof18musc.osim")
info = model.inspect()
print(f"{info['name']}: {len(model.coordinates)} coordinates, {len(model.muscles)} muscles, {info['mass']:.1f} kg")

result = predgait.simulate(
    model,
    config="examples/demo-gait9.toml",
    speed=1.2,
    mesh=10,
    max_iter=50,
    out="out/python-demo",
    force=True,
    progress=lambda line: print("  " + line),
)
print(result)
s = result.summary
print(f"converged {s['converged']}, cycle {s['gait_cycle_duration']:.3f} s, stride {s['stride_length']:.3f} m")

kin = result.trajectories["kinematics"]
knee = kin["knee_angle_r"]
print(f"right knee {knee.min():.1f}° to {knee.max():.1f}° over {kin.time[-1]:.3f} s")
grf = result.trajectories["grf"]
print(f"peak vertical GRF right {grf['ground_force_r_vy'].max():.0f} N")

# SPM{t} paired test and Shapley values, as `predgait stats … --json`.
rng = np.random.default_rng(0)
a = rng.normal(size=(8, 101)).cumsum(axis=1)
b = a + rng.normal(scale=0.5, size=(8, 101))
spm = predgait.stats.spm_paired(a, b, alpha=0.05)
print(f"SPM: df {spm['df']}, z* {spm['zstar']:.3f}, H0 rejected: {spm['h0_rejected']}")
print(predgait.stats.shapley({"GEN": 5.0, "W": 6.0, "C": 7.5, "G": 5.5, "WC": 8.0, "WG": 6.5, "CG": 8.0, "WCG": 9.0}))
