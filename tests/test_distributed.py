"""Multi-process runs on localhost (jax.distributed, Gloo collectives, one CPU device per process): the same
numbers as one process with two devices, process 0 alone writes, and a killed process ends the run."""

import json
import os
import random
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from jaxdsmc import cli, distributed, experiments

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIMING = {"wall_time_s", "compile_time_s", "collisions_per_s", "convergence"}
LIMIT = 240  # seconds: no subprocess of these tests may run longer


_ports: set[int] = set()


def _port() -> int:
    """A free port for a coordinator, a new one each call, below the kernel's ephemeral range: a port that
    bind(0) hands out could be taken (by a Gloo listener, by any outgoing connection) between this check and
    the coordinator's bind."""
    try:
        with open("/proc/sys/net/ipv4/ip_local_port_range") as fh:
            low = int(fh.read().split()[0])
    except OSError:
        low = 32768
    for port in random.Random().sample(range(max(low - 8192, 1024), low), 200):
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
        if port not in _ports:
            _ports.add(port)
            return port
    raise RuntimeError("no free port below the ephemeral range")


def _start(args, *, devices: int, port: int | None = None, pid: int | None = None, stderr=subprocess.PIPE):
    env = dict(os.environ, JAXDSMC_HOST_DEVICES=str(devices), PYTHONPATH=ROOT)
    env.pop("XLA_FLAGS", None)  # this process's, set by jaxdsmc for its own device count
    argv = [sys.executable, "-m", "jaxdsmc.cli", *args]
    if port is not None:
        env["JAX_COORDINATOR_BIND_ADDRESS"] = f"127.0.0.1:{port}"  # not JAX's default, every interface
        argv += ["--coordinator", f"127.0.0.1:{port}", "--num-processes", "2", "--process-id", str(pid)]
    return subprocess.Popen(
        argv, env=env, stdout=subprocess.PIPE, stderr=stderr, text=True, cwd=ROOT, start_new_session=True
    )


def _finish(proc, timeout=LIMIT):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"a process ran past {timeout} s")
    return proc.returncode, out, err


def _numbers(path) -> dict:
    data = json.load(open(path))
    return {k: v for k, v in (data.items() if isinstance(data, dict) else enumerate(data)) if k not in TIMING}


def _compare(tmp_path, command_args):
    """One process with two devices and two processes with one each, at the same time; JSON numbers."""
    port = _port()
    one = _start([*command_args, "--json", str(tmp_path / "one.json")], devices=2)
    pair = [
        _start([*command_args, "--json", str(tmp_path / f"p{i}.json")], devices=1, port=port, pid=i) for i in (0, 1)
    ]
    results = [_finish(p) for p in (one, *pair)]
    for code, _, err in results:
        assert code == 0, err
    report = lambda out: [line for line in out.splitlines() if "wall time" not in line]  # noqa: E731
    assert report(results[0][1]) == report(results[1][1])  # the report, but for wall times
    assert (results[2][1], results[2][2]) == ("", "")  # process 1 prints nothing ...
    assert not (tmp_path / "p1.json").exists()  # ... and writes nothing
    return _numbers(tmp_path / "one.json"), _numbers(tmp_path / "p0.json")


SMALL = ["--alpha", "0.8", "--particles", "400", "--replicas", "4", "--quiet"]


def test_two_processes_same_numbers_steady(tmp_path):
    one, two = _compare(tmp_path, ["steady", *SMALL, "--time", "40"])
    assert one == two


@pytest.mark.slow
@pytest.mark.parametrize(
    "command",
    [["steady", "--time", "60", "--sensitivity-method", "score"], ["cool", "--time", "2"]],
    ids=["steady", "cool"],
)
def test_two_processes_same_numbers_sensitivity(tmp_path, command):
    """--sensitivity over two processes (the runner's sharded loop with the tangent kernel): every JSON
    number, the derivatives included, equals that of one process with two devices."""
    one, two = _compare(tmp_path, [command[0], *SMALL, *command[1:], "--sensitivity"])
    for numbers in (one, two):
        numbers["sensitivity"].pop("wall_time_s")
    assert one == two and one["sensitivity"]["a2"]["alpha"]["err"] > 0


