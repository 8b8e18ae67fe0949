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


def components(dim: int) -> tuple[tuple[int, int], ...]:
    """The independent components (a, b), a <= b, of a symmetric d x d tensor: xx, xy, yy (d = 2) or
    xx, xy, xz, yy, yz, zz (d = 3)."""
    return tuple((a, b) for a in range(dim) for b in range(a, dim))


def stress_names(dim: int) -> list[str]:
    """The names of ``components``: "xx", "xy", ... (the P*_ab keys of ``jaxdsmc shear``)."""
    return ["xyz"[a] + "xyz"[b] for a, b in components(dim)]
