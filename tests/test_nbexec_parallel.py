"""tools/nbexec.py pre-execution: the book's notebooks two at a time into the jupyter-cache the build reads.

On a small book in a temporary folder: notebooks run concurrently and land in the cache where
myst-nb's ``cache`` mode finds them (the same ``match_cache_notebook`` call), the longest first; a
failing notebook is not cached; a child that runs too long is killed with its kernel; Ctrl-C (an
injected KeyboardInterrupt, and a real SIGINT to ``nbexec.py build``) kills every child and kernel.
"""

import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import psutil
import pytest
from jupyter_cache import get_cache

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("nbexec_parallel", ROOT / "tools" / "nbexec.py")
nbexec = importlib.util.module_from_spec(spec)
spec.loader.exec_module(nbexec)

pytestmark = pytest.mark.timeout(180)

CONFIG = """execute:
  execute_notebooks: cache
  timeout: {timeout}
  allow_errors: false
"""


def _notebook(folder: Path, name: str, seconds: float, fail: bool = False, partner: str | None = None) -> Path:
    """A notebook that writes its kernel's pid and its start and end times beside the book, sleeping in between.

    With ``partner`` it first waits (at most 60 s) until the partner notebook has started, so two
    notebooks run at the same time only if they are executed concurrently, however loaded the machine.
    """
    wait = (
        f"deadline = time.monotonic() + 60\n"
        f"while not (d / 'start-{partner}').exists() and time.monotonic() < deadline:\n"
        "    time.sleep(0.05)\n"
        if partner
        else ""
    )
    code = (
        "import os, pathlib, time\n"
        f"d = pathlib.Path({str(folder)!r})\n"
        f"(d / 'pid-{name}').write_text(str(os.getpid()))\n"
        f"(d / 'start-{name}').write_text(repr(time.time()))\n"
        f"{wait}"
        f"time.sleep({seconds})\n"
        f"(d / 'end-{name}').write_text(repr(time.time()))\n"
    )
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_markdown_cell(f"# {name}"), nbformat.v4.new_code_cell(code)]
    if fail:
        nb.cells.append(nbformat.v4.new_code_cell("raise RuntimeError('injected failure')"))
    path = folder / "book" / f"{name}.ipynb"
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, str(path))
    return path


def _book(tmp_path: Path, notebooks: dict, timeout: int = 60, partners: dict | None = None) -> Path:
    """A book folder with ``_toc.yml`` and ``_config.yml`` and one notebook per ``{name: seconds or (seconds, fail)}``.

    ``partners`` (``{name: other}``): the notebooks that wait for another to start (:func:`_notebook`).
    """
    names = list(notebooks)
    toc = f"format: jb-book\nroot: book/{names[0]}\nchapters:\n" + "".join(f"  - file: book/{n}\n" for n in names[1:])
    (tmp_path / "_toc.yml").write_text(toc)
    (tmp_path / "_config.yml").write_text(CONFIG.format(timeout=timeout))
    for name, spec_ in notebooks.items():
        seconds, fail = spec_ if isinstance(spec_, tuple) else (spec_, False)
        _notebook(tmp_path, name, seconds, fail, (partners or {}).get(name))
    return tmp_path


def _cached(book: Path, name: str) -> bool:
    cache = get_cache(str(book / "_build" / ".jupyter_cache"))
    try:
        cache.match_cache_notebook(nbformat.read(str(book / "book" / f"{name}.ipynb"), as_version=4))
    except KeyError:
        return False
    return True


