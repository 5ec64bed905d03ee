"""An output folder is one unit: one run's files, swapped in whole, one writer at a time.

The interrupted and the concurrent runs are real ``hexdyn analyze`` processes; a small script
(``_SLOW_WRITER``) replaces the NPZ writer by one that starts writing, says so in a marker file
and waits, so the signal or the second run lands while the run is writing, every time.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hexdyn.cli import main
from hexdyn.fileio import MANIFEST_NAME, OutputFolder, read_manifest

FAST = ["--rate", "20", "--quiet", "--no-figures"]

_SLOW_WRITER = """
import sys, time, pathlib
import hexdyn.report.stream
from hexdyn.fileio import atomic_write
from hexdyn.cli import main

ready, go = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
original = hexdyn.report.stream.write_npz_members

def slow_write_npz(path, members, **options):
    with atomic_write(path, "wb") as handle:
        handle.write(b"\\0" * (1 << 20))
        handle.flush()
        ready.touch()
        deadline = time.monotonic() + 120
        while not go.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
    return original(path, members, **options)

hexdyn.report.stream.write_npz_members = slow_write_npz
sys.exit(main(sys.argv[3:]))
"""


def _start_slow(tmp_path: Path, out: Path) -> tuple[subprocess.Popen, Path, Path]:
    script = tmp_path / "slow_writer.py"
    script.write_text(_SLOW_WRITER)
    ready, go = tmp_path / "ready", tmp_path / "go"
    process = subprocess.Popen(
        [sys.executable, str(script), str(ready), str(go), "analyze", "--out", str(out), *FAST],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 240
    while not ready.exists():
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f"the writer did not reach the NPZ: {process.communicate()}")
        time.sleep(0.05)
    return process, ready, go


def _one_run(out: Path) -> str:
    """The folder's run id, after checking it holds exactly that run's files, unchanged."""
    manifest = read_manifest(out)
    assert manifest is not None, sorted(p.name for p in out.iterdir())
    present = {p.name for p in out.iterdir()}
    assert present == {*manifest["files"], MANIFEST_NAME}
    for name, entry in manifest["files"].items():
        data = (out / name).read_bytes()
        assert len(data) == entry["bytes"] and hashlib.sha256(data).hexdigest() == entry["sha256"]
    run_id = manifest["run_id"]
    if "summary.json" in present:
        assert json.loads((out / "summary.json").read_text())["run_id"] == run_id
    if "analysis.npz" in present:
        with np.load(out / "analysis.npz") as archive:
            assert str(archive["run_id"]) == run_id
    return str(run_id)


def _siblings(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name != out.name)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_run_interrupted_while_writing_leaves_the_old_folder_whole(tmp_path, signum):
    out = tmp_path / "work" / "out"
    assert main(["analyze", "--out", str(out), *FAST]) == 0
    before = _one_run(out)
    process, _, _ = _start_slow(tmp_path, out)
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode == (130 if signum == signal.SIGINT else 128 + signum), err
    assert _one_run(out) == before
    assert _siblings(out) == []  # no temporary folder, no lock file, no hidden temporary


def test_a_second_writer_is_refused_and_the_folder_holds_one_run(tmp_path):
    out = tmp_path / "out"
    first, _, go = _start_slow(tmp_path, out)
    second = subprocess.run(
        [sys.executable, "-m", "hexdyn.cli", "analyze", "--out", str(out), *FAST],
        capture_output=True,
        text=True,
        timeout=240,
        check=False,
    )
    go.touch()
    _, err = first.communicate(timeout=240)
    assert first.returncode == 0, err
    assert second.returncode == 2
    assert f"being written by another hexdyn run (pid {first.pid}" in second.stderr
    assert len(second.stderr.strip().splitlines()) == 1
    _one_run(out)
    assert _siblings(out) == ["go", "ready", "slow_writer.py"]


def test_no_figures_into_an_old_folder_leaves_no_old_figure(tmp_path):
    out = tmp_path / "out"
    assert main(["analyze", "--out", str(out), "--rate", "20", "--quiet"]) == 0
    assert len(list(out.glob("*.png"))) == 4
    assert main(["analyze", "--out", str(out), *FAST]) == 0
    assert list(out.glob("*.png")) == []
    _one_run(out)


def test_empty_out_is_an_error_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for command in ("analyze", "paper", "tables"):
        assert main([command, "--out", ""]) == 2
        assert "--out is empty" in capsys.readouterr().err
        assert main([command, "--out", "."]) == 2
        assert "current folder" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_refused_run_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "new" / "out"
    assert main(["analyze", "--out", str(out), "--rate", "0.5", "--quiet"]) == 2
    assert "fewer than 4 samples" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_files_hexdyn_did_not_write_are_never_replaced(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "timeseries.csv").write_text("old")
    assert main(["analyze", "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err
    assert "holds files hexdyn did not write (notes.txt)" in err and "planned" not in err
    assert {p.name: p.read_text() for p in out.iterdir()} == {
        "notes.txt": "mine",
        "timeseries.csv": "old",
    }


def test_a_folder_of_older_hexdyn_files_is_replaced_whole(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("timeseries.csv", "fig5_foot_forces.png", ".analysis.npz.k2j3h4.tmp"):
        (out / name).write_text("old")
    assert main(["analyze", "--out", str(out), *FAST]) == 0
    assert {p.name for p in out.iterdir()} == {
        "timeseries.csv", "summary.json", "analysis.npz", MANIFEST_NAME
    }
    _one_run(out)


def test_another_commands_folder_is_not_replaced(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["paper", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["analyze", "--out", str(out), *FAST]) == 2
    assert "holds the output of `hexdyn paper`" in capsys.readouterr().err
    assert {p.name for p in out.iterdir()} == {"paper.json", MANIFEST_NAME}


def test_tables_and_paper_write_one_unit(tmp_path, capsys):
    for command, names in (("tables", {"tables.csv", "tables.md"}), ("paper", {"paper.json"})):
        out = tmp_path / command
        assert main([command, "--out", str(out)]) == 0
        assert read_manifest(out)["command"] == command
        assert set(read_manifest(out)["files"]) == names
        _one_run(out)


def test_the_lock_of_a_dead_process_and_its_leftovers_do_not_block(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    (tmp_path / ".out.lock").write_text(dead.stdout)
    leftover = tmp_path / ".out.tmp-20260101T000000Z-0123abcd"
    leftover.mkdir()
    (leftover / "analysis.npz").write_bytes(b"\0" * 1000)
    assert main(["analyze", "--out", str(out), *FAST]) == 0
    assert _siblings(out) == []
    _one_run(out)


def test_the_lock_names_the_live_writer(tmp_path):
    with OutputFolder(tmp_path / "out", "analyze"):
        with pytest.raises(Exception, match=rf"another hexdyn run \(pid {os.getpid()}"):
            OutputFolder(tmp_path / "out", "analyze").__enter__()
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------- memory


def test_a_run_the_memory_cannot_hold_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    import hexdyn.memory

    monkeypatch.setattr(hexdyn.memory, "available_bytes", lambda: (300 * 2**20, "a test bound"))
    out = tmp_path / "out"
    assert main(["analyze", "--out", str(out), "--rate", "20", "--cycles", "3"]) == 2
    err = capsys.readouterr().err
    assert "360 samples (20 Hz, 3 cycle(s)) need about" in err
    assert "300.0 MB is available (a test bound)" in err and "--rate" in err and "--cycles" in err
    assert "planned" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_memory_rlimit_refuses_a_long_run_with_the_estimate(tmp_path):
    import resource

    import hexdyn.memory

    limit = 2**30  # 1 GB of address space: the interpreter and libraries take 0.4 GB
    others = [hexdyn.memory.meminfo_available_bytes(), hexdyn.memory.cgroup_available_bytes()]
    if any(bound is not None and bound < limit for bound in others):
        pytest.skip("this machine's free memory is below the 1 GB limit the test sets")

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))

    # 4.8 million samples streamed: 0.4 GB, one chunk, the figures' two cycles, 128 B a sample
    argv = ["analyze", "--out", str(tmp_path / "out"), "--rate", "1000", "--cycles", "800"]
    # one BLAS thread: OpenBLAS reserves address space per thread, which on a many-core
    # machine alone would exceed the limit before hexdyn is imported
    threads = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    result = subprocess.run(
        [sys.executable, "-m", "hexdyn.cli", *argv],
        capture_output=True, text=True, preexec_fn=cap, timeout=240, check=False,
        env={**os.environ, **threads},
    )
    assert result.returncode == 2, result.stderr
    assert "4,800,000 samples (1000 Hz, 800 cycle(s)) need about" in result.stderr
    assert "(the RLIMIT_AS limit (ulimit -v))" in result.stderr
    assert "planned" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def _traced_peak(robot, cycles: int, folder: Path) -> tuple[int, int]:
    """Samples and the tracemalloc peak of analyzing and writing one run, bytes."""
    import tracemalloc

    from hexdyn.analysis import analyze
    from hexdyn.report import write_csv, write_json, write_npz

    tracemalloc.start()
    try:
        result = analyze(robot, "tripod", rate_hz=50, cycles=cycles, chunk_size=300)
        write_csv(result, folder / f"{cycles}.csv", chunk_rows=300)
        write_json(result, folder / f"{cycles}.json")
        write_npz(result, folder / f"{cycles}.npz")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return result.n_samples, peak


def test_the_memory_estimate_matches_what_the_pipeline_allocates(robot, tmp_path):
    from hexdyn.analysis import analyze
    from hexdyn.memory import PEAK_OVER_KEPT, analysis_bytes, kept_bytes_per_sample

    analyze(robot, "tripod", rate_hz=50)  # kernels loaded before measuring
    n1, peak1 = _traced_peak(robot, 2, tmp_path)
    n2, peak2 = _traced_peak(robot, 8, tmp_path)
    measured_per_sample = (peak2 - peak1) / (n2 - n1)
    estimated_per_sample = PEAK_OVER_KEPT * kept_bytes_per_sample(robot)
    assert 0.67 < estimated_per_sample / measured_per_sample < 1.5
    assert analysis_bytes(robot, n2) > peak2


def test_writing_reports_its_progress(tmp_path, capsys):
    assert main(["analyze", "--out", str(tmp_path / "out"), "--rate", "20"]) == 0
    err = capsys.readouterr().err
    assert "timeseries.csv: 120/120 rows" in err
    assert "analysis.npz: 20/20 arrays" in err
    assert "fig8_support_torques.png: figure 4/4" in err


def test_a_symbolic_link_as_out_is_refused(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    assert main(["analyze", "--out", str(tmp_path / "link"), *FAST]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]
    assert list((tmp_path / "real").iterdir()) == []


@pytest.mark.parametrize(
    ("limit_name", "field", "flag"),
    [("RLIMIT_AS", "VmSize", "ulimit -v"), ("RLIMIT_DATA", "VmData", "ulimit -d")],
)
def test_the_memory_bound_names_the_limit_and_its_ulimit_flag(monkeypatch, limit_name, field, flag):
    import resource

    import hexdyn.memory

    limits = {"RLIMIT_AS": resource.RLIM_INFINITY, "RLIMIT_DATA": resource.RLIM_INFINITY}
    limits[limit_name] = 5 * 2**30
    monkeypatch.setattr(hexdyn.memory, "meminfo_available_bytes", lambda: None)
    monkeypatch.setattr(hexdyn.memory, "cgroup_available_bytes", lambda: None)
    monkeypatch.setattr(hexdyn.memory, "status_bytes", lambda name: 2**30 if name == field else 0)
    by_number = {getattr(resource, name): value for name, value in limits.items()}
    monkeypatch.setattr(
        hexdyn.memory.resource, "getrlimit", lambda which: (by_number[which], by_number[which])
    )
    assert hexdyn.memory.available_bytes() == (4 * 2**30, f"the {limit_name} limit ({flag})")
