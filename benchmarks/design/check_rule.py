"""Replay the stopping rule of a target error on stored runs: which checks a rule would make and where it stops.

The Green-Kubo runs of the routes table and of the routes seeds (benchmarks/results/routes/points/,
benchmarks/results/routes_seeds/points/) were made checking the error at every monitor time, so their
``convergence`` lists hold the error at each of those times. A rule that skips a check does not change the run
(the same trajectory, the same analysis at the times it does check), so replaying a rule on those lists gives
exactly where it would stop. A rule is: check once the time since the transient reaches ``margin`` times the
time at which the last check's error, falling as t^(-p), would reach the target (``experiments.check_due``;
the code's rule is margin ``experiments.CHECK_MARGIN``, p = 1). Prints, per rule, the runs that would stop
later than checking every time (never earlier) and the checks made by the others.

    python benchmarks/design/check_rule.py --json benchmarks/results/check_rule.json

Cited by: docs/performance.md, "Accuracy and what it costs".
Decided: the `--target-error` check rule, experiments.CHECK_MARGIN = 0.8 with p = 1: on the stored runs it never
stops later than checking every time, and makes 167 of their 254 checks.
Stored results: benchmarks/results/check_rule.json.
Run time: about 7 s (it replays stored runs; its JSON equals the stored one).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys

sys.path.insert(
    0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
)  # the repository: jaxdsmc

from jaxdsmc import _io, experiments  # noqa: E402

BENCHMARKS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RULES = ((0.5, 0.8), (0.75, 0.8), (1.0, 0.8), (1.0, 1.0))


def replay(run: dict, p: float, margin: float) -> dict:
    history = [(t, e) for t, _, e in run["convergence"]]
    target, t0 = run["target_error"], run["transient"]
    checks, last = 0, None
    for t, e in history:
        if last is not None and t < experiments.check_due(t0, last[0], last[1], target, margin, p):
            continue
        checks, last = checks + 1, (t, e)
        if e <= target:
            return {"stop": t, "checks": checks, "every_time": len(history), "later": False}
    # no check passed: later than the stored run if that one stopped on a passing check, else both ran to the cap
    return {"stop": None, "checks": checks, "every_time": len(history), "later": history[-1][1] <= target}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    files = sorted(glob.glob(os.path.join(BENCHMARKS, "results", "routes*", "points", "gk*.json")))
    runs = {os.path.relpath(f, BENCHMARKS): json.load(open(f))["result"] for f in files}
    out = []
    for p, margin in RULES:
        rows = {name: replay(run, p, margin) for name, run in runs.items() if run["convergence"]}
        later = [n for n, r in rows.items() if r["later"]]
        same = [r for r in rows.values() if not r["later"]]
        checks, every = sum(r["checks"] for r in same), sum(r["every_time"] for r in same)
        print(f"p = {p}, margin = {margin}: {len(later)} of {len(rows)} later; the others {checks} of {every} checks")
        out.append({"p": p, "margin": margin, "later": later, "checks": checks, "every_time": every, "runs": rows})
    if args.json:
        _io.write_json(args.json, out)


if __name__ == "__main__":
    main()
