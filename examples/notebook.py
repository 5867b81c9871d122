"""A notebook-style tour of the sweetspot Python package (run it as a script, or cell by cell).

    pip install ./python
    python examples/notebook.py [OUTPUT_DIR]

Each "cell" prints what it found; with matplotlib installed the map and the waves are also
saved as PNG files in OUTPUT_DIR (default: the current directory).
"""

import math
import pathlib
import sys

import numpy as np

import sweetspot

out_dir = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")

# %% The efficiency map: eta over (kappa, lambda), rows are lambda (as `map --data`).
eta = sweetspot.grid("1e-2:1e2:512:log", "0:1:256")
kappa = sweetspot.axis("1e-2:1e2:512:log")
lam = sweetspot.axis("0:1:256", non_negative=True)
i, j = np.unravel_index(np.argmax(eta), eta.shape)
print(f"map {eta.shape} {eta.dtype}: max eta {eta.max():.6f} at kappa {kappa[j]:.4f}, lambda {lam[i]:.4f}")

# %% Any array of cases: the optimum stiffness at lambda = 0 is kappa = 1, where eta = 4/e^2.
k = np.logspace(-1, 1, 7)
print("eta(kappa, 0):", np.round(sweetspot.evaluate(k, 0.0), 6))
print(f"eta(1, 0) = {float(sweetspot.evaluate(1.0, 0.0)):.7f}, 4/e^2 = {4 / math.e**2:.7f}")

# %% A longer impact: a half-sine of duration 2 T* with elastic recovery (gamma = 3).
soft = sweetspot.evaluate(k, 0.3, pulse="halfsine:2", gamma=3.0)
print("halfsine:2, gamma 3, lambda 0.3:", np.round(soft, 6))

# %% One case in full, with its waves at the interface.
p = sweetspot.point(2.0, 0.3, pulse="halfsine:2", gamma=3.0)
w = p.pop("waves")
print(f"point: eta {p['eta']:.6f} = frag {p['eta_frag']:.6f} + rad {p['eta_rad']:.6f}; "
      f"{w['t'].size} nodes, peak force {p['ft_max']:.4f} F* at {p['tau_p']:.4f} T*")

# %% The ridge and the critical impedance ratio.
r = sweetspot.ridge("0:0.45:4")
for row in r["rows"]:
    print(f"  lambda {row['lambda']:.3f}: kappa_opt {row['kappa_opt']:.4f}, eta_max {row['eta_max']:.6f}")
print(f"critical impedance ratio: {r['lambda_critical']:.6f}")

# %% The other objective (docs/model.md §6): eta_frag alone peaks at kappa = 1/(1 + lambda).
rf = sweetspot.ridge("0:2:5", objective="eta_frag")
for row in rf["rows"]:
    lam_r = row["lambda"]
    print(f"  lambda {lam_r:.2f}: kappa_opt {row['kappa_opt']:.4f} (1/(1+lambda) = "
          f"{1 / (1 + lam_r):.4f}), eta_frag_max {row['eta_frag_max']:.6f} "
          f"(4/(e^2 (1+lambda)) = {4 / (math.e**2 * (1 + lam_r)):.6f})")

# %% From SI inputs, the rock a half-space under eight buttons (docs/model.md §9.2).
si = {"hammer_mass": 10.0, "impact_velocity": 8.0, "bit_modulus": 210e9, "bit_density": 7850.0,
      "bit_area": 3e-3, "rock_modulus": 60e9, "rock_density": 2700.0, "stiffness": 2e9,
      "rock_contact": "half-space", "buttons": 8, "button_radius": 6e-3, "rock_poisson": 0.25}
q = sweetspot.point(si=si)
print(f"SI point: kappa {q['kappa']:.4f}, lambda {q['lambda']:.4f}, eta {q['eta']:.4f}, "
      f"peak force {q['peak_force_n'] / 1e3:.1f} kN, effective rock area "
      f"{q['rock_effective_area_m2'] * 1e4:.2f} cm^2")

# %% A drilling configuration: the WOB sweet spot and a Monte Carlo over the rock.
config = pathlib.Path(__file__).with_name("dth_granite.toml")
s = sweetspot.wob(config)["sweet_spot"]
print(f"sweet spot: WOB {s['wob']:.0f} N, ROP {s['rop']:.3f} m/h, eta {s['eta']:.4f}")
m = sweetspot.mc(config, 100_000, seed=1)
print(f"ROP over 1e5 samples: P10 {m['rop']['p10']:.3f}, P50 {m['rop']['p50']:.3f}, "
      f"P90 {m['rop']['p90']:.3f} m/h")

# %% Identification: synthetic waves of a known interface, then the fit.
rec = sweetspot.synth(1.3, 0.25, noise=0.01, seed=2, samples=1500)
fit = sweetspot.identify(rec["t"], rec["f_i"], rec["f_r"], kappa_axis="0.1:10:128:log",
                         lam_axis="0:1:128")
print(f"identify: kappa {fit['kappa']:.4f} in {fit['kappa_ci']}, lambda {fit['lambda']:.4f} "
      f"in {fit['lambda_ci']} (true 1.3, 0.25)")

# %% Figures, where matplotlib is installed.
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no figures")
else:
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    im = ax.pcolormesh(kappa, lam, eta, shading="auto")
    ax.set_xscale("log")
    ax.set_xlabel("scaled interface stiffness kappa")
    ax.set_ylabel("impedance ratio lambda")
    fig.colorbar(im, label="transmission efficiency eta")
    fig.savefig(out_dir / "notebook_eta.png", dpi=100)
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for key in ("f_i", "f_r", "f_t"):
        ax.plot(w["t"], w[key], label=key)
    ax.set_xlabel("time / T*")
    ax.set_ylabel("force / F*")
    ax.legend()
    fig.savefig(out_dir / "notebook_waves.png", dpi=100)
    print(f"wrote {out_dir / 'notebook_eta.png'} and {out_dir / 'notebook_waves.png'}")
