"""The command line of the restitution laws and the sensitivities (bad input: one line, exit 2, no file)."""

import json

import numpy as np
import pytest

from jaxdsmc import cli


def test_cool_with_the_exponential_law(tmp_path, capsys):
    path = tmp_path / "c.json"
    args = ["cool", "--alpha", "0.5", "--law", "exponential", "--g-c", "0.8", "--particles", "300"]
    assert cli.main([*args, "--replicas", "2", "--time", "5", "--quiet", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "law=exponential (alpha_inf=0.5, g_c=0.8)" in out and "no Haff law" in out
    data = json.loads(path.read_text())
    assert data["law"] == "exponential" and data["g_c"] == 0.8 and data["zeta0"] is None
    assert data["temperature"][-1] < data["temperature"][0]


@pytest.mark.parametrize(
    "args,name",
    [
        (["steady", "--law", "exponential", "--g-c", "1"], "no steady representation"),
        (["viscosity", "--law", "exponential", "--g-c", "1"], "no steady representation"),
        (["cool", "--law", "exponential"], "g_c"),
        (["cool", "--law", "exponential", "--g-c", "0"], "g_c"),
        (["cool", "--law", "exponential", "--g-c", "inf"], "g_c"),
        (["cool", "--g-c", "1"], "g_c"),
        (["cool", "--law", "viscoelastic"], "law"),
        (["cool", "--sensitivity", "--replicas", "1"], "replicas"),
        (["steady", "--sensitivity", "--time", "20"], "time"),
        (["steady", "--sensitivity", "--omega0", "0"], "omega0"),
    ],
)
def test_bad_law_input(tmp_path, capsys, args, name):
    path = tmp_path / "out.json"
    assert cli.main([*args, "--alpha", "0.5", "--json", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err and "Traceback" not in err
    assert not path.exists()


def test_steady_sensitivity_json(tmp_path, capsys):
    """steady --sensitivity: the derivatives of T_st, zeta0, a2 w.r.t. alpha and omega0 in the JSON and the
    report; the exact identity omega0 dT_st/domega0 = 2 T_st holds within 4 standard errors."""
    path = tmp_path / "s.json"
    args = ["steady", "--alpha", "0.6", "--particles", "64", "--replicas", "8", "--time", "150", "--sensitivity"]
    assert cli.main([*args, "--quiet", "--json", str(path)]) == 0
    assert "dtemperature/domega0" in capsys.readouterr().out
    data = json.loads(path.read_text())
    s = data["sensitivity"]
    assert {k: set(s[k]) for k in ("temperature", "zeta0", "a2")} == {
        k: {"alpha", "omega0"} for k in ("temperature", "zeta0", "a2")
    }
    d = s["temperature"]["omega0"]
    ratio, err = data["omega0"] * d["value"] / data["temperature"], data["omega0"] * d["err"] / data["temperature"]
    assert abs(ratio - 2) < 4 * err and err < 0.1, (ratio, err)


def test_cool_sensitivity_json(tmp_path, capsys):
    """cool --sensitivity: dT(t)/dalpha on the trace grid (0 at t = 0, where T(0) is fixed; positive after,
    a more elastic gas cools less), and dzeta0/dalpha, da2/dalpha."""
    path = tmp_path / "c.json"
    args = ["cool", "--alpha", "0.6", "--particles", "100", "--replicas", "32", "--time", "1", "--sensitivity"]
    assert cli.main([*args, "--quiet", "--json", str(path)]) == 0
    assert "dT(t)/dalpha" in capsys.readouterr().out
    data = json.loads(path.read_text())
    s = data["sensitivity"]
    assert set(s["zeta0"]) == set(s["a2"]) == {"alpha"}
    trace = s["temperature_trace"]["alpha"]
    assert np.allclose(trace["times"], data["times"], rtol=1e-12) and trace["value"][0] == 0.0
    i = len(trace["times"]) // 2
    assert trace["value"][i] > 4 * trace["err"][i]
