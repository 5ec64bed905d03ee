"""hexdyn.sweep end to end: the same rows on every backend, checked against direct analyses."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hexdyn
from hexdyn.errors import OutputError, ParameterError, SchedulerError
from hexdyn.stance import default_plan
from hexdyn.sweep.backends import run_local
from hexdyn.sweep.variant import rendered_robot

RATE = 20.0  # 120 samples a tripod cycle: quick designs
SPACE = {
    "tibia_length": [0.09, 0.12],
    "trunk_mass": [-1.0, 2.5],  # -1 kg: a design that cannot be built, a row all the same
    "body_height_m": [0.12, 0.3],  # 0.3 m: beyond the legs' reach, a row all the same
}


@pytest.fixture(scope="module")
def local_one():
    return hexdyn.sweep(SPACE, rate_hz=RATE, workers=1)


def test_rows_are_ordered_and_failures_are_rows(local_one):
    rows = local_one
    assert list(rows["design"]) == list(range(8))
    bad_mass = rows["trunk_mass"] < 0
    wrong_mass = rows.loc[bad_mass, "status"]
    assert wrong_mass.str.startswith("ParameterError: parameter 'trunk_mass'").all()
    high = (rows["body_height_m"] == 0.3) & ~bad_mass
    assert rows.loc[high, "status"].str.startswith("UnreachableTarget").all()
    ok = rows["status"] == "ok"
    assert ok.sum() == 2
    assert rows.loc[~ok, "peak_torque_Nm"].isna().all()
    assert (rows.loc[~ok, "n_samples"] == -1).all()
    assert (rows.loc[ok, "n_samples"] == 120).all()
    assert (rows["attempts"] == 1).all()


def test_rows_match_a_direct_analysis_of_the_rendered_design(local_one):
    """Spot check: each ok row against hexdyn.analyze of the xacro-rendered, URDF-loaded robot."""
    from hexdyn.sizing import suggest

    for row in local_one[local_one["status"] == "ok"].to_dict("records"):
        overrides = {"tibia_length": row["tibia_length"], "trunk_mass": row["trunk_mass"]}
        robot = rendered_robot(overrides)
        plan = dataclasses.replace(default_plan(robot), body_height_m=row["body_height_m"])
        result = hexdyn.analyze(robot, "tripod", force_model="qp", rate_hz=RATE, plan=plan)
        tau = result.tau
        assert row["peak_torque_Nm"] == pytest.approx(np.abs(tau).max(), abs=1e-9)
        assert row["rms_torque_Nm"] == pytest.approx(np.sqrt((tau**2).mean(axis=0)).max(), abs=1e-9)
        femur = [j for j, name in enumerate(result.joint_names) if "femur" in name]
        assert row["peak_torque_femur_Nm"] == pytest.approx(np.abs(tau[:, femur]).max(), abs=1e-9)
        assert row["mass_kg"] == pytest.approx(robot.total_mass_kg, abs=1e-12)
        # the trunk mass given plus the six legs of Table 5
        assert row["mass_kg"] == pytest.approx(row["trunk_mass"] + 6 * (0.152 + 0.040 + 0.106))
        forces = np.linalg.norm(result.foot_forces, axis=2).max()
        assert row["peak_foot_force_N"] == pytest.approx(forces, abs=1e-9)
        assert row["min_stability_margin_m"] == pytest.approx(result.stability_margin.min())
        report = suggest(result)
        assert row["cost_of_transport"] == pytest.approx(report.cost_of_transport, rel=1e-9)
        assert row["actuator_femur"] == report.actuators[result.joint_names[1]].name


def test_two_workers_give_the_same_rows_to_the_last_bit(local_one):
    two = hexdyn.sweep(SPACE, rate_hz=RATE, workers=2)
    pd.testing.assert_frame_equal(two, local_one, check_exact=True)


def test_dask_local_cluster_gives_the_same_rows_to_the_last_bit(local_one):
    pytest.importorskip("distributed")
    rows = hexdyn.sweep(SPACE, rate_hz=RATE, backend="dask", workers=2)
    pd.testing.assert_frame_equal(rows, local_one, check_exact=True)


def test_a_scheduler_that_does_not_answer_is_a_clear_error_within_the_timeout():
    pytest.importorskip("distributed")
    with socket.socket() as sock:  # a free port nobody listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    start = time.monotonic()
    with pytest.raises(SchedulerError, match=rf"tcp://127.0.0.1:{port} did not answer within 2 s"):
        hexdyn.sweep({"tibia_length": [0.1]}, backend="dask",
                     scheduler=f"tcp://127.0.0.1:{port}", connect_timeout_s=2.0)
    assert time.monotonic() - start < 60.0  # not a hang


def _silent_port() -> int:
    with socket.socket() as sock:  # a free port nobody listens on
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_a_scheduler_that_does_not_answer_leaves_the_sweep_folder_as_it_was(tmp_path):
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{_silent_port()}"
    new = tmp_path / "new"
    with pytest.raises(SchedulerError, match="did not answer"):
        hexdyn.sweep({"tibia_length": [0.1]}, backend="dask", scheduler=address,
                     connect_timeout_s=1.0, out=new)
    assert not new.exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SchedulerError, match="did not answer"):
        hexdyn.sweep({"tibia_length": [0.1]}, backend="dask", scheduler=address,
                     connect_timeout_s=1.0, out=empty)
    assert list(empty.iterdir()) == []
    # a sweep folder to resume: not a byte changed, no chunk or results added
    kept = tmp_path / "kept"
    space = {"trunk_mass": [-1.0, 2.5]}  # the -1 kg design fails at once: a quick first run
    hexdyn.sweep(space, rate_hz=RATE, workers=1, sizing=False, out=kept)
    (kept / "chunks" / sorted(os.listdir(kept / "chunks"))[0]).unlink()  # designs to resume
    before = {p: p.read_bytes() for p in kept.rglob("*") if p.is_file()}
    with pytest.raises(SchedulerError, match="did not answer"):
        hexdyn.sweep(space, rate_hz=RATE, sizing=False, backend="dask", scheduler=address,
                     connect_timeout_s=1.0, out=kept)
    assert {p: p.read_bytes() for p in kept.rglob("*") if p.is_file()} == before


def test_the_sweep_errors_and_return_type_are_the_package_s():
    import typing

    from hexdyn.sweep import backends

    assert backends.SchedulerError is SchedulerError is hexdyn.SchedulerError
    assert issubclass(SchedulerError, hexdyn.HexdynError)
    with pytest.raises(hexdyn.HexdynError, match="not an address"):
        hexdyn.sweep({"tibia_length": [0.1]}, backend="dask", scheduler="localhost:8786")
    hints = typing.get_type_hints(hexdyn.sweep, localns={"pd": pd})
    assert hints["return"] is pd.DataFrame


def test_the_progress_bar_shows_designs_done_failed_rate_and_time_left(capsys):
    hexdyn.sweep({"trunk_mass": [-1.0, 2.5, 3.0]}, rate_hz=RATE, workers=1, sizing=False,
                 progress=True)
    err = capsys.readouterr().err
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert "3/3" in last and "failed=1" in last  # the -1 kg trunk
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d, +[\d.]+(s/)?design", last), last


def test_bad_arguments_fail_before_any_work(tmp_path):
    with pytest.raises(ParameterError, match=r"valid: .*tibia_length.*body_height_m"):
        hexdyn.sweep({"tibia": [0.1]})
    with pytest.raises(ParameterError, match=r"low 0\.2 must be < high 0\.1"):
        hexdyn.sweep({"tibia_length": (0.2, 0.1)}, method="lhs", n=3)
    with pytest.raises(ParameterError, match="empty"):
        hexdyn.sweep({"tibia_length": []})
    with pytest.raises(ParameterError, match="gait"):
        hexdyn.sweep({"gait": ["gallop"]})
    with pytest.raises(hexdyn.InputError, match="backend"):
        hexdyn.sweep({"tibia_length": [0.1]}, backend="spark")
    with pytest.raises(hexdyn.InputError, match="workers"):
        hexdyn.sweep({"tibia_length": [0.1]}, workers=0)
    assert not any(tmp_path.iterdir())


def test_a_worker_that_dies_is_retried_once_then_its_design_says_so(tmp_path):
    marker = tmp_path / "died"
    items = [(0, (2.0, "", "")), (1, (3.0, "always", "")), (2, (4.0, "once", str(marker))),
             (3, (5.0, "", ""))]
    import sweep_tasks

    outcomes = list(run_local(sweep_tasks.square, items, workers=2))
    by_index = {o.index: o for o in outcomes}
    assert sorted(o.index for o in outcomes) == [0, 1, 2, 3]  # each once
    assert by_index[1].row is None and by_index[1].attempts == 2
    assert marker.exists()  # design 2 did kill a worker once, and then came through
    assert [by_index[i].row for i in (0, 2, 3)] == [{"square": 4.0}, {"square": 16.0},
                                                    {"square": 25.0}]


def test_a_design_that_kills_its_worker_is_a_row(monkeypatch):
    import importlib

    import sweep_tasks

    # hexdyn.sweep is the function at the top level; its module is reached by import
    monkeypatch.setattr(importlib.import_module("hexdyn.sweep.run"), "run_design",
                        sweep_tasks.die_on_short_tibia)
    rows = hexdyn.sweep({"tibia_length": [0.08, 0.1]}, rate_hz=RATE, workers=2, sizing=False)
    assert rows.loc[0, "status"].startswith("WorkerDied: ")
    assert rows.loc[0, "attempts"] == 2
    assert rows.loc[1, "status"] == "ok" and rows.loc[1, "attempts"] == 1


# ------------------------------------------------------------------ nothing lost
RESUME_SPACE = {"tibia_length": [0.09, 0.1, 0.11, 0.12, 0.13, 0.14], "femur_length": [0.1, 0.13]}
RESUME_SCRIPT = """
import sys
import hexdyn
if __name__ == "__main__":
    hexdyn.sweep({space!r}, rate_hz={rate!r}, workers=1, out=sys.argv[1], chunk_rows=1,
                 sizing=False)
