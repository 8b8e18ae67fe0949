"""The curated mutants of tests/mutants.py still apply: each one's text occurs once in its file and the
tests it names exist (a refactoring that moved the code would otherwise leave the mutation test checking
nothing). Running them is the script's job (docs/testing.md, "Mutation testing")."""

import importlib.util
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("mutants", os.path.join(ROOT, "tests", "mutants.py"))
mutants = importlib.util.module_from_spec(_spec)
sys.modules["mutants"] = mutants  # (its dataclasses look their module up there)
_spec.loader.exec_module(mutants)


@pytest.mark.parametrize("mutant", mutants.MUTANTS, ids=lambda m: m.name)
def test_mutant_applies_and_names_existing_tests(mutant):
    with open(os.path.join(ROOT, mutant.file)) as fh:
        assert fh.read().count(mutant.old) == 1, mutant.name
    for test in mutant.tests:
        path, _, name = test.partition("::")
        with open(os.path.join(ROOT, path)) as fh:
            assert not name or f"def {name}(" in fh.read(), test
