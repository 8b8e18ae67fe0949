"""The command line: results, JSON keys, and bad input (one line on stderr, exit 2, no file)."""

import argparse
import json
import re
import subprocess
import sys
import warnings
from collections import Counter

import pytest
from conftest import conforms, interrupt_after

import jaxdsmc
from jaxdsmc import _io, cli
from jaxdsmc.commands._common import strict
from jaxdsmc.results import ViscosityResult

#: Keys of a result that differ between two runs of the same settings (times, versions).
TIMING = {"wall_time_s", "compile_time_s", "collisions_per_s", "convergence", "schema_version", "jaxdsmc_version"}


def _run(*args):
    return subprocess.run([sys.executable, "-m", "jaxdsmc.cli", *args], capture_output=True, text=True, timeout=300)


COOL_KEYS = {
    "alpha",
    "dim",
    "particles",
    "replicas",
    "seed",
    "times",
    "temperature",
    "temperature_err",
    "zeta0",
    "zeta0_err",
    "a2",
    "a2_err",
    "wall_time_s",
}
STEADY_KEYS = {
    "alpha",
    "dim",
    "particles",
    "replicas",
    "seed",
    "omega0",
    "temperature",
    "temperature_err",
    "v0",
    "zeta0",
    "zeta0_err",
    "a2",
    "a2_err",
    "collisions_per_particle",
    "max_com_speed",
    "gmax_violations",
    "wall_time_s",
}