def _gone(pid: int, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.long
def test_notebooks_run_two_at_a_time_into_the_cache_the_build_reads(tmp_path):
    book = _book(tmp_path, {"a": 3.0, "b": 3.0, "c": 0.1}, partners={"a": "b", "b": "a"})
    lines = []
    outcome = nbexec.preexecute(book, 2, log=lines.append)
    assert outcome == {"a": "executed", "b": "executed", "c": "executed"}
    assert all(_cached(book, n) for n in "abc")  # what myst-nb's cache mode looks up
    start = {n: float((tmp_path / f"start-{n}").read_text()) for n in "ab"}
    end = {n: float((tmp_path / f"end-{n}").read_text()) for n in "ab"}
    assert start["a"] < end["b"] and start["b"] < end["a"]  # they ran at the same time
    # the cached notebook carries the outputs of its execution (the cell ran: no error output)
    cache = get_cache(str(book / "_build" / ".jupyter_cache"))
    record = cache.match_cache_notebook(nbformat.read(str(book / "book" / "a.ipynb"), as_version=4))
    assert record.data["execution_seconds"] >= 3.0
    # a second build finds them all: nothing runs
    assert nbexec.preexecute(book, 2, log=lines.append) == {"a": "cached", "b": "cached", "c": "cached"}


@pytest.mark.slow
def test_one_job_leaves_the_execution_to_jupyter_book(tmp_path):
    book = _book(tmp_path, {"a": 0.1})
    assert nbexec.preexecute(book, 1, log=lambda m: None) == {}
    assert not (tmp_path / "start-a").exists()


@pytest.mark.long
def test_the_longest_notebooks_start_first(tmp_path, monkeypatch):
    book = _book(tmp_path, {"short": 0.1, "long": 0.1, "unknown": 0.1})
    monkeypatch.setattr(nbexec, "COLD_SECONDS", {"short": 1, "long": 100})
    lines = []
    nbexec.preexecute(book, 2, log=lines.append)
    started = [line.split()[2] for line in lines if line.startswith("nbexec: executing")]
    assert started == ["book/unknown.ipynb", "book/long.ipynb", "book/short.ipynb"]


@pytest.mark.long
def test_a_failing_notebook_is_not_cached_and_the_others_are(tmp_path):
    book = _book(tmp_path, {"good": 0.1, "bad": (0.1, True)})
    lines = []
    outcome = nbexec.preexecute(book, 2, log=lines.append)
    assert outcome == {"good": "executed", "bad": "failed"}
    assert _cached(book, "good") and not _cached(book, "bad")
    assert any("bad.ipynb failed (CellExecutionError)" in line for line in lines)


@pytest.mark.long
def test_a_notebook_past_its_deadline_is_killed_with_its_kernel(tmp_path, monkeypatch):
    book = _book(tmp_path, {"slow": 120.0, "quick": 0.1}, timeout=600)
    monkeypatch.setattr(nbexec, "GRACE", 30.0 - 600)  # deadline: 600 s per code cell + GRACE = 30 s
    start = time.monotonic()
    outcome = nbexec.preexecute(book, 2, log=lambda m: None)
    assert outcome == {"slow": "killed", "quick": "executed"}
    assert time.monotonic() - start < 30.0 + nbexec.KILL_WAIT + 15
    assert _gone(int((tmp_path / "pid-slow").read_text()))  # the kernel too
    assert not _cached(book, "slow")


def _wait_for(paths, seconds=60.0):
    deadline = time.monotonic() + seconds
    while not all(p.exists() and p.read_text() for p in paths):
        assert time.monotonic() < deadline, f"not started: {paths}"
        time.sleep(0.05)


@pytest.mark.long
def test_ctrl_c_kills_every_child_and_kernel(tmp_path):
    book = _book(tmp_path, {"a": 120.0, "b": 120.0, "c": 0.1})
    children = []
    # only the build's children: the session's shared Dask clusters (tests/conftest.py) are children too
    before = {c.pid for c in psutil.Process().children()}

    def log(message):  # Ctrl-C arrives once both notebooks are running
        if message.startswith("nbexec: executing") and "(2 running)" in message:
            _wait_for([tmp_path / "pid-a", tmp_path / "pid-b"])
            children.extend(c for c in psutil.Process().children() if c.pid not in before)
            raise KeyboardInterrupt

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        nbexec.preexecute(book, 2, log=log)
    assert time.monotonic() - start < 60
    kernels = [int((tmp_path / f"pid-{n}").read_text()) for n in "ab"]
    assert len(children) >= 2  # the two notebooks' executors
    assert all(_gone(pid) for pid in kernels + [c.pid for c in children])
    assert not (tmp_path / "start-c").exists()  # nothing new started
    assert not _cached(book, "a") and not _cached(book, "b")


@pytest.mark.long
def test_sigint_to_the_build_command_stops_it_and_its_kernels(tmp_path):
    book = _book(tmp_path, {"a": 120.0, "b": 120.0})
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "tools" / "nbexec.py"), "build", str(book), "--jobs", "2"], env=env
    )
    try:
        _wait_for([tmp_path / "pid-a", tmp_path / "pid-b"])
        kernels = [int((tmp_path / f"pid-{n}").read_text()) for n in "ab"]
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        assert time.monotonic() - start < nbexec.KILL_WAIT + 10
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0
    assert all(_gone(pid) for pid in kernels)


@pytest.mark.parametrize(
    ("argv", "jobs", "rest"),
    [
        (["build", ".", "--jobs", "3", "--keep-going"], 3, ["build", ".", "--keep-going"]),
        (["build", ".", "--jobs=1"], 1, ["build", "."]),
        (["build", ".", "--nitpick"], nbexec.JOBS, ["build", ".", "--nitpick"]),
    ],
)
def test_jobs_is_taken_out_of_the_jupyter_book_arguments(argv, jobs, rest):
    assert nbexec._split_args(argv) == (jobs, rest)


@pytest.mark.parametrize("bad", ["0", "17", "two", "1.5"])
def test_bad_jobs_are_refused_before_any_work(bad):
    with pytest.raises(ValueError, match="--jobs must be an integer from 1 to 16"):
        nbexec._split_args(["build", ".", "--jobs", bad])
    with pytest.raises(ValueError, match="jobs must be an integer from 1 to 16"):
        nbexec.preexecute(Path("."), 0)


def test_the_order_table_names_exactly_the_books_notebooks():
    stems = [p.stem for p in nbexec.book_notebooks(ROOT)]
    assert stems[0] == "intro" and len(stems) == len(set(stems)) == 11
    assert set(nbexec.COLD_SECONDS) == set(stems)  # a new chapter needs its measured seconds here


def test_the_book_is_pre_executed_as_its_config_says():
    config = nbexec.execute_config(ROOT)
    assert config["mode"] == "cache" and config["timeout"] == 1200 and not config["allow_errors"]
    assert not config["run_in_temp"] and config["cache"] == ""
    assert nbexec._build_target(["build", str(ROOT), "--keep-going"]) == (ROOT, ROOT / "_build")
    assert nbexec._build_target(["clean", str(ROOT)]) is None
    assert nbexec._build_target(["build", str(ROOT), "--path-output", "/tmp/x"]) is None
