"""The reports of the ``jaxdsmc`` commands (the text printed after a run) and the columns of their CSV files."""

from __future__ import annotations

import math

from jaxdsmc.defaults import stress_names
from jaxdsmc.experiments import stopped_where


def fmt(value, err=None, digits=5, with_err=True) -> str:
    """``value +- err``; "n/a" for a quantity that could not be measured (None), "+- n/a" for its error."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if not with_err:
        return f"{value:.{digits}f}"
    if err is None or (isinstance(err, float) and not math.isfinite(err)):
        return f"{value:.{digits}f} +- n/a"
    return f"{value:.{digits}f} +- {err:.{digits}f}"


def _rate(collisions_per_s: float | None) -> str:
    """The collision rate in M collisions/s with three significant digits (a small gas's 1.2e-3 M, not 0.00)."""
    return "n/a M collisions/s" if collisions_per_s is None else f"{collisions_per_s / 1e6:.3g} M collisions/s"


def _header(r: dict) -> str:
    return (
        f"d={r['dim']}  N={r['particles']}  replicas={r['replicas']}  alpha={r['alpha']:g}  seed={r['seed']}  "
        f"{r['dtype']}  {r['pairs_per_step']} candidate pairs/step"
    )


def _footer(r: dict) -> list[str]:
    return [
        f"collisions per particle  {r['collisions_per_particle']:.1f}   acceptance {r['acceptance']:.3f}   "
        f"g_max violations {r['gmax_violations']}   max |V_cm|/v0 {r['max_com_speed']:.2e}",
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s), {_rate(r['collisions_per_s'])}"
        + ("   INTERRUPTED" if r["interrupted"] else ""),
    ]


