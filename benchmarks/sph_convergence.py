"""Resolution study: base radius vs time at ~556, 2200 and 8900 fluid particles (dt scaled).

``python -m benchmarks.sph_convergence [--config paper|remedy] [--out results]`` writes
``sph_convergence_CONFIG.csv`` (time series) and ``sph_convergence_CONFIG.png``, and prints the
differences between successive levels: max and RMS of |R_l(t) - R_{l+1}(t)| over
0.019 s <= t <= t_end.  Converging means the differences shrink.

Runs start from the analytic free fall at t = 0.018 s (1 ms before contact; an isolated drop
of uniform density feels no SPH force while it falls) to save the 18 ms of flight.
"""
import argparse
import os

import numpy as np

from benchmarks.outputs import check_outputs

from trackbench.io import write_csv, write_png

CONFIGS = {
    # the paper's model; sigma = 7.3e-4 has no measurable effect (docs/notes/2026-12-24-sph-droplet-paper.md),
    # so it is off
    "paper": ("droplet-paper", dict(st_model="none")),
    # beyond the paper: delta-SPH (Molteni & Colagrossi 2009) instead of most of the artificial
    # viscosity (alpha 1 -> 0.02), and a physical viscosity that dominates the remaining
    # numerical one (mu = 0.05 Pa s, Re = 400), so that the resolved flow is resolution-independent
    "remedy": ("droplet-paper", dict(st_model="none", delta=0.1, alpha=0.02, mu=0.05)),
    # the same with the adaptive step (CFL/AV, force, viscous bounds) instead of dt = 1e-5 / refine
    "remedy-adaptive": ("droplet-paper", dict(st_model="none", delta=0.1, alpha=0.02, mu=0.05,
                                              dt=0.0)),
}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks.sph_convergence")
    ap.add_argument("--config", default="paper", choices=sorted(CONFIGS))
    ap.add_argument("--levels", type=int, nargs="*", default=[1, 2, 4])
    ap.add_argument("--t-end", type=float, default=0.035)
    ap.add_argument("--out", default="results")
    a = ap.parse_args(argv)
    check_outputs(ap, folders=(a.out,))   # before the first run
    from trackbench.sph.scenes import get_scene
    from trackbench.sph.solver import run_scene
    name, over = CONFIGS[a.config]
    runs = {}
    for r in a.levels:
        ds = run_scene(get_scene(name, refine=r, t_start=0.018, t_end=a.t_end, **over))
        runs[r] = ds
        print(f"refine {r}: {ds.attrs['n_fluid']} fluid, {ds.attrs['steps']} steps, "
              f"{ds.attrs['runtime_s']:.1f} s, status {ds.attrs['status']}, "
              f"energy residual {ds.attrs['energy_residual_max']:.3g}", flush=True)
    t = runs[a.levels[0]].time.values
    sel = t >= 0.019
    rows = []
    for l0, l1 in zip(a.levels[:-1], a.levels[1:]):
        d = np.abs(runs[l0]["base_radius"].values - runs[l1]["base_radius"].values)[sel]
        rows.append((l0, l1, d.max(), np.sqrt(np.mean(d**2))))
        print(f"|R_{l0} - R_{l1}|: max {d.max() * 1e3:.3f} mm, rms {np.sqrt(np.mean(d**2)) * 1e3:.3f} mm")
    os.makedirs(a.out, exist_ok=True)
    # the series, a blank line, then the differences of successive levels
    table = [[f"{t[k]:.5f}"] + [f"{runs[r]['base_radius'].values[k]:.6g}" for r in a.levels]
             + [f"{runs[r]['height'].values[k]:.6g}" for r in a.levels] for k in range(t.size)]
    table += [[], ["levels", "max_abs_diff_m", "rms_diff_m"]]
    table += [[f"{l0}-{l1}", f"{mx:.6g}", f"{rms:.6g}"] for l0, l1, mx, rms in rows]
    write_csv(table, os.path.join(a.out, f"sph_convergence_{a.config}.csv"),
              header=["time_s"] + [f"base_radius_m_refine{r}" for r in a.levels]
              + [f"height_m_refine{r}" for r in a.levels])
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for r, ds in runs.items():
        ax.plot(ds.time.values * 1e3, ds["base_radius"].values * 1e3,
                label=f"{ds.attrs['n_fluid']} particles")
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("base radius [mm]")
    ax.set_title(f"resolution study, config '{a.config}': " + ", ".join(
        f"|R{l0}-R{l1}|rms={rms * 1e3:.2f} mm" for l0, l1, _, rms in rows), fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    write_png(fig, os.path.join(a.out, f"sph_convergence_{a.config}.png"), dpi=130)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
