"""The typed results (jaxdsmc.results): construction checks keys and types, the JSON Schemas derived from the
declarations accept what the results write and reject what they cannot, the CSV columns keep their order."""

import dataclasses
import json
import math
import typing

import jsonschema
import pytest

from jaxdsmc import _io, _schema, results


def _sample(hint):
    """A value of the type ``hint`` (the first non-null member of a union)."""
    if _schema._is_union(hint):
        return _sample(next(h for h in typing.get_args(hint) if h is not type(None)))
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is list:
        return [_sample(args[0]), _sample(args[0])]
    if origin is dict:
        return {"alpha": _sample(args[1])}
    if isinstance(hint, type) and issubclass(hint, _schema.Result):
        return hint.build({f.name: _sample(h) for f, h in _fields(hint)})
    return {float: 0.25, int: 3, str: "x", bool: True, typing.Any: "any"}[hint]


def _fields(cls):
    hints = typing.get_type_hints(cls)
    return [(f, hints[f.name]) for f in dataclasses.fields(cls)]


@pytest.mark.parametrize("name", list(results.SCHEMAS))
def test_schema_accepts_a_result_and_rejects_a_changed_one(name):
    cls, listed = results.SCHEMAS[name]
    r = _sample(cls)
    data = _io.stamped(_io.to_strict(r))
    schema = results.schema(name)
    wrap = (lambda d: [d]) if listed else (lambda d: d)  # noqa: E731
    jsonschema.validate(wrap(data), schema)
    # the first key of a plain type, given a value of another (a number as a string, a string as a number)
    name, hint = next((f.name, h) for f, h in _fields(cls) if h in (float, int, str, bool))
    for broken in (
        {k: v for k, v in data.items() if k != "warnings"} if "warnings" in data else {**data, "law": None},
        {**data, "eta_star_typo": 1.0},
        {**data, name: 1.0 if hint is str else "1.0"},
        {**data, "schema_version": _io.SCHEMA_VERSION - 1},
    ):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(wrap(broken), schema)


def test_construction_names_a_missing_an_unknown_or_a_mistyped_key():
    data = _sample(results.ViscosityResult).to_data()
    with pytest.raises(TypeError, match=r"missing keys \['eta_star'\]"):
        results.ViscosityResult.build({k: v for k, v in data.items() if k != "eta_star"})
    with pytest.raises(TypeError, match=r"unknown keys \['eta_star_typo'\]"):
        results.ViscosityResult.build({**data, "eta_star_typo": 1.0})
    with pytest.raises(TypeError, match="ViscosityResult.eta_star: .* none of"):
        results.ViscosityResult.build({**data, "eta_star": "1.0"})
    with pytest.raises(TypeError, match=r"Distribution.chi\[1\]"):
        results.ViscosityResult.build({**data, "distribution": {**data["distribution"], "chi": [1.0, "x"]}})
    with pytest.raises(TypeError, match="ViscosityResult.particles: expected int, got bool"):
        results.ViscosityResult.build({**data, "particles": True})


