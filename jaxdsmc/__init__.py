"""jaxdsmc: JAX-vectorised, differentiable DSMC of granular gases (inelastic hard disks and spheres)."""

from jaxdsmc._host import configure as _configure

_configure()

from jaxdsmc import (  # noqa: E402
    analysis,
    calibrate,
    correlations,
    distributed,
    dynamics,
    experiments,
    observables,
    response,
    restitution,
    sensitivity,
    shear,
    theory,
    transport,
)
from jaxdsmc.dynamics import fold, init, make, step, sweep  # noqa: E402
from jaxdsmc.observables import StationaryAverages, TemperatureTrace  # noqa: E402
from jaxdsmc.runner import Run, simulate  # noqa: E402
from jaxdsmc.scene import Params, Scene  # noqa: E402
from jaxdsmc.state import Draws, State, StepInfo  # noqa: E402

__version__ = "0.1.0"
__all__ = [
    "Draws",
    "Params",
    "Run",
    "Scene",
    "State",
    "StationaryAverages",
    "StepInfo",
    "TemperatureTrace",
    "analysis",
    "calibrate",
    "correlations",
    "distributed",
    "dynamics",
    "experiments",
    "fold",
    "init",
    "make",
    "observables",
    "response",
    "restitution",
    "sensitivity",
    "shear",
    "simulate",
    "step",
    "sweep",
    "theory",
    "transport",
]