@pytest.mark.slow
def test_two_processes_same_numbers_viscosity(tmp_path):
    one, two = _compare(tmp_path, ["viscosity", *SMALL, "--time", "80"])
    assert one == two


@pytest.mark.slow
def test_two_processes_stop_at_target_error(tmp_path):
    """The monitor (process 0's clock decides when it looks) ends both processes early, together."""
    port = _port()
    args = ["viscosity", *SMALL, "--time", "2000", "--target-error", "0.5"]
    pair = [_start([*args, "--json", str(tmp_path / f"p{i}.json")], devices=1, port=port, pid=i) for i in (0, 1)]
    for code, _, err in (_finish(p) for p in pair):
        assert code == 0, err
    result = json.load(open(tmp_path / "p0.json"))
    # stopped at the first check past the length its first check set (experiments.pilot_length), before the cap
    (t1, _, e1), *_ = result["convergence"]
    due = result["transient"] + experiments.pilot_length([(t1 - result["transient"], e1)], 0.5)
    assert due <= result["time"] == result["convergence"][-1][0] < 2000, (result["convergence"], due)


def _one_error_line(err: str) -> str:
    lines = [x for x in err.replace("\r", "\n").splitlines() if x.strip() and " t = " not in x]
    assert len(lines) == 1, err
    return lines[0]


def _collect(proc) -> tuple[list[bytes], threading.Thread]:
    """Read ``proc``'s stderr as it comes (a progress bar ends its lines with a carriage return), in a
    thread that ends at the end of the stream."""
    chunks = []

    def read():
        while chunk := os.read(proc.stderr.fileno(), 4096):
            chunks.append(chunk)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return chunks, reader


LONG = ["steady", "--alpha", "0.8", "--particles", "2000", "--replicas", "2", "--time", "100000"]


def _stop_mid_run(sig, victims) -> tuple[list, list[str], float]:
    """Start one pair of processes per victim (0 or 1), wait until each run is under way, send ``sig`` to
    the victim's process group (it and its supervisor), then wait for the other process of each pair.
    Returns the survivors' exit codes, their stderr and the seconds from the signal to the last exit."""
    pairs = [[_start(LONG, devices=1, port=port, pid=i) for i in (0, 1)] for port in [_port() for _ in victims]]
    readers = [[_collect(p) for p in pair] for pair in pairs]
    err = [[chunks for chunks, _ in pair] for pair in readers]
    survivors = [pair[1 - v] for pair, v in zip(pairs, victims, strict=True)]
    # a survivor ends at its next collective with the dead peer, or by the runtime's abort (coordinator
    # lost) or the coordinator's missed heartbeats: seconds, but a loaded machine may take a few timeouts
    patience = 6 * distributed.HEARTBEAT_S
    try:
        deadline = time.monotonic() + LIMIT
        for pair, e in zip(pairs, err, strict=True):
            # process 0's progress bar: it runs chunks, each after a collective with process 1 (both run)
            while b" t = " not in b"".join(e[0]):
                alive = all(p.poll() is None for p in pair)
                assert time.monotonic() < deadline and alive, b"".join(e[0]) + b"".join(e[1])
                time.sleep(0.2)
        for pair, v in zip(pairs, victims, strict=True):
            os.killpg(pair[v].pid, sig)
        sent = time.monotonic()
        codes = []
        for p in survivors:
            try:
                codes.append(p.wait(timeout=max(sent + patience - time.monotonic(), 0.1)))
            except subprocess.TimeoutExpired:
                pytest.fail(f"a survivor still ran {patience} s after the signal")
        took = time.monotonic() - sent
    finally:
        for p in (p for pair in pairs for p in pair):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)
    for pair in readers:  # every process has ended: each stream is at its end
        for _, reader in pair:
            reader.join(timeout=30)
            assert not reader.is_alive()
    assert all(p.stdout.read() == "" for p in survivors)
    return codes, [b"".join(e[1 - v]).decode() for e, v in zip(err, victims, strict=True)], took