def test_a_result_reads_as_the_mapping_of_its_json_keys():
    r = _sample(results.TransportResult)
    assert r["kappa_star"] == r.kappa_star == 0.25 and r["distribution"]["c"] == r.distribution.c
    assert list(r) == [f.name for f in dataclasses.fields(r)] and r == r.to_data()
    assert json.loads(json.dumps(_io.to_strict(r))) == r.to_data()
    with pytest.raises(KeyError):
        r["kappa"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.eta_star = 1.0
    assert r.replace(eta_star=None).eta_star is None
    with pytest.raises(TypeError, match="eta_star"):
        r.replace(eta_star="x")


def test_values_that_are_not_finite_are_null_in_the_result_with_one_warning():
    """A result is built as its JSON reads (one conversion): a value that is not finite is null in the library's
    result too, and its warning is there, not only in the command's file (a NaN tail rate at alpha = 0.6 was
    null with a warning in reproduce's JSON and NaN without one in the library's result: issue 35)."""
    data = _sample(results.ViscosityResult).to_data()
    data["distribution"]["tail_rate"] = math.nan
    r = results.ViscosityResult.build({**data, "eta_star": math.inf, "warnings": ["w"]})
    assert r.distribution.tail_rate is None and r.eta_star is None
    assert r.warnings == ["w", "2 values that could not be measured are null: eta_star, distribution.tail_rate"]
    assert _io.to_strict(r) == r.to_data() and json.loads(_io.dumps(r)) == r.to_data()
    again = r.replace(a2=1.0)  # the note stays, once; a new value that is not finite adds its own
    assert again.warnings == r.warnings and again.replace(a2=math.nan).warnings[2:] == [
        "1 values that could not be measured are null: a2"
    ]


def test_unmeasured_nulls_every_measured_key_and_nothing_else():
    null = results.TransportResult.unmeasured()
    assert {"eta_star", "eta_star_err", "kappa_star", "g_kappa", "distribution", "j_prime"} <= set(null)
    assert not {"alpha", "eta_star_sonine", "kappa_star_sonine", "origins", "warnings"} & set(null)
    assert set(null) > set(results.ViscosityResult.unmeasured()) and set(null.values()) == {None}


def test_csv_columns_keep_their_published_order():
    """The reproduce CSV columns (a script reading them by position keeps working): those of schema 2."""
    shear = (
        "alpha omega0 v0 v0_err zeta0 zeta0_err a2 a2_err j_prime_0 j_prime_0_err j1_0 j1_0_err j2_0 j2_0_err "
        "lambda_eta lambda_eta_err eta_star eta_star_err eta_star_fit eta_star_fit_err eta_star_sonine "
        "eta_star_modified_sonine"
    ).split()
    heat = [
        f"{k}{e}"
        for k in ("kappa_star", "kappa_star_fit", "mu_star", "mu_star_fit", "lambda_kappa")
        + ("kappa_star_fit_minus_direct", "mu_star_fit_minus_direct")
        + ("g_kappa_self_0", "g_kappa_self_0_deviation", "g_mu_self_0", "g_mu_self_0_deviation")
        for e in ("", "_err")
    ] + ["kappa_star_sonine", "kappa_star_modified_sonine", "mu_star_sonine", "mu_star_modified_sonine"]
    end = ["time", "interrupted"]  # added after the published columns: a partial run's rows say so
    assert list(results.ViscosityResult.csv_columns()) == shear + end
    assert list(results.TransportResult.csv_columns()) == shear + heat + end


def test_stored_schemas_are_the_declared_ones():
    """docs/schema/ is written from the declarations (python -m jaxdsmc.results docs/schema): a field changed
    without rewriting them fails here."""
    import os

    folder = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "schema")
    assert sorted(os.listdir(folder)) == sorted(f"{n}.json" for n in results.SCHEMAS)
    for name in results.SCHEMAS:
        with open(os.path.join(folder, f"{name}.json")) as fh:
            assert json.load(fh) == results.schema(name), name


def test_a_union_of_results_builds_the_member_that_fits():
    """A transverse slab's waves are fitted waves or failed ones (box_modes.json of reproduce --box): each mapping
    is built as the member of the union whose keys it has, and written back unchanged; one that fits neither is a
    TypeError naming both, and the schema refuses it."""
    row = _sample(results.TransverseRow).to_data()
    failed = {"harmonic": 2, "k": 0.5, "error": "noise swamps it"}
    r = results.TransverseRow.build({**row, "waves": [row["waves"][0], failed]})
    assert [type(w) for w in r.waves] == [results.TransverseWave, results.FailedWave]
    assert r.to_data()["waves"][1] == failed
    schema = results.schema("box_modes")
    jsonschema.validate(_io.stamped({"machine": "x", "rows": [r.to_data()]}), schema)
    neither = {"harmonic": 2, "k": 0.5}
    with pytest.raises(TypeError, match=r"TransverseWave: missing keys .*; or FailedWave: missing keys \['error'\]"):
        results.TransverseRow.build({**row, "waves": [neither]})
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_io.stamped({"machine": "x", "rows": [{**row, "waves": [neither]}]}), schema)


def test_the_slab_settings_compare_by_all_their_fields():
    """SlabSettings and ClusterSettings are results and stay the plain frozen dataclasses they were: equal (and of
    one hash) when their fields are, a slab's settings (its set's and its own length) different when its length is."""
    assert results.SlabSettings(alpha=0.8) == results.SlabSettings() != results.SlabSettings(alpha=0.7)
    assert hash(results.ClusterSettings()) == hash(results.ClusterSettings(size=20.0))
    slab = {"length": 5.0, "harmonics": [1], "particles": 10}
    assert results.TransverseSlab(**slab) == results.TransverseSlab(**slab)
    assert results.TransverseSlab(**slab) != results.TransverseSlab(**{**slab, "length": 6.0})
