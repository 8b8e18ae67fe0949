"""``jaxdsmc box`` (the gas in a periodic box) and its host-side analysis (``jaxdsmc.box_fields``): the JSON and
its schema, the fields file, bad input (one line, exit 2, nothing written) and extreme input (no traceback,
strict JSON). The runs are tiny and shared by a module fixture: the compilation is the slow part."""

import json
import math

import jax.numpy as jnp
import numpy as np
import pytest
from conftest import conforms
from conftest import run_cli as _main

from jaxdsmc import box_fields, cells, geometry, theory
from jaxdsmc.commands import box as box_command
from jaxdsmc.modes import ModeCorrelations
from jaxdsmc.results import Discretisation


def _strict(text: str) -> dict:
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


#: The shared run: an elastic 6 x 3 box, square cells from one number (24 along x, so 12 along y).
RUN = ["box", "--alpha", "1", "--size", "6", "--size-y", "3", "--cells", "24", "--particles", "1000"]
RUN += ["--replicas", "3", "--time", "12", "--transient", "2", "--lags", "12", "--fields-every", "4", "--quiet"]


@pytest.fixture(scope="module")
def elastic(tmp_path_factory):
    path = tmp_path_factory.mktemp("box") / "out.json"
    code, out, err = _main([*RUN, "--json", str(path)])
    data = _strict(path.read_text()) if path.exists() else None
    fields = dict(np.load(path.with_suffix(".fields.npz"))) if data else None
    return {"code": code, "out": out, "err": err, "data": data, "fields": fields, "path": path}


def test_box_writes_its_json_and_report(elastic):
    assert elastic["code"] == 0, elastic["err"]
    data = elastic["data"]
    conforms(data, "box")
    assert elastic["out"].startswith("jaxdsmc box: d=2  N=1000  replicas=3  alpha=1")
    assert (data["sides"], data["cells"], data["particles"], data["replicas"]) == ([6.0, 3.0], [24, 12], 1000, 3)
    assert data["omega0"] == 0 and not data["free_cooling"] and data["transient"] == 2.0 and data["lags"] == 12
    assert data["gmax_violations"] == 0
    assert len(data["modes"]) == 2 and len(data["lag_times"]) == 12
    assert [m["k"] for m in data["modes"]] == pytest.approx([2 * math.pi / 6, 2 * math.pi / 3])
    # the elastic gas: eta* and kappa* wherever the decay is fitted (their values are noise at this size), from
    # nu = eta* l v0 / (2 nu0) and D_T = kappa / (n c_p)
    assert not any(w.startswith("alpha < 1") for w in data["warnings"])
    v0, nu0 = math.sqrt(2 * data["temperature"]), theory.nu0(2)
    for m in data["modes"]:
        rate, heat = m["transverse_decay"]["rate"], m["heat_decay"]["rate"]
        assert (m["eta_star"] is None) == (rate is None) and (m["kappa_star"] is None) == (heat is None)
        if rate is not None:
            assert m["eta_star"] == pytest.approx(2 * nu0 * rate / (m["k"] ** 2 * v0))
        if heat is not None:
            assert m["kappa_star"] == pytest.approx(nu0 * heat / (m["k"] ** 2 * v0))
    assert data["modes"][0]["transverse_decay"]["rate"] is not None


def test_box_collision_rate_is_the_boltzmann_rate(elastic):
    """Each particle collides at beta <|g|> of the Maxwellian (the rate normalisation of the cells)."""
    data = elastic["data"]
    assert data["collision_rate_boltzmann"] == pytest.approx(2 * math.sqrt(math.pi * data["temperature"]))
    z = (data["collision_rate_ratio"] - 1) / data["collision_rate_ratio_err"]
    assert abs(z) < 4, (data["collision_rate_ratio"], data["collision_rate_ratio_err"])


