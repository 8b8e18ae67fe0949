"""Strict, atomic output files."""

import json
import math
import os

import numpy as np
import pytest

from jaxdsmc import _io


def test_strict_json_nulls_non_finite_and_says_where(tmp_path):
    nulled = []
    path = tmp_path / "r.json"
    _io.write_json(path, {"a": np.float64(1.5), "b": [1.0, math.nan], "c": {"d": np.array([np.inf, 2])}}, nulled)
    text = path.read_text()
    assert json.loads(text) == {"a": 1.5, "b": [1.0, None], "c": {"d": [None, 2.0]}}
    assert "NaN" not in text and "Infinity" not in text
    assert nulled == ["b[1]", "c.d[0]"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.json"
    path.write_text("old")

    def failing(tmp):
        with open(tmp, "w") as fh:
            fh.write("partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        _io.write_with(path, failing)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]
