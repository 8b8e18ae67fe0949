"""The notebooks run end to end (their own small sizes). In the slow suite (`pytest -m slow`): together they
take about three minutes, and what they compute is tested in the default suite."""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def _execute(name, tmp_path) -> str:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not cell.get("outputs") for cell in nb.cells if cell.cell_type == "code"), "stored with outputs"
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)


@pytest.mark.slow
@pytest.mark.parametrize("name,expect", [("viscosity", ("eta*=", "J1(0)")), ("transport", ("kappa*=", "mu*="))])
def test_notebook_executes(tmp_path, name, expect):
    text = _execute(f"{name}.ipynb", tmp_path)
    assert all(e in text for e in expect)


@pytest.mark.slow
def test_shear_notebook_executes(tmp_path):
    text = _execute("shear.ipynb", tmp_path)
    assert "energy balance" in text and "response eta*=" in text and "Green-Kubo J' eta*=" in text
    assert (tmp_path / "shear_routes.png").stat().st_size > 10_000
    # the heat-flux routes: kappa'* measured by each (a null one stops the notebook: None has no :.3f)
    routes = "force response|Green-Kubo, natural origins|Green-Kubo, decorrelated"
    kappa = re.findall(rf"^({routes}): kappa'\*=\d", text, re.M)
    assert len(kappa) == 3, text


@pytest.mark.slow
def test_calibrate_notebook_executes(tmp_path):
    text = _execute("calibrate.ipynb", tmp_path)
    z = [float(v) for v in re.findall(r"^(?:alpha_inf|g_c): .*z = ([+-]\d+\.\d+)\)$", text, re.M)]
    assert len(z) == 2 and max(map(abs, z)) < 3, text  # both parameters recovered within 3 error bars
    assert re.search(r"^chi2 = .*, p = \d", text, re.M), text
    assert (tmp_path / "calibrate.png").stat().st_size > 10_000


@pytest.mark.slow
def test_box_notebook_executes(tmp_path):
    """What the box notebook's markdown says of its output: the collision rate is beta <|g|> and the fitted eta*
    the Chapman-Enskog one, each within 3 of its errors, and the cooling gas's shear flow has grown far above
    the homogeneous gas's noise level 2 / sqrt(N) by the last snapshot."""
    text = _execute("box.ipynb", tmp_path)
    ratio, err = (float(v) for v in re.search(r"ratio (\d+\.\d+) \+- (\d+\.\d+)$", text, re.M).groups())
    assert abs(ratio - 1) < 3 * err, text
    eta, eta_err = (float(v) for v in re.search(r"eta\*=(\d+\.\d+) \+- (\d+\.\d+)", text).groups())
    assert abs(eta - 1.021971) < 3 * eta_err, text
    flows = re.findall(r"along x (\d+\.\d+), along y (\d+\.\d+) \(2 / sqrt\(N\) = (\d+\.\d+)\)$", text, re.M)
    assert len(flows) == 2, text
    *last, noise = (float(v) for v in flows[-1])
    assert max(last) > 10 * noise, text
    for name in ("box_fields", "box_modes", "box_cooling"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