def test_box_discretisation_is_the_box_in_lambda_and_tau(elastic):
    data = elastic["data"]
    disc = data["discretisation"]
    lam, tau = geometry.mean_free_path(2), geometry.mean_free_time(2, data["temperature"])
    assert disc["cell_over_lambda"] == pytest.approx([0.25 / lam, 0.25 / lam])
    assert disc["dt_over_tau"] == pytest.approx(data["dt"] / tau)
    assert disc["particles_per_cell"] == pytest.approx(1000 / 288)
    law, cell = geometry.error_law(2), max(disc["cell_over_lambda"])
    expected = {"eta": law.viscosity(cell, disc["dt_over_tau"]), "kappa": law.conductivity(cell, disc["dt_over_tau"])}
    assert disc["predicted_error"] == pytest.approx(expected)
    assert not any("mean free path" in w for w in data["warnings"])
    few = any("particles per cell" in w for w in data["warnings"])
    assert few == (1000 / 288 < geometry.MIN_PER_CELL)


def test_box_fields_file_beside_the_json(elastic):
    """The fields at t = 4, 8 and the end, beside the JSON; the last is of the final states, whose particles
    per cell the JSON's cell statistics describe."""
    data, fields = elastic["data"], elastic["fields"]
    assert data["fields_file"] == str(elastic["path"].with_suffix(".fields.npz"))
    times = fields["times"]
    assert times.shape == (3, 3) and data["fields_times"] == pytest.approx(times[:, 0].tolist())
    assert times[0, 0] >= 4 and times[1, 0] >= 8 and times[2, 0] >= 12 and times[1, 0] < 12
    assert fields["density"].shape == (3, 3, 24, 12) and fields["velocity"].shape == (3, 3, 2, 24, 12)
    assert fields["temperature"].shape == fields["vorticity"].shape == (3, 3, 24, 12)
    counts = fields["density"][-1] * 1000 / 288
    assert np.allclose(counts, np.round(counts)) and np.all(counts.sum(axis=(1, 2)).round() == 1000)
    stats = data["cell_statistics"]
    assert stats["variance"] == pytest.approx(np.var(counts)) and stats["empty_fraction"] == np.mean(counts == 0)
    # momentum is conserved at zero: the cells' momenta add up to nothing
    momentum = np.nansum(fields["velocity"][-1] * counts[:, None], axis=(2, 3))
    assert np.allclose(momentum, 0, atol=1e-3)


@pytest.mark.parametrize(
    "args,name",
    [
        (["--size", "0"], "size"),
        (["--size", "-2"], "size"),
        (["--size", "nan"], "size"),
        (["--size", "inf"], "size"),
        (["--size-y", "0"], "size_y"),
        (["--size-y", "nan"], "size_y"),
        (["--size-z", "4"], "size_z"),
        (["--dim", "3", "--size-z", "-1"], "size_z"),
        (["--cells", "0"], "cells"),
        (["--cells", "8,0"], "cells"),
        (["--cells", "2.5"], "cells"),
        (["--cells", "4,4,4"], "cells"),
        (["--cells", "10000,10000"], "cells"),
        (["--dt", "0"], "dt"),
        (["--dt", "-0.1"], "dt"),
        (["--dt", "nan"], "dt"),
        (["--dt", "inf"], "dt"),
        (["--lags", "0"], "lags"),
        (["--fields-every", "0"], "fields_every"),
        (["--transient", "5", "--time", "5"], "transient"),
        (["--particles", "1"], "particles"),
        (["--alpha", "1.5"], "alpha"),
        (["--omega0", "0.2"], "omega0"),  # alpha = 1: no steady state with streaming
        (["--omega0", "0.2", "--free-cooling"], "free-cooling"),
    ],
)
def test_box_bad_input_is_one_line_exit_2_and_no_file(tmp_path, args, name):
    path = tmp_path / "out.json"
    alpha = [] if "--alpha" in args else ["--alpha", "1"]
    code, out, err = _main(["box", *alpha, "--size", "4", "--particles", "50", *args, "--json", str(path), "--quiet"])
    assert code == 2 and err.count("\n") == 1 and name in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("json_arg", [[], ["--json", "-"]])
def test_box_fields_need_a_json_file(tmp_path, json_arg):
    code, out, err = _main(
        ["box", "--alpha", "1", "--size", "4", "--particles", "20", "--time", "1", "--fields-every", "1", *json_arg]
    )
    assert code == 2 and err.count("\n") == 1 and "fields_every" in err and "--json PATH" in err


