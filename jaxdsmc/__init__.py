"""jaxdsmc: JAX-vectorised, differentiable DSMC of granular gases (inelastic hard disks and spheres).

Importing jaxdsmc changes nothing process-wide and imports no JAX: call ``jaxdsmc.configure()`` first (one
XLA device per CPU core, float64), then use the names below, loaded when first used.
"""

from __future__ import annotations

import importlib

from jaxdsmc._host import configure as configure

__version__ = "0.1.0"

_MODULES = (
    "analysis",
    "box",
    "calibrate",
    "correlations",
    "differences",
    "distributed",
    "dynamics",
    "experiments",
    "geometry",
    "instability",
    "modes",
    "observables",
    "origins",
    "response",
    "restitution",
    "sensitivity",
    "shear",
    "theory",
    "transport",
    "waves",
)
_NAMES = {
    "Box": "geometry",
    "Draws": "state",
    "Modes": "modes",
    "ModeTrace": "waves",
    "Params": "scene",
    "Run": "runner",
    "Scene": "scene",
    "ObservationWindow": "state",
    "State": "state",
    "StationaryAverages": "observables",
    "StepInfo": "state",
    "TemperatureTrace": "observables",
    "Wave": "waves",
    "fold": "dynamics",
    "init": "dynamics",
    "make": "dynamics",
    "simulate": "runner",
    "step": "dynamics",
    "sweep": "dynamics",
}
__all__ = sorted(["configure", *_MODULES, *_NAMES])


def __getattr__(name: str):
    if name in _MODULES:
        return importlib.import_module(f"jaxdsmc.{name}")
    if name in _NAMES:
        return getattr(importlib.import_module(f"jaxdsmc.{_NAMES[name]}"), name)
    raise AttributeError(f"module 'jaxdsmc' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