def test_killed_process_ends_the_run():
    """SIGKILL process 0 (the coordinator) of one run and process 1 of another, at once: the other
    process of each ends within a few heartbeat timeouts, with exit code 1, one line on stderr and nothing
    on stdout."""
    codes, errs, took = _stop_mid_run(signal.SIGKILL, (0, 1))
    for code, err in zip(codes, errs, strict=True):
        line = _one_error_line(err)
        assert code == 1 and line.startswith("jaxdsmc: error:"), line
        print(f"the other had ended {took:.1f} s later at most: {line}")


def test_one_line_when_the_runtime_aborts_after_the_report(tmp_path):
    """The race behind a lost peer: the child reports the failed collective (``fail``) and the runtime aborts
    it a moment later for the same loss. The supervisor prints the child's line alone and exits with 1."""
    child = tmp_path / "child"
    child.write_text(
        f"#!{sys.executable}\n"
        "import os, signal\n"
        "from jaxdsmc import distributed\n"
        "distributed.as_worker()\n"
        "os._exit = lambda code: os.kill(os.getpid(), signal.SIGABRT)  # the abort, after the report\n"
        "distributed.fail('Gloo AllGather failed: connection closed by peer')\n"
    )
    child.chmod(0o755)
    supervisor = f"import sys; from jaxdsmc import distributed; sys.executable = {str(child)!r}; "
    supervisor += "sys.exit(distributed.supervise([], 'process 1'))"
    env = dict(os.environ, PYTHONPATH=ROOT)
    done = subprocess.run([sys.executable, "-c", supervisor], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and done.stdout == ""
    line = "jaxdsmc: error: this process: Gloo AllGather failed: connection closed by peer"
    assert _one_error_line(done.stderr) == line


@pytest.mark.slow
def test_stopped_process_is_declared_dead():
    """SIGSTOP process 1 (alive, silent): the coordinator misses its heartbeats and ends process 0."""
    (code,), (err,), took = _stop_mid_run(signal.SIGSTOP, (1,))
    line = _one_error_line(err)
    assert code == 1 and line.startswith("jaxdsmc: error:"), line
    print(f"process 0 ended {took:.1f} s after process 1 stopped: {line}")


def test_bad_flags_one_line_exit_2(capsys):
    for extra, name in (
        (["--coordinator", "127.0.0.1"], "coordinator"),
        (["--coordinator", "127.0.0.1:70000", "--num-processes", "2", "--process-id", "0"], "coordinator port"),
        (["--coordinator", "127.0.0.1:5000", "--num-processes", "0", "--process-id", "0"], "num_processes"),
        (["--coordinator", "127.0.0.1:5000", "--num-processes", "2", "--process-id", "2"], "process_id"),
        (["--num-processes", "2"], "--process-id"),
    ):
        assert cli.main(["steady", "--alpha", "0.8", *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("jaxdsmc: error:") and name in err, err


def test_distributed_outside_a_cluster_is_bad_input():
    """--distributed where no cluster is detected: bad input, exit 2, one line that says what to set (was: an
    internal failure, "ValueError: coordinator_address should be defined.; please report it", exit 3)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "OMPI_", "PMIX_", "KUBERNETES_"))}
    env.pop("XLA_FLAGS", None)
    argv = [sys.executable, "-m", "jaxdsmc.cli", "cool", "--alpha", "0.8", "--particles", "20", "--distributed"]
    done = subprocess.run(argv, env=dict(env, PYTHONPATH=ROOT), capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    line = _one_error_line(done.stderr)
    assert "no cluster detected" in line and "--coordinator HOST:PORT" in line, line


def test_the_supervisor_starts_its_child_before_importing_jax():
    """The supervisor of a multi-process run's process imports only the standard library (docs/distributed.md:
    0.04 s of CPU against 2 s with JAX): ``supervise`` is reached with JAX not imported."""
    probe = (
        "import sys; from jaxdsmc import _supervisor, cli\n"
        "_supervisor.supervise = lambda argv, label: print('jax' in sys.modules, label) or 0\n"
        "sys.exit(cli.main(['cool', '--alpha', '0.8', '--coordinator', '127.0.0.1:5000', "
        "'--num-processes', '2', '--process-id', '1']))"
    )
    env = dict(os.environ, PYTHONPATH=ROOT)
    done = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    assert (done.returncode, done.stdout, done.stderr) == (0, "False process 1\n", "")


def test_walkers_must_divide_over_processes():
    port = _port()
    procs = [_start(["cool", "--alpha", "0.8", "--replicas", "3"], devices=1, port=port, pid=i) for i in (0, 1)]
    for code, out, err in (_finish(p, 120) for p in procs):
        assert code == 2 and out == ""
        assert "must be a multiple of the 2 processes" in _one_error_line(err)


def test_single_process_helpers_are_plain_jax():
    assert distributed.processes() == 1 and distributed.is_main()
    assert distributed.agree(7) == 7


@pytest.mark.slow
def test_two_processes_checkpoint_and_resume(tmp_path, capsys):
    """Each process saves its shard and process 0 the metadata; after SIGKILL of both mid-run, the same
    command resumes and ends with the numbers of one uninterrupted process with two devices; another
    layout is refused."""
    ck = tmp_path / "run.ck"
    args = ["steady", *SMALL, "--time", "600"]
    ref = _start([*args, "--json", str(tmp_path / "ref.json")], devices=2)
    port = _port()
    saving = [*args, "--checkpoint", str(ck), "--checkpoint-every", "0.2", "--json", str(tmp_path / "out.json")]
    pair = [_start(saving, devices=1, port=port, pid=i) for i in (0, 1)]
    deadline = time.monotonic() + LIMIT
    while not ck.exists():  # the metadata: every shard has been written
        assert time.monotonic() < deadline and pair[0].poll() is None, _finish(pair[0], 1)
        time.sleep(0.05)
    time.sleep(0.3)
    for p in pair:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
    assert not (tmp_path / "out.json").exists()
    assert {f.name for f in tmp_path.glob("run.ck.*-of-2.*")} >= {"run.ck.0-of-2.0", "run.ck.1-of-2.0"}
    port = _port()
    pair = [_start(saving, devices=1, port=port, pid=i) for i in (0, 1)]
    for code, _, err in (_finish(p) for p in (*pair, ref)):
        assert code == 0, err
    resumed, reference = (json.load(open(tmp_path / name)) for name in ("out.json", "ref.json"))
    assert resumed["resumed_at"] is not None and reference["resumed_at"] is None
    differ = TIMING | {"resumed_at", "warnings"}
    assert {k: v for k, v in resumed.items() if k not in differ} == {
        k: v for k, v in reference.items() if k not in differ
    }
    assert cli.main(saving) == 2  # one process (this one): another layout
    assert "other settings" in _one_error_line(capsys.readouterr().err)


def _generation(path) -> int:
    """The live generation that process 0's metadata at ``path`` names."""
    with np.load(path, allow_pickle=False) as z:
        return json.loads(bytes(z["header"]).decode())["progress"]["generation"]


def test_resumed_run_saves_the_other_generation(tmp_path):
    """A resumed two-process run writes its next save to the generation that it did not load, so that a
    kill in the middle of that save leaves the loaded one whole: run to the end (one save, at the end:
    generation 0), then the same command again (it resumes at the end and saves once more)."""
    ck = tmp_path / "run.ck"
    args = ["steady", *SMALL, "--time", "20", "--checkpoint", str(ck), "--checkpoint-every", "1e6"]
    shards = [tmp_path / f"run.ck.{i}-of-2.{g}" for g in (0, 1) for i in (0, 1)]
    for live in (0, 1):
        port = _port()
        pair = [_start([*args, "--json", str(tmp_path / f"{live}.json")], devices=1, port=port, pid=i) for i in (0, 1)]
        for code, _, err in (_finish(p) for p in pair):
            assert code == 0, err
        assert _generation(ck) == live
        if live == 0:
            assert [f.exists() for f in shards] == [True, True, False, False]
            loaded = [f.read_bytes() for f in shards[:2]]
    assert all(f.exists() for f in shards) and [f.read_bytes() for f in shards[:2]] == loaded
    first, again = ({k: v for k, v in _numbers(tmp_path / f"{g}.json").items() if k != "warnings"} for g in (0, 1))
    assert again.pop("resumed_at") >= first["time"] and first.pop("resumed_at") is None  # resumed at the end
    assert first == again
