"""Mutation testing of the mutants that matter: each one a deliberate defect in the engine or the physics
(a weight in a Green-Kubo integral, a constant of the collision rule, the acceptance rule, ...), applied to a
copy of the source tree, and the default-suite tests that guard it run against that copy. A mutant is
killed when they fail. The list is curated: a general mutation tool (cosmic-ray) needs about 11 s per mutant
on the smallest module and hours on the engine (docs/testing.md, "Mutation testing"). It lives with the tests
but is not collected by pytest (its name does not start with ``test_``); tests/test_mutants.py checks that
every mutant still applies.

    python tests/mutants.py [--baseline] [--only NAME,...] [--out benchmarks/results/mutants.json]
    python tests/mutants.py --baseline --estimators      # the estimators' (benchmarks/results/mutants_estimators.json)

Every mutant's text must occur exactly once in its file (checked). The unmutated copy must pass the same
tests first (``--baseline``), else a "kill" would mean nothing.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from jaxdsmc import _io  # noqa: E402


@dataclass(frozen=True)
class Mutant:
    name: str
    what: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    #: the tests' marker expression: the default suite's, or "slow and ci" for the slow tests CI runs
    marks: str = "not slow"


#: The README's estimators (sensitivities, calibration errors, the transport routes in d = 2 and 3: Green-Kubo eta*,
#: kappa* and mu*, the shear response, the heat-flux force; the self-stopping rules) and the seeds of a run made of
#: runs, each with a test that CI runs (the default suite or "slow and ci").
ESTIMATORS = (
    Mutant(
        "score-dropped-windows",
        "the score part of the steady sensitivities dropped (the pathwise tangent alone)",
        "jaxdsmc/sensitivity.py",
        "terms = tangent + (value - others[..., None])[:, None] * score[:, :, None, :]",
        "terms = tangent + 0.0 * (value - others[..., None])[:, None] * score[:, :, None, :]",
        (
            "tests/test_sensitivity.py::test_window_score_terms_give_the_exact_derivative_of_a_solvable_model",
            "tests/test_sensitivity.py::test_score_estimator_of_the_alpha_derivative_against_differences",
        ),
        "not slow or (slow and ci)",
    ),
    Mutant(
        "score-doubled-windows",
        "the score part of the steady sensitivities weighted 2x",
        "jaxdsmc/sensitivity.py",
        "terms = tangent + (value - others[..., None])[:, None] * score[:, :, None, :]",
        "terms = tangent + 2.0 * (value - others[..., None])[:, None] * score[:, :, None, :]",
        ("tests/test_sensitivity.py::test_window_score_terms_give_the_exact_derivative_of_a_solvable_model",),
    ),
    Mutant(
        "score-dropped-trace",
        "the score part of the cooling sensitivities (cool --sensitivity) dropped",
        "jaxdsmc/sensitivity.py",
        "return tangent + (value - _leave_one_out(value))[:, None] * score",
        "return tangent + 0.0 * (value - _leave_one_out(value))[:, None] * score",
        ("tests/test_sensitivity.py::test_trace_score_terms_give_the_exact_derivative_of_a_solvable_model",),
    ),
    Mutant(
        "calibration-sim-noise-dropped",
        "the simulated curve's noise Sigma_sim left out of the calibration's error sandwich",
        "jaxdsmc/calibrate.py",
        "cov = a_inv @ (wj.T @ (cov_data + cov_sim) @ wj) @ a_inv",
        "cov = a_inv @ (wj.T @ cov_data @ wj) @ a_inv",
        (
            "tests/test_calibrate.py::test_error_bar_is_the_sandwich_of_the_true_covariances",
            "tests/test_calibrate.py::test_error_bars_cover_on_a_gaussian_model",
        ),
    ),
    Mutant(
        "calibration-data-correlation-dropped",
        "the data's correlation across times dropped from Sigma_data (its diagonal kept)",
        "jaxdsmc/calibrate.py",
        "cov_data = corr * np.sqrt(np.outer(var_d, var_d))",
        "cov_data = np.diag(var_d) + 0 * corr",
        (
            "tests/test_calibrate.py::test_error_bar_is_the_sandwich_of_the_true_covariances",
            "tests/test_calibrate.py::test_error_bars_cover_on_a_gaussian_model",
        ),
    ),
    Mutant(
        "calibration-sim-noise-halved",
        "Sigma_sim of the pooled runs divided by twice the replicas per run",
        "jaxdsmc/calibrate.py",
        "cov_sim = cov_replica / r_count",
        "cov_sim = cov_replica / (2 * r_count)",
        (
            "tests/test_calibrate.py::test_error_bar_is_the_sandwich_of_the_true_covariances",
            "tests/test_calibrate.py::test_error_bars_cover_on_a_gaussian_model",
        ),
    ),
    Mutant(
        "shells-of-disks-in-3d",
        "the speed histogram's shells c^d made c^2 in every dimension (the fitted psi of spheres wrong)",
        "jaxdsmc/distribution.py",
        "omega * (np.asarray(hi) ** dim - np.asarray(lo) ** dim) / dim",
        "omega * (np.asarray(hi) ** 2 - np.asarray(lo) ** 2) / 2",
        ("tests/test_transport.py::test_equal_time_identities_in_3d",),
        "slow and ci",
    ),
    Mutant(
        "heat-flux-weight-3d",
        "the modified heat flux's weight (psi - d) / (2 v0) made (psi - 2) / (2 v0) (right for disks only)",
        "jaxdsmc/transport.py",
        "w = np.stack([(psi_b - dim) / (2 * v0), -psi_b / (2 * v0**3)], axis=-1)",
        "w = np.stack([(psi_b - 2) / (2 * v0), -psi_b / (2 * v0**3)], axis=-1)",
        ("tests/test_transport.py::test_equal_time_identities_in_3d",),
        "slow and ci",
    ),
    Mutant(
        "viscosity-shear-component-2d",
        "the disks' second traceless shear component (v_x^2 - v_y^2) / 2 normalised by 1.9 (J1(0) 5% high)",
        "jaxdsmc/fluxes.py",
        "return [x * y, (x * x - y * y) / 2]",
        "return [x * y, (x * x - y * y) / 1.9]",
        ("tests/test_viscosity.py::test_self_part_identity",),
    ),
    Mutant(
        "viscosity-shear-component-3d",
        "the spheres' fifth traceless shear component normalised by 2 sqrt(2) instead of 2 sqrt(3)",
        "jaxdsmc/fluxes.py",
        "(x * x + y * y - 2 * z * z) / (2 * math.sqrt(3))",
        "(x * x + y * y - 2 * z * z) / (2 * math.sqrt(2))",
        ("tests/test_transport.py::test_equal_time_identities_in_3d",),
        "slow and ci",
    ),
    Mutant(
        "response-nu0-scale",
        "the shear response's eta* = R nu0(T) / T with nu0(T) proportional to sqrt(T) instead of sqrt(2 T)",
        "jaxdsmc/response.py",
        "nu = theory.nu0(run.scene.dim) * np.sqrt(2 * np.where(full, temp, 1.0))",
        "nu = theory.nu0(run.scene.dim) * np.sqrt(np.where(full, temp, 1.0))",
        ("tests/test_response.py::test_elastic_response_is_chapman_enskog",),
        "slow and ci",
    ),
    Mutant(
        "response-nu0-of-disks",
        "the shear response reduced with the disks' collision frequency nu0 in every dimension",
        "jaxdsmc/response.py",
        "nu = theory.nu0(run.scene.dim) * np.sqrt(2 * np.where(full, temp, 1.0))",
        "nu = theory.nu0(2) * np.sqrt(2 * np.where(full, temp, 1.0))",
        ("tests/test_response.py::test_elastic_response_is_chapman_enskog",),
        "slow and ci",
    ),
    Mutant(
        "heat-kappa-sign",
        "the heat route's kappa'* = -q_x / (epsilon T kappa0 / n) without its minus sign",
        "jaxdsmc/heat.py",
        "block_kappa = np.where(full, -flux / (eps * temp * kappa0_per_particle(temp, dim)), 0.0)",
        "block_kappa = np.where(full, flux / (eps * temp * kappa0_per_particle(temp, dim)), 0.0)",
        ("tests/test_heat.py::test_elastic_kappa_in_standard_errors",),
    ),
    Mutant(
        "heat-flux-half-dropped",
        "the heat route's flux |u|^2 u_x / 2 without its 1/2 (kappa'* doubled)",
        "jaxdsmc/heat.py",
        "return dynamics.squared_norm(u) * u[..., 0] / 2",
        "return dynamics.squared_norm(u) * u[..., 0]",
        ("tests/test_heat.py::test_elastic_kappa_in_standard_errors",),
    ),
    Mutant(
        "heat-kappa0-of-disks",
        "the heat route's kappa0 = d (d + 2) eta0 / (2 (d - 1)) with the disks' d = 2 in the first factor "
        "(spheres' kappa'* 1.5x)",
        "jaxdsmc/heat.py",
        "return dim * (dim + 2) / (2 * (dim - 1)) * t / (theory.nu0(dim) * np.sqrt(2 * t))",
        "return 2 * (dim + 2) / (2 * (dim - 1)) * t / (theory.nu0(dim) * np.sqrt(2 * t))",
        ("tests/test_heat.py::test_elastic_kappa_in_standard_errors",),
        "slow and ci",
    ),
    Mutant(
        "heat-force-impulse",
        "the heat-flux force's impulse (h / 2) (<u u_x> - u_x u) made h (<u u_x> - u_x u)",
        "jaxdsmc/dynamics.py",
        "half = (h / 2).astype(u.dtype)",
        "half = h.astype(u.dtype)",
        ("tests/test_heat.py::test_elastic_kappa_in_standard_errors",),
    ),
    Mutant(
        "gk-stop-smallest-error",
        "a Green-Kubo error check judged by the smallest relative error of its quantities, not the largest",
        "jaxdsmc/experiments.py",
        "self.history.append((partial.time, partial.wall_time, float(np.max(rel))))",
        "self.history.append((partial.time, partial.wall_time, float(np.min(rel))))",
        ("tests/test_transport.py::test_the_elastic_gas_stops_at_its_target_error",),
    ),
    Mutant(
        "gk-stop-absolute-error",
        "a Green-Kubo error check on the absolute errors instead of the relative ones",
        "jaxdsmc/experiments.py",
        "out[k] = err / abs(value) if value else math.inf",
        "out[k] = err if value else math.inf",
        (
            "tests/test_transport.py::test_the_elastic_gas_stops_at_its_target_error",
            "tests/test_viscosity.py::test_a_target_error_run_goes_to_the_length_its_first_check_sets",
        ),
    ),
    Mutant(
        "stop-length-from-last-check",
        "the run's length set by its latest error check instead of its first (the stop selects the error it reports)",
        "jaxdsmc/experiments.py",
        "first = next(((n, e) for n, e in checks if math.isfinite(e)), None)",
        "first = next(((n, e) for n, e in reversed(checks) if math.isfinite(e)), None)",
        (
            "tests/test_stopping.py::test_the_first_check_sets_the_length",
            "tests/test_stopping.py::test_the_rule_does_not_select_the_error_it_reports",
        ),
    ),
    Mutant(
        "stop-length-as-one-over-t",
        "the length set by the first check for errors falling as 1 / L instead of L^(-1/2)",
        "jaxdsmc/experiments.py",
        "return n * ratio * ratio * (1 - 1e-9)",
        "return n * ratio * (1 - 1e-9)",
        (
            "tests/test_stopping.py::test_the_first_check_sets_the_length",
            "tests/test_viscosity.py::test_a_target_error_run_goes_to_the_length_its_first_check_sets",
            "tests/test_response.py::test_the_first_batch_sets_the_batches_of_a_target_error",
        ),
    ),
    Mutant(
        "gk-checks-not-resumed",
        "a resumed Green-Kubo run forgets its error checks (the history not restored from the checkpoint)",
        "jaxdsmc/experiments.py",
        "self.history = [(float(t), float(w), float(e)) for t, w, e in saved or []]",
        "self.history = []",
        ("tests/test_viscosity.py::test_a_resumed_run_checks_and_stops_where_the_uninterrupted_one_does",),
    ),
    Mutant(
        "stop-at-first-within",
        "the rule before the pilot back: a run also stops at any check within the target",
        "jaxdsmc/experiments.py",
        "return bool(checks) and checks[-1][0] >= pilot_length(checks, target)",
        "return bool(checks) and (checks[-1][0] >= pilot_length(checks, target) or checks[-1][1] <= target)",
        (
            "tests/test_stopping.py::test_the_rule_does_not_select_the_error_it_reports",
            "tests/test_response.py::test_the_first_batch_sets_the_batches_of_a_target_error",
        ),
    ),
    Mutant(
        "response-batches-worth-dropped",
        "the response's batches counted as batches, without the Hartlap factor of the first batch's few replicas",
        "jaxdsmc/response.py",
        "checks.append((worth, fit.eta_star_err / abs(fit.eta_star) if fit.eta_star else math.inf))",
        "checks.append((batch + 1, fit.eta_star_err / abs(fit.eta_star) if fit.eta_star else math.inf))",
        ("tests/test_response.py::test_the_first_batch_sets_the_batches_of_a_target_error",),
    ),
    Mutant(
        "batch-seeds-consecutive",
        "batch k of a shear response run with seed + k (the seeds of neighbouring runs shared)",
        "jaxdsmc/response.py",
        "            seed=sub_seed(seed, batch),",
        "            seed=seed + batch,",
        ("tests/test_response.py::test_neighbouring_seeds_share_no_batch",),
    ),
)

MUTANTS = (
    Mutant(
        "collision-impulse",
        "the impulse (1 + alpha)/2 of the collision rule made (1.02 + alpha)/2",
        "jaxdsmc/collision.py",
        "(0.5 * (1 + a)) * term",
        "(0.5 * (1.02 + a)) * term",
        ("tests/test_collision.py",),
    ),
    Mutant(
        "collision-energy-loss",
        "the energy lost per collision (1 - alpha^2)/4 (s.g)^2 made (1 - alpha)/4 (s.g)^2",
        "jaxdsmc/collision.py",
        "(0.25 * (1 - alpha * alpha)) * sg2",
        "(0.25 * (1 - alpha)) * sg2",
        ("tests/test_dynamics.py",),
    ),
    Mutant(
        "restitution-exponential",
        "the speed scale of the exponential law doubled",
        "jaxdsmc/restitution.py",
        "jnp.exp(-g_n / g_c)",
        "jnp.exp(-g_n / (2 * g_c))",
        ("tests/test_restitution.py",),
    ),
    Mutant(
        "restitution-derivative-guard",
        "the guard of sqrt at g_n = 0 removed (positive = g_n^2 >= 0): an infinite derivative there (a cosmic-ray "
        "survivor of tests/test_restitution.py alone)",
        "jaxdsmc/restitution.py",
        "positive = sg2 > 0",
        "positive = sg2 >= 0",
        ("tests/test_sensitivity.py::test_certain_accepts_and_zero_relative_velocity_give_finite_derivatives",),
    ),
    Mutant(
        "constant-law-steady",
        "the constant law declared without a steady representation (a cosmic-ray survivor of "
        "tests/test_restitution.py)",
        "jaxdsmc/restitution.py",
        "    steady = True\n",
        "    steady = False\n",
        ("tests/test_cli.py::test_commands_write_json",),
    ),
    Mutant(
        "acceptance-rule",
        "accept with probability (|g| / g_max)^(1/2) instead of |g| / g_max",
        "jaxdsmc/dynamics.py",
        "(uniforms[0] * uniforms[0] * gmax2 < g2)",
        "(uniforms[0] * uniforms[0] * uniforms[0] * uniforms[0] * gmax2 < g2)",
        ("tests/test_dynamics.py",),
    ),
    Mutant(
        "violation-ignored",
        "a relative speed above the majorant ignored: not counted, the bound not raised",
        "jaxdsmc/dynamics.py",
        "violated = chosen & (g2 > gmax2)",
        "violated = chosen & (g2 < 0)",
        ("tests/test_dynamics.py",),
    ),
    Mutant(
        "score-reject-dropped",
        "the score of the rejections, log(1 - |g|/g_max), dropped",
        "jaxdsmc/dynamics.py",
        "jnp.where(accepted, jnp.log(ratio), jnp.log1p(-jnp.minimum(ratio, 1 - eps)))",
        "jnp.where(accepted, jnp.log(ratio), 0.0)",
        ("tests/test_sensitivity.py",),
    ),
    Mutant(
        "checkpoint-leaf",
        "every floating-point leaf of a loaded checkpoint off by one part in 10^7",
        "jaxdsmc/checkpoint.py",
        "                leaves.append(x)",
        '                leaves.append(x * (1 + 1e-7) if x.dtype.kind == "f" else x)',
        ("tests/test_checkpoint.py",),
    ),
    Mutant(
        "validation-upper-bound",
        "the upper bound of every real-valued input no longer checked (alpha = 1.5 accepted)",
        "jaxdsmc/_validate.py",
        "bad_hi = (hi is not None and (v >= hi if hi_open else v > hi)) or math.isinf(v)",
        "bad_hi = math.isinf(v)",
        ("tests/test_cli.py::test_bad_input_is_one_line_exit_2_and_no_file",),
    ),
    Mutant(
        "kappa-fit-rate",
        "the kappa* fit's denominator lambda - omega0 made lambda + omega0",
        "jaxdsmc/transport.py",
        '"kappa_star_fit": k * g0 / (lam - omega0)',
        '"kappa_star_fit": k * g0 / (lam + omega0)',
        ("tests/test_transport.py",),
    ),
    Mutant(
        "heat-prefactor",
        "the prefactor 4 (d - 1) / (d (d + 2)) of kappa* and mu* made 4 d / (d (d + 2))",
        "jaxdsmc/transport.py",
        "k = 4 * (dim - 1) / (dim * (dim + 2)) * nu0 * v0",
        "k = 4 * dim / (dim * (dim + 2)) * nu0 * v0",
        ("tests/test_transport.py",),
    ),
    Mutant(
        "simpson-weight",
        "a weight of Simpson's rule in the Green-Kubo integral, 4 made 3.9",
        "jaxdsmc/greenkubo.py",
        "4 * f[1:m:2].sum()",
        "3.9 * f[1:m:2].sum()",
        ("tests/test_greenkubo.py",),
    ),
    Mutant(
        "green-kubo-tail",
        "the exponential tail of the direct integral dropped",
        "jaxdsmc/greenkubo.py",
        "return simpson(f, float(t[1] - t[0])) + float(f[-1]) / ((lam if tail_rate is None else tail_rate) + omega0)",
        "return simpson(f, float(t[1] - t[0]))",
        ("tests/test_greenkubo.py",),
    ),
    Mutant(
        "green-kubo-weight",
        "the weight exp(-omega0 t) of Eq. 24 made exp(+omega0 t)",
        "jaxdsmc/greenkubo.py",
        '"eta_star": 2 * nu0 * integral(t, j, omega0, lam, tail_rate=rate) / v0',
        '"eta_star": 2 * nu0 * integral(t, j, -omega0, lam + 2 * omega0, tail_rate=rate + 2 * omega0) / v0',
        ("tests/test_greenkubo.py",),
    ),
    Mutant(
        "green-kubo-tail-rate",
        "the tail's decay rate min(lambda, nu(0)) made max(lambda, nu(0))",
        "jaxdsmc/greenkubo.py",
        "return lam if rest_rate is None else min(lam, rest_rate)",
        "return lam if rest_rate is None else max(lam, rest_rate)",
        ("tests/test_greenkubo.py",),
    ),
    Mutant(
        "eq27-fit",
        "Eq. 27's denominator lambda + omega0 made lambda",
        "jaxdsmc/greenkubo.py",
        '"eta_star_fit": 2 * nu0 * j0 / (v0 * (lam + omega0))',
        '"eta_star_fit": 2 * nu0 * j0 / (v0 * lam)',
        ("tests/test_greenkubo.py",),
    ),
    Mutant(
        "time-origin",
        "the correlations' time origins a quarter step late (the bias fixed on 2026-12-21)",
        "jaxdsmc/correlations.py",
        "t_origin = state.time\n",
        "t_origin = state.time + hold / 2\n",
        ("tests/test_correlations.py",),
    ),
    Mutant(
        "shear-flux-weight",
        "the modified shear flux's weight -psi / v0^2 made -psi / v0",
        "jaxdsmc/viscosity.py",
        "(-psi_b / v0[..., None] ** 2)[..., None]",
        "(-psi_b / v0[..., None])[..., None]",
        ("tests/test_greenkubo.py", "tests/test_viscosity.py"),
    ),
    Mutant(
        "streaming-scale",
        "the deferred streaming scale s = 1 + omega0 tau made 1 + 1.01 omega0 tau",
        "jaxdsmc/dynamics.py",
        "return 1 + omega0 * state.tau if scene.streaming else jnp.ones((), F64)",
        "return 1 + 1.01 * omega0 * state.tau if scene.streaming else jnp.ones((), F64)",
        ("tests/test_physics.py",),
    ),
    Mutant(
        "sonine-cooling-rate",
        "the first Sonine zeta* (Eq. 7) without its a2 correction",
        "jaxdsmc/theory.py",
        "return (d + 2) / (4 * d) * (1 - alpha**2) * (1 + 3 * c / 16)",
        "return (d + 2) / (4 * d) * (1 - alpha**2)",
        ("tests/test_theory.py",),
    ),
    Mutant(
        "eq10-cooling-rate",
        "zeta0 = 2 omega0 / v0_st (Eq. 10) of the steady command made omega0 / v0_st",
        "jaxdsmc/experiments.py",
        "        zeta0 = 2 * omega0 / v0\n",
        "        zeta0 = omega0 / v0\n",
        ("tests/test_physics.py",),
    ),
    Mutant(
        "haff-law",
        "Haff's law with zeta(0) t instead of zeta(0) t / 2",
        "jaxdsmc/analysis.py",
        "return t0 / (1 + zeta0 * math.sqrt(2 * t0) * np.asarray(times) / 2) ** 2",
        "return t0 / (1 + zeta0 * math.sqrt(2 * t0) * np.asarray(times)) ** 2",
        ("tests/test_physics.py",),
    ),
) + ESTIMATORS


def _copy_tree(dest: str) -> None:
    """The tracked source tree (git ls-files) copied to ``dest``."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if f.startswith(("jaxdsmc/", "tests/", "docs/")) or f in ("pyproject.toml", "README.md", "mkdocs.yml"):
            os.makedirs(os.path.dirname(os.path.join(dest, f)) or dest, exist_ok=True)
            shutil.copy2(os.path.join(ROOT, f), os.path.join(dest, f))


