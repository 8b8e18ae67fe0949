"""The command line of the restitution laws and the sensitivities (bad input: one line, exit 2, no file)."""

import json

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
    ],
)
def test_bad_law_input(tmp_path, capsys, args, name):
    path = tmp_path / "out.json"
    assert cli.main([*args, "--alpha", "0.5", "--json", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err and "Traceback" not in err
    assert not path.exists()
