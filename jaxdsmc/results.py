"""The typed results of the commands: one frozen dataclass per result file.

Each JSON file a command writes is ``to_data()`` of one of these (``reproduce``'s results.json: a list of
them), led by schema_version and jaxdsmc_version (``jaxdsmc._io.stamped``). From the same declarations come
the null values of what a run cannot measure (``unmeasured``), the CSV columns (``csv_columns``) and the JSON
Schemas under docs/schema/ (``json_schema``; ``python -m jaxdsmc.results docs/schema`` writes them). A result
also reads as the mapping of its keys (``r["eta_star"]`` is ``r.eta_star``). Units as on the theory page
(docs/physics.md): mass 1, particle diameter 1, the initial temperature T(0) = 1/2; the starred quantities
are reduced as defined there.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys

from jaxdsmc._schema import Result, field

Number = float | None
Series = list[float | None]

_ERR = "standard error of {} (scatter between replicas)"
_REACHED = (
    "with a target error: whether the relative errors are within it at the end (false: the run reached its {} "
    "or was interrupted first, and a warning says so; null: no target)"
)
_ERROR_REACHED = "with a target error: the largest relative error of the target quantities at the end (null: none)"


def _err(name: str, csv: bool = False) -> float | None:
    return _measured(_ERR.format(name), csv=csv)


def _measured(doc: str, csv: bool = False):
    """A field that is null when the run cannot measure it (``Result.unmeasured``)."""
    return field(doc, measured=True, csv=csv)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ValueErr(Result):
    """A measured value and its standard error."""

    value: Number = field("the value")
    err: Number = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _RunSettings(Result):
    """The settings of a run that every command reports first."""

    alpha: float = field("restitution coefficient (alpha_inf of the exponential law)", csv=True)
    dim: int = field("dimension d: 2 (disks) or 3 (spheres)")
    particles: int = field("particles N per replica")
    replicas: int = field("independent replicas per parameter point")
    seed: int = field("the seed of the run")
    dtype: str = field("floating-point type of the velocities")
    time: float = field("simulated time reached (the time cap or earlier: target error, interruption)", csv="end")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _EngineSteps(Result):
    """The step sizes of the homogeneous engine (a box scene has its own: ``BoxResult``)."""

    pairs_per_step: int = field("candidate pairs K per deferred-conflict step (docs/method.md)")
    steps_per_fold: int = field("steps between two folds of the streaming scale")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _RunRecord(Result):
    """What every run reports about how it went: collisions, conservation, the majorant, times, warnings."""

    collisions_per_particle: float = field("collisions per particle, mean over the replicas (of every point)")
    max_com_speed: float = field("largest centre-of-mass speed seen, in units of v0 (momentum conservation)")
    gmax_violations: int = field("candidates whose relative speed exceeded the majorant g_max (0 in a correct run)")
    acceptance: float = field("accepted collisions over candidates")
    collisions_per_s: Number = field("collisions per second of wall time after compilation (null after a resume)")
    interrupted: bool = field("the run was interrupted: the results cover it up to time", csv="end")
    resumed_at: Number = field("the simulated time of the checkpoint this run resumed from (null: not resumed)")
    wall_time_s: float = field("wall time of the run, in seconds")
    compile_time_s: float = field("of which compilation, in seconds")
    warnings: list[str] = field("what the run could not give and why, and caveats of its numbers")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class EngineRun(_RunRecord, _EngineSteps, _RunSettings):
    """What every command that runs the engine reports about its run (the keys in this order: the settings,
    the steps, the record)."""


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Derivative(Result):
    """A derivative d<observable>/d<parameter> with its standard error (docs/differentiability.md)."""

    value: Number = field("the derivative")
    err: Number = field("its standard error")
    step_bias_second_order: Number = field(
        "finite differences: the second-order stencil minus the fourth-order one (the step bias removed)", default=None
    )
    step_bias_second_order_err: Number = field("its standard error", default=None)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class TraceDerivative(Result):
    """dT(t)/d<parameter> on the temperature trace's times."""

    times: list[float] = field("times")
    value: Series = field("the derivative at each time")
    err: Series = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Sensitivity(Result):
    """The ``sensitivity`` entry of ``steady``/``cool --sensitivity``: derivatives by parameter name (alpha,
    omega0; g_c for the exponential law), with the estimator's settings (docs/differentiability.md)."""

    estimator: str = field("how the derivatives were estimated")
    temperature: dict[str, Derivative] | None = field("dT_st/d<parameter> (steady)", default=None)
    zeta0: dict[str, Derivative] | None = field("dzeta0/d<parameter> (null for a speed-dependent law)", default=None)
    a2: dict[str, Derivative] = field("da2/d<parameter>")
    temperature_trace: dict[str, TraceDerivative] | None = field("dT(t)/d<parameter> (cool)", default=None)
    stencils: dict[str, str] | None = field("finite differences: the stencil in each parameter", default=None)
    steps: dict[str, float] | None = field("finite differences: the step in each parameter", default=None)
    points: int | None = field("finite differences: parameter points run", default=None)
    start: Number = field("finite differences: averages from this time", default=None)
    window_omega0: Number = field("score (steady): window length in units of 1/omega0", default=None)
    slice_omega0: Number = field("score (steady): window start spacing in units of 1/omega0", default=None)
    windows: int | None = field("score (steady): windows averaged", default=None)
    interrupted: bool = field("the sensitivity run was interrupted")
    resumed_at: Number = field("the checkpoint time it resumed from (null: not resumed)")
    wall_time_s: float = field("its wall time, in seconds")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _HcsAverages(Result):
    """zeta0 from the energy loss and a2, with their first Sonine values."""

    zeta0_energy: Number = field("cooling rate zeta0 from the energy loss in collisions (Eq. 4)", measured=True)
    zeta0_energy_err: Number = _err("zeta0_energy")
    zeta0_sonine: Number = field("first Sonine zeta0 (Eq. 7; null for a speed-dependent restitution)")
    a2: Number = field("kurtosis coefficient a2 of the scaled distribution (Eq. 6)", measured=True, csv=True)
    a2_err: Number = _err("a2", csv=True)
    a2_sonine: Number = field("first Sonine a2 (null for a speed-dependent restitution)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CoolResult(EngineRun, _HcsAverages):
    """``jaxdsmc cool``: free cooling from a Maxwellian at T(0) = 1/2, Haff's law fitted after the transient."""

    SCHEMA = "cool"
    law: str = field("restitution law: constant or exponential")
    g_c: Number = field("speed scale g_c of the exponential law (null for the constant law)")
    transient: float = field("averages and fits use t >= transient")
    times: list[float] = field("times of the temperature trace")
    temperature: Series = field("T(t), mean over the replicas")
    temperature_err: Series = field("standard error of T(t)")
    haff_temperature: Series | None = field("Haff's law T(t) = T0 / (1 + zeta0 v0(t0) t / 2)^2 fitted (Eq. 5)")
    haff_t0: Number = field("T0 of the Haff fit")
    zeta0: Number = field("zeta0 of the Haff fit (null for a speed-dependent restitution)")
    zeta0_err: Number = field("standard error of the fitted zeta0")
    sensitivity: Sensitivity | None = field("derivatives with respect to the parameters (--sensitivity)", default=None)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class SteadyResult(EngineRun, _HcsAverages):
    """``jaxdsmc steady``: the steady representation of the homogeneous cooling state (Eq. 14 of the seed paper)."""

    SCHEMA = "steady"
    omega0: float = field("rate omega0 of the accelerating streaming (Eq. 11)")
    transient: float = field("averages use t >= transient")
    temperature: Number = field("steady temperature T_st", measured=True)
    temperature_err: Number = _err("T_st")
    v0: Number = field("steady thermal speed v0_st = sqrt(2 T_st)", measured=True)
    v0_err: Number = _err("v0_st")
    zeta0: Number = field("zeta0 = 2 omega0 / v0_st (Eq. 10)", measured=True)
    zeta0_err: Number = _err("zeta0")
    collision_rate: Number = field("collisions per particle per unit time", measured=True)
    collision_rate_err: Number = _err("the collision rate")
    times: list[float] = field("times of the temperature trace")
    temperature_trace: Series = field("T(t), mean over the replicas")
    temperature_trace_err: Series = field("standard error of T(t)")
    sensitivity: Sensitivity | None = field("derivatives with respect to the parameters (--sensitivity)", default=None)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Distribution(Result):
    """The scaled speed distribution chi(c), c = v / v0_st, sampled at the time origins (Fig. 1)."""

    c: Series = field("bin centres in c (null without a measured v0_st)")
    chi: Series = field("chi(c) per unit volume of velocity space")
    c_derivative: Series = field("points of the numerical derivative")
    dlnchi: Series = field("numerical d ln chi / dc (null where a bin or its neighbour is empty)")
    dlnchi_err: Series = field("its standard error")
    maxwellian: bool = field("alpha = 1: chi is the Maxwellian, nothing fitted")
    fit: Series | None = field("fitted d ln chi / dc at c (null at alpha = 1)", default=None)
    fit_params_velocity_units: Series | None = field(
        "parameters of the fit, velocity units (null where the fit failed)", default=None
    )
    kappa: Number = field("curvature parameter of the fit, in units of v0_st^-2", default=None)
    tail_rate: Number = field("fitted rate of the exponential tail, in units of 1/v0_st", default=None)
    tail_rate_derived: Number = field("the tail rate 2 beta_d / zeta0 derived for the HCS", default=None)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ViscosityResult(EngineRun):
    """``jaxdsmc viscosity``: the Green-Kubo shear viscosity of the homogeneous cooling state (Eqs. 24-29 of
    the seed paper); one parameter point (a row of ``reproduce``)."""

    SCHEMA = "viscosity"
    omega0: float = field("rate omega0 of the accelerating streaming (Eq. 11)", csv=True)
    v0: Number = _measured("steady thermal speed v0_st = sqrt(2 T_st)", csv=True)
    v0_err: Number = _err("v0_st", csv=True)
    temperature: Number = _measured("steady temperature T_st")
    temperature_err: Number = _err("T_st")
    zeta0: Number = _measured("zeta0 = 2 omega0 / v0_st (Eq. 10)", csv=True)
    zeta0_err: Number = _err("zeta0", csv=True)
    a2: Number = field("kurtosis coefficient a2 (Eq. 6)", csv=True)
    a2_err: Number = field(_ERR.format("a2"), csv=True)
    j_prime_0: Number = _measured("J'(0), in units of v0_st^2 (Eq. 26)", csv=True)
    j_prime_0_err: Number = _err("J'(0)", csv=True)
    j1_0: Number = _measured("J1(0), the one-particle part (exactly v0_st^2 / 2)", csv=True)
    j1_0_err: Number = _err("J1(0)", csv=True)
    j1_0_deviation: Number = _measured("J1(0) - v0_st^2 / 2 (exactly 0)")
    j1_0_deviation_err: Number = _err("the J1(0) deviation")
    j2_0: Number = _measured("J2(0) = J'(0) - J1(0), the velocity correlations", csv=True)
    j2_0_err: Number = _err("J2(0)", csv=True)
    j_prime_0_fit: Number = _measured("J'(0) of the exponential fit (Eq. 27)")
    j_prime_0_fit_err: Number = _err("the fitted J'(0)")
    lambda_eta: Number = _measured("decay rate lambda of J'(t), units v0_st / l (Eq. 27)", csv=True)
    lambda_eta_err: Number = _err("lambda", csv=True)
    eta_star: Number = _measured("eta* by the direct integral (Eq. 24)", csv=True)
    eta_star_err: Number = _err("eta*", csv=True)
    eta_star_fit: Number = _measured("eta* of the exponential fit (Eq. 27), the paper's estimator", csv=True)
    eta_star_fit_err: Number = _err("eta* (fit)", csv=True)
    eta_star_thermostat: Number = _measured("eta* of the thermostatted gas (the unweighted integral)")
    eta_star_thermostat_err: Number = _err("eta* (thermostat)")
    eta_star_sonine: float = field("first Sonine eta* (standard)", csv=True)
    eta_star_modified_sonine: float = field("first Sonine eta* (modified)", csv=True)
    lambda_eta_sonine: float = field("first Sonine decay rate of J'(t)")
    fit_window: Number = field("the exponential fit uses 0 <= t <= fit_window", measured=True)
    times: list[float] | None = field("lags t of J'(t)", measured=True)
    j_prime: Series | None = field("J'(t) at the lags", measured=True)
    j_prime_err: Series | None = field("standard error of J'(t)", measured=True)
    j1_times: list[float] | None = field("lags of the one-particle J1(t) (decorrelated origins)", default=None)
    j1: Series | None = field("J1(t) (decorrelated origins)", default=None)
    j1_err: Series | None = field("standard error of J1(t)", default=None)
    fast_fraction: Number = field("time-weighted fraction of particles beyond the last speed bin", measured=True)
    distribution: Distribution | None = field("the scaled distribution (Fig. 1)", measured=True)
    time_cap: float = field("the time cap of the run (--time)")
    transient: float = field("averages and time origins use t >= transient")
    target_error: Number = field("the relative error the first error check set the run's length for (null: none)")
    target_reached: bool | None = field(_REACHED.format("time cap"))
    error_reached: Number = field(_ERROR_REACHED)
    convergence: list[list[float]] = field("(time, wall time, largest relative error) at each check")
    origins: str = field("time origins: natural (Eq. 26) or decorrelated (the one-particle J, Eq. 25)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class TransportResult(ViscosityResult):
    """``jaxdsmc transport``: eta*, the thermal conductivity kappa* and the diffusive heat conductivity mu* by
    Green-Kubo from one run (docs/physics.md, "Green-Kubo for the heat flux")."""

    SCHEMA = "transport"
    kappa_star: Number = _measured("kappa* by the direct integral", csv=True)
    kappa_star_err: Number = _err("kappa*", csv=True)
    kappa_star_fit: Number = _measured("kappa* of the exponential fit", csv=True)
    kappa_star_fit_err: Number = _err("kappa* (fit)", csv=True)
    mu_star: Number = _measured("mu* by the direct integral", csv=True)
    mu_star_err: Number = _err("mu*", csv=True)
    mu_star_fit: Number = _measured("mu* of the exponential fit", csv=True)
    mu_star_fit_err: Number = _err("mu* (fit)", csv=True)
    kappa_prime_star: Number = _measured(
        "kappa'* = kappa* - mu*/2 by the direct integrals, the combination the heat-flux force measures"
    )
    kappa_prime_star_err: Number = _err("kappa'* (its jackknife holds the two integrals' correlation)")
    kappa_prime_star_fit: Number = _measured("kappa'* of the exponential fits")
    kappa_prime_star_fit_err: Number = _err("kappa'* (fit)")
    lambda_kappa: Number = _measured("decay rate of G_kappa(t), units v0_st / l", csv=True)
    lambda_kappa_err: Number = _err("lambda_kappa", csv=True)
    kappa_star_fit_minus_direct: Number = _measured("kappa* fit minus direct (the fit's bias)", csv=True)
    kappa_star_fit_minus_direct_err: Number = _err("the kappa* difference", csv=True)
    mu_star_fit_minus_direct: Number = _measured("mu* fit minus direct", csv=True)
    mu_star_fit_minus_direct_err: Number = _err("the mu* difference", csv=True)
    g_kappa_self_0: Number = _measured("<S_x Phi_kappa,x>(0), one-particle part", csv=True)
    g_kappa_self_0_err: Number = _err("g_kappa_self_0", csv=True)
    g_kappa_self_0_deviation: Number = _measured("g_kappa_self_0 minus its exact value (d+2)(1 + 2 a2)/4", csv=True)
    g_kappa_self_0_deviation_err: Number = _err("the g_kappa_self_0 deviation", csv=True)
    g_mu_self_0: Number = _measured("<S_x Phi_mu,x>(0), one-particle part", csv=True)
    g_mu_self_0_err: Number = _err("g_mu_self_0", csv=True)
    g_mu_self_0_deviation: Number = _measured("g_mu_self_0 minus its exact value (d+2) a2/4", csv=True)
    g_mu_self_0_deviation_err: Number = _err("the g_mu_self_0 deviation", csv=True)
    kappa_star_sonine: float = field("first Sonine kappa* (standard)", csv=True)
    kappa_star_modified_sonine: float = field("first Sonine kappa* (modified)", csv=True)
    mu_star_sonine: float = field("first Sonine mu* (standard)", csv=True)
    mu_star_modified_sonine: float = field("first Sonine mu* (modified)", csv=True)
    lambda_kappa_sonine: float = field("first Sonine decay rate of G_kappa(t)")
    heat_fit_window: float = field("the G_kappa fit uses 0 <= t <= heat_fit_window")
    g_kappa_0_fit: Number = _measured("G_kappa(0) of the exponential fit")
    g_kappa_0_fit_err: Number = _err("G_kappa(0) (fit)")
    heat_cutoff: Number = _measured("the direct integrals end at t = heat_cutoff, the fitted tail beyond")
    heat_cutoff_err: Number = _err("the cut-off")
    g_kappa_0: Number = _measured("G_kappa(0)")
    g_kappa_0_err: Number = _err("G_kappa(0)")
    g_mu_0: Number = _measured("G_mu(0)")
    g_mu_0_err: Number = _err("G_mu(0)")
    g_kappa_distinct_0: Number = _measured("G_kappa(0) - g_kappa_self_0: the velocity correlations' part (as J2(0))")
    g_kappa_distinct_0_err: Number = _err("g_kappa_distinct_0")
    g_mu_distinct_0: Number = _measured("G_mu(0) - g_mu_self_0")
    g_mu_distinct_0_err: Number = _err("g_mu_distinct_0")
    a2_origins: Number = _measured("a2 of the distribution the time origins sampled")
    a2_origins_err: Number = _err("a2_origins")
    g_kappa_self_0_exact: Number = _measured("(d+2)(1 + 2 a2)/4 for the sampled distribution")
    g_kappa_self_0_exact_err: Number = _err("the exact g_kappa_self_0")
    g_mu_self_0_exact: Number = _measured("(d+2) a2/4 for the sampled distribution")
    g_mu_self_0_exact_err: Number = _err("the exact g_mu_self_0")
    g_kappa: Series | None = _measured("G_kappa(t) at the lags")
    g_kappa_err: Series | None = _measured("standard error of G_kappa(t)")
    g_mu: Series | None = _measured("G_mu(t) at the lags")
    g_mu_err: Series | None = _measured("standard error of G_mu(t)")
    kappa_running: Series | None = _measured("running kappa* integral without a tail")
    kappa_running_err: Series | None = _measured("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ShearResult(EngineRun):
    """``jaxdsmc shear``: the steady uniform shear flow (docs/shear.md); P*_ab = P_ab / (n T), a* = a / nu0(T)."""

    SCHEMA = "shear"
    law: str = field("restitution law: constant or exponential")
    g_c: Number = field("speed scale g_c of the exponential law (null for the constant law)")
    shear_rate: float = field("the shear rate a")
    transient: Number = field("averages use t >= transient (found by MSER unless given)")
    a_star: Number = field("reduced shear rate a* = a / nu0(T)", measured=True)
    a_star_err: Number = _err("a*")
    eta_star: Number = field("eta* = -P_xy* / a*", measured=True)
    eta_star_err: Number = _err("eta*")
    Pxx_star: Number = field("P*_xx", measured=True)
    Pxx_star_err: Number = _err("P*_xx")
    Pxy_star: Number = field("P*_xy", measured=True)
    Pxy_star_err: Number = _err("P*_xy")
    Pxz_star: Number = field("P*_xz (d = 3; null in d = 2)", measured=True, default=None)
    Pxz_star_err: Number = field(_ERR.format("P*_xz"), measured=True, default=None)
    Pyy_star: Number = field("P*_yy", measured=True)
    Pyy_star_err: Number = _err("P*_yy")
    Pyz_star: Number = field("P*_yz (d = 3; null in d = 2)", measured=True, default=None)
    Pyz_star_err: Number = field(_ERR.format("P*_yz"), measured=True, default=None)
    Pzz_star: Number = field("P*_zz (d = 3; null in d = 2)", measured=True, default=None)
    Pzz_star_err: Number = field(_ERR.format("P*_zz"), measured=True, default=None)
    zeta_star: Number = field("reduced cooling rate zeta* = zeta / nu0(T)", measured=True)
    zeta_star_err: Number = _err("zeta*")
    temperature: Number = field("temperature T", measured=True)
    temperature_err: Number = _err("T")
    energy_balance: ValueErr = field("zeta* + (2/d) a* P_xy*, exactly 0 in the steady flow")
    grad: dict[str, float] | None = field("Grad's values of the steady flow (null for a speed-dependent law)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ResponsePoint(Result):
    """One amplitude of the response route."""

    a_star_nominal: float = field("the amplitude asked for (a* at the end of the window)")
    a_star: float = field("rms a* over the plateau")
    eta_star: Number = field("eta*(a*) = -P_xy* / a* on the plateau")
    eta_star_err: Number = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ResponseFit(Result):
    """The fit eta*(a*) = eta* + c a*^2 over the amplitudes (generalised least squares)."""

    model: str = field("the fitted model")
    c: Number = field("the curvature c")
    c_err: Number = field("its standard error")
    chi2: Number = field("chi2 of the fit")
    dof: int = field("degrees of freedom")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ResponseWindow(Result):
    """The times of the response protocol."""

    switch_on: float = field("the shear is switched on at this time")
    start: float = field("plateau start")
    end: float = field("plateau end (the end of the run)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class InitialSlope(Result):
    """The initial slope K(0)/T of the response, exactly 1."""

    value: Number = field("measured K(0)/T")
    err: Number = field("its standard error")
    exact: float = field("the exact value")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class RunningResponse(Result):
    """The running response eta*(t) of every amplitude after the switch-on (twin subtracted)."""

    t: list[float] = field("time since the switch-on")
    eta_star: list[Series] = field("eta*(t), one list per amplitude")
    eta_star_err: list[Series] = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class NavierStokesResult(EngineRun):
    """``jaxdsmc shear --navier-stokes``: the Navier-Stokes eta* by response (docs/shear.md)."""

    SCHEMA = "shear_navier_stokes"
    route: str = field('"shear_response"')
    gas: str = field("cooling (weighted response) or thermostatted (--thermostat)")
    estimator: str = field("plain or subtraction (the unsheared twin's stress subtracted)")
    omega0: float = field("streaming rate omega0 of the steady representation")
    batches: int = field("batches of replicas run")
    max_batches: int = field("the most batches the run could add (the cap of a target error)")
    target_error: Number = field("the relative error of eta* the first batch set the batches for (null: none)")
    target_reached: bool | None = field(_REACHED.format("cap of batches"))
    error_reached: Number = field(_ERROR_REACHED)
    replicas_total: int = field("replicas per amplitude over all batches")
    seeds: list[int] = field("the seed of every batch (batch 0: the seed; batch k: rng.sub_seed(seed, k))")
    collisions_total: float = field("collisions over all batches")
    eta_star: Number = field("eta* in the a* -> 0 limit of the fit")
    eta_star_err: Number = field("its standard error")
    eta_star_plain: Number = field("the same fit with the plain estimator")
    eta_star_plain_err: Number = field("its standard error")
    eta_star_subtraction: Number = field("the same fit with the subtraction estimator")
    eta_star_subtraction_err: Number = field("its standard error")
    fit: ResponseFit = field("the fit eta* + c a*^2")
    points: list[ResponsePoint] = field("the amplitudes")
    window: ResponseWindow = field("the protocol's times")
    initial_slope: InitialSlope = field("K(0)/T, exactly 1")
    running: RunningResponse = field("the running response eta*(t)")
    eta_star_sonine: float = field("first Sonine value of this gas's eta*")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatPoint(Result):
    """One amplitude of the heat-flux force route."""

    epsilon: float = field("the force's amplitude epsilon (units 1/l; the grad ln T it mimics)")
    kappa_prime_star: Number = field("kappa'*(epsilon) = -q_x / (epsilon T kappa0 / n) over the window")
    kappa_prime_star_err: Number = field("its standard error")
    temperature: Number = field("mean temperature over the window")
    temperature_err: Number = field("its standard error")
    force_power: Number = field("the force's work per particle and time over the window (booked at the folds)")
    force_power_err: Number = field("its standard error")
    flux_power: Number = field("-epsilon <q_x>: the force's power in continuous time (equal to force_power)")
    flux_power_err: Number = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatFit(Result):
    """The fit kappa'*(epsilon) = kappa'* + c epsilon^2 over the amplitudes (generalised least squares)."""

    model: str = field("the fitted model")
    c: Number = field("the curvature c")
    c_err: Number = field("its standard error")
    chi2: Number = field("chi2 of the fit")
    dof: int = field("degrees of freedom")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatWindow(Result):
    """The averaging window of the heat-flux force route (the force acts from t = 0)."""

    start: float = field("window start")
    end: float = field("window end (the end of the run)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatResult(EngineRun):
    """``jaxdsmc heat``: the modified conductivity kappa'* = kappa* - mu*/2 by the heat-flux force's response
    (docs/heat_response.md)."""

    SCHEMA = "heat"
    route: str = field('"force_response"')
    law: str = field("restitution law")
    omega0: float = field("streaming rate omega0 of the steady representation")
    batches: int = field("batches of replicas run")
    max_batches: int = field("the most batches the run could add (the cap of a target error)")
    target_error: Number = field("the relative error of kappa'* the first batch set the batches for (null: none)")
    target_reached: bool | None = field(_REACHED.format("cap of batches"))
    error_reached: Number = field(_ERROR_REACHED)
    replicas_total: int = field("replicas per amplitude over all batches")
    seeds: list[int] = field("the seed of every batch (batch 0: the seed; batch k: rng.sub_seed(seed, k))")
    collisions_total: float = field("collisions over all batches")
    kappa_prime_star: Number = field("kappa'* = kappa* - mu*/2 in the epsilon -> 0 limit of the fit")
    kappa_prime_star_err: Number = field("its standard error")
    kappa_star: Number = field("kappa* (= kappa'* at alpha = 1, where mu* = 0; null at alpha < 1)")
    kappa_star_err: Number = field("its standard error")
    mu_star: Number = field("mu* (0 at alpha = 1; null at alpha < 1: the force gives kappa* - mu*/2 only)")
    fit: HeatFit = field("the fit kappa'* + c epsilon^2")
    points: list[HeatPoint] = field("the amplitudes")
    window: HeatWindow = field("the averaging window")
    kappa_prime_star_sonine: float = field("first Sonine kappa* - mu*/2 (standard)")
    kappa_prime_star_modified_sonine: float = field("modified first Sonine kappa* - mu*/2")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CalibrationSettings(Result):
    """The model's size and the descent's settings."""

    dim: int = field("dimension")
    particles: int = field("particles of the model runs")
    replicas: int = field("replicas of the model runs")
    seed: int = field("seed of the first model run")
    iterations: int = field("most model runs of the descent")
    error_runs: int = field("independent runs for the errors")
    data_correlation: str = field("how the data's errors are correlated: independent or simulated")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CalibrateResult(Result):
    """``jaxdsmc calibrate``: restitution-law parameters fitted to a measured cooling curve T(t)."""

    SCHEMA = "calibrate"
    law: str = field("restitution law: constant or exponential")
    parameters: dict[str, ValueErr] = field("fitted parameters with their errors")
    covariance: list[list[float]] = field("covariance of the parameters")
    chi2: float = field("chi2 of the final model against the data")
    dof: int = field("data points minus parameters")
    chi2_expected: float = field("the expected chi2 (correlated model noise included)")
    dof_effective: float = field("effective degrees of freedom (Satterthwaite)")
    p_value: float = field("probability of a chi2 at least this large")
    error_scale: float = field("errors were scaled by this (1: the fit is plausible)")
    errors_estimated: bool = field(
        "the data had no errors: estimated from the residuals (then chi2 and p_value do not test the fit)"
    )
    times: list[float] = field("the data's times")
    temperature: list[float] = field("the model's T(t) at the fitted parameters")
    temperature_err: list[float] = field("its standard error")
    history: list[float] = field("chi2 of each model run of the descent")
    converged: bool = field("the descent's last step was below its tolerance")
    iterations_used: int = field("model runs of the descent")
    last_step: dict[str, float] = field("the last proposed step in each parameter")
    settings: CalibrationSettings = field("the settings")
    wall_time_s: float = field("wall time, in seconds")
    warnings: list[str] = field("caveats of the fit")


def _routes_field(doc: str, number: bool = True):
    """A column of the routes table (every key is a CSV column); ``number``: null where a run cannot give it."""
    return field(doc, measured=number, csv=True)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class RoutesRow(Result):
    """``jaxdsmc reproduce --routes``: one row of routes.json and routes.csv, the Navier-Stokes eta* at one (d,
    alpha) by three routes (docs/shear.md, "Routes to eta*"): the shear response (``jaxdsmc shear
    --navier-stokes``), the Green-Kubo integral of J'(t) (Eqs. 24 and 27 of the seed paper, natural origins)
    and that of the one-particle J(t) (Eq. 25, decorrelated origins)."""

    SCHEMA = "routes"
    dim: int = _routes_field("dimension d: 2 (disks) or 3 (spheres)", number=False)
    alpha: float = _routes_field("restitution coefficient", number=False)
    eta_star_response: Number = _routes_field("eta* by shear response (a* -> 0)")
    eta_star_response_err: Number = _routes_field("its standard error")
    eta_star_gk_direct: Number = _routes_field("eta* by the direct integral of J'(t) (Eq. 24)")
    eta_star_gk_direct_err: Number = _routes_field("its standard error")
    eta_star_gk_fit: Number = _routes_field("eta* by the exponential fit of J'(t) (Eq. 27)")
    eta_star_gk_fit_err: Number = _routes_field("its standard error")
    eta_star_gk1_direct: Number = _routes_field("eta* by the direct integral of the one-particle J(t) (Eq. 25)")
    eta_star_gk1_direct_err: Number = _routes_field("its standard error")
    eta_star_gk1_fit: Number = _routes_field("eta* by the exponential fit of the one-particle J(t)")
    eta_star_gk1_fit_err: Number = _routes_field("its standard error")
    response_minus_gk_direct: Number = _routes_field("eta_star_response - eta_star_gk_direct")
    response_minus_gk_direct_err: Number = _routes_field("its standard error (the two errors combined)")
    response_minus_gk1_direct: Number = _routes_field("eta_star_response - eta_star_gk1_direct")
    response_minus_gk1_direct_err: Number = _routes_field("its standard error (the two errors combined)")
    j2_0: Number = _routes_field("J2(0) of the J'(t) run, in units of v0_st^2")
    j2_0_err: Number = _routes_field("its standard error")
    j2_0_decorrelated: Number = _routes_field("J2(0) of the decorrelated-origin run (mixed away: near 0)")
    j2_0_decorrelated_err: Number = _routes_field("its standard error")
    initial_slope: Number = _routes_field("K(0)/T of the response run, exactly 1")
    initial_slope_err: Number = _routes_field("its standard error")
    eta_star_sonine: float = _routes_field("first Sonine eta*", number=False)
    eta_star_modified_sonine: float = _routes_field("modified first Sonine eta*", number=False)
    wall_time_response_s: float = _routes_field("wall time of the response run, in seconds", number=False)
    wall_time_gk_s: float = _routes_field("wall time of the J'(t) run, in seconds", number=False)
    wall_time_gk1_s: float = _routes_field("wall time of the decorrelated-origin run, in seconds", number=False)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatRoutesRow(Result):
    """``jaxdsmc reproduce --routes --heat``: one row of heat_routes.json and heat_routes.csv, the heat-flux
    coefficients at one (d, alpha) by three routes (docs/heat_response.md, "Routes to the heat-flux coefficients"):
    the force response (``jaxdsmc heat``: kappa'* = kappa* - mu*/2 only), the Green-Kubo integrals of the
    N-particle correlations (``jaxdsmc transport``, natural origins) and of the one-particle ones (decorrelated
    origins)."""

    SCHEMA = "heat_routes"
    dim: int = _routes_field("dimension d: 2 (disks) or 3 (spheres)", number=False)
    alpha: float = _routes_field("restitution coefficient", number=False)
    kappa_prime_star_force: Number = _routes_field(
        "kappa'* = kappa* - mu*/2 by the heat-flux force response (epsilon -> 0)"
    )
    kappa_prime_star_force_err: Number = _routes_field("its standard error")
    kappa_star_force: Number = _routes_field("kappa* by the force response (= kappa'* at alpha = 1; null at alpha < 1)")
    kappa_star_force_err: Number = _routes_field("its standard error")
    force_fit_chi2: Number = _routes_field(
        "chi2 of the force response's fit kappa'* + c epsilon^2 (1 dof at 3 amplitudes)"
    )
    kappa_prime_star_gk: Number = _routes_field("kappa'* by the direct integrals of the natural-origin Green-Kubo run")
    kappa_prime_star_gk_err: Number = _routes_field("its standard error")
    kappa_prime_star_fit_gk: Number = _routes_field(
        "kappa'* by the exponential fits of the natural-origin Green-Kubo run"
    )
    kappa_prime_star_fit_gk_err: Number = _routes_field("its standard error")
    kappa_star_gk: Number = _routes_field("kappa* by the direct integral of the natural-origin Green-Kubo run")
    kappa_star_gk_err: Number = _routes_field("its standard error")
    kappa_star_fit_gk: Number = _routes_field("kappa* by the exponential fit of the natural-origin Green-Kubo run")
    kappa_star_fit_gk_err: Number = _routes_field("its standard error")
    mu_star_gk: Number = _routes_field("mu* by the direct integral of the natural-origin Green-Kubo run")
    mu_star_gk_err: Number = _routes_field("its standard error")
    mu_star_fit_gk: Number = _routes_field("mu* by the exponential fit of the natural-origin Green-Kubo run")
    mu_star_fit_gk_err: Number = _routes_field("its standard error")
    g_kappa_distinct_0_gk: Number = _routes_field(
        "G_kappa(0) minus its one-particle part (as J2(0)), of the natural-origin Green-Kubo run"
    )
    g_kappa_distinct_0_gk_err: Number = _routes_field("its standard error")
    g_mu_distinct_0_gk: Number = _routes_field(
        "G_mu(0) minus its one-particle part, of the natural-origin Green-Kubo run"
    )
    g_mu_distinct_0_gk_err: Number = _routes_field("its standard error")
    g_kappa_self_0_deviation_gk: Number = _routes_field(
        "<S_x Phi_kappa,x>(0) minus its exact value, of the natural-origin Green-Kubo run"
    )
    g_kappa_self_0_deviation_gk_err: Number = _routes_field("its standard error")
    g_mu_self_0_deviation_gk: Number = _routes_field(
        "<S_x Phi_mu,x>(0) minus its exact value, of the natural-origin Green-Kubo run"
    )
    g_mu_self_0_deviation_gk_err: Number = _routes_field("its standard error")
    force_minus_gk: Number = _routes_field("kappa_prime_star_force - kappa_prime_star_gk")
    force_minus_gk_err: Number = _routes_field("its standard error (the two errors combined)")
    kappa_prime_star_gk1: Number = _routes_field(
        "kappa'* by the direct integrals of the decorrelated-origin Green-Kubo run"
    )
    kappa_prime_star_gk1_err: Number = _routes_field("its standard error")
    kappa_prime_star_fit_gk1: Number = _routes_field(
        "kappa'* by the exponential fits of the decorrelated-origin Green-Kubo run"
    )
    kappa_prime_star_fit_gk1_err: Number = _routes_field("its standard error")
    kappa_star_gk1: Number = _routes_field("kappa* by the direct integral of the decorrelated-origin Green-Kubo run")
    kappa_star_gk1_err: Number = _routes_field("its standard error")
    kappa_star_fit_gk1: Number = _routes_field(
        "kappa* by the exponential fit of the decorrelated-origin Green-Kubo run"
    )
    kappa_star_fit_gk1_err: Number = _routes_field("its standard error")
    mu_star_gk1: Number = _routes_field("mu* by the direct integral of the decorrelated-origin Green-Kubo run")
    mu_star_gk1_err: Number = _routes_field("its standard error")
    mu_star_fit_gk1: Number = _routes_field("mu* by the exponential fit of the decorrelated-origin Green-Kubo run")
    mu_star_fit_gk1_err: Number = _routes_field("its standard error")
    g_kappa_distinct_0_gk1: Number = _routes_field(
        "G_kappa(0) minus its one-particle part (as J2(0)), of the decorrelated-origin Green-Kubo run"
    )
    g_kappa_distinct_0_gk1_err: Number = _routes_field("its standard error")
    g_mu_distinct_0_gk1: Number = _routes_field(
        "G_mu(0) minus its one-particle part, of the decorrelated-origin Green-Kubo run"
    )
    g_mu_distinct_0_gk1_err: Number = _routes_field("its standard error")
    g_kappa_self_0_deviation_gk1: Number = _routes_field(
        "<S_x Phi_kappa,x>(0) minus its exact value, of the decorrelated-origin Green-Kubo run"
    )
    g_kappa_self_0_deviation_gk1_err: Number = _routes_field("its standard error")
    g_mu_self_0_deviation_gk1: Number = _routes_field(
        "<S_x Phi_mu,x>(0) minus its exact value, of the decorrelated-origin Green-Kubo run"
    )
    g_mu_self_0_deviation_gk1_err: Number = _routes_field("its standard error")
    force_minus_gk1: Number = _routes_field("kappa_prime_star_force - kappa_prime_star_gk1")
    force_minus_gk1_err: Number = _routes_field("its standard error (the two errors combined)")
    kappa_prime_star_sonine: float = _routes_field("standard first Sonine kappa* - mu*/2", number=False)
    kappa_star_sonine: float = _routes_field("standard first Sonine kappa*", number=False)
    mu_star_sonine: float = _routes_field("standard first Sonine mu*", number=False)
    kappa_prime_star_modified_sonine: float = _routes_field("modified first Sonine kappa* - mu*/2", number=False)
    kappa_star_modified_sonine: float = _routes_field("modified first Sonine kappa*", number=False)
    mu_star_modified_sonine: float = _routes_field("modified first Sonine mu*", number=False)
    wall_time_force_s: float = _routes_field("wall time of the force response run, in seconds", number=False)
    wall_time_gk_s: float = _routes_field("wall time of the natural-origin Green-Kubo run, in seconds", number=False)
    wall_time_gk1_s: float = _routes_field(
        "wall time of the decorrelated-origin Green-Kubo run, in seconds", number=False
    )


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Curve(Result):
    """A normalised time correlation function C(t) / C(0) at the lags, the ratio of the means over the
    replicas, with its jackknife standard error over the replicas (null with one replica)."""

    value: Series = field("C(t) / C(0) at each lag")
    err: Series = field("its standard error")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class DecayFit(Result):
    """An exponential decay rate fitted to a normalised autocorrelation (``jaxdsmc.modes.decay_rate``): a
    least-squares line through ln C(t) from t_min to the last lag where C(t) / C(0) >= 0.3, the error by the
    jackknife over the replicas."""

    rate: Number = _measured("the decay rate gamma of C(t) ~ exp(-gamma t), in units v0(T(0)) / l")
    rate_err: Number = _err("the rate")
    t_min: Number = _measured("first lag of the fit")
    t_max: Number = _measured("last lag of the fit")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class AxisModes(Result):
    """The hydrodynamic modes at the smallest wave vector k = 2 pi / L_a along one axis of the box
    (``jaxdsmc.modes``): the longitudinal momentum is along the axis, the transverse one along the next axis,
    the heat mode is q = e - (d + 2)/2 T rho (energy density e, number density rho)."""

    axis: int = field("the axis a (0: x, 1: y, 2: z)")
    side: float = field("the side L_a, in units l")
    k: float = field("the wave number 2 pi / L_a, in units 1 / l")
    k_lambda: float = field("k times the mean free path lambda")
    structure_factors: dict[str, ValueErr] = field(
        "C_mm(k, 0) / N of the fields density, longitudinal, transverse, energy and heat (density: S(k)), mean "
        "over the replicas"
    )
    structure_factors_ideal: dict[str, Number] = field(
        "the same for an ideal gas (uncorrelated uniform positions, Maxwellian velocities) at the measured T: "
        "1, T, T, d (d + 2) T^2 / 4, (d + 2) T^2 / 2"
    )
    correlations: dict[str, Curve] = field(
        "normalised autocorrelations C_mm(k, t) / C_mm(k, 0) of transverse, longitudinal, density and heat at "
        "the lags lag_times"
    )
    transverse_decay: DecayFit = field("the decay of the transverse autocorrelation (exp(-nu k^2 t), elastic)")
    heat_decay: DecayFit = field("the decay of the heat-mode autocorrelation (exp(-D_T k^2 t), elastic)")
    eta_star: Number = _measured(
        "eta* = 2 nu0 gamma_transverse / (k^2 v0) from nu = eta* l v0 / (2 nu0) at this k (no k -> 0 "
        "extrapolation; elastic gas only, else null)"
    )
    eta_star_err: Number = _err("eta*")
    kappa_star: Number = _measured(
        "kappa* = 2 nu0 (d - 1) gamma_heat / (d k^2 v0) from D_T = kappa / (n c_p) at this k (elastic gas "
        "only, else null)"
    )
    kappa_star_err: Number = _err("kappa*")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CellStatistics(Result):
    """Particles per cell in the final states, pooled over the cells of every replica, against the
    multinomial counts of uniform positions."""

    cells: int = field("cells C of the grid")
    mean: float = field("mean particles per cell (N / C)")
    variance: float = field("variance of the particles per cell")
    empty_fraction: float = field("fraction of the cells that are empty")
    uniform_variance: float = field("the variance for uniform independent positions, (N / C)(1 - 1 / C)")
    uniform_empty_fraction: float = field("the empty fraction for uniform independent positions, (1 - 1 / C)^N")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Discretisation(Result):
    """The cell size and the time step in units of the mean free path lambda = l / (sqrt(2) beta) and the mean
    free time tau_c = lambda / <|v|> (``jaxdsmc.geometry``), the particles per cell, and the error of the
    transport coefficients that the measured error laws predict for them."""

    cell_over_lambda: list[float] = field("the cell side along each axis over lambda")
    dt_over_tau: Number = field("the time step over tau_c at the measured temperature", measured=True)
    dt_over_tau_final: Number = field(
        "the time step over tau_c at the final temperature (smaller in free cooling: tau_c grows as T falls)",
        measured=True,
    )
    particles_per_cell: float = field("particles per cell on average, N / C")
    predicted_error: dict[str, float] | None = field(
        "the relative errors of eta and kappa that the discretisation error laws predict at the measured "
        "temperature (jaxdsmc.geometry.error_law; null without a measured temperature)"
    )


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxResult(_HcsAverages, _RunRecord, _RunSettings):
    """``jaxdsmc box``: the gas in a periodic box with cells and a time step (docs/commands.md, "box"): the
    temperature, the collision frequency against the Boltzmann rate, the cells, the hydrodynamic modes at the
    smallest wave vectors and their decay rates, the discretisation."""

    SCHEMA = "box"
    free_cooling: bool = field("free cooling (omega0 = 0, the temperature falls) instead of the steady representation")
    omega0: float = field("rate omega0 of the accelerating streaming (0: free cooling or the elastic gas)")
    sides: list[float] = field("the box's sides L_a, in units l")
    cells: list[int] = field("cells along each axis")
    dt: float = field("the time step, in units l / v0(T(0))")
    steps_per_sample: int = field("time steps between two samples of the modes")
    rounds_per_step: float = field("collision rounds per time step (candidates per cell at most one a round)")
    transient: float = field("averages and correlations use t >= transient")
    lags: int = field("lags of the modes' correlations")
    temperature: Number = _measured("temperature T averaged over the window (in free cooling: of a falling T)")
    temperature_err: Number = _err("T")
    temperature_final: Number = _measured("the temperature of the final states, mean over the replicas")
    collision_rate: Number = _measured("collisions per particle per unit time")
    collision_rate_err: Number = _err("the collision rate")
    collision_rate_boltzmann: Number = _measured(
        "the Boltzmann rate beta <|g|> of the Maxwellian at the measured T (the homogeneous cooling state differs "
        "by a term of order a2)"
    )
    collision_rate_ratio: Number = _measured("the collision rate over the Boltzmann rate, mean of the replicas'")
    collision_rate_ratio_err: Number = _err("the ratio")
    cell_statistics: CellStatistics = field("particles per cell in the final states")
    discretisation: Discretisation = field("cell size and time step against lambda and tau_c")
    lag_times: list[float] = field("the lags of the correlations, in units l / v0(T(0))")
    modes: list[AxisModes] = field("the modes along each axis")
    eta_star_chapman_enskog: float = field("the elastic Chapman-Enskog eta* (docs/physics.md)")
    kappa_star_chapman_enskog: float = field("the elastic Chapman-Enskog kappa* (docs/physics.md)")
    fields_file: str | None = field("the .npz file of the fields on the cell grid (--fields-every; null: none)")
    fields_times: list[float] = field("the times of the fields saved, in that file")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ScanRate(Result):
    """One size of ``jaxdsmc box --scan-sizes``: the growth rate of a transverse wave imposed at k = 2 pi / L on a
    slab of length L (docs/box_cooling.md, "The critical size L_perp")."""

    size: float = field("the slab's length L along x, in units l")
    particles: int = field("particles of the slab")
    cells: list[int] = field("cells along each axis (the box's default at T_st)")
    k: float = field("the wave number 2 pi / L, in units 1 / l")
    k_lambda: float = field("k times the mean free path lambda")
    lambda_perp: Number = _measured(
        "growth rate lambda_perp of the wave (positive: it grows), units v0(T(0)) / l, at the window's thermal "
        "temperature; the weighted mean over the batches"
    )
    lambda_perp_err: Number = _measured("its standard error (the jackknife over the walkers, combined over batches)")
    lambda_perp_st: Number = _measured(
        "lambda_perp moved to the homogeneous T_st (the viscous part omega0 - lambda_perp scales as sqrt(T)): the "
        "rate the L_perp fit uses"
    )
    lambda_perp_st_err: Number = _measured("its standard error")
    predicted: float = field("the Navier-Stokes lambda_perp = omega0 - nu_st k^2 at T_st with eta_star")
    temperature: Number = _measured("the fit window's thermal temperature T_w, mean over the batches")
    window: list[float] | None = _measured("the fitted [t_min, t_max] of the first batch")
    batches: int = field("batches that gave a rate")
    error: str | None = field("why this size gave no rate (null: it gave one)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ScanFit(Result):
    """The weighted least-squares fit lambda_perp(k) = c0 + c1 k^2 of the scan's rates (at T_st)."""

    coefficients: list[float] = field("c0, c1")
    errors: list[float] = field("their standard errors (the stated errors of the rates, not rescaled by chi2)")
    chi2: float = field("chi2 of the rates about the fit")
    dof: int = field("its degrees of freedom: the rates fitted minus 2")
    k_range: list[float] = field("the smallest and largest k fitted")
    intercept_minus_omega0: ValueErr = field("c0 - omega0 (exactly 0 for Navier-Stokes: the anti-drag)")
    eta_star_slope: ValueErr = field("the eta* the slope c1 implies, -c1 2 nu0-hat / sqrt(2 T_st)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxScanResult(Result):
    """``jaxdsmc box --scan-sizes``: the critical size L_perp of the shearing instability of the homogeneous cooling
    state from transverse waves imposed on slabs of several lengths, against the Navier-Stokes prediction with the
    tool's zeta0 and eta* (docs/box_cooling.md, "The critical size L_perp")."""

    SCHEMA = "box_scan"
    alpha: float = field("restitution coefficient")
    dim: int = field("dimension d: 2 (disks) or 3 (spheres)")
    replicas: int = field("walkers per size and batch")
    seed: int = field("the seed of the scan (batch b runs with rng.sub_seed(seed, b))")
    dtype: str = field("floating-point type of the velocities")
    sizes: list[float] = field("the slab lengths L scanned, in units l")
    width: float = field("the slab's other sides, in units l")
    density: float = field("particles per unit volume l^d")
    amplitude: float = field("the wave's amplitude, in units sqrt(T_st)")
    time_cap: float = field("the longest run of a size")
    t_min: float = field("the fits start at t_min")
    growth: float = field("a growing wave is fitted until it has grown by this factor")
    floor: float = field("a decaying wave is fitted until it falls to this fraction of its start")
    omega0: float = field("rate omega0 of the accelerating streaming")
    temperature_st: ValueErr = field("T_st of the homogeneous engine (N = 2000, 8 replicas, t = 150)")
    zeta0: ValueErr = field("zeta0 = 2 omega0 / v0_st of the homogeneous engine")
    eta_star: ValueErr = field("the eta* of the prediction")
    eta_star_source: str = field("where eta_star comes from")
    k_perp_predicted: ValueErr = field("Navier-Stokes k_perp l = sqrt(nu0-hat zeta0 / eta*), errors of both")
    l_perp_predicted: ValueErr = field("Navier-Stokes L_perp = 2 pi / k_perp, in units l")
    k_perp: ValueErr = field("k_perp measured: the zero crossing of the fit (null: not measured, a warning says why)")
    l_perp: ValueErr = field("L_perp measured, 2 pi / k_perp, in units l, with its error from the fit")
    l_perp_deviation: Number = _measured("(L_perp measured - predicted) / the two errors combined")
    fit: ScanFit | None = _measured("the fit of the rates (null: fewer than 3 rates or no crossing)")
    rates: list[ScanRate] = field("the rate of each size")
    batches: int = field("batches of walkers run per size")
    target_error: Number = field("the relative error of L_perp the first batch set the batches for (null: none)")
    target_reached: bool | None = field(_REACHED.format("batch limit"))
    error_reached: Number = field("the relative error of L_perp at the end (null: not measured)")
    wall_time_s: float = field("wall time of the scan, in seconds")
    compile_time_s: float = field("of which compilation, in seconds")
    warnings: list[str] = field("what the scan could not give and why, and caveats of its numbers")


# --- reproduce --box (docs/box_cooling.md): the sets' settings, the slabs' rows and the summary ------------------

_PAIR = "[value, standard error]"
_UNIT_T = "in units l / v0(T(0))"
_UNIT_RATE = "in units v0(T(0)) / l"


# The settings compare (and hash, without list fields) by their fields, as the plain dataclasses they were.
@dataclasses.dataclass(frozen=True, kw_only=True)
class SlabSettings(Result):
    """A set of slabs L x ``width`` (x ``width`` in d = 3) of ``density`` particles per l^d, ``replicas`` walkers,
    in the steady representation, started from the Maxwellian at the homogeneous T_st with imposed waves of
    ``amplitude``; the run at most ``time`` long; the fits from ``t_min``, a decaying wave to where it falls to
    ``floor`` of its start, a growing one until it has grown by ``growth``; ``samples`` of the mode trace
    (docs/box_cooling.md, "The measurement"). The longitudinal slabs' ``kind`` ("heat" or "longitudinal") and
    ``shear_max``, where the fit of a longitudinal wave ends once the transverse mode at its k reaches it."""

    alpha: float = field("restitution coefficient", default=0.8)
    dim: int = field("dimension d: 2 (disks) or 3 (spheres)", default=2)
    width: float = field("the slab's other sides, in units l", default=1.0)
    density: float = field("particles per unit volume l^d", default=1300.0)
    replicas: int = field("walkers (independent replicas) per slab", default=16)
    amplitude: float = field("the imposed wave's amplitude, in units sqrt(T_st)", default=0.2)
    time: float = field(f"the longest run of a slab, {_UNIT_T}", default=30.0)
    growth: float = field("a growing wave is fitted until it has grown by this factor", default=2.5)
    samples: int = field("samples of the mode trace over the run", default=400)
    t_min: float = field(f"the fits start at t_min, {_UNIT_T}", default=1.0)
    floor: float = field("a decaying wave is fitted until it falls to this fraction of its start", default=0.25)
    seed: int = field("the seed of the slabs' runs", default=5)
    dtype: str = field("floating-point type of the velocities", default="float32")
    kind: str = field('the imposed wave: "transverse", or "heat" or "longitudinal"', default="transverse")
    shear_max: float = field(
        "a longitudinal wave's fit ends where the transverse mode at its k reaches shear_max sqrt(T)", default=0.1
    )


@dataclasses.dataclass(frozen=True, kw_only=True)
class ClusterSettings(Result):
    """A square box ``size`` x ``size`` l of ``particles`` disks in ``cells`` x ``cells`` cells, one replica, in the
    steady representation (omega0 = zeta0_Sonine / 2) at ``alpha``, from a Maxwellian with uniform positions, to
    ``time``, with ``frames`` snapshots of the fields (docs/box_cooling.md, "Vortices and clusters")."""

    alpha: float = field("restitution coefficient", default=0.6)
    size: float = field("the square box's side, in units l", default=20.0)
    particles: int = field("disks in the box", default=64000)
    cells: int = field("cells along each axis", default=80)
    time: float = field(f"the run's length, {_UNIT_T}", default=21.0)
    frames: int = field("snapshots of the fields over the run (and one at the end)", default=14)
    seed: int = field("the seed of the run", default=1)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Slab(SlabSettings):
    """The settings of a set and the slab's own length."""

    length: float = field("the slab's length L along x, in units l")


_PARTICLES = "particles of the slab, round(density L width^(d-1))"


@dataclasses.dataclass(frozen=True, kw_only=True)
class TransverseSlab(_Slab):
    """One transverse slab: the settings of its set, its length, harmonics and particles."""

    harmonics: list[int] = field("the harmonics m of the imposed transverse waves, k = 2 pi m / L")
    particles: int = field(_PARTICLES)


@dataclasses.dataclass(frozen=True, kw_only=True)
class LongitudinalSlab(_Slab):
    """One heat or longitudinal slab (harmonic 1): the settings of its set, its length and particles."""

    particles: int = field(_PARTICLES)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HomogeneousState(Result):
    """The homogeneous engine's steady state at the slabs' omega0 (``hcs_box.homogeneous``: ``jaxdsmc steady``,
    N = 2000, 8 replicas, t = 150; the elastic gas T = 1/2 with omega0 = 0, not run)."""

    omega0: float = field("rate omega0 of the accelerating streaming (by default zeta0_Sonine / 2; 0: the elastic gas)")
    temperature: Series = field(f"the steady temperature T_st, {_PAIR}")
    zeta0: Series = field(f"zeta0 = 2 omega0 / v0_st (the reduced cooling rate), {_PAIR}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _SlabRun(Result):
    """What every slab's row says of its run and its box, after its settings."""

    time: float = field(
        f"the run's length (where the slowest wave is due at its floor or growth, at most the set's time), {_UNIT_T}"
    )
    sides: list[float] = field("the box's sides L_a, in units l")
    cells: list[int] = field("cells along each axis (the box's default at T_st)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _TransverseSettings(Result):
    settings: TransverseSlab = field("the set's settings, the slab's length, particles and harmonics")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _LongitudinalSettings(Result):
    settings: LongitudinalSlab = field("the set's settings, the slab's length and particles")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class TransverseWave(Result):
    """A transverse wave u_y = A sqrt(T_st) sin(k x) of a slab, fitted (``waves.decay``): its growth rate against
    the Navier-Stokes lambda_perp = omega0 - nu k^2 with each eta* (docs/box_cooling.md, "lambda_perp against
    Navier-Stokes"), and its trace for the figure (every n-th sample)."""

    harmonic: int = field("the harmonic m")
    k: float = field("the wave number 2 pi m / L, in units 1 / l")
    k_lambda: float = field("k times the mean free path lambda")
    lambda_perp: Series = field(f"growth rate lambda_perp (positive: it grows), {_UNIT_RATE}, {_PAIR}")
    window: Series = field(f"the fitted [t_min, t_max], {_UNIT_T}")
    temperature: Number = field("the window's mean thermal temperature T_w (the rate is at T_w)")
    predicted: dict[str, Number] = field(
        "the Navier-Stokes lambda_perp at T_w with each eta* of the row's eta_star (response, j_prime or given)"
    )
    times: Series = field(f"the trace's times, {_UNIT_T}")
    amplitude: Series = field("the walkers' mean amplitude a(t) / a(0)")
    temperatures: Series = field("the walkers' mean thermal temperature T(t)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class FailedWave(Result):
    """A transverse wave that gave no rate, and why."""

    harmonic: int = field("the harmonic m")
    k: float = field("the wave number 2 pi m / L, in units 1 / l")
    error: str = field("why it gave no rate (for example: noise swamps its mean amplitude in the window)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class TransverseRow(_SlabRun, _TransverseSettings):
    """One transverse slab (``hcs_box.transverse_box``): its settings, box and run, the homogeneous state, the
    eta* of the predictions and each wave's rate."""

    dt_over_tau: float = field("the time step over the mean free time tau_c at T_st (docs/box.md)")
    cell_over_lambda: list[float] = field("the cell side along each axis over the mean free path lambda")
    predicted_eta_error: float = field(
        "the relative error of eta* that the discretisation error law predicts for the largest cell side and this "
        "step (jaxdsmc.geometry.error_law, docs/box.md)"
    )
    omega0: float = field("rate omega0 of the accelerating streaming")
    homogeneous: HomogeneousState = field("the homogeneous state the slab starts from")
    eta_star: dict[str, Series] = field(
        f"the eta* of the predictions by route (response: shear response, j_prime: Green-Kubo of J'), {_PAIR}"
    )
    waves: list[TransverseWave | FailedWave] = field("one per harmonic, in the order of settings.harmonics")
    wall_s: float = field("wall time of the slab's run, in seconds")
    compile_s: float = field("of which compilation, in seconds")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxModesResult(Result):
    """``jaxdsmc reproduce --box``: box_modes.json, the transverse slabs of docs/box_cooling.md ("lambda_perp
    against Navier-Stokes"); box_modes.csv, box_l_perp.csv and box_modes.md are made from these rows."""

    SCHEMA = "box_modes"
    machine: str = field("the machine: architecture, cores, JAX version")
    rows: list[TransverseRow] = field("one per slab, in the order of the sets")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HeatCoefficients(Result):
    """One set of heat-flux coefficients of the longitudinal predictions (docs/heat_response.md)."""

    kappa_star: list[float] = field(f"kappa*, {_PAIR}")
    mu_star: list[float] = field(f"mu*, {_PAIR}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class LongitudinalCoefficients(Result):
    """The coefficients of the longitudinal predictions at (d, alpha) (``hcs_box.longitudinal_coefficients``)."""

    eta_star: list[float] = field(
        "eta* by the shear response (Chapman-Enskog at alpha = 1, first Sonine where the routes table has none), "
        + _PAIR
    )
    heat: dict[str, HeatCoefficients] = field(
        "kappa* and mu* per set: green_kubo (the Green-Kubo routes, disks), chapman_enskog (alpha = 1), "
        "modified_sonine (the modified first Sonine approximation)"
    )


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class LongitudinalPrediction(Result):
    """The linearised Navier-Stokes equations of the steady representation with one set of coefficients
    (``instability.longitudinal_modes``, docs/box_cooling.md, "Longitudinal modes"): their eigenvalues, and the
    same fit as the measured wave's of their signal from the same start over the same window."""

    fitted: Series = field(
        f"the fitted gamma of the Navier-Stokes signal (a longitudinal wave: [gamma, omega]), {_UNIT_RATE}"
    )
    fitted_err: Series = field("its errors from those of eta*, kappa*, mu* (independent, finite differences)")
    heat_eigenvalue: Number = field("the real eigenvalue, the heat mode's growth rate (null: all three real)")
    sound: Series | None = field("the complex pair as [Re, |Im|] (null: no propagating pair)")
    real: Series = field("the real eigenvalues, largest first")
    kappa_minus_mu: list[float] = field(f"kappa* - mu* of the set, {_PAIR}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class LongitudinalRow(_SlabRun, _LongitudinalSettings):
    """One heat or longitudinal slab (``hcs_box.longitudinal_box``): its settings, box and run, the homogeneous
    state, the coefficients, the wave's fitted rate against each set's Navier-Stokes signal, and its traces."""

    omega0: float = field("rate omega0 of the accelerating streaming (0 at alpha = 1)")
    homogeneous: HomogeneousState = field("the homogeneous state the slab starts from")
    coefficients: LongitudinalCoefficients = field("the coefficients of the predictions")
    k: float = field("the wave number 2 pi / L, in units 1 / l")
    k_lambda: float = field("k times the mean free path lambda")
    rate: Series = field(
        f"the decay rate gamma of the amplitude, a(t) ~ exp(-gamma t) (a longitudinal wave: times cos(omega t)), "
        f"{_UNIT_RATE}, {_PAIR}"
    )
    omega: Series | None = field(f"the longitudinal wave's omega, {_PAIR} (null: a heat wave)")
    window: Series = field(f"the fitted [t_min, t_max], {_UNIT_T}")
    temperature: Number = field("the window's mean thermal temperature T_w (the rate is at T_w)")
    predicted: dict[str, LongitudinalPrediction] = field("per set of coefficients: the Navier-Stokes prediction")
    times: Series = field(f"the trace's times, {_UNIT_T}")
    amplitude: Series = field("the walkers' mean amplitude a(t) / a(0)")
    shear_times: Series = field(f"the times of the transverse mode's trace, {_UNIT_T}")
    shear_amplitude: Series = field(
        "the rms over the walkers of the transverse-momentum mode at the wave's k over sqrt(T_st) (the fit ends "
        "where it reaches shear_max)"
    )
    shear_max: float = field("the set's shear_max")
    wall_s: float = field("wall time of the slab's run, in seconds")
    compile_s: float = field("of which compilation, in seconds")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxLongitudinalResult(Result):
    """``jaxdsmc reproduce --box``: box_longitudinal.json, the heat and longitudinal slabs of docs/box_cooling.md
    ("Longitudinal modes"); box_longitudinal.csv and box_longitudinal.md are made from these rows."""

    SCHEMA = "box_longitudinal"
    machine: str = field("the machine: architecture, cores, JAX version")
    rows: list[LongitudinalRow] = field("one per slab, in the order of the sets")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxClustersResult(Result):
    """``jaxdsmc reproduce --box``: box_clusters.json, the cluster run of docs/box_cooling.md ("Vortices and
    clusters", ``hcs_box.clusters``): the energy per particle over Haff's law and the energies of the smallest
    transverse and density modes against time, against the Navier-Stokes lambda_perp and L_perp."""

    SCHEMA = "box_clusters"
    settings: ClusterSettings = field("the run's settings")
    omega0: float = field("rate omega0 of the accelerating streaming, zeta0_Sonine / 2")
    temperature_st: float = field("the box's T_st (the steady temperature the run starts from)")
    eta_star_response: float = field("the shear-response eta* of the predictions (the routes table of docs/shear.md)")
    lambda_perp_predicted: float = field(
        f"Navier-Stokes lambda_perp = omega0 - nu_st k^2 at k = 2 pi / size, T_st, {_UNIT_RATE}"
    )
    l_perp_predicted: float = field("Navier-Stokes L_perp = 2 pi / sqrt(omega0 / nu_st), in units l")
    box_over_l_perp: float = field("the box's side over l_perp_predicted")
    times: Series = field(f"the times of the energies, {_UNIT_T}")
    energy_over_haff: Series = field(
        "T(t) / T_st, the temperature at the end of each sweep over the homogeneous T_st (Haff's law in the steady "
        "representation: 1)"
    )
    mode_times: Series = field(f"the times of the mode energies (those of times), {_UNIT_T}")
    transverse_energy: Series = field(
        "|A(k)|^2 / N of the transverse momentum at the smallest k of each axis, the two axes averaged"
    )
    density_energy: Series = field("|A(k)|^2 / N of the density at the smallest k of each axis, the two axes averaged")
    wall_s: float = field("wall time of the run, in seconds")
    compile_s: float = field("of which compilation, in seconds")
    machine: str = field("the machine: architecture, cores, JAX version")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class TransverseSet(Result):
    """A transverse set of docs/box_cooling.md: its settings and boxes."""

    settings: SlabSettings = field("the set's settings")
    boxes: str = field('its slabs, "L:m,m;L:m" (lengths in units l and their harmonics)')


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class LongitudinalSet(Result):
    """A heat or longitudinal set of docs/box_cooling.md: its settings and slab lengths."""

    settings: SlabSettings = field("the set's settings")
    lengths: list[float] = field("its slabs' lengths, in units l")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class _Case(Result):
    dim: int = field("dimension d: 2 (disks) or 3 (spheres)")
    alpha: float = field("restitution coefficient")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class HomogeneousCase(HomogeneousState, _Case):
    """The homogeneous state of one (d, alpha), shared by its transverse and longitudinal slabs."""


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CriticalFit(Result):
    """The weighted least-squares fit lambda_perp(k) = sum_j c_j k^(2 j), j = 0 .. order, of the rates moved to
    T_st (``instability.critical_size``) and where it crosses zero (docs/box_cooling.md, "The critical size
    L_perp")."""

    k_perp: Series = field(f"k_perp, in units 1 / l, {_PAIR}")
    l_perp: Series = field(f"L_perp = 2 pi / k_perp, in units l, {_PAIR}")
    coefficients: Series = field("c_0 .. c_order")
    errors: Series = field("their standard errors (the stated errors of the rates, not rescaled by chi2)")
    chi2: Number = field("chi2 of the rates about the fit")
    dof: int = field("its degrees of freedom")
    order: int = field("the order of the polynomial in k^2")
    k_range: list[float] = field("the smallest and largest k fitted")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CriticalPrediction(Result):
    """The Navier-Stokes critical size, k_perp l = sqrt(nu0-hat zeta0 / eta*), at T_st."""

    k_perp: Series = field(f"k_perp, in units 1 / l, {_PAIR} (from those of zeta0 and eta*)")
    l_perp: Series = field(f"L_perp = 2 pi / k_perp, in units l, {_PAIR}")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CriticalSummary(_Case):
    """L_perp of one (d, alpha), measured against predicted (part of ``hcs_box.summary``'s entry; box_l_perp.csv has
    all of it)."""

    points: int = field("the waves fitted (those with k lambda at most hcs_box.K_LAMBDA_MAX = 0.5)")
    measured: CriticalFit | None = field("the fit, linear in k^2 (null: fewer than 3 waves, or no crossing)")
    predicted_response: CriticalPrediction | None = field("with the shear-response eta* (null: none at this alpha)")
    predicted_j_prime: CriticalPrediction | None = field("with the Green-Kubo eta* of J' (null: none at this alpha)")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxWallTimes(Result):
    """The wall times of reproduce --box, in seconds."""

    transverse_s: float = field("the transverse slabs (with their homogeneous runs)")
    longitudinal_s: float = field("the heat and longitudinal slabs")
    clusters_s: float = field("the cluster run")
    total_s: float = field("everything, the figures included")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class BoxReproduceResult(Result):
    """``jaxdsmc reproduce --box``: box_reproduce.json, the summary of the folder (docs/box_cooling.md,
    "Reproducing this page"): the settings of every set, the homogeneous states, the L_perp fits, the files and
    the wall times."""

    SCHEMA = "box_reproduce"
    machine: str = field("the machine: architecture, cores, JAX version")
    quick: bool = field("the reduced sets (--quick): their numbers test the pipeline, not the physics")
    transverse: list[TransverseSet] = field("the transverse sets")
    longitudinal: list[LongitudinalSet] = field("the heat and longitudinal sets")
    clusters: ClusterSettings = field("the cluster run's settings")
    homogeneous: list[HomogeneousCase] = field("the homogeneous state of each (d, alpha), in the order they were run")
    l_perp: list[CriticalSummary] = field("the L_perp fit of each (d, alpha) of the transverse sets")
    files: list[str] = field("the files written into the folder, sorted")
    wall_time_s: BoxWallTimes = field("the wall times")


#: The JSON Schema files of docs/schema/: name -> (result type, a list of them?).
SCHEMAS: dict[str, tuple[type[Result], bool]] = {
    "cool": (CoolResult, False),
    "steady": (SteadyResult, False),
    "viscosity": (ViscosityResult, False),
    "transport": (TransportResult, False),
    "shear": (ShearResult, False),
    "shear_navier_stokes": (NavierStokesResult, False),
    "heat": (HeatResult, False),
    "calibrate": (CalibrateResult, False),
    "reproduce": (TransportResult, True),
    "routes": (RoutesRow, True),
    "heat_routes": (HeatRoutesRow, True),
    "box": (BoxResult, False),
    "box_scan": (BoxScanResult, False),
    "box_reproduce": (BoxReproduceResult, False),
    "box_modes": (BoxModesResult, False),
    "box_longitudinal": (BoxLongitudinalResult, False),
    "box_clusters": (BoxClustersResult, False),
}


def schema(name: str) -> dict:
    """The JSON Schema of the result file ``name`` (``SCHEMAS``); ``reproduce``'s results.json is a list of
    viscosity rows, or of transport rows with --heat, and ``reproduce --routes``'s routes.json a list of routes
    rows."""
    cls, listed = SCHEMAS[name]
    if not listed:
        return cls.json_schema()
    kinds = [ViscosityResult, TransportResult] if name == "reproduce" else [cls]
    rows = [k.json_schema() for k in kinds]
    for r in rows:
        r.pop("$schema")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": name,
        "description": _LISTED[name],
        "type": "array",
        "items": {"anyOf": rows} if len(rows) > 1 else rows[0],
    }


_LISTED = {
    "reproduce": "``jaxdsmc reproduce``: results.json, one row per alpha (transport rows with --heat)",
    "routes": "``jaxdsmc reproduce --routes``: routes.json, one row per dimension and alpha",
    "heat_routes": "``jaxdsmc reproduce --routes --heat``: heat_routes.json, one row per dimension and alpha",
}


def write_schemas(folder: str) -> None:
    """Write every JSON Schema to ``folder``/NAME.json (the folder is created if it does not exist)."""
    from jaxdsmc import _io

    os.makedirs(folder, exist_ok=True)
    for name in SCHEMAS:
        _io.write_atomic(os.path.join(folder, f"{name}.json"), json.dumps(schema(name), indent=1) + "\n")


if __name__ == "__main__":
    write_schemas(sys.argv[1] if len(sys.argv) > 1 else os.path.join("docs", "schema"))