def _run_tests(tree: str, tests, timeout: float, marks: str = "not slow") -> tuple[int, float, str]:
    env = dict(os.environ, PYTHONPATH=tree)
    env.pop("XLA_FLAGS", None)
    where = subprocess.run([sys.executable, "-c", "import jaxdsmc; print(jaxdsmc.__file__)"], cwd=tree, env=env,
                           capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    if not where.startswith(tree):
        raise SystemExit(f"the tests would import {where}, not the copy in {tree}")
    start = time.perf_counter()
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-n", "0", "-p", "no:cacheprovider", "-m", marks, *tests]
    try:
        done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
        code, out = done.returncode, done.stdout + done.stderr
    except subprocess.TimeoutExpired:
        code, out = -1, "timeout"
    summary = ([x for x in out.strip().splitlines() if x.strip()] or [""])[-1]
    return code, time.perf_counter() - start, summary


def run(mutants, baseline: bool, timeout: float) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        if baseline:
            clean = os.path.join(tmp, "clean")
            _copy_tree(clean)
            for tests, marks in sorted({(m.tests, m.marks) for m in mutants}):
                code, took, summary = _run_tests(clean, tests, timeout, marks)
                print(f"baseline {' '.join(tests)}: rc {code} in {took:.0f} s ({summary})", flush=True)
                if code != 0:
                    raise SystemExit(f"the unmutated tree fails {tests}: fix that first")
        for m in mutants:
            tree = os.path.join(tmp, m.name)
            _copy_tree(tree)
            path = os.path.join(tree, m.file)
            text = open(path).read()
            if text.count(m.old) != 1:
                raise SystemExit(f"{m.name}: its text occurs {text.count(m.old)} times in {m.file}, not once")
            _io.write_atomic(path, text.replace(m.old, m.new))
            code, took, summary = _run_tests(tree, m.tests, timeout, m.marks)
            verdict = "killed" if code not in (0, 5) else "survived"
            print(f"{m.name:28s} {verdict:8s} {took:5.0f} s  {summary}", flush=True)
            rows.append({"name": m.name, "what": m.what, "file": m.file, "tests": list(m.tests), "verdict": verdict,
                         "exit_code": code, "seconds": round(took, 1), "summary": summary})  # fmt: skip
            shutil.rmtree(tree)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="comma-separated mutant names")
    ap.add_argument("--estimators", action="store_true", help="only the estimators' mutants (ESTIMATORS)")
    ap.add_argument("--baseline", action="store_true", help="first run the tests on the unmutated tree")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per test run")
    ap.add_argument("--out", help="the JSON (default benchmarks/results/mutants.json, or mutants_estimators.json)")
    args = ap.parse_args()
    chosen = ESTIMATORS if args.estimators else MUTANTS
    if args.only:
        unknown = set(args.only.split(",")) - {m.name for m in chosen}
        if unknown:
            ap.error(f"--only: no such mutant{'s' if len(unknown) > 1 else ''} here: {', '.join(sorted(unknown))}")
        chosen = [m for m in chosen if m.name in args.only.split(",")]
    name = "mutants_estimators.json" if args.estimators else "mutants.json"
    args.out = args.out or os.path.join(ROOT, "benchmarks", "results", name)
    rows = run(chosen, args.baseline, args.timeout)
    killed = sum(r["verdict"] == "killed" for r in rows)
    print(f"{killed} of {len(rows)} killed")
    _io.write_json(args.out, {"mutants": rows, "killed": killed, "total": len(rows)})


if __name__ == "__main__":
    main()