"""


def chunk_designs(folder: Path) -> list[int]:
    designs = []
    for path in sorted((folder / "chunks").glob("rows-*")):
        designs.extend(pd.read_parquet(path)["design"] if path.suffix == ".parquet"
                       else pd.read_csv(path)["design"])
    return [int(d) for d in designs]


def test_a_killed_sweep_resumes_with_only_the_missing_designs(tmp_path):
    out = tmp_path / "sweep"
    script = tmp_path / "run_sweep.py"
    script.write_text(RESUME_SCRIPT.format(space=RESUME_SPACE, rate=RATE))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, str(script), str(out)], env=env,
                            start_new_session=True, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while len(chunk_designs(out)) < 3 if (out / "chunks").is_dir() else True:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, mid-run
        proc.wait()
    before = chunk_designs(out)
    assert 3 <= len(before) < 12
    state = json.loads((out / "sweep.json").read_text())
    assert state["state"] == "running" and state["n_designs"] == 12

    rows = hexdyn.sweep(RESUME_SPACE, rate_hz=RATE, workers=1, out=out, chunk_rows=1,
                        sizing=False)
    after = chunk_designs(out)
    assert after[: len(before)] == before  # the first run's chunks are kept as they were
    assert sorted(after) == list(range(12))  # every design once: none twice, none lost
    assert list(rows["design"]) == list(range(12))
    assert (rows["status"] == "ok").all()
    assert json.loads((out / "sweep.json").read_text())["state"] == "complete"
    # the rows read back from the chunks are the bits of a sweep that was never interrupted
    fresh = hexdyn.sweep(RESUME_SPACE, rate_hz=RATE, workers=2, sizing=False)
    pd.testing.assert_frame_equal(rows, fresh, check_exact=True)
    on_disk = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(on_disk, fresh, check_exact=True, check_dtype=False)
    from_csv = pd.read_csv(out / "results.csv", keep_default_na=False,
                           na_values={c: [""] for c in fresh.columns if fresh[c].dtype != object})
    np.testing.assert_array_equal(from_csv["peak_torque_Nm"], fresh["peak_torque_Nm"])

    # a finished sweep started again computes nothing; other arguments are refused
    again = hexdyn.sweep(RESUME_SPACE, rate_hz=RATE, workers=1, out=out, sizing=False)
    pd.testing.assert_frame_equal(again, fresh, check_exact=True)
    assert sorted(chunk_designs(out)) == list(range(12))
    with pytest.raises(OutputError, match="other arguments"):
        hexdyn.sweep(RESUME_SPACE, rate_hz=RATE * 2, workers=1, out=out, sizing=False)


def test_on_dask_a_worker_that_dies_is_retried_once_then_its_design_says_so(tmp_path):
    pytest.importorskip("distributed")
    import sweep_tasks
    from hexdyn.sweep.backends import run_dask

    marker = tmp_path / "died"
    items = [(0, (2.0, "", "")), (1, (3.0, "always", "")), (2, (4.0, "once", str(marker)))]
    outcomes = {o.index: o for o in run_dask(sweep_tasks.square, items, workers=2)}
    assert sorted(outcomes) == [0, 1, 2]
    assert outcomes[1].row is None and outcomes[1].attempts == 2
    assert marker.exists()
    assert outcomes[0].row == {"square": 4.0} and outcomes[0].attempts == 1
    # it died beside no other design, but is blamed only once it has died alone
    assert outcomes[2].row == {"square": 16.0} and outcomes[2].attempts == 1


def test_dask_batches_shrink_to_one_design_at_the_end():
    from hexdyn.sweep.backends import MAX_BATCH, batch_size

    assert batch_size(1000, 2) == MAX_BATCH
    assert batch_size(24, 2) == 3
    assert [batch_size(n, 2) for n in (7, 1, 0)] == [1, 1, 1]


def test_on_dask_a_batch_whose_worker_died_runs_its_designs_alone(tmp_path):
    pytest.importorskip("distributed")
    import sweep_tasks
    from hexdyn.sweep.backends import run_dask

    marker = tmp_path / "died"
    # 40 designs on 2 workers: the first tasks hold 5 designs each, so the killers share theirs
    items = [(i, (float(i), "", "")) for i in range(40)]
    items[3] = (3, (3.0, "always", ""))
    items[12] = (12, (12.0, "once", str(marker)))
    outcomes = {o.index: o for o in run_dask(sweep_tasks.square, items, workers=2)}
    assert sorted(outcomes) == list(range(40))
    assert outcomes[3].row is None and outcomes[3].attempts == 2
    assert marker.exists()
    for i in set(range(40)) - {3}:
        assert outcomes[i].row == {"square": float(i) ** 2}
    # the batch mates of a death ran again alone; none of them is blamed for it
    assert all(outcomes[i].attempts == 1 for i in set(range(40)) - {3, 12})
    assert outcomes[12].attempts == 1  # it died in a batch, then came through alone


def _cluster_client(workers: int, threads: int, allowed_failures: int):
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": allowed_failures}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True,
                               dashboard_address=None, silence_logs=50)
    return cluster, Client(cluster)


def test_on_a_multithreaded_dask_worker_a_design_beside_a_killer_is_not_blamed():
    pytest.importorskip("distributed")
    import sweep_tasks
    from hexdyn.sweep.backends import run_dask

    cluster, client = _cluster_client(workers=1, threads=2, allowed_failures=0)
    items = [(0, (3.0, "always", "")), (1, (5.0, "", ""))]  # both in flight on one worker
    try:
        outcomes = {o.index: o for o in run_dask(sweep_tasks.square, items, workers=None,
                                                 client=client)}
    finally:
        cluster.close()
    assert outcomes[0].row is None and outcomes[0].attempts == 2
    assert outcomes[1].row == {"square": 25.0} and outcomes[1].attempts == 1


def test_a_scheduler_that_retries_tasks_gets_one_design_per_task(tmp_path):
    pytest.importorskip("distributed")
    import sweep_tasks
    from hexdyn.sweep.backends import run_dask, scheduler_retries

    cluster, client = _cluster_client(workers=2, threads=1, allowed_failures=1)
    assert scheduler_retries(client) == 1
    marker = tmp_path / "died"
    items = [(i, (float(i), "", "")) for i in range(40)]
    items[3] = (3, (3.0, "always", ""))
    items[12] = (12, (12.0, "once", str(marker)))
    sizes = []  # the number of designs of every task submitted
    submit = client.submit

    def counted(*args, **kwargs):
        sizes.append(len(args[2]))  # run_batch, task, payloads
        return submit(*args, **kwargs)

    client.submit = counted
    try:
        outcomes = {o.index: o for o in run_dask(sweep_tasks.square, items, workers=None,
                                                 client=client)}
    finally:
        cluster.close()
    assert sorted(outcomes) == list(range(40))
    assert len(sizes) >= 40 and set(sizes) == {1}  # 40 designs in batches of 5 otherwise
    # one design per task: the scheduler's retry of design 12 came through by itself, and the
    # killer, after its first task's two deaths beside other tasks, died twice alone (the
    # scheduler's run and its retry), which counts
    assert marker.exists() and outcomes[12].row == {"square": 144.0}
    assert outcomes[3].row is None and outcomes[3].attempts == 2
    assert all(outcomes[i].attempts == 1 for i in set(range(40)) - {3})
