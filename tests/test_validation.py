import pytest

import jaxdsmc as jd


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"dim": 4}, "dim"),
        ({"particles": 1}, "particles"),
        ({"particles": 10.5}, "particles"),
        ({"replicas": 0}, "replicas"),
        ({"dtype": "float16"}, "dtype"),
        ({"particles": 10, "pairs": 6}, "pairs"),
        ({"steps_per_fold": 0}, "steps_per_fold"),
        ({"particles": 100, "pairs": 5, "steps_per_fold": 321}, r"steps_per_fold must be an integer in \[1, 320\]"),
    ],
)
def test_scene_rejects_bad_structure(kwargs, name):
    with pytest.raises(ValueError, match=name):
        jd.Scene(**kwargs)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"alpha": 1.5}, r"alpha must be in \[0, 1\]"),
        ({"alpha": -0.2}, r"alpha must be in \[0, 1\]"),
        ({"alpha": "x"}, "alpha must be a number"),
        ({"alpha": 0.5, "omega0": -1.0}, r"omega0 must be in \[0, inf\)"),
        ({"alpha": [0.5, 2.0]}, "alpha"),
    ],
)
def test_params_reject_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        jd.Params(**kwargs)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"time": 0.0}, "time"),
        ({"time": "a"}, "time"),
        ({"time": 1.0, "seed": -1}, "seed"),
        ({"time": 1.0, "temperature": 0.0}, "temperature"),
    ],
)
def test_simulate_rejects_bad_settings(kwargs, name):
    with pytest.raises(ValueError, match=name):
        jd.simulate(jd.Scene(particles=10), jd.Params(alpha=0.5), progress=False, **kwargs)
