"""Coverage of the calibration's error bars on synthetic cooling curves (``jaxdsmc.calibrate.coverage``).

Data: plain DSMC runs with N = 4000, 4 replicas, 21 points on t in [0, 10], T_err the standard error over
the replicas, seeds 100, 101, ...; fits at the defaults of ``jaxdsmc calibrate`` (N = 2000, 16 replicas,
15 iterations), descent seeds 0, 2, .... Prints, per parameter, std(values) / mean(err) with its standard
error (1 if the error bars are right), rms z, the fractions within 1 and 2 error bars, and the bias.

    python benchmarks/calibration_coverage.py --sets 64 --json benchmarks/results/calibration_coverage.json
    python benchmarks/calibration_coverage.py --law exponential --sets 24 \
        --json benchmarks/results/calibration_coverage_exponential.json   # alpha_inf = 0.6, g_c = 0.8
"""

from __future__ import annotations

import argparse

import jaxdsmc as jd

jd.configure()  # first, before JAX starts: one XLA device per core, float64

from jaxdsmc import _io, calibrate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", default="constant")
    ap.add_argument("--sets", type=int, default=32)
    ap.add_argument("--data-correlation", default="simulated", choices=calibrate.DATA_CORRELATIONS)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = calibrate.coverage(args.law, sets=args.sets, data_correlation=args.data_correlation)
    out["data_correlation"] = args.data_correlation
    if args.json:  # written before the summary is printed
        _io.write_json(args.json, out)
    for name, c in out["parameters"].items():
        r = c["scatter_over_error"]
        print(
            f"{name}: scatter / error = {r['value']:.3f} +- {r['err']:.3f}, rms z = {c['rms_z']:.2f}, "
            f"|z| < 1: {c['within_1']:.2f}, |z| < 2: {c['within_2']:.2f}, "
            f"bias = {c['bias']['value']:.2g} +- {c['bias']['err']:.2g}"
        )
    print(f"{out['sets']} sets in {out['wall_time_s']:.0f} s")


if __name__ == "__main__":
    main()
