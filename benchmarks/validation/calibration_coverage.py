"""Coverage of the calibration's error bars on synthetic cooling curves (``jaxdsmc.calibrate.coverage``).

Data: plain DSMC runs (``jaxdsmc.calibrate.synthetic``) with T_err the standard error over the data's
replicas, seeds 100, 101, ...; fits at the defaults of ``jaxdsmc calibrate`` (N = 2000, 16 replicas),
descent seeds 0, 2, .... Prints, per parameter, std(values) / mean(err) with its standard error (1 if the
error bars are right), rms z, the fractions within 1, 2 and 3 error bars, the bias, and the fraction of
chi2 p-values below 0.05 (0.05 if chi2's distribution is right). ``--plot`` draws the |z| distributions of
all the JSON files given to ``--figure-from``.

    python benchmarks/validation/calibration_coverage.py --sets 32 --json benchmarks/results/calibration_coverage.json
    python benchmarks/validation/calibration_coverage.py --law exponential --sets 24 \
        --json benchmarks/results/calibration_coverage_exponential.json   # alpha_inf = 0.6, g_c = 0.8
    python benchmarks/validation/calibration_coverage.py --law exponential --sets 24 --alpha 0.55 --g-c 0.8 \
        --data-particles 2000 --data-replicas 32 --time 20 --points 61 \
        --json benchmarks/results/calibration_coverage_precise.json
    python benchmarks/validation/calibration_coverage.py --plot docs/calibration_coverage.png --figure-from \
        benchmarks/results/calibration_coverage_exponential.json benchmarks/results/calibration_coverage_precise.json

Cited by: docs/differentiability.md, "Coverage".
Stored results: benchmarks/results/calibration_coverage.json,
benchmarks/results/calibration_coverage_exponential.json, benchmarks/results/calibration_coverage_precise.json,
docs/calibration_coverage.png.
Run time: 323 s for 32 sets; 177 s and 279 s for the two exponential sets.
"""

from __future__ import annotations

import argparse
import json

import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64

from jaxdsmc import _io, calibrate


def figure(paths: list[str], out: str) -> None:
    """Cumulative |z| of each study's parameters against the Gaussian's (what 'covers the truth' means)."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.linspace(0, 4, 200)
    ax.plot(x, [math.erf(v / math.sqrt(2)) for v in x], "k-", lw=1, label="Gaussian")
    for path in paths:
        with open(path) as fh:
            study = json.load(fh)
        d = study["data"]
        for name, c in study["parameters"].items():
            z = np.sort(np.abs(c["z"]))
            label = f"{name}: N = {d['particles']}, {d['replicas']} replicas, {d['points']} points"
            label += f" ({study['sets']} sets)"
            ax.step(z, np.arange(1, z.size + 1) / z.size, where="post", label=label)
    for k in (1, 2, 3):
        ax.axvline(k, color="0.8", lw=0.5)
    ax.set_xlabel("|fitted - true| / reported error")
    ax.set_ylabel("fraction of data sets")
    ax.set_title("calibration coverage (exponential law)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    _io.write_with(out, lambda tmp: fig.savefig(tmp, format="png", dpi=100))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", default="constant")
    ap.add_argument("--sets", type=int, default=32)
    ap.add_argument("--alpha", type=float, default=None, help="true alpha (or alpha_inf); default the law's")
    ap.add_argument("--g-c", type=float, default=0.8, help="true g_c of the exponential law")
    ap.add_argument("--data-particles", type=int, default=4000)
    ap.add_argument("--data-replicas", type=int, default=4)
    ap.add_argument("--time", type=float, default=10.0)
    ap.add_argument("--points", type=int, default=21)
    ap.add_argument("--particles", type=int, default=2000, help="N of the model")
    ap.add_argument("--replicas", type=int, default=16, help="replicas of the model")
    ap.add_argument("--error-runs", type=int, default=4, help="final runs of the model for the errors")
    ap.add_argument("--data-correlation", default="simulated", choices=calibrate.DATA_CORRELATIONS)
    ap.add_argument("--json", default=None)
    ap.add_argument("--plot", default=None, help="draw the figure from the --figure-from files instead of a run")
    ap.add_argument("--figure-from", nargs="*", default=[])
    args = ap.parse_args()
    if args.plot:
        figure(args.figure_from, args.plot)
        return
    truth = None
    if args.alpha is not None:
        truth = {"alpha": args.alpha} if args.law == "constant" else {"alpha_inf": args.alpha, "g_c": args.g_c}
    out = calibrate.coverage(
        args.law, truth, sets=args.sets, data_particles=args.data_particles, data_replicas=args.data_replicas,
        time=args.time, points=args.points, data_correlation=args.data_correlation, particles=args.particles,
        replicas=args.replicas, error_runs=args.error_runs,
    )  # fmt: skip
    out["data_correlation"] = args.data_correlation
    if args.json:  # written before the summary is printed
        _io.write_json(args.json, out)
    for name, c in out["parameters"].items():
        r = c["scatter_over_error"]
        print(
            f"{name}: scatter / error = {r['value']:.3f} +- {r['err']:.3f}, rms z = {c['rms_z']:.2f}, "
            f"|z| < 1, 2, 3: {c['within_1']:.2f}, {c['within_2']:.2f}, {c['within_3']:.2f}, "
            f"bias = {c['bias']['value']:.2g} +- {c['bias']['err']:.2g}"
        )
    print(
        f"p < 0.05: {out['below_p_0_05']:.2f}; warned {out['warned']}, converged {out['converged']} of "
        f"{out['sets']} sets in {out['wall_time_s']:.0f} s"
    )


if __name__ == "__main__":
    main()
