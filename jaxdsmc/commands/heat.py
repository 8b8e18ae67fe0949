"""``jaxdsmc heat``: the heat-flux force route (``jaxdsmc.heat``): its flags checked together."""

from __future__ import annotations

from jaxdsmc import heat
from jaxdsmc._validate import BadInput
from jaxdsmc.defaults import HEAT, HEAT_AMPLITUDES


def setup(args) -> tuple:
    """``heat``: defaults filled in, flags checked; returns the run function and the number of parameter points
    (the amplitudes)."""
    for key, value in HEAT.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    for name in ("time", "transient"):
        if getattr(args, name) is not None:
            raise BadInput(f"{name}: heat sets its window itself (docs/heat_response.md)")
    given = HEAT_AMPLITUDES if args.amplitudes is None else [x.strip() for x in args.amplitudes.split(",")]
    amps = heat.check_amplitudes(given)
    return (lambda scene, **kw: heat.heat_response(scene, amplitudes=amps, **kw)), len(amps)
