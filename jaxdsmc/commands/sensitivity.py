"""``steady --sensitivity`` and ``cool --sensitivity``: the estimator chosen and checked, the derivatives' run
(``jaxdsmc.sensitivity``, ``jaxdsmc.differences``) and its entry in the result."""

from __future__ import annotations

from jaxdsmc import _validate, experiments
from jaxdsmc._validate import BadInput
from jaxdsmc.results import Sensitivity

#: Estimators of ``steady --sensitivity``: the first is the default (docs/differentiability.md, "Two estimators").
SENSITIVITY_METHODS = ("differences", "score")


def method_of(args) -> str | None:
    """The estimator of ``steady --sensitivity`` (None without --sensitivity; the flag alone is refused)."""
    method = getattr(args, "sensitivity_method", None)
    if not getattr(args, "sensitivity", False):
        if method is not None:
            raise BadInput("sensitivity_method: --sensitivity-method needs --sensitivity")
        return None
    return (
        SENSITIVITY_METHODS[0]
        if method is None
        else _validate.choice("sensitivity_method", method, SENSITIVITY_METHODS)
    )


def check_steady(args, settings: dict) -> None:
    """steady --sensitivity needs omega0 > 0 (the steps of omega0 are relative; the score's windows last a
    multiple of 1/omega0) and, for the score, room for one window of ``Windows.window`` / omega0 after the
    transient. Checked once the processes have joined: the default omega0 is computed with JAX, which must
    not start before ``distributed.initialize``."""
    from jaxdsmc.sensitivity import Windows

    omega0 = (
        settings["omega0"] if "omega0" in settings else experiments.default_omega0(settings["alpha"], int(args.dim))
    )
    if omega0 <= 0:
        raise BadInput("omega0: --sensitivity needs omega0 > 0 (the steady state of the elastic gas needs none)")
    if args.sensitivity_method == "differences":
        return
    time = settings["time"]
    transient = settings.get("transient", min(max(10.0, 5.0 / omega0), time / 2))
    need = transient + Windows.window / omega0
    if time < need:
        raise BadInput(f"time: --sensitivity needs time >= transient + {Windows.window:g}/omega0 = {need:.4g}")


def run(command: str, scene, result, settings: dict, progress: bool, method: str) -> Sensitivity | None:
    """The "sensitivity" entry of ``cool``/``steady`` (``jaxdsmc.sensitivity``), same scene, time and seed;
    with --checkpoint PATH its run is checkpointed to PATH.sensitivity. None, with a warning, after an
    interrupted run (Ctrl-C ends the command); an interrupted sensitivity run adds a warning."""
    from jaxdsmc import differences, sensitivity

    if result["interrupted"]:
        result["warnings"].append("sensitivity: not run, the run was interrupted")
        return None

    common = {
        "time": settings["time"],
        "seed": settings["seed"],
        "transient": result["transient"],
        "progress": progress,
    }
    if "checkpoint" in settings:
        common |= {
            "checkpoint": f"{settings['checkpoint']}.sensitivity",
            "checkpoint_every": settings["checkpoint_every"],
        }
    if command == "steady":
        estimator = differences.steady if method == "differences" else sensitivity.steady
        out = estimator(scene, settings["alpha"], result["omega0"], **common)
    else:
        out = sensitivity.cool(scene, settings["alpha"], g_c=settings.get("g_c", 1.0), **common)
    if out["interrupted"]:
        result["warnings"].append("sensitivity: its run was interrupted: the derivatives cover it up to there")
    return Sensitivity.build(out)
