import os

import numpy as np

import jaxdsmc

# no persistent compilation cache for the suite (and the commands it starts): parallel test processes would
# write the same entries, and a test would load what another compiled; tests/test_cli.py tests the cache
os.environ.setdefault("JAXDSMC_CACHE", "off")
jaxdsmc.configure()  # before any test imports JAX: one XLA device per core, float64


def chi2_uniform_ok(counts, expected, z_max=4.5):
    """Each bin's count within z_max standard errors of its Poisson expectation, and the total chi^2
    within 5 standard deviations of its mean (the number of bins)."""
    counts = np.asarray(counts, float)
    expected = np.broadcast_to(np.asarray(expected, float), counts.shape)
    z = (counts - expected) / np.sqrt(expected)
    chi2 = float(np.sum(z**2))
    k = counts.size
    return bool(np.all(np.abs(z) < z_max) and abs(chi2 - k) < 5 * np.sqrt(2 * k)), z, chi2


def conforms(data, name: str) -> None:
    """``data`` (a command's JSON) is valid under the command's JSON Schema stored in docs/schema/ (jsonschema),
    and that stored schema is the one the typed results declare (``jaxdsmc.results.schema``)."""
    import json
    import os

    import jsonschema

    from jaxdsmc import results

    stored = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "schema", f"{name}.json")
    with open(stored) as fh:
        schema = json.load(fh)
    assert schema == results.schema(name), f"docs/schema/{name}.json is stale: python -m jaxdsmc.results docs/schema"
    jsonschema.validate(data, schema)


def interrupt_after(monkeypatch, calls: int, error=KeyboardInterrupt):
    """Make the compiled chunk raise ``error`` at its ``calls``-th call: KeyboardInterrupt is what Ctrl-C
    does; another error ends the run without its final save, as a kill does."""
    from jaxdsmc import runner

    original = runner._chunk_fn
    count = []

    def patched(*key):
        fn = original(*key)

        def chunk(*args):
            count.append(1)
            if len(count) == calls:
                raise error
            return fn(*args)

        return chunk

    monkeypatch.setattr(runner, "_chunk_fn", patched)


def run_cli(args: list[str]) -> tuple[int, str, str]:
    """``jaxdsmc ARGS`` in this process: the exit code (argparse's SystemExit included) and what it printed to
    stdout and stderr."""
    import contextlib
    import io

    from jaxdsmc import cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(args)
        except SystemExit as exc:  # argparse's errors (one line too: cli._Parser)
            code = exc.code
    return code, out.getvalue(), err.getvalue()