def report_cool(r: dict) -> str:
    haff = r["haff_temperature"]
    law = "" if r["law"] == "constant" else f"  law=exponential (alpha_inf={r['alpha']:g}, g_c={r['g_c']:g})"
    lines = [
        f"jaxdsmc cool: {_header(r)}{law}",
        "",
        "       t     T(t)                  " + ("  Haff fit" if haff else ""),
    ]
    times, temp, err = r["times"], r["temperature"], r["temperature_err"]
    for i in range(0, len(times), max(1, len(times) // 10)):
        lines.append(
            (f"  {times[i]:7.2f}  {fmt(temp[i], err[i], 6):22s}  " + (f"{haff[i]:.6f}" if haff else "")).rstrip()
        )
    lines.append("")
    if haff is not None:
        lines.append(
            f"zeta0 (Haff fit, t >= {r['transient']:.2f})     {fmt(r['zeta0'], r['zeta0_err'])}   "
            f"(first Sonine {r['zeta0_sonine']:.5f})"
        )
    else:
        lines.append(
            f"no Haff law: the restitution depends on the impact speed (averages below over t >= {r['transient']:.2f})"
        )
    sonine = lambda key: f"   (first Sonine {r[key]:.5f})" if r[key] is not None else ""  # noqa: E731
    lines += [
        f"zeta0 (energy loss rate)          {fmt(r['zeta0_energy'], r['zeta0_energy_err'])}",
        f"a2 of the scaled distribution     {fmt(r['a2'], r['a2_err'])}{sonine('a2_sonine')}",
        *_footer(r),
    ]
    return "\n".join(lines)


def report_steady(r: dict) -> str:
    lines = [
        f"jaxdsmc steady: {_header(r)}  omega0={r['omega0']:.6g}",
        "",
        f"averages over {r['transient']:.2f} <= t <= {r['time']:g}",
        f"T_st                              {fmt(r['temperature'], r['temperature_err'])}",
        f"v0_st = sqrt(2 T_st)              {fmt(r['v0'], r['v0_err'])}",
        f"zeta0 = 2 omega0 / v0_st (Eq. 10) {fmt(r['zeta0'], r['zeta0_err'])}   (first Sonine {r['zeta0_sonine']:.5f})",
        f"zeta0 (energy loss rate)          {fmt(r['zeta0_energy'], r['zeta0_energy_err'])}",
        f"a2                                {fmt(r['a2'], r['a2_err'])}   (first Sonine {r['a2_sonine']:.5f})",
        f"collision rate per particle       {fmt(r['collision_rate'], r['collision_rate_err'], 4)}",
        *_footer(r),
    ]
    return "\n".join(lines)


def report_sensitivity(s: dict) -> str:
    """The derivatives as lines "d<observable>/d<parameter>  value +- err"."""
    how = f"; {s['windows']} windows of {s['window_omega0']:g}/omega0" if s.get("windows") is not None else ""
    if s.get("steps") is not None:
        how = "; " + ", ".join(f"{s['stencils'][p]} in {p}, h = {h:.4g}" for p, h in s["steps"].items())
    lines = ["", f"sensitivity ({s['estimator']}{how}):"]
    for obs in ("temperature", "zeta0", "a2"):
        for name, e in (s.get(obs) or {}).items():
            lines.append(f"  d{obs}/d{name}".ljust(24) + fmt(e["value"], e["err"]))
    for name, e in (s.get("temperature_trace") or {}).items():
        t, v, err = e["times"], e["value"], e["err"]
        picks = sorted({len(t) // 10, len(t) // 2, len(t) - 1})
        lines.append(f"  dT(t)/d{name}: " + "   ".join(f"t={t[i]:g}: {fmt(v[i], err[i])}" for i in picks))
    lines.append(f"  wall time {s['wall_time_s']:.1f} s")
    return "\n".join(lines)


def _viscosity_lines(r: dict) -> list[str]:
    origins = []
    if r.get("origins") == "decorrelated":
        origins = ["time origins decorrelated: the one-particle J(t) of Eq. 25 (its J2(0) vanishes up to 1/replicas)"]
    return origins + [
        f"T_st {fmt(r['temperature'], r['temperature_err'])}   v0_st {fmt(r['v0'], r['v0_err'])}   "
        f"zeta0 {fmt(r['zeta0'], r['zeta0_err'])}   a2 {fmt(r['a2'], r['a2_err'])}",
        f"J'(0)  = {fmt(r['j_prime_0'], r['j_prime_0_err'])}    J1(0) = {fmt(r['j1_0'], r['j1_0_err'])} "
        f"(exact v0_st^2/2 = {fmt(r['v0'] and r['v0'] ** 2 / 2, with_err=False)})    "
        f"J2(0) = {fmt(r['j2_0'], r['j2_0_err'])}",
        f"lambda = {fmt(r['lambda_eta'], r['lambda_eta_err'], 4)}  (first Sonine {r['lambda_eta_sonine']:.4f}; "
        f"fit 0 <= t <= {fmt(r['fit_window'], digits=3, with_err=False)})",
        f"eta* (Eq. 24, direct integral) = {fmt(r['eta_star'], r['eta_star_err'], 4)}",
        f"eta* (Eq. 27, exponential fit, the paper's estimator) = {fmt(r['eta_star_fit'], r['eta_star_fit_err'], 4)}",
        f"eta* of the thermostatted gas (unweighted integral) = "
        f"{fmt(r['eta_star_thermostat'], r['eta_star_thermostat_err'], 4)}",
        f"eta* first Sonine: standard {r['eta_star_sonine']:.4f}, modified {r['eta_star_modified_sonine']:.4f}",
    ]


def _target(r: dict) -> list[str]:
    """With a target error, whether the run reached it: the largest relative error at the end and the cap (the
    time cap, or the cap of batches of the response route), or where it was interrupted."""
    if r.get("target_error") is None:
        return []
    error = "n/a" if r["error_reached"] is None else f"{r['error_reached']:.3g}"
    if r["target_reached"]:
        return [f"target error {r['target_error']:g} reached: largest relative error {error}"]
    if "max_batches" in r:
        at, capped, cap = f"after {r['batches']} batches", r["batches"] >= r["max_batches"], "after the cap of batches"
        where = stopped_where(at, interrupted=r["interrupted"], capped=capped, cap=f"{cap}, {r['batches']}")
    else:
        capped = r["time"] >= r["time_cap"] * (1 - 1e-9)
        cap = f"at the time cap t = {r['time_cap']:g}"
        where = stopped_where(f"at t = {r['time']:g}", interrupted=r["interrupted"], capped=capped, cap=cap)
    return [f"target error {r['target_error']:g} NOT REACHED: largest relative error {error} {where}"]


def report_viscosity(r: dict) -> str:
    lines = [f"jaxdsmc viscosity: {_header(r)}  omega0={r['omega0']:.6g}", ""]
    lines += [f"averages over {r['transient']:.2f} <= t <= {r['time']:.1f}", *_viscosity_lines(r), *_target(r)]
    lines.append(
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s)"
        + ("   INTERRUPTED" if r["interrupted"] else "")
    )
    return "\n".join(lines)


def _heat_lines(r: dict) -> list[str]:
    return [
        f"<S_x Phi_kappa,x>(0) self = {fmt(r['g_kappa_self_0'], r['g_kappa_self_0_err'])}   "
        f"(exact (d+2)(1 + 2 a2)/4 = {fmt(r['g_kappa_self_0_exact'], r['g_kappa_self_0_exact_err'])}; "
        f"difference {fmt(r['g_kappa_self_0_deviation'], r['g_kappa_self_0_deviation_err'])})",
        f"<S_x Phi_mu,x>(0) self    = {fmt(r['g_mu_self_0'], r['g_mu_self_0_err'])}   "
        f"(exact (d+2) a2/4 = {fmt(r['g_mu_self_0_exact'], r['g_mu_self_0_exact_err'])}; "
        f"difference {fmt(r['g_mu_self_0_deviation'], r['g_mu_self_0_deviation_err'])})",
        f"lambda_kappa = {fmt(r['lambda_kappa'], r['lambda_kappa_err'], 4)}  (first Sonine "
        f"{r['lambda_kappa_sonine']:.4f}, units v0_st/l; fit 0 <= t <= {r['heat_fit_window']:.3f}; "
        f"direct integral to t = {fmt(r['heat_cutoff'], digits=2, with_err=False)})",
        f"kappa* (direct integral) = {fmt(r['kappa_star'], r['kappa_star_err'], 4)}   "
        f"exponential fit {fmt(r['kappa_star_fit'], r['kappa_star_fit_err'], 4)}   "
        f"fit - direct {fmt(r['kappa_star_fit_minus_direct'], r['kappa_star_fit_minus_direct_err'], 4)}",
        f"kappa* first Sonine: standard {r['kappa_star_sonine']:.4f}, modified {r['kappa_star_modified_sonine']:.4f}",
        f"mu* (direct integral)    = {fmt(r['mu_star'], r['mu_star_err'], 4)}   "
        f"exponential fit {fmt(r['mu_star_fit'], r['mu_star_fit_err'], 4)}   "
        f"fit - direct {fmt(r['mu_star_fit_minus_direct'], r['mu_star_fit_minus_direct_err'], 4)}",
        f"mu* first Sonine: standard {r['mu_star_sonine']:.4f}, modified {r['mu_star_modified_sonine']:.4f}",
    ]


def report_transport(r: dict) -> str:
    lines = [f"jaxdsmc transport: {_header(r)}  omega0={r['omega0']:.6g}", ""]
    lines += [f"averages over {r['transient']:.2f} <= t <= {r['time']:.1f}", *_viscosity_lines(r), *_heat_lines(r)]
    lines += _target(r)
    lines.append(
        f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s)"
        + ("   INTERRUPTED" if r["interrupted"] else "")
    )
    return "\n".join(lines)


def report_heat(r: dict) -> str:
    """The heat-flux force route's report (docs/heat_response.md)."""
    w, f = r["window"], r["fit"]
    lines = [
        f"jaxdsmc heat: {_header(r)}  omega0={r['omega0']:.6g}",
        "",
        f"the force acts from t = 0; averages over {w['start']:.3g} <= t <= {w['end']:.3g}; {r['batches']} batch(es), "
        f"{r['replicas_total']} replicas per amplitude",
        "   epsilon   kappa'*(epsilon)        T        force power / (-epsilon <q_x>)",
        *(
            f"   {p['epsilon']:7.3f}   {fmt(p['kappa_prime_star'], p['kappa_prime_star_err'], 4)}   "
            f"{fmt(p['temperature'], digits=4, with_err=False)}   "
            f"{fmt(_ratio(p['force_power'], p['flux_power']), digits=3, with_err=False)}"
            for p in r["points"]
        ),
        "kappa'* = kappa* - mu*/2 (epsilon -> 0, fit + c epsilon^2)  "
        f"{fmt(r['kappa_prime_star'], r['kappa_prime_star_err'], 4)}"
        f"   chi2 = {fmt(f['chi2'], digits=2, with_err=False)} for {f['dof']} dof",
        f"first Sonine kappa* - mu*/2: standard {r['kappa_prime_star_sonine']:.4f}, modified "
        f"{r['kappa_prime_star_modified_sonine']:.4f}",
        *_target(r),
        *_footer(r),
    ]
    return "\n".join(lines)


def _ratio(a, b):
    return None if a is None or not b else a / b


def report_shear(r: dict) -> str:
    """The steady flow's report, or the response route's (``route``)."""
    if r.get("route") == "shear_response":
        w = r["window"]
        lines = [
            f"jaxdsmc shear --navier-stokes: {_header(r)}  omega0={r['omega0']:.6g}  {r['gas']} gas",
            "",
            f"switch-on t = {w['switch_on']:.3g}, plateau {w['start']:.3g} <= t <= {w['end']:.3g}; "
            f"{r['batches']} batch(es), {r['replicas_total']} replicas per amplitude, estimator {r['estimator']}",
            "   a* (nominal)  a* (rms)   eta*(a*)",
            *(
                f"   {p['a_star_nominal']:10.3f}  {p['a_star']:8.4f}   {fmt(p['eta_star'], p['eta_star_err'], 4)}"
                for p in r["points"]
            ),
            f"eta* (a* -> 0, fit eta* + c a*^2)  {fmt(r['eta_star'], r['eta_star_err'], 4)}   "
            f"chi2 = {fmt(r['fit']['chi2'], digits=2, with_err=False)} for {r['fit']['dof']} dof   "
            f"(first Sonine {r['eta_star_sonine']:.4f})",
            f"initial slope K(0)/T              {fmt(r['initial_slope']['value'], r['initial_slope']['err'], 3)}"
            "   (exact: 1)",
            *_target(r),
            *_footer(r),
        ]
        return "\n".join(lines)
    bal = r["energy_balance"]
    names = [f"P{n}_star" for n in stress_names(r["dim"])]
    grad = r["grad"] or {}
    ref = lambda k: f"   ({grad[k]:.4f})" if k in grad else ""  # noqa: E731
    lines = [
        f"jaxdsmc shear: {_header(r)}  shear rate a = {r['shear_rate']:.6g}",
        "",
        f"steady uniform shear flow, averages over {fmt(r['transient'], digits=2, with_err=False)} <= t <= "
        f"{r['time']:g}                 (Grad)",
        f"a* = a / nu0(T)                   {fmt(r['a_star'], r['a_star_err'])}{ref('a_star')}",
        f"eta* = -P_xy* / a*                {fmt(r['eta_star'], r['eta_star_err'])}{ref('eta_star')}",
        *(f"P*_{k[1:3]:<31s}{fmt(r[k], r[k + '_err'])}{ref(k)}" for k in names),
        f"zeta*                             {fmt(r['zeta_star'], r['zeta_star_err'])}{ref('zeta_star')}",
        f"T                                 {fmt(r['temperature'], r['temperature_err'])}",
        f"energy balance zeta* + (2/d) a* P_xy* = {fmt(bal['value'], bal['err'], 6)}   (exactly 0)",
        *_footer(r),
    ]
    return "\n".join(lines)


def _box_modes_lines(r: dict) -> list[str]:
    lines = []
    lam = " x ".join(f"{c:.3g}" for c in r["discretisation"]["cell_over_lambda"])
    for m in r["modes"]:
        s = m["structure_factors"]
        ideal = m["structure_factors_ideal"]
        tr, heat = m["transverse_decay"], m["heat_decay"]
        lines += [
            f"modes along {'xyz'[m['axis']]}: k = {m['k']:.4g}/l, k lambda = {m['k_lambda']:.3g}",
            "  C(k,0)/N   "
            + "   ".join(
                f"{name} {fmt(s[name]['value'], s[name]['err'], 4)} ({fmt(ideal[name], digits=4, with_err=False)})"
                for name in ("density", "transverse", "heat")
            ),
            f"  transverse decay rate {fmt(tr['rate'], tr['rate_err'], 4)}   heat decay rate "
            f"{fmt(heat['rate'], heat['rate_err'], 4)}   (fits from t = {fmt(tr['t_min'], digits=2, with_err=False)})",
        ]
        if m["eta_star"] is not None or m["kappa_star"] is not None:
            lines.append(
                f"  eta* = {fmt(m['eta_star'], m['eta_star_err'], 4)} (Chapman-Enskog {r['eta_star_chapman_enskog']})"
                f"   kappa* = {fmt(m['kappa_star'], m['kappa_star_err'], 4)} "
                f"(Chapman-Enskog {r['kappa_star_chapman_enskog']})"
            )
    return [f"(C(k,0)/N in parentheses: the ideal gas at T; cells {lam} lambda)", *lines]


def report_box(r: dict) -> str:
    """The report of ``jaxdsmc box``."""
    disc, cells = r["discretisation"], r["cell_statistics"]
    gas = "free cooling" if r["free_cooling"] else ("elastic" if r["alpha"] == 1 else "steady representation")
    sides = " x ".join(f"{s:g}" for s in r["sides"])
    lines = [
        f"jaxdsmc box: d={r['dim']}  N={r['particles']}  replicas={r['replicas']}  alpha={r['alpha']:g}  "
        f"seed={r['seed']}  {r['dtype']}  {gas}  omega0={r['omega0']:.6g}",
        f"box {sides} l, cells {' x '.join(map(str, r['cells']))}, {disc['particles_per_cell']:.3g} particles/cell, "
        f"dt = {r['dt']:.4g} ({fmt(disc['dt_over_tau'], digits=3, with_err=False)} tau_c), "
        f"{r['steps_per_sample']} steps/sample",
        "",
        f"averages over {r['transient']:.2f} <= t <= {r['time']:g}",
        f"T                                 {fmt(r['temperature'], r['temperature_err'])}",
        f"collision rate per particle       {fmt(r['collision_rate'], r['collision_rate_err'], 4)}   "
        f"(Boltzmann beta <|g|> {fmt(r['collision_rate_boltzmann'], digits=4, with_err=False)})",
        f"  measured / Boltzmann            {fmt(r['collision_rate_ratio'], r['collision_rate_ratio_err'], 4)}",
        f"a2                                {fmt(r['a2'], r['a2_err'])}   (first Sonine {r['a2_sonine']:.5f})",
        f"particles per cell: mean {cells['mean']:.4g}, variance {cells['variance']:.4g} (uniform "
        f"{cells['uniform_variance']:.4g}), empty {cells['empty_fraction']:.4f} (uniform "
        f"{cells['uniform_empty_fraction']:.4f})",
        *_box_modes_lines(r),
        f"collision rounds per step {r['rounds_per_step']:.2f}",
        *_footer(r),
    ]
    return "\n".join(lines)


def table(results: list[dict]) -> str:
    """One line per alpha: the reproduction table ("n/a" where a quantity could not be measured)."""
    j0 = "J'(0)"
    head = (
        f"{'alpha':>5} {'eta*':>8} {'+-':>6} {'fit':>8} {'+-':>6} {'Sonine':>7} {'modif.':>7} "
        f"{'lambda':>7} {'+-':>6} {j0:>7} {'+-':>6} {'J1(0)':>7} {'+-':>6} {'J2(0)':>7} {'+-':>6}"
    )
    cols = [
        ("eta_star", 8, 4),
        ("eta_star_err", 6, 4),
        ("eta_star_fit", 8, 4),
        ("eta_star_fit_err", 6, 4),
        ("eta_star_sonine", 7, 4),
        ("eta_star_modified_sonine", 7, 4),
        ("lambda_eta", 7, 4),
        ("lambda_eta_err", 6, 4),
        ("j_prime_0", 7, 4),
        ("j_prime_0_err", 6, 4),
        ("j1_0", 7, 4),
        ("j1_0_err", 6, 4),
        ("j2_0", 7, 4),
        ("j2_0_err", 6, 4),
    ]
    rows = [head]
    for r in results:
        cells = [f"{fmt(r[k], digits=d, with_err=False):>{w}}" for k, w, d in cols]
        rows.append(f"{r['alpha']:5.2f} " + " ".join(cells))
    return "\n".join(rows)


def heat_table(results: list[dict]) -> str:
    """One line per alpha: kappa*, mu* and the equal-time checks (deviations from the exact values)."""
    cols = ("kappa_star", "kappa_star_fit", "mu_star", "mu_star_fit")
    head = f"{'alpha':>5} " + " ".join(f"{c:>17} {'+-':>6}" for c in cols)
    head += (
        f" {'k Son.':>7} {'k mod.':>7} {'mu Son.':>7} {'mu mod.':>7} {'dG_k(0)':>8} {'+-':>6} {'dG_mu(0)':>8} {'+-':>6}"
    )
    rows = [head]
    for r in results:
        cell = lambda key, width, r=r: f"{fmt(r[key], digits=4, with_err=False):>{width}}"  # noqa: E731
        line = f"{r['alpha']:5.2f} " + " ".join(f"{cell(c, 17)} {cell(c + '_err', 6)}" for c in cols)
        line += (
            f" {r['kappa_star_sonine']:7.4f} {r['kappa_star_modified_sonine']:7.4f} {r['mu_star_sonine']:7.4f}"
            f" {r['mu_star_modified_sonine']:7.4f} {cell('g_kappa_self_0_deviation', 8)}"
            f" {cell('g_kappa_self_0_deviation_err', 6)} {cell('g_mu_self_0_deviation', 8)}"
            f" {cell('g_mu_self_0_deviation_err', 6)}"
        )
        rows.append(line)
    return "\n".join(rows)


def report_box_scan(r: dict) -> str:
    """The report of ``jaxdsmc box --scan-sizes``: the rates per size, L_perp measured against predicted."""
    lines = [
        f"jaxdsmc box --scan-sizes: d={r['dim']}  alpha={r['alpha']:g}  walkers={r['replicas']} per size x "
        f"{r['batches']} batches  seed={r['seed']}  {r['dtype']}  omega0={r['omega0']:.6g}",
        f"slabs L x {r['width']:g} l, {r['density']:g} particles per l^{r['dim']}, transverse wave A = "
        f"{r['amplitude']:g}, runs at most t = {r['time_cap']:.4g}",
        f"homogeneous engine: T_st = {fmt(r['temperature_st']['value'], r['temperature_st']['err'])}, zeta0 = "
        f"{fmt(r['zeta0']['value'], r['zeta0']['err'])}; eta* = {fmt(r['eta_star']['value'], r['eta_star']['err'], 4)} "
        f"({r['eta_star_source']})",
        "",
        f"{'L':>8} {'k lambda':>9} {'lambda_perp (T_st)':>22} {'Navier-Stokes':>14}  window",
    ]
    for x in r["rates"]:
        if x["lambda_perp_st"] is None:
            lines.append(f"{x['size']:8.4g} {x['k_lambda']:9.3f}   no rate: {x['error']}")
            continue
        window = f"{x['window'][0]:.1f}-{x['window'][1]:.1f}"
        lines.append(
            f"{x['size']:8.4g} {x['k_lambda']:9.3f} {fmt(x['lambda_perp_st'], x['lambda_perp_st_err'], 4):>22} "
            f"{x['predicted']:+14.4f}  {window}"
        )
    fit, lp, pred = r["fit"], r["l_perp"], r["l_perp_predicted"]
    lines.append("")
    if fit is not None:
        lines.append(
            f"fit lambda_perp = c0 + c1 k^2: chi2 = {fit['chi2']:.3g} for {fit['dof']} dof, c0 - omega0 = "
            f"{fmt(fit['intercept_minus_omega0']['value'], fit['intercept_minus_omega0']['err'], 4)}, eta* from "
            f"the slope {fmt(fit['eta_star_slope']['value'], fit['eta_star_slope']['err'], 4)}"
        )
    lines.append(f"L_perp measured                   {fmt(lp['value'], lp['err'], 4)}")
    dev = "" if r["l_perp_deviation"] is None else f"   (measured - predicted: {r['l_perp_deviation']:+.1f} errors)"
    lines.append(f"L_perp predicted (Navier-Stokes)  {fmt(pred['value'], pred['err'], 4)}{dev}")
    if r["target_error"] is not None:
        reached = "reached" if r["target_reached"] else "NOT reached"
        got = fmt(r["error_reached"], digits=4, with_err=False)
        lines.append(f"target error {r['target_error']:g} {reached} (relative error of L_perp {got})")
    lines.append(f"wall time {r['wall_time_s']:.1f} s (compile {r['compile_time_s']:.1f} s)")
    return "\n".join(lines)
