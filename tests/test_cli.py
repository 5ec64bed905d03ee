"""The command line: every command runs, writes what it says, and fails in one line."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hexdyn.cli import main
from hexdyn.plan import GaitPlan

ROOT = Path(__file__).resolve().parents[1]


def test_an_unwritable_out_fails_before_any_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["analyze", "--out", str(blocker / "sub")]) == 2
    captured = capsys.readouterr()
    assert "cannot create the output folder" in captured.err
    assert "planned" not in captured.err  # nothing was computed


def test_results_are_readable_by_others(tmp_path):
    import os

    assert main(["analyze", "--out", str(tmp_path), "--rate", "20", "--quiet", "--no-figures"]) == 0
    mask = os.umask(0)
    os.umask(mask)
    for name in ("timeseries.csv", "summary.json", "analysis.npz"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~mask


def test_analyze_writes_series_summary_and_figures(tmp_path, capsys):
    assert main(["analyze", "--out", str(tmp_path), "--rate", "50", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "middle_left_femur_joint" in out and "peak |f|" in out
    for name in ("timeseries.csv", "summary.json", "analysis.npz", "fig5_foot_forces.png",
                 "fig6_swing_terms_left.png", "fig7_swing_terms_right.png",
                 "fig8_support_torques.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_samples"] == round(50 * GaitPlan().cycle_time_s)  # one cycle at 50 Hz
    assert summary["force_model"] == "qp"
    # the CSV and the NPZ hold the same torques, and each is the sum of its terms
    arrays = np.load(tmp_path / "analysis.npz")
    csv = np.genfromtxt(tmp_path / "timeseries.csv", delimiter=",", names=True)
    for j, joint in enumerate(arrays["joint_names"]):
        tau = csv[f"{joint}_tau_Nm"]
        np.testing.assert_allclose(tau, arrays["tau"][:, j], rtol=1e-9, atol=1e-9)
        terms = sum(csv[f"{joint}_tau_{key}_Nm"] for key in ("M", "H", "G", "F"))
        np.testing.assert_allclose(terms, tau, rtol=1e-8, atol=1e-8)
    assert (tmp_path / "fig5_foot_forces.png").read_bytes()[:4] == b"\x89PNG"


def test_analyze_in_the_papers_support_mode_reports_the_jumps(tmp_path, capsys):
    argv = ["analyze", "--support-mode", "paper", "--out", str(tmp_path), "--quiet"]
    assert main([*argv, "--no-figures", "--rate", "50"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("joins"))
    jump = float(line.split("largest jump ")[1].split(" deg")[0])
    assert jump > 0.01  # the degree-6 fit's ends miss the swing's by a measurable angle


def test_paper_prints_and_writes_every_number(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path)]) == 0
    rows = json.loads((tmp_path / "paper.json").read_text())
    assert {"quantity", "unit", "paper", "hexdyn"} <= set(rows[0])
    quantities = [row["quantity"] for row in rows]
    assert any("middle legs" in q and "force" in q for q in quantities)
    assert any("joint-1" in q for q in quantities)
    force = next(r for r in rows if r["quantity"] == "peak foot force, middle legs")
    assert force["hexdyn"] == pytest.approx(19.7, rel=0.01)
    assert "19.700" in capsys.readouterr().out


def test_tables_writes_csv_and_markdown(tmp_path, capsys):
    assert main(["tables", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "Table 3" in text and "Table 4" in text
    table = np.genfromtxt(tmp_path / "tables.csv", delimiter=",", names=True, dtype=None,
                          encoding=None)
    swing = table[table["table"] == "swing"]
    assert len(swing) == 18  # 3 joints x 6 coefficients
    # Table 3 of the paper: the swing starts at rest at the lift-off angles 110.0, -20.8 and
    # -61.8 deg (a_0 and a_1 of each joint's quintic)
    start = swing[swing["coefficient"] == 0]
    np.testing.assert_allclose(start["hexdyn_deg"], [110.0, -20.8, -61.8], atol=0.1)
    np.testing.assert_allclose(start["paper_deg"], [110.0, -20.8, -61.8])
    assert np.all(swing[swing["coefficient"] == 1]["hexdyn_deg"] == 0.0)
    # the Markdown table holds the CSV's numbers
    markdown = (tmp_path / "tables.md").read_text()
    md_rows = [
        line.strip("|").split("|")
        for line in markdown.splitlines()
        if line.startswith("| swing") or line.startswith("| support")
    ]
    assert len(md_rows) == len(table)
    for cells, row in zip(md_rows, table, strict=True):
        assert float(cells[3]) == pytest.approx(row["hexdyn_deg"], abs=5e-5)


def test_urdf_renders_a_variant(tmp_path):
    target = tmp_path / "long.urdf"
    assert main(["urdf", "--set", "tibia_length=0.12", "-o", str(target)]) == 0
    assert 'length="0.12"' in target.read_text()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "--mu", "-1"], r"mu must be finite and > 0"),
        (["analyze", "--gait", "gallop"], r"unknown gait 'gallop'"),
        (["analyze", "--solver", "nosuch"], r"unknown QP solver 'nosuch'"),
        (["analyze", "--rate", "0"], r"rate"),
        (["info", "--urdf", "missing.urdf"], r"does not exist"),
        (["urdf", "--set", "tibia_length=-1"], r"'tibia_length' = -1 must be > 0"),
        (["urdf", "--set", "nonsense"], r"expected NAME=VALUE"),
        (["urdf", "--xacro", "missing.xacro"], r"xacro file missing.xacro does not exist"),
        (["urdf", "-o", "/proc/no/such.urdf"], r"cannot write /proc/no/such.urdf"),
        (["paper", "--legs", "missing.toml"], r"leg map missing.toml does not exist"),
        (["tables", "--out", "/etc/hostname"], r"is a file, not a folder"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, message, capsys, tmp_path):
    needs_out = argv[0] in ("analyze", "paper") and "--out" not in argv
    code = main([*argv, *(["--out", str(tmp_path)] if needs_out else [])])
    err = capsys.readouterr().err
    assert code == 2
    assert re.search(message, err), err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith(f"hexdyn {argv[0]}: error:")


def test_the_installed_command_runs(tmp_path):
    script = Path(sys.executable).parent / "hexdyn"
    assert script.exists(), "the hexdyn console script is installed beside the interpreter"
    result = subprocess.run([str(script), "info"], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert "6 legs" in result.stdout


def test_readme_python_example_runs_and_prints_the_papers_angles(capsys):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", readme, flags=re.S)
    assert blocks, "the README has a Python example"
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    assert "109.93" in capsys.readouterr().out


def test_readme_starts_with_the_two_setup_commands():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = re.findall(r"```bash\n(.*?)```", readme, flags=re.S)
    assert "pip install -e" in commands[0] and "hexdyn analyze" in commands[0]
    assert commands[1].strip() == "bash .ci/run"
    assert "python -m pytest" in (ROOT / ".ci" / "run").read_text()


def test_replay_writes_one_self_contained_html(tmp_path, capsys):
    target = tmp_path / "cycle.html"
    assert main(["replay", "--html", str(target), "--rate", "50"]) == 0
    size = target.stat().st_size
    assert 0 < size < 10e6
    text = target.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=[\"']https?://", text)
    assert "wrote" in capsys.readouterr().out