@pytest.mark.parametrize(
    "flags",
    [
        # two particles in 10^4 cells, one replica (the jackknife errors are null)
        ["--alpha", "1", "--size", "10", "--cells", "100,100", "--particles", "2", "--replicas", "1"],
        # one cell, alpha = 0 (the steady representation of the sticky gas)
        ["--alpha", "0", "--size", "2", "--cells", "1", "--particles", "40", "--replicas", "2"],
    ],
)
def test_box_extreme_input_ends_with_strict_json(tmp_path, flags):
    path = tmp_path / "out.json"
    code, out, err = _main(["box", *flags, "--time", "3", "--lags", "4", "--json", str(path), "--quiet"])
    assert code == 0 and "Traceback" not in err, err
    data = _strict(path.read_text())
    conforms(data, "box")
    assert data["particles"] == int(flags[flags.index("--particles") + 1])
    coarse = ("the error laws predict", "collide again and again")  # a wide cell, or few per cell
    assert any(c in w for w in data["warnings"] for c in coarse)


def test_box_free_cooling_in_3d(tmp_path):
    """--free-cooling in d = 3 with its own z side: no streaming, the gas cools, the fields of d = 3 (the curl)."""
    path = tmp_path / "cool.json"
    flags = ["--alpha", "0.8", "--free-cooling", "--dim", "3", "--size", "2", "--size-z", "1", "--cells", "6"]
    flags += ["--particles", "300", "--replicas", "2", "--time", "4", "--lags", "4", "--fields-every", "2"]
    code, out, err = _main(["box", *flags, "--json", str(path), "--quiet"])
    assert code == 0, err
    data = _strict(path.read_text())
    conforms(data, "box")
    assert data["free_cooling"] and data["omega0"] == 0 and "free cooling" in out
    assert all(m["eta_star"] is None and m["kappa_star"] is None for m in data["modes"])  # not simple decays
    assert any(w.startswith("alpha < 1: the modes of the cooling gas") for w in data["warnings"])
    assert data["sides"] == [2.0, 2.0, 1.0] and data["cells"] == [6, 6, 3]
    assert data["temperature_final"] < data["temperature"] < 0.5
    disc = data["discretisation"]  # dt / tau_c falls as sqrt(T): the cooling gas collides ever more rarely
    assert disc["dt_over_tau_final"] / disc["dt_over_tau"] == pytest.approx(
        math.sqrt(data["temperature_final"] / data["temperature"])
    )
    fields = np.load(tmp_path / "cool.fields.npz")
    assert fields["vorticity"].shape == (2, 2, 3, 6, 6, 3) and fields["velocity"].shape == (2, 2, 3, 6, 6, 3)


def test_cells_of_fills_the_axes_left_out_with_cells_no_longer():
    assert box_command.cells_of("10", (5.0, 2.0)) == (10, 4)
    assert box_command.cells_of("10", (5.0, 2.1)) == (10, 5)  # 2.1 / 0.5 = 4.2: five cells, not four longer ones
    assert box_command.cells_of("4,3", (4.0, 3.0, 6.0)) == (4, 3, 6)
    assert box_command.cells_of(None, (4.0, 3.0)) is None


# host-side analysis


def test_cell_labels_are_the_engines_cells():
    """float32 positions at and beside every cell boundary, and just below L (where r n / L rounds to n for these
    sides): the labels of the engine's ``cells.cell_index``."""
    rng = np.random.default_rng(1)
    sides, grid = (0.3, 1.1), (7, 19)
    r = (rng.random((4000, 2)) * sides).astype(np.float32)
    edges = [np.float32(j * sides[0] / grid[0]) for j in range(grid[0] + 1)]
    near = np.array([np.nextafter(e, np.float32(t)) for e in edges for t in (-1, 1)] + edges, np.float32)
    near = near[(near >= 0) & (near < np.float32(sides[0]))]
    r[: near.size, 0] = near
    r[-2:] = np.nextafter(np.float32(sides), np.float32(0))  # r n / L rounds to n: the last cell
    engine = np.asarray(cells.cell_index(jnp.asarray(r), sides, grid))
    assert np.array_equal(box_fields.cell_labels(r, sides, grid), engine)


