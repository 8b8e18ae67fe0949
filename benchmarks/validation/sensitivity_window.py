"""The window of the stationary sensitivity estimator: truncation bias and error against the window length.

Steady representation, alpha = 0.6, omega0 = 0.40397 (d = 2), N = 100 disks. For each window tau (in
units of 1/omega0, the relaxation time of T) one run of the same length and replicas (so the same cost)
gives, by ``jaxdsmc.sensitivity`` (pathwise tangent + score, forward mode):

- the exact identity omega0 dT_st/domega0 / T_st = 2 (docs/physics.md, "Gradients through DSMC"): its deviation is
  the truncation bias;
- dT_st/dalpha, dzeta0/dalpha, da2/dalpha with their errors, against central finite differences of plain
  runs (alpha +- h, same N, replicas and seed) measured in the same script.

    python benchmarks/validation/sensitivity_window.py --out benchmarks/results        # about 10 minutes on 2 cores

Cited by: docs/differentiability.md, "The window".
Stored results: benchmarks/results/sensitivity_window.json.
Run time: about 10 min.
"""

from __future__ import annotations

import argparse
import os
import time

# isort: off
import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64
import matplotlib

# isort: on
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, analysis, sensitivity  # noqa: E402

ALPHA, OMEGA0, START = 0.6, 0.40397, 15.0


def finite_differences(n, replicas, time_, h, seed):
    """Central differences of T_st, zeta0 = 2 omega0 / sqrt(2 T_st) and a2 from plain runs at alpha +- h."""
    scene = jd.Scene(particles=n, replicas=replicas, streaming=True, observables=(jd.StationaryAverages(),))
    per = []
    t = time.perf_counter()
    for a in (ALPHA - h, ALPHA + h):
        run = jd.simulate(scene, jd.Params(alpha=a, omega0=OMEGA0), time=time_, seed=seed, progress=False)
        acc = analysis.observable(run, jd.StationaryAverages).blocks
        first = int(np.ceil(START / time_ * 100))
        temp = acc.temperature[0, :, first:].sum(-1) / acc.duration[0, :, first:].sum(-1)
        a2 = acc.a2[0, :, first:].sum(-1) / acc.duration[0, :, first:].sum(-1)
        per.append((temp, a2))
    (t0, a0), (t1, a1) = per
    out = {"h": h, "wall_s": time.perf_counter() - t}
    out["temperature"] = sensitivity.jackknife(lambda x, y: (y - x) / (2 * h), t0, t1)
    z = lambda x: 2 * OMEGA0 / np.sqrt(2 * x)  # noqa: E731
    out["zeta0"] = sensitivity.jackknife(lambda x, y: (z(y) - z(x)) / (2 * h), t0, t1)
    out["a2"] = sensitivity.jackknife(lambda x, y: (y - x) / (2 * h), a0, a1)
    return {k: [float(np.asarray(x)) for x in v] if isinstance(v, tuple) else v for k, v in out.items()}


def windowed(n, replicas, time_, window, slice_, seed):
    """The estimator with windows of ``window`` / omega0, averaging over their last ``slice_`` / omega0."""
    scene = jd.Scene(particles=n, replicas=replicas, streaming=True)
    obs = sensitivity.Windows(window=window, slice=slice_)
    t = time.perf_counter()
    sr = sensitivity.simulate(
        scene, jd.Params(alpha=ALPHA, omega0=OMEGA0), wrt=("alpha", "omega0"), time=time_,
        window=(START, time_), observable=obs, progress=False, seed=seed,
    )  # fmt: skip
    wall = time.perf_counter() - t
    values, terms, count = sensitivity.window_terms(sr)
    d = sensitivity.stationary_derivatives(sr)
    ident = sensitivity.jackknife(lambda t_, d_: OMEGA0 * d_ / t_, values[:, 0], terms[:, 1, 0])
    return {
        "omega0_tau": window,
        "omega0_slice": slice_,
        "windows": int(count.sum()),
        "wall_s": wall,
        "compile_s": sr.run.compile_time,
        "identity": [float(x) for x in ident],
        **{f"d{k}_d{p}": [float(x) for x in v[p]] for k, v in d.items() for p in v},
    }


def plot(results, fd, path):
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 4))
    x = np.array([r["omega0_tau"] for r in results])
    ident = np.array([r["identity"] for r in results])
    ax0.errorbar(x, ident[:, 0] - 2, ident[:, 1], fmt="o", label="measured - exact")
    xs = np.linspace(0.8 * x.min(), 1.05 * x.max(), 100)
    ax0.axhline(0, color="k", lw=0.8)
    ax0.set(xlabel="window omega0 tau", ylabel="omega0 dT/domega0 / T - 2", title="truncation bias (exact identity)")
    ax0.plot(xs, -2 * np.exp(-(xs - 0.5)), ":", label="-2 exp(-(omega0 tau - 1/2))")
    ax0.legend(frameon=False)
    d = np.array([r["dtemperature_dalpha"] for r in results])
    ax1.errorbar(x, d[:, 0], d[:, 1], fmt="o", label="pathwise + score (same cost each)")
    v, e = fd["temperature"]
    ax1.axhspan(v - e, v + e, color="C1", alpha=0.3, label=f"finite differences {v:.3f} +- {e:.3f}")
    ax1.set(xlabel="window omega0 tau", ylabel="dT_st / dalpha", title="alpha = 0.6, N = 100")
    ax1.legend(frameon=False)
    fig.tight_layout()
    _io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="benchmarks/results")
    p.add_argument("--figure", default="docs/sensitivity_window.png")
    p.add_argument("--particles", type=int, default=100)
    p.add_argument("--replicas", type=int, default=64)
    p.add_argument("--time", type=float, default=1200.0)
    p.add_argument("--windows", default="1.5,3,5,6,8", help="window lengths in units of 1/omega0")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    fd = finite_differences(args.particles, args.replicas, 3 * args.time, 0.03, seed=5)
    print("finite differences", fd, flush=True)
    results = []
    for w in (float(x) for x in args.windows.split(",")):
        r = windowed(args.particles, args.replicas, args.time, w, min(1.0, w / 2), seed=11)
        results.append(r)
        meta = {"alpha": ALPHA, "omega0": OMEGA0, "particles": args.particles, "replicas": args.replicas}
        _io.write_json(os.path.join(args.out, "sensitivity_window.json"), meta | {"fd": fd, "windows": results})
        print(r, flush=True)  # once it is on disk
    plot(results, fd, args.figure)


if __name__ == "__main__":
    main()
