"""Choices and defaults that the command line names in its help, importable without JAX (``jaxdsmc --help``
answers without it); the modules that use them re-export them."""

#: Velocity precisions of a scene (``Scene.dtype``).
DTYPES = ("float32", "float64")
#: The nominal a* of the response amplitudes (a* at the end of the window at the steady temperature of the
#: Sonine approximation): small enough that c a*^2 stays a correction (``jaxdsmc.response``).
AMPLITUDES = (0.1, 0.15, 0.2)
#: The largest a* at the end of the window that the fit eta* + c a*^2 can use: the steady shear flow at
#: a* = 0.6 is already shear-thinned by 30% (docs/shear.md), so a fourth-order term would show beyond this.
MAX_AMPLITUDE = 0.25
#: Estimators of the shear response, and the default, chosen by the measured error per cost (docs/shear.md).
ESTIMATORS = ("subtraction", "plain")
ESTIMATOR = "plain"
#: The time origins of the Green-Kubo correlations: the run's own states (J'(t), Eq. 26 of the seed paper) or
#: states without velocity correlations (J(t), Eq. 25; ``jaxdsmc.origins``).
ORIGINS = ("natural", "decorrelated")

#: The command line's run sizes (``jaxdsmc.cli`` names them in its help, ``jaxdsmc.commands`` fills them in).
#: viscosity defaults: N = 2000 resolves no finite-N change of eta* at 1% (benchmarks/performance/accuracy_cost.py); the
#: time (the cap of --target-error) gives the direct integral, the headline, about 0.8% at alpha = 0.6
VISCOSITY = {"time": "6000", "particles": "2000", "replicas": "16"}
#: shear defaults: the steady flow (a 1% a* in about 20 s here, docs/shear.md) and the response route
SHEAR_STEADY = {"time": "100", "particles": "1000", "replicas": "8"}
SHEAR_RESPONSE = {"particles": "2000", "replicas": "16"}
#: heat defaults (``jaxdsmc heat``): the force amplitudes epsilon (units 1/l), the largest allowed, and the sizes
HEAT_AMPLITUDES = (0.04, 0.08, 0.12)
MAX_HEAT_AMPLITUDE = 0.3
HEAT = {"particles": "2000", "replicas": "8"}
#: The most batches of replicas the response route adds for a target error (``jaxdsmc.response.navier_stokes``).
MAX_BATCHES = 64
#: The steady shear flow forgets its initial state within about 10-30 time units (docs/shear.md).
SHEAR_MIN_TIME = 20.0
#: box defaults (``jaxdsmc box``): the run and its sample of the modes' correlations
BOX = {"time": "100", "particles": "10000", "replicas": "8", "lags": "100"}
#: box --scan-sizes defaults (``jaxdsmc.hcs_box.scan``): walkers per size, particles per l^d, the wave's amplitude
BOX_SCAN = {"replicas": "16", "density": {2: 1300.0, 3: 12000.0}, "amplitude": "0.2"}
#: The paper's run (N = 10^4) and the quick one, for ``reproduce``.
DEFAULT = {"dim": "2", "particles": "10000", "replicas": "16", "time": "1000", "seed": "0", "dtype": "float32"}
QUICK = {"dim": "2", "particles": "2000", "replicas": "8", "time": "800", "seed": "0", "dtype": "float32"}
ALPHAS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)


def components(dim: int) -> tuple[tuple[int, int], ...]:
    """The independent components (a, b), a <= b, of a symmetric d x d tensor: xx, xy, yy (d = 2) or
    xx, xy, xz, yy, yz, zz (d = 3)."""
    return tuple((a, b) for a in range(dim) for b in range(a, dim))


def stress_names(dim: int) -> list[str]:
    """The names of ``components``: "xx", "xy", ... (the P*_ab keys of ``jaxdsmc shear``)."""
    return ["xyz"[a] + "xyz"[b] for a, b in components(dim)]