def test_cell_fields_of_a_known_flow():
    """Particles at the cell centres with the flow u = (sin(q y), sin(k x)) plus +-w along x in pairs: the density,
    the flow, the temperature w^2 / d and the vorticity of the central differences, k cos(k x) sin(k dx) / (k dx)
    - q cos(q y) sin(q dy) / (q dy)."""
    n_x, n_y, side_x, side_y = 16, 8, 8.0, 4.0
    dx, dy = side_x / n_x, side_y / n_y
    cx, cy = np.meshgrid((np.arange(n_x) + 0.5) * dx, (np.arange(n_y) + 0.5) * dy, indexing="ij")
    centres = np.stack([cx.ravel(), cy.ravel()], axis=1)
    k, q, w = 2 * math.pi / side_x, 2 * math.pi / side_y, 0.3
    flow = np.stack([np.sin(q * centres[:, 1]), np.sin(k * centres[:, 0])], axis=1)
    r = np.concatenate([centres, centres])[None]
    v = np.concatenate([flow + [w, 0], flow - [w, 0]])[None]
    f = box_fields.cell_fields(r, v, (side_x, side_y), (n_x, n_y))
    assert np.allclose(f.density, 1.0)
    assert np.allclose(f.velocity[0, 1], np.sin(k * cx)) and np.allclose(f.velocity[0, 0], np.sin(q * cy))
    assert np.allclose(f.temperature, w * w / 2)
    curl = np.cos(k * cx) * math.sin(k * dx) / dx - np.cos(q * cy) * math.sin(q * dy) / dy
    assert np.allclose(f.vorticity[0], curl)


def test_cell_fields_curl_in_3d():
    """d = 3: the flow u = (sin(k z), 0, sin(k y)) on a grid of cell centres has the curl (k cos(k y), k cos(k z), 0)
    of the central differences (k -> sin(k h) / h)."""
    n, side = 8, 4.0
    h, k = side / n, 2 * math.pi / side
    c = (np.arange(n) + 0.5) * h
    x, y, z = (a.ravel() for a in np.meshgrid(c, c, c, indexing="ij"))
    r = np.stack([x, y, z], axis=1)[None]
    v = np.stack([np.sin(k * z), 0 * x, np.sin(k * y)], axis=1)[None]
    f = box_fields.cell_fields(r, v, (side,) * 3, (n,) * 3)
    g = math.sin(k * h) / h
    _, cy, cz = np.meshgrid(c, c, c, indexing="ij")
    assert np.allclose(f.vorticity[0, 0], g * np.cos(k * cy))
    assert np.allclose(f.vorticity[0, 1], g * np.cos(k * cz))
    assert np.allclose(f.vorticity[0, 2], 0)


def test_cell_fields_of_empty_cells_are_nan_and_curl_in_3d():
    r = np.array([[[0.1, 0.1, 0.1], [0.2, 0.2, 0.2]]])
    v = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    f = box_fields.cell_fields(r, v, (1.0, 1.0, 1.0), (3, 3, 3))
    assert f.vorticity.shape == (1, 3, 3, 3, 3)
    assert f.density[0, 0, 0, 0] == 27 and np.all(np.isnan(f.velocity[0, :, 1, 1, 1]))
    assert np.allclose(f.velocity[0, :, 0, 0, 0], [0.5, 0.5, 0]) and f.temperature[0, 0, 0, 0] == pytest.approx(1 / 6)


def test_cell_statistics_of_uniform_positions():
    """Uniform positions: the variance and the empty fraction within 4 standard errors of the multinomial values
    (the standard errors from the same numbers of independent cells)."""
    rng = np.random.default_rng(2)
    r = rng.random((40, 500, 2)) * (5.0, 2.0)
    s = box_fields.cell_statistics(r, (5.0, 2.0), (25, 10))
    cells_total, mean = 40 * 250, 2.0
    assert s.mean == mean and s.cells == 250
    # Poisson(2): var of a cell's count^2 deviation is 2 + 2 mean^2 = 10; of the empty indicator p(1-p)
    assert abs(s.variance - s.uniform_variance) < 4 * math.sqrt((mean + 2 * mean**2) / cells_total)
    p = s.uniform_empty_fraction
    assert abs(s.empty_fraction - p) < 4 * math.sqrt(p * (1 - p) / cells_total)