@pytest.mark.parametrize("command,keys", [("cool", COOL_KEYS), ("steady", STEADY_KEYS)])
def test_commands_write_json(tmp_path, command, keys):
    path = tmp_path / "out.json"
    args = [
        command,
        "--alpha",
        "0.8",
        "--particles",
        "400",
        "--replicas",
        "2",
        "--time",
        "20",
        "--json",
        str(path),
    ]
    proc = _run(*args, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert f"jaxdsmc {command}" in proc.stdout and "zeta0" in proc.stdout
    data = json.loads(path.read_text())
    assert keys <= set(data)
    assert (data["schema_version"], data["jaxdsmc_version"]) == (_io.SCHEMA_VERSION, jaxdsmc.__version__)
    assert data["particles"] == 400 and data["replicas"] == 2 and data["alpha"] == 0.8
    assert data["steps_per_fold"] == 20  # the engine's fold interval, N / K (K = N / 20)
    conforms(data, command)


@pytest.mark.parametrize(
    "args,name",
    [
        (["--alpha", "1.5"], "alpha"),
        (["--alpha", "-0.1"], "alpha"),
        (["--alpha", "abc"], "alpha"),
        (["--alpha", "0.5", "--dim", "4"], "dim"),
        (["--alpha", "0.5", "--particles", "1"], "particles"),
        (["--alpha", "0.5", "--particles", "2.5"], "particles"),
        (["--alpha", "0.5", "--replicas", "0"], "replicas"),
        (["--alpha", "0.5", "--time", "0"], "time"),
        (["--alpha", "0.5", "--time", "-3"], "time"),
        (["--alpha", "0.5", "--dtype", "float16"], "dtype"),
        (["--alpha", "0.5", "--omega0", "-1"], "omega0"),
        (["--alpha", "0.5", "--pairs", "0"], "pairs"),
        (["--alpha", "0.5", "--steps-per-fold", "0"], "steps_per_fold"),
        (["--alpha", "0.5", "--steps-per-fold", "2.5"], "steps_per_fold"),
        (["--alpha", "0.5", "--steps-per-fold", "99999999999"], "steps_per_fold"),
        (["--alpha", "nan"], "alpha"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_file(tmp_path, capsys, args, name):
    path = tmp_path / "out.json"
    code = cli.main(["steady", *args, "--json", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and name in err and "Traceback" not in err
    assert not path.exists()


def test_version_and_help(capsys):
    """--version prints the package's version; every command's help says its defaults in words (no "see above"
    with nothing above, no Python dict for --quick), says what - means for --json, and every --target-error help
    is a whole sentence with its range."""
    with pytest.raises(SystemExit) as end:
        cli.main(["--version"])
    assert end.value.code == 0 and capsys.readouterr().out == f"jaxdsmc {jaxdsmc.__version__}\n"
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name, sub in commands.items():
        text = sub.format_help()
        assert "see above" not in text and "{'" not in text, name
        flags = {a.dest: a.help for a in sub._actions}
        if "json" in flags:
            assert "- : standard output" in flags["json"], name
        if "target_error" in flags:
            assert "to aim at, in (0, 1]" in flags["target_error"], name
    helps = lambda name: {a.dest: a.help for a in commands[name]._actions}  # noqa: E731
    assert "1000 (the steady flow), 2000 (--navier-stokes)" in helps("shear")["particles"]
    assert "N = 2000, 8 replicas per alpha, t = 800" in helps("reproduce")["quick"]


def test_argparse_errors_are_one_line_too():
    proc = _run("cool")  # --alpha missing
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "alpha" in proc.stderr
    proc = _run("boil", "--alpha", "0.5")  # no such command
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "boil" in proc.stderr


@pytest.mark.parametrize(
    "command,headlines",
    [("viscosity", ["eta* (Eq. 24", "eta* (Eq. 27"]), ("transport", ["kappa* (direct integral)", "<S_x Phi_mu,x>(0)"])],
)
def test_green_kubo_commands_are_the_library_experiments(tmp_path, capsys, command, headlines):
    """The command runs the library's experiment with the flags' values: its JSON is the result of
    ``experiments.viscosity`` (``transport``) at the same settings, number for number (a flag lost or
    mis-wired, a default that differs, fails here), and the report prints the headlines."""
    from jaxdsmc import experiments
    from jaxdsmc.scene import Scene

    path = tmp_path / "out.json"
    args = [command, "--alpha", "0.7", "--particles", "300", "--replicas", "3", "--time", "60", "--seed", "4"]
    args += ["--steps-per-fold", "7"]
    assert cli.main([*args, "--json", str(path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert all(h in out for h in headlines), out
    data = json.loads(path.read_text())
    scene = Scene(particles=300, replicas=3, steps_per_fold=7)
    run = getattr(experiments, command)(scene, 0.7, time=60.0, seed=4, progress=False)
    ref = strict(run[0])  # as the command converts it, with its note of the values written as null
    differ = sorted(k for k in set(data) | set(ref) if k not in TIMING and data.get(k) != ref.get(k))
    assert differ == [], differ
    assert data["eta_star"] > 0 and data["alpha"] == 0.7 and data["seed"] == 4 and data["steps_per_fold"] == 7
    conforms(data, command)


def test_reproduce_writes_figures_and_tables(tmp_path, capsys):
    """The figures, the CSV (its columns those of the typed result) and results.json; three alphas (the
    default nine cost 9 distribution fits, the slow suite runs them: tests/test_slow.py)."""
    out = tmp_path / "repro"
    args = ["reproduce", "--out", str(out), "--particles", "200", "--replicas", "2", "--time", "60", "--quiet"]
    assert cli.main([*args, "--alphas", "1.0,0.6,0.2"]) == 0
    for name in ("fig1_dlnchi.png", "fig2_eta.png", "fig3_j0.png", "results.csv", "results.json"):
        assert (out / name).stat().st_size > 0, name
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0].split(",") == list(ViscosityResult.csv_columns())
    data = json.loads((out / "results.json").read_text())
    for row, r in zip(rows[1:], data, strict=True):  # each CSV row is its JSON row's numbers, 6 digits
        cells = dict(zip(rows[0].split(","), row.split(","), strict=True))
        assert all(cells[k] == ("" if r[k] is None else f"{r[k]:.6g}") for k in cells), (row, r["alpha"])
    # the rows are the library's viscosity runs of those alphas (same settings and seed: equal numbers)
    from jaxdsmc import experiments
    from jaxdsmc.scene import Scene

    ref = experiments.viscosity(Scene(particles=200, replicas=2), [1.0, 0.6, 0.2], time=60.0, seed=0, progress=False)
    for r, want in zip(data, map(_io.to_strict, ref), strict=True):
        assert sorted(k for k in set(r) | set(want) if k not in TIMING and r.get(k) != want.get(k)) == [], r["alpha"]
    report = capsys.readouterr().out
    assert "eta*" in report and "  J'(0)  " in report  # (the header read J`(0))
    conforms(json.loads((out / "results.json").read_text()), "reproduce")


def test_a_target_error_not_reached_is_said(tmp_path, capsys):
    """A run that reaches its time cap before its target error says so: target_reached false and the largest
    relative error in the JSON, a warning and a line of the report (it returned 5% for a target of 0.1% with
    exit 0 and no word: issue 35); a target that is reached says that too, with no warning. The target
    0.001 is out of reach of 200 particles over t = 60 on any trajectory (their eta* error is near 10%), 0.99 is
    reached at the first check."""
    path = tmp_path / "v.json"
    args = ["viscosity", "--alpha", "0.6", "--particles", "200", "--replicas", "2", "--time", "60", "--quiet"]
    assert cli.main([*args, "--target-error", "0.001", "--json", str(path)]) == 0
    out, err = capsys.readouterr()
    data = json.loads(path.read_text())
    assert data["time"] == 60.0 and data["target_reached"] is False
    assert data["error_reached"] == data["eta_star_err"] / abs(data["eta_star"]) > 0.001
    missed = f"target error 0.001 not reached: the relative error of eta* is {data['error_reached']:.3g}"
    assert f"jaxdsmc: warning: {missed} at the time cap t = 60" in err and missed in " ".join(data["warnings"])
    assert f"target error 0.001 NOT REACHED: largest relative error {data['error_reached']:.3g} at the time cap" in out
    conforms(data, "viscosity")
    assert cli.main([*args, "--target-error", "0.99", "--json", str(path)]) == 0
    out, err = capsys.readouterr()
    data = json.loads(path.read_text())
    assert data["time"] < 60.0 and data["target_reached"] is True and data["error_reached"] <= 0.99
    assert "not reached" not in err and "target error 0.99 reached" in out
    assert cli.main([*args, "--json", str(path)]) == 0  # no target: null
    data = json.loads(path.read_text())
    assert data["target_reached"] is None and data["error_reached"] is None


def test_an_interrupted_reproduce_marks_its_table_csv_and_figures(tmp_path, capsys, monkeypatch):
    """Ctrl-C during reproduce: the partial results are written, and marked so (they were written as the run's
    figures and table without a word, issue 35): every figure carries "INTERRUPTED at t = ... of 60", the CSV's
    interrupted column is 1 with the time reached, and the report prints the mark."""
    from matplotlib.figure import Figure

    from jaxdsmc import figures

    marks = []
    text = Figure.text
    monkeypatch.setattr(Figure, "text", lambda self, x, y, s, *a, **k: marks.append(s) or text(self, x, y, s, *a, **k))
    interrupt_after(monkeypatch, 3)
    out = tmp_path / "repro"
    args = ["reproduce", "--out", str(out), "--particles", "200", "--replicas", "2", "--time", "60", "--quiet"]
    with warnings.catch_warnings():  # matplotlib's "No artists with labels" for a figure without a curve
        warnings.simplefilter("error")
        cli.main([*args, "--alphas", "1.0,0.6,0.2"])  # the sizes of test_reproduce_writes_figures_and_tables
    data = json.loads((out / "results.json").read_text())
    t = data[0]["time"]
    assert all(r["interrupted"] for r in data) and 0 < t < 60.0
    mark = figures.PARTIAL.format(time=t, cap=60.0)
    assert marks == [mark] * 4 and sorted(p.name for p in out.glob("*.png")) == [
        "fig1_dlnchi.png", "fig2_eta.png", "fig3_j0.png", "j_prime.png"
    ]  # fmt: skip
    head, *lines = (out / "results.csv").read_text().splitlines()
    rows = [dict(zip(head.split(","), line.split(","), strict=True)) for line in lines]
    assert [(r["time"], r["interrupted"]) for r in rows] == [(f"{t:.6g}", "1")] * 3
    assert mark in capsys.readouterr().out


@pytest.mark.parametrize(
    "args,name", [(["--target-error", "0"], "target_error"), (["--target-error", "x"], "target_error")]
)
def test_viscosity_bad_target(capsys, args, name):
    assert cli.main(["viscosity", "--alpha", "0.5", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and name in err


def test_reproduce_bad_input(capsys, tmp_path):
    assert cli.main(["reproduce", "--out", str(tmp_path / "x"), "--particles", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "particles" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("command", [["reproduce", "--quick"], ["reproduce", "--routes", "--quick"]])
def test_out_dash_is_no_folder(command, capsys, tmp_path, monkeypatch):
    """'-' is standard output for a file; as reproduce's folder it was made as a folder named '-'."""
    monkeypatch.chdir(tmp_path)
    assert cli.main([*command, "--out", "-"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "out" in err and "folder" in err
    assert not (tmp_path / "-").exists()


def test_reproduce_heat_in_3d_with_chosen_alphas(tmp_path):
    out = tmp_path / "heat"
    proc = _run(
        "reproduce", "--out", str(out), "--heat", "--dim", "3", "--alphas", "1.0,0.5",
        "--particles", "200", "--replicas", "2", "--time", "40", "--quiet",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for name in ("fig1_dlnchi.png", "fig2_eta.png", "fig4_kappa.png", "fig5_mu.png", "results.csv", "results.json"):
        assert (out / name).stat().st_size > 0, name
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and "kappa_star" in rows[0].split(",")
    assert [r["alpha"] for r in json.loads((out / "results.json").read_text())] == [1.0, 0.5]
    assert all(r["dim"] == 3 for r in json.loads((out / "results.json").read_text()))
    conforms(json.loads((out / "results.json").read_text()), "reproduce")


@pytest.mark.parametrize("alphas", ["0.5,1.2", "0.5,,0.3", "x", "0.5,0.5"])
def test_reproduce_bad_alphas(capsys, tmp_path, alphas):
    assert cli.main(["reproduce", "--out", str(tmp_path / "x"), "--alphas", alphas]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "alphas" in err
    assert not (tmp_path / "x").exists()


def test_a_run_too_short_for_the_analysis_gives_nulls_and_warnings(tmp_path, capsys):
    out = tmp_path / "t.json"
    args = ["transport", "--alpha", "0.6", "--time", "0.2", "--particles", "100", "--replicas", "2", "--quiet"]
    assert cli.main([*args, "--json", str(out)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and all(line.startswith("jaxdsmc: warning: ") for line in err.splitlines())
    data = json.loads(out.read_text())
    assert data["eta_star"] is None and data["kappa_star"] is None
    # the check value of docs/physics.md, "First Sonine approximations"
    assert data["kappa_star_sonine"] == pytest.approx(1.51323, abs=1e-5)
    assert any("eta*" in w for w in data["warnings"])
    conforms(data, "transport")  # the null results too


_SIDE_EFFECTS = """
import os, sys
before = dict(os.environ)
import jaxdsmc
jaxdsmc.Scene  # a lazily loaded name: its modules load, still nothing process-wide changes
changed = sorted(k for k in set(before) | set(os.environ) if before.get(k) != os.environ.get(k))
import jax
print(changed, jax.config.jax_enable_x64)
"""


def test_importing_jaxdsmc_changes_nothing_process_wide():
    """Importing the package (and loading its names) sets no environment variable and leaves float64 off;
    ``jaxdsmc.configure()`` is the explicit step, and a Scene refuses to be built without it."""
    out = subprocess.run([sys.executable, "-c", _SIDE_EFFECTS], capture_output=True, text=True, timeout=300)
    assert out.stdout.split() == ["[]", "False"], out.stdout + out.stderr
    refuse = _SIDE_EFFECTS.replace("jaxdsmc.Scene  #", "jaxdsmc.Scene(dim=2, particles=10, replicas=1)  #")
    out = subprocess.run([sys.executable, "-c", refuse], capture_output=True, text=True, timeout=300)
    assert "jaxdsmc.configure()" in out.stderr.splitlines()[-1], out.stderr


@pytest.mark.parametrize(
    "command", [[], ["steady"], ["cool"], ["viscosity"], ["transport"], ["shear"], ["calibrate"], ["reproduce"]]
)
def test_help_answers_without_importing_jax(command):
    """Every ``--help`` is answered by the parser alone: JAX is never imported (it costs seconds of CPU)."""
    code = (
        "import sys\nfrom jaxdsmc import cli\ntry:\n    cli.main(sys.argv[1:] + ['--help'])\nexcept SystemExit as e:\n"
        "    print('exit', e.code, 'jax' in sys.modules, file=sys.stderr)"
    )
    out = subprocess.run([sys.executable, "-c", code, *command], capture_output=True, text=True, timeout=60)
    assert out.stderr.split()[-3:] == ["exit", "0", "False"], out.stderr
    assert "usage: jaxdsmc" in out.stdout


def test_the_commands_do_not_import_the_command_line():
    """The imports run one way, ``jaxdsmc.cli`` -> ``jaxdsmc.commands`` -> the shared definitions
    (``jaxdsmc._exit``, ``jaxdsmc.defaults``): no command module imports ``jaxdsmc.cli``."""
    code = (
        "import pkgutil, sys, importlib\nimport jaxdsmc.commands as c\n"
        "for m in pkgutil.iter_modules(c.__path__):\n    importlib.import_module('jaxdsmc.commands.' + m.name)\n"
        "print('jaxdsmc.cli' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.split()[-1:] == ["False"], out.stdout + out.stderr


def test_a_cache_entry_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    """A compiled program's cache entry that a process stops writing halfway (Ctrl-C during the first
    compilation; here a write that raises KeyboardInterrupt after half the bytes) leaves no entry, so the next
    run stores it whole: JAX's plain write left a truncated one, which it never rewrites and every later run
    failed to read (``jaxdsmc._host._atomic_cache_writes``)."""
    import builtins
    import io

    from jax._src import lru_cache

    from jaxdsmc import _host

    _host._atomic_cache_writes()
    cache = lru_cache.LRUCache(str(tmp_path), max_size=-1)
    value = bytes(range(256)) * 64
    real_open = builtins.open

    class Stopped(io.FileIO):
        def write(self, data):
            super().write(bytes(data)[: len(data) // 2])
            raise KeyboardInterrupt

    def stopping_open(file, mode="r", *args, **kwargs):
        return Stopped(file, mode) if "w" in mode and "b" in mode else real_open(file, mode, *args, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(builtins, "open", stopping_open)
        m.setattr(io, "open", stopping_open)
        with pytest.raises(KeyboardInterrupt):
            cache.put("key", value)
    assert cache.get("key") is None and list(tmp_path.iterdir()) == []
    cache.put("key", value)
    assert cache.get("key") == value


def test_compiled_programs_are_cached_on_disk_and_change_no_result(tmp_path):
    """The persistent compilation cache (``jaxdsmc._host``): a run writes its compiled programs under
    XDG_CACHE_HOME/jaxdsmc (or JAXDSMC_CACHE); a second run, which loads them, gives the same result key by
    key; JAXDSMC_CACHE=off writes nothing, and a JAXDSMC_CACHE that cannot be made is one line, exit 2."""
    import os

    def run(out, **env):
        full = {
            k: v
            for k, v in os.environ.items()
            if k not in ("JAXDSMC_CACHE", "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS")
        }
        full |= env
        args = [
            "steady",
            "--alpha",
            "0.8",
            "--particles",
            "60",
            "--replicas",
            "2",
            "--time",
            "20",
            "--json",
            str(out),
            "--quiet",
        ]
        return subprocess.run(
            [sys.executable, "-m", "jaxdsmc.cli", *args],
            capture_output=True,
            text=True,
            timeout=300,
            env=full,
            cwd=tmp_path,
        )

    def compiled(stderr):  # the programs JAX compiled, by name, from its compile log (JAX_LOG_COMPILES)
        return Counter(f"jit_{m}" for m in re.findall(r"Finished XLA compilation of jit\((\w+)\)", stderr))

    home = tmp_path / "xdg"
    first = run(tmp_path / "a.json", XDG_CACHE_HOME=str(home), JAX_LOG_COMPILES="1")
    assert first.returncode == 0, first.stderr
    entries = sorted(p.name for p in (home / "jaxdsmc").iterdir())
    # every program the run compiled is stored, the small ones too (JAX's default threshold of a second of
    # compilation keeps one of them)
    assert Counter(name.rsplit("-", 2)[0] for name in entries) == compiled(first.stderr), entries
    second = run(tmp_path / "b.json", XDG_CACHE_HOME=str(home), JAX_LOG_COMPILES="1")
    assert second.returncode == 0, second.stderr
    # and the second run loads every one of them, storing nothing new
    assert second.stderr.count("Persistent compilation cache hit") == len(entries), second.stderr[-2000:]
    assert sorted(p.name for p in (home / "jaxdsmc").iterdir()) == entries
    a, b = (json.loads((tmp_path / f"{x}.json").read_text()) for x in "ab")
    assert {k: v for k, v in a.items() if k not in TIMING} == {k: v for k, v in b.items() if k not in TIMING}
    # where the cache goes, and that "off" writes none: one small program (a run of the command compiles ~30)
    tiny = "\n".join(
        ["import jaxdsmc", "jaxdsmc.configure()", "import jax", "", "@jax.jit", "def plus_one(x):", "    return x + 1"]
    )
    tiny += "\n\nprint(plus_one(1))"

    def compile_one(**env):
        full = {k: v for k, v in os.environ.items() if k != "JAXDSMC_CACHE"} | env
        done = subprocess.run([sys.executable, "-c", tiny], capture_output=True, text=True, env=full, cwd=tmp_path)
        assert done.returncode == 0 and done.stdout == "2\n", done.stderr

    chosen = tmp_path / "chosen"
    compile_one(JAXDSMC_CACHE=str(chosen))
    assert [p.name.rsplit("-", 2)[0] for p in chosen.iterdir()] == ["jit_plus_one"]
    unused = tmp_path / "unused"
    compile_one(XDG_CACHE_HOME=str(unused), JAXDSMC_CACHE="off")
    assert not unused.exists() and not (tmp_path / "off").exists()
    blocked = tmp_path / "file"
    blocked.write_text("")
    bad = run(tmp_path / "e.json", JAXDSMC_CACHE=str(blocked / "sub"))
    assert bad.returncode == 2 and bad.stderr.startswith("jaxdsmc: error: JAXDSMC_CACHE"), bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "e.json").exists()
