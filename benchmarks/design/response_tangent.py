"""The tangent estimator of the shear response against the amplitudes' estimators (plain, the default, and
the twin subtraction; docs/shear.md, "Navier-Stokes viscosity by response"): what each costs for a 1% eta*
of the cooling gas.

The tangent estimator runs the unsheared gas (a0 = 0) with the forward-mode tangent of the shear rate
(``jaxdsmc.sensitivity.TangentSweep``, wrt = ("shear",)): the derivative of <P_xy(t)> with respect to a0 at
a0 = 0 is the linear response itself (no c a*^2 correction, no amplitudes, no fit), by Eq. (1) of
``jaxdsmc.sensitivity``: the pathwise tangent with the decisions frozen plus (A - b) times the score of the
accept/reject decisions (which the shear changes through |g| and the majorant). Both estimators use the
protocol of ``jaxdsmc.response`` (switch-on, plateau, end) and the same scene; the amplitudes' run is
``response.navier_stokes`` (both of its fits). The cost of a 1% eta* is wall time x (error / (0.01 eta*))^2
(eta* the default's), each from its own run on the same machine, one after the other, without the compilation (the
runs are short).

    python benchmarks/design/response_tangent.py [--alpha 0.6] [--particles 500] [--replicas 16]

Cited by: docs/shear.md, "Navier-Stokes viscosity by response".
Decided: the shear response keeps the amplitudes' estimators as its default: the tangent estimator's 1% eta* costs
far more wall time.
Stored results: benchmarks/results/response_tangent_N500.json, benchmarks/results/response_tangent_N2000.json.
Run time: not measured.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os

import jaxdsmc as jd

jd.configure()
import jax  # noqa: E402
import numpy as np  # noqa: E402

from jaxdsmc import _io, response, runner, theory  # noqa: E402
from jaxdsmc.analysis import mean_sem  # noqa: E402
from jaxdsmc.scene import Params  # noqa: E402
from jaxdsmc.sensitivity import TangentSweep, _Interpolated, _leave_one_out  # noqa: E402
from jaxdsmc.shear import StressAverages  # noqa: E402


@dataclasses.dataclass(frozen=True)
class TangentStress(StressAverages, _Interpolated):
    """``StressAverages`` in a tangent run: its own step sums and folds (``_Interpolated`` only marks it as the
    observable that ``TangentSweep`` looks for)."""

    step_rows = StressAverages.step_rows
    on_fold = StressAverages.on_fold


def _tangent_run(scene, alpha, times, seed, progress):
    """Per replica: the plateau's time average of P_xy / growth (primal, ~0), its tangent in a0, the score
    (the tangent of log P), and the mean temperature over the plateau."""
    w, t_on, end = times.omega0, times.switch_on, times.end
    blocks = max(int(round(response.BLOCKS_PER_TIME * (end - t_on))), 10)
    sc = scene.replace(streaming=w > 0, shear="cooling", score=True, observables=(TangentStress(blocks),))
    params = Params(alpha=alpha, omega0=w, shear=0.0, shear_start=t_on)
    kernel = TangentSweep(("shear",))
    run = runner.simulate(sc, params, time=end, seed=seed, window=(t_on, end), progress=progress, kernel=kernel)
    walkers = run.states
    with_path = jax.tree_util.tree_flatten_with_path(walkers.state)[0]
    floats = [i for i, (_, leaf) in enumerate(with_path) if np.issubdtype(leaf.dtype, np.inexact)]
    primal, tangent = {}, {}
    for j, t in zip(floats, walkers.tangents, strict=True):
        path, leaf = with_path[j]
        key = str(getattr(path[-1], "key", getattr(path[-1], "name", "")))
        if path[0].name in ("observables", "log_prob"):
            primal[key], tangent[key] = np.asarray(leaf), np.asarray(t)[:, 0]
    dur = primal["duration"]
    since = primal["lag"] / np.where(dur > 0, dur, 1.0)
    plateau = (dur > 0) & (since + t_on >= t_on + times.plateau)
    # the plateau's time averages (its length fixed: the tangent of an average is that of its integral)
    length = np.sum(np.where(plateau, dur, 0), axis=-1)
    avg = lambda x: np.sum(np.where(plateau, x, 0), axis=-1) / length  # noqa: E731  (per replica)
    return {
        "a": avg(primal["response"]),
        "da": avg(tangent["response"]),
        "score": tangent["log_prob"],
        "temperature": avg(primal["temperature"]),
        "wall_s": run.wall_time - run.compile_time,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--alpha", type=float, default=0.6)
    ap.add_argument("--particles", type=int, default=500)
    ap.add_argument("--replicas", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=os.path.join("benchmarks", "results", "response_tangent.json"))
    args = ap.parse_args()
    scene = jd.Scene(dim=2, particles=args.particles, replicas=args.replicas)
    times = response.protocol(args.alpha, 2)
    tr = _tangent_run(scene, args.alpha, times, args.seed, progress=True)
    wall_tangent = tr["wall_s"]
    conv = theory.nu0(2) * np.sqrt(2 * tr["temperature"]) / tr["temperature"]  # eta* = R nu0(T) / T
    pathwise = -tr["da"] * conv
    score = -(tr["a"] - _leave_one_out(tr["a"])) * tr["score"] * conv
    total = pathwise + score
    rows = {}
    for name, x in (("pathwise", pathwise), ("score", score), ("tangent", total)):
        m, e = mean_sem(x)
        rows[name] = {"eta_star": float(m), "eta_star_err": float(e)}
    amp = response.navier_stokes(scene, args.alpha, seed=args.seed, progress=True)
    wall_amp = amp.wall_time_s - amp.compile_time_s
    # the wall time of a 1% error, relative to the default's eta* (the tangent's own mean is too noisy)
    cost = lambda wall, e: wall * (e / 0.01 / amp.eta_star) ** 2  # noqa: E731
    out = {
        "machine": "2 cores (the CI machine); the two runs one after the other; wall times without compilation",
        "alpha": args.alpha,
        "particles": args.particles,
        "replicas": args.replicas,
        "seed": args.seed,
        "protocol": times,
        "eta_star_sonine": float(theory.eta_star(args.alpha, 2)),
        "tangent": rows
        | {"wall_s": wall_tangent, "wall_for_1pct_s": cost(wall_tangent, rows["tangent"]["eta_star_err"])},
        "amplitudes": {"wall_s": wall_amp}
        | {
            name: {
                "eta_star": amp[f"eta_star_{name}"],
                "eta_star_err": amp[f"eta_star_{name}_err"],
                "wall_for_1pct_s": cost(wall_amp, amp[f"eta_star_{name}_err"]),
            }
            for name in ("plain", "subtraction")
        },
    }
    out["cost_ratio_tangent_over_plain"] = (
        out["tangent"]["wall_for_1pct_s"] / out["amplitudes"]["plain"]["wall_for_1pct_s"]
    )
    _io.write_json(args.json, out)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