def test_normalised_errors_are_the_scatter_of_the_estimate():
    """The jackknife error of C(t)/C(0) against the scatter of the estimate over 2000 independent sets of 8
    replicas: equal within 10% (the relative error of a standard deviation from 2000 samples is 1.6%)."""
    rng = np.random.default_rng(3)
    lags = np.arange(6)
    truth = np.exp(-lags / 3)
    sets = truth * (1 + 0.2 * rng.standard_normal((2000, 8, 1))) + 0.05 * rng.standard_normal((2000, 8, 6))
    results = [box_fields.normalised(s) for s in sets]
    values = np.array([v for v, _ in results])
    errors = np.array([e for _, e in results])
    assert np.allclose(values[:, 0], 1) and np.all(errors[:, 0] == 0)
    # with C(0) the same in every replica the ratio is a mean, whose jackknife error is its standard error
    same = np.concatenate([np.full((8, 1), 2.0), sets[0][:, 1:]], axis=1)
    assert np.allclose(box_fields.normalised(same)[1], np.std(same / 2, axis=0, ddof=1) / math.sqrt(8))
    assert np.allclose(np.mean(errors[:, 1:], axis=0) / np.std(values[:, 1:], axis=0), 1, atol=0.1)
    assert np.all(np.isnan(box_fields.normalised(sets[0][:1])[1]))


def _ideal_correlations(rng, replicas: int, n: int, t: float, sides) -> ModeCorrelations:
    """The lag-0 correlations of the modes (``jaxdsmc.modes``) of ideal-gas samples, computed here with NumPy."""
    d = len(sides)
    values = np.zeros((replicas, 1, d, d + 2, d + 2), complex)
    for r in range(replicas):
        acc = 0
        for _ in range(20):
            pos = rng.random((n, d)) * sides
            vel = rng.standard_normal((n, d)) * math.sqrt(t)
            f = np.concatenate([np.ones((n, 1)), vel, (vel**2).sum(1, keepdims=True) / 2], axis=1)
            phase = np.exp(-2j * math.pi * pos / np.asarray(sides))  # (n, d)
            amp = np.einsum("na,nm->am", phase, f)  # (d, m)
            acc = acc + amp[:, :, None] * amp[:, None, :].conj()
        values[r, 0] = acc / 20
    return ModeCorrelations(values=values, lag_times=np.zeros(1), pairs=np.full((replicas, 1), 20.0))


def test_structure_factors_of_an_ideal_gas_are_the_ideal_values():
    """Uniform positions and Maxwellian velocities at T: C_mm(k,0)/N of the density, the momenta, the energy and
    the heat mode q = e - (d+2)/2 T rho within 4 standard errors of 1, T, T, d(d+2)T^2/4 and (d+2)T^2/2."""
    rng = np.random.default_rng(4)
    t, n, sides = 0.7, 400, (5.0, 3.0)
    corr = _ideal_correlations(rng, 16, n, t, sides)
    modes, _ = box_fields.axis_modes(corr, sides, 2, n, np.full(16, t), t, elastic=False)
    for m in modes:
        for name, ideal in m.structure_factors_ideal.items():
            s = m.structure_factors[name]
            assert abs(s.value - ideal) < 4 * s.err, (m.axis, name, s, ideal)


def test_coarse_discretisation_warns():
    def disc(cell, dt, ppc):
        error = {"eta": 0.25, "kappa": 0.125}
        return Discretisation(
            cell_over_lambda=cell, dt_over_tau=dt, dt_over_tau_final=dt, particles_per_cell=ppc, predicted_error=error
        )

    assert box_fields.coarse_warnings(disc([0.3, 0.9], 0.5, 10.0)) == []
    said = box_fields.coarse_warnings(disc([1.5, 0.3], 1.2, 2.0))
    assert len(said) == 3
    assert "along x (1.5 lambda)" in said[0] and "1.2 mean free times" in said[1] and "2 particles" in said[2]
    assert all("the error laws predict +25.00% in eta, +12.50% in kappa" in w for w in said[:2])
    assert "collide again and again" in said[2]  # a bias the error laws do not include
