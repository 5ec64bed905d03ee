"""``hexdyn report``: the self-contained HTML page of an analysis folder and of a sweep folder."""

from __future__ import annotations

import base64
import csv
import json
import re
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from chromium import start_browser
from hexdyn.cli import main
from hexdyn.errors import InputError
from hexdyn.report.folders import read_sweep_folder
from hexdyn.report.html import write_report
from hexdyn.report.pareto import objective_pairs, pareto_mask

pytestmark = pytest.mark.filterwarnings(
    "ignore:zmq.eventloop.ioloop is deprecated:DeprecationWarning"  # meshcat 0.3.2's import
)


class Tables(HTMLParser):
    """The tables (by id), images and outer-page references of an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.values: dict[str, list[list[str]]] = {}
        self.images: list[str] = []
        self.references: list[str] = []
        self.iframes: list[dict[str, str]] = []
        self._table: str | None = None
        self._cell: list[str] | None = None
        self._row: list[str] = []
        self._row_values: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for name in ("src", "href"):
            if name in a and tag != "iframe":
                self.references.append(a[name])
        if tag == "table":
            self._table = a.get("id") or f"table{len(self.tables)}"
            self.tables[self._table] = []
            self.values[self._table] = []
        elif tag == "tr":
            self._row, self._row_values = [], []
        elif tag in ("td", "th"):
            self._cell = []
            self._row_values.append(a.get("data-value", ""))
        elif tag == "img":
            self.images.append(a["src"])
        elif tag == "iframe":
            self.iframes.append(a)

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._table is not None:
            self.tables[self._table].append(self._row)
            self.values[self._table].append(self._row_values)
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parse(text: str) -> Tables:
    parser = Tables()
    parser.feed(text)
    return parser


# --------------------------------------------------------------------------- analysis
@pytest.fixture(scope="module")
def analysis_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis") / "run"
    assert main(["analyze", "--out", str(out), "--rate", "25", "--cycles", "1", "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def analysis_report(analysis_dir):
    path = analysis_dir.parent / "report.html"
    assert main(["report", str(analysis_dir), "-o", str(path)]) == 0
    return path


def test_analysis_report_tables_match_the_run_arrays(analysis_dir, analysis_report):
    """The joint table's peaks are the run's |tau| maxima read back from analysis.npz."""
    page = parse(analysis_report.read_text(encoding="utf-8"))
    with np.load(analysis_dir / "analysis.npz") as data:
        tau = data["tau"]
        forces = data["foot_forces"]
        names = [str(n) for n in data["joint_names"]]
    header, *rows = page.tables["joints"]
    assert header[0] == "joint" and header[1].startswith("peak |tau|")
    assert [r[0] for r in rows] == names
    peaks = [float(v[1]) for v in page.values["joints"][1:]]
    np.testing.assert_allclose(peaks, np.abs(tau).max(axis=0), rtol=1e-12)
    legs = page.values["legs"][1:]
    np.testing.assert_allclose(
        [float(v[2]) for v in legs], np.linalg.norm(forces, axis=-1).max(axis=0), rtol=1e-9
    )
    summary = json.loads((analysis_dir / "summary.json").read_text())
    assert summary["gait"] in analysis_report.read_text(encoding="utf-8")


def test_analysis_report_robot_is_the_default_hexapod(analysis_report):
    """The robot table's mass is Pinocchio's total mass of the default URDF, its legs six."""
    import pinocchio as pin

    from hexdyn.model import load_robot

    page = parse(analysis_report.read_text(encoding="utf-8"))
    pairs = {
        row[0]: value[1]  # the cell's full-precision value (its text is rounded)
        for table in ("table0", "table1", "table2")
        for row, value in zip(page.tables.get(table, []), page.values.get(table, []), strict=True)
        if len(row) == 2
    }
    robot = load_robot()
    assert pairs["robot"] == robot.model.name == "hexapod"
    mass = float(pairs["mass (kg)"])
    assert mass == pytest.approx(pin.computeTotalMass(robot.model), rel=1e-9)
    assert float(pairs["legs"]) == len(robot.legs) == 6
    assert len(page.tables["legs"]) == 1 + 6


def test_analysis_report_inlines_every_figure(analysis_dir, analysis_report):
    page = parse(analysis_report.read_text(encoding="utf-8"))
    pngs = sorted(analysis_dir.glob("*.png"))
    assert len(pngs) == 4
    inlined = [base64.b64decode(src.split(",", 1)[1]) for src in page.images]
    assert inlined == [p.read_bytes() for p in pngs]


def test_analysis_report_is_self_contained(analysis_report):
    text = analysis_report.read_text(encoding="utf-8")
    page = parse(text)
    # the outer page refers to nothing but data: URIs; the replay is inline (srcdoc)
    assert page.references and all(r.startswith("data:") for r in page.references)
    (frame,) = page.iframes
    assert "src" not in frame and "MeshCat.Viewer" in frame["srcdoc"]
    assert "default-src 'none'" in text and "connect-src 'none'" in text


def test_sizing_table_when_present(analysis_dir, tmp_path):
    sized = tmp_path / "sized"
    argv = ["size", "--actuator", "MX-64", "--out", str(sized), "--rate", "25", "--no-figures"]
    assert main(argv) in (0, 1)
    sizing = json.loads((sized / "sizing.json").read_text())
    path = tmp_path / "with-sizing.html"
    written = write_report(analysis_dir, path, replay=False, sizing=sized)
    assert not written.replay and written.kind == "analysis"
    page = parse(path.read_text(encoding="utf-8"))
    _, *rows = page.tables["sizing"]
    assert [r[1] for r in rows] == [j["actuator"] for j in sizing["joints"]] == ["MX-64"] * 18
    peaks = [float(v[2]) for v in page.values["sizing"][1:]]
    assert peaks == [j["peak_torque_Nm"] for j in sizing["joints"]]
    # without it, no sizing section
    write_report(analysis_dir, tmp_path / "plain.html", replay=False)
    assert "sizing" not in parse((tmp_path / "plain.html").read_text()).tables


def test_replay_that_cannot_be_built_is_a_note(analysis_dir, tmp_path, capsys):
    from hexdyn.model import example_robot_urdf

    path = tmp_path / "noted.html"
    written = write_report(analysis_dir, path, urdf=example_robot_urdf("solo12"))
    assert not written.replay
    assert any("replay left out" in n and "columns" in n for n in written.notes)
    assert "replay left out" in path.read_text()


def test_bad_report_inputs_end_with_one_line(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", str(empty), "-o", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "holds neither summary.json" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert main(["report", str(tmp_path / "nowhere"), "-o", str(tmp_path / "x.html")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    (empty / "summary.json").write_text("[1, 2]")
    assert main(["report", str(empty), "-o", str(tmp_path / "x.html")]) == 2
    assert "not an object" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def _meta_of(srcdoc: str) -> dict:
    """The ``hexdyn-meta`` block of an embedded replay page."""
    found = re.search(
        r'<script type="application/json" id="hexdyn-meta">(.*?)</script>', srcdoc, re.S
    )
    assert found is not None
    return json.loads(found.group(1))


@pytest.fixture(scope="module")
def implausible_run(tmp_path_factory):
    """``hexdyn analyze --allow-implausible-inertia`` of a quadruped with placeholder inertials."""
    import robot_corpus as corpus

    folder = tmp_path_factory.mktemp("implausible")
    case = corpus.placeholder_inertial_quadruped(folder)
    out = folder / "run"
    argv = ["analyze", "--urdf", str(case.path), "--gait", "trot", "--rate", "20"]
    argv += ["--no-figures", "--quiet", "--allow-implausible-inertia", "--out", str(out)]
    assert main(argv) == 0
    return out


def test_report_of_an_allowed_implausible_robot_is_marked_and_replays_it(implausible_run, tmp_path):
    """A run made with --allow-implausible-inertia: its notes head the page and the replay."""
    import html
    import xml.etree.ElementTree as ET

    out = implausible_run
    notes = json.loads((out / "summary.json").read_text(encoding="utf-8"))["model_notes"]
    assert notes[0].startswith("IMPLAUSIBLE MASS PROPERTIES accepted")
    # the corpus gives every link a placeholder inertial: each is named, and the total mass
    urdf = out.parent / "robot.urdf"
    links = [link.get("name") for link in ET.parse(urdf).getroot().iter("link")
             if link.find("inertial") is not None]
    assert len(links) == 13  # the trunk and three links on each of four legs
    assert all(any(note.startswith(f"link {name!r}") for note in notes) for name in links)
    assert any(note.startswith("total mass") for note in notes)
    path = tmp_path / "report.html"
    written = write_report(out, path)
    assert written.replay, written.notes
    assert not any("allow-implausible-inertia" in n for n in written.notes)
    text = path.read_text(encoding="utf-8")
    # every note in the block before the first section, the block right under the title
    top = text[text.index("<h1>") : text.index("<h2>")]
    block = top[top.index('id="model-notes"') :]
    assert all(html.escape(note) in block for note in notes)
    # the replay drawn from the robot the run analysed, and marked with the same notes
    (frame,) = parse(text).iframes
    srcdoc = frame["srcdoc"]
    assert "IMPLAUSIBLE MASS PROPERTIES accepted" in srcdoc
    assert _meta_of(srcdoc)["model_notes"] == notes


def test_report_of_a_plausible_robot_has_no_model_notes(analysis_report):
    text = analysis_report.read_text(encoding="utf-8")
    assert 'id="model-notes"' not in text and "IMPLAUSIBLE" not in text
    (frame,) = parse(text).iframes
    assert _meta_of(frame["srcdoc"])["model_notes"] == []


def test_report_replay_draws_the_payload_on_the_trunk(tmp_path):
    """--payload 2@0.03,-0.02,0.05: the embedded replay has the cube where the trunk carries it."""
    import umsgpack

    out = tmp_path / "run"
    argv = ["analyze", "--out", str(out), "--rate", "25", "--cycles", "1", "--quiet"]
    argv += ["--no-figures", "--payload", "2@0.03,-0.02,0.05", "--body-rpy-end", "3", "-2", "5"]
    assert main(argv) == 0
    info = json.loads((out / "summary.json").read_text(encoding="utf-8"))["info"]
    assert info["payload_kg"] == 2.0 and info["payload_com_m"] == [0.03, -0.02, 0.05]
    written = write_report(out, tmp_path / "report.html")
    assert written.replay, written.notes
    (frame,) = parse(written.path.read_text(encoding="utf-8")).iframes
    srcdoc = frame["srcdoc"]
    assert _meta_of(srcdoc)["payload"]["kg"] == 2.0
    commands = [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r'hexdynCommand\("([A-Za-z0-9+/=]+)"\)', srcdoc)
    ]
    paths = {c["path"] for c in commands if c["type"] == "set_object"}
    assert "/meshcat/payload/shape" in paths
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    (clip,) = [a["clip"] for a in animation["animations"] if a["path"] == "/meshcat/payload"]
    (track,) = [tr for tr in clip["tracks"] if tr["name"] == ".position"]
    drawn = np.frombuffer(track["values"].data, dtype="<f4").reshape(-1, 3)
    with np.load(out / "analysis.npz") as data:
        q = data["q"]
    # the trunk (the hexapod's free-flyer) turns the centre by its quaternion x y z w
    u, w = q[:, 3:6], q[:, 6:7]
    com = np.array([0.03, -0.02, 0.05])
    uv = np.cross(u, com)
    expected = q[:, :3] + com + 2.0 * w * uv + 2.0 * np.cross(u, uv)
    assert np.abs(q[:, 3:6]).max() > 0.03  # the posture turns the trunk
    # every frame shows one sample: its cube is at that sample's trunk pose applied to the centre
    gaps = np.linalg.norm(drawn[:, None, :] - expected[None, :, :], axis=-1)
    assert len(drawn) > 10 and gaps.min(axis=1).max() < 2e-6
    # the centre of mass drawn is the robot's and the payload's together, weighed by hand
    import pinocchio as pin

    from hexdyn.model import load_robot

    bare = load_robot().model
    data = bare.createData()
    mass = pin.computeTotalMass(bare)
    (clip,) = [a["clip"] for a in animation["animations"] if a["path"] == "/meshcat/com_projection"]
    (track,) = [tr for tr in clip["tracks"] if tr["name"] == ".position"]
    com_drawn = np.frombuffer(track["values"].data, dtype="<f4").reshape(-1, 3)
    samples = gaps.argmin(axis=1)
    robot_com = np.array([pin.centerOfMass(bare, data, q[k]) for k in samples])
    both = (mass * robot_com + 2.0 * expected[samples]) / (mass + 2.0)
    np.testing.assert_allclose(com_drawn[:, :2], both[:, :2], atol=2e-6)
    assert np.abs(both - robot_com)[:, :2].min() > 5e-3  # the payload moves it sideways


# --------------------------------------------------------------------------- sweep
def brute_force_front(points: np.ndarray) -> set[int]:
    """Indices no other point dominates (both objectives minimized), by comparing all pairs."""
    front = set()
    for i, p in enumerate(points):
        if not any(np.all(q <= p) and np.any(q < p) for j, q in enumerate(points) if j != i):
            front.add(i)
    return front


@pytest.mark.parametrize("k", [2, 3])
def test_pareto_mask_matches_brute_force(k):
    rng = np.random.default_rng(7)
    for _ in range(20):
        points = np.round(rng.random((40, k)) * 5) / 5  # ties on purpose
        mask = pareto_mask(points, [True] * k)
        assert set(np.flatnonzero(mask)) == brute_force_front(points)
    flipped = pareto_mask(
        np.column_stack([points[:, 0], -points[:, 1], points[:, 2:]]),
        [True, False] + [True] * (k - 2),
    )
    assert np.array_equal(flipped, pareto_mask(points, [True] * k))


def test_pareto_mask_rejects_bad_values():
    with pytest.raises(InputError, match="finite"):
        pareto_mask(np.array([[1.0, np.nan]]), [True, True])
    with pytest.raises(InputError, match="shape"):
        pareto_mask(np.ones((3, 2)), [True])


def write_sweep(folder: Path, rows: list[dict], description: dict | None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    columns = list(dict.fromkeys(c for r in rows for c in r))
    with open(folder / "results.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    if description is not None:
        (folder / "sweep.json").write_text(json.dumps(description))
    return folder


def sweep_rows(n: int = 30) -> list[dict]:
    rng = np.random.default_rng(3)
    rows = []
    for d in range(n):
        tibia, femur = 0.08 + 0.01 * (d % 6), 0.09 + 0.01 * (d // 6)
        failed = d in (4, 17)
        rows.append(
            {
                "design": d,
                "tibia_length": tibia,
                "femur_length": femur,
                "gait": "tripod",
                "force_model": "qp",
                "status": "ValueError: unreachable foot" if failed else "ok",
                "attempts": 1,
                "mass_kg": "" if failed else 3.5 + 4 * tibia + 3 * femur + 0.05 * rng.random(),
                "peak_torque_Nm": "" if failed else 1.0 / tibia + 0.3 * rng.random(),
                "cost_of_transport": "" if failed else 1.0 + rng.random(),
            }
        )
    return rows


@pytest.fixture()
def sweep_dir(tmp_path):
    description = {
        "format": "hexdyn-sweep",
        "parameters": ["tibia_length", "femur_length"],
        "arguments": {"method": "grid", "gait": "tripod"},
        "n_designs": 30,
        "state": "complete",
    }
    return write_sweep(tmp_path / "sweep", sweep_rows(), description)


def test_sweep_reader_finds_parameters_status_and_results(sweep_dir):
    sweep = read_sweep_folder(sweep_dir)
    assert sweep.parameters == ("tibia_length", "femur_length")
    assert sweep.index_column == "design" and sweep.status_column == "status"
    assert sweep.results[:3] == ("mass_kg", "peak_torque_Nm", "cost_of_transport")
    assert len(sweep.rows) == 30 and len(sweep.ok_rows()) == 28
    assert sweep.rows[4]["mass_kg"] is None


def test_sweep_report_fronts_are_the_brute_force_fronts(sweep_dir, tmp_path):
    path = tmp_path / "sweep.html"
    assert main(["report", str(sweep_dir), "-o", str(path)]) == 0
    text = path.read_text(encoding="utf-8")
    page = parse(text)
    ok = [r for r in sweep_rows() if r["status"] == "ok"]
    fronts = [t for name, t in page.tables.items() if name.startswith("table")]
    pairs = objective_pairs(
        ("mass_kg", "peak_torque_Nm", "cost_of_transport"),
        {"mass_kg": True, "peak_torque_Nm": True, "cost_of_transport": True},
    )
    assert pairs == [
        ("mass_kg", "peak_torque_Nm"),
        ("mass_kg", "cost_of_transport"),
        ("peak_torque_Nm", "cost_of_transport"),
    ]
    listed = [t for t in fronts if t and t[0] and t[0][0] == "design" and len(t[0]) == 5]
    assert len(listed) == 3 and len(page.images) == 3
    for (x, y), table in zip(pairs, listed, strict=True):
        points = np.array([[r[x], r[y]] for r in ok])
        expected = {ok[i]["design"] for i in brute_force_front(points)}
        assert {int(row[0]) for row in table[1:]} == expected
    designs = page.tables["designs"]
    assert len(designs) == 31 and designs[0][0] == "design"


def test_sweep_reader_tolerates_other_columns(tmp_path):
    """No sweep.json, no status, no index: the results still make a front and a table."""
    rows = [
        {"trunk_mass": m, "total_mass_kg": 2 + m, "peak_torque_Nm": 3 - m, "note": "x"}
        for m in (0.5, 1.0, 1.5, 2.0)
    ]
    folder = write_sweep(tmp_path / "bare", rows, None)
    sweep = read_sweep_folder(folder)
    assert sweep.index_column is None and sweep.status_column is None
    assert "trunk_mass" in sweep.parameters
    assert sweep.results[:2] == ("total_mass_kg", "peak_torque_Nm")
    written = write_report(folder, tmp_path / "bare.html")
    assert written.kind == "sweep" and written.figures == 1
    empty = write_sweep(tmp_path / "none", [], None)
    (empty / "results.csv").write_text("design,status\n")
    with pytest.raises(InputError, match="hold no designs"):
        write_report(empty, tmp_path / "none.html")


def test_unfinished_sweep_is_read_from_its_chunks(tmp_path):
    """A sweep killed mid-run: the chunks (newer than an earlier run's results.csv) are read,
    in design order, and the page says how many of the designs it holds."""
    rows = sweep_rows(12)
    folder = write_sweep(tmp_path / "killed", rows[:3], None)  # an earlier run's results
    description = {"parameters": ["tibia_length", "femur_length"], "n_designs": 30}
    (folder / "sweep.json").write_text(json.dumps({**description, "state": "running"}))
    (folder / "chunks").mkdir()
    finished = [rows[k] for k in (7, 2, 9, 0, 5, 11, 1, 3, 4, 6, 8, 10)]  # as they finished
    for c in range(3):
        write_sweep(folder / "tmp", finished[4 * c : 4 * c + 4], None)
        (folder / "tmp" / "results.csv").rename(folder / "chunks" / f"rows-{c:06d}.csv")
    sweep = read_sweep_folder(folder)
    assert sweep.table_file == folder / "chunks"
    assert [r["design"] for r in sweep.rows] == list(range(12))
    assert [r["tibia_length"] for r in sweep.rows] == [r["tibia_length"] for r in rows]
    written = write_report(folder, tmp_path / "killed.html")
    assert any("running" in n and "12 of 30" in n for n in written.notes)
    # once complete, results.csv is the table
    (folder / "sweep.json").write_text(json.dumps({**description, "state": "complete"}))
    assert len(read_sweep_folder(folder).rows) == 3


def test_parquet_results_are_read(tmp_path):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    folder = tmp_path / "pq"
    folder.mkdir()
    table = pa.table(
        {
            "design": [0, 1, 2],
            "status": ["ok", "ok", "ok"],
            "mass_kg": [3.0, 2.0, 1.0],
            "peak_torque_Nm": [1.0, 2.0, 3.0],
        }
    )
    pq.write_table(table, folder / "results.parquet")
    sweep = read_sweep_folder(folder)
    assert sweep.table_file.name == "results.parquet" and len(sweep.ok_rows()) == 3


# --------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    yield from start_browser(tmp_path_factory)


def trunk_pixels(image: np.ndarray) -> int:
    """Pixels of the hexapod trunk's orange (as tests/test_viz.py counts them)."""
    from test_viz import trunk_pixels as count

    return count(image)


@pytest.mark.browser
def test_browser_shows_the_analysis_report_and_plays_its_replay(browser, analysis_report):
    before = len(browser.requested_urls())
    browser.open(analysis_report.as_uri())
    frame = "document.getElementById('hexdyn-replay').contentWindow"
    browser.wait_for(
        f"{frame}.viewer !== undefined && {frame}.viewer.animator.actions.length > 0",
        timeout_s=90,
    )
    assert browser.evaluate(f"{frame}.viewer.animator.playing") is True
    browser.evaluate("document.getElementById('hexdyn-replay').scrollIntoView()")
    deadline = time.monotonic() + 60
    while (orange := trunk_pixels(browser.screenshot("report-replay"))) < 300:
        assert time.monotonic() < deadline, f"only {orange} trunk pixels in the embedded replay"
        time.sleep(0.5)
    shown = browser.evaluate(
        "Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length"
    )
    assert shown == 4
    urls = browser.requested_urls()[before:]
    assert all(u.startswith(("file://", "data:", "about:")) for u in urls), urls
    assert browser.exceptions() == []


@pytest.mark.browser
def test_browser_shows_the_model_notes_first_and_the_marked_replay(
    browser, implausible_run, tmp_path
):
    path = tmp_path / "implausible.html"
    assert main(["report", str(implausible_run), "-o", str(path)]) == 0
    browser.open(path.as_uri())
    frame = "document.getElementById('hexdyn-replay').contentWindow"
    browser.wait_for(
        f"{frame}.viewer !== undefined && {frame}.viewer.animator.actions.length > 0",
        timeout_s=90,
    )
    # the notes' box is drawn, in red, right under the title and above every section
    box = browser.evaluate(
        "(() => { const b = document.getElementById('model-notes').getBoundingClientRect();"
        " const h = document.querySelector('h2').getBoundingClientRect();"
        " return [b.top, b.height, h.top, getComputedStyle("
        "document.getElementById('model-notes')).color]; })()"
    )
    top, height, first_section, color = box
    assert 0 <= top < 150 and height > 100 and top + height <= first_section, box
    assert color == "rgb(176, 0, 32)"
    legend = browser.evaluate(f"{frame}.document.querySelector('.model-note').innerText")
    assert legend.startswith("IMPLAUSIBLE MASS PROPERTIES accepted")
    assert browser.exceptions() == []


@pytest.mark.browser
def test_browser_sorts_the_sweep_table(browser, sweep_dir, tmp_path):
    path = tmp_path / "sweep.html"
    write_report(sweep_dir, path)
    browser.open(path.as_uri())
    column = (
        "Array.from(document.querySelectorAll('#designs thead th')).findIndex("
        "th => th.textContent === 'mass_kg')"
    )
    index = browser.evaluate(column)
    assert index > 0
    values = (
        f"Array.from(document.querySelectorAll('#designs tbody tr')).map("
        f"r => r.cells[{index}].getAttribute('data-value'))"
    )
    masses = [float(r["mass_kg"]) for r in sweep_rows() if r["mass_kg"] != ""]
    for order in (sorted(masses), sorted(masses, reverse=True)):
        browser.evaluate(f"document.querySelectorAll('#designs thead th')[{index}].click()")
        browser.wait_for(f"{values}[0] !== null")
        shown = browser.evaluate(values)
        assert [float(v) for v in shown[:28]] == order
        assert shown[28:] == ["", ""]  # the failed designs last, either way
    assert re.search(r'aria-sort="descending"', browser.evaluate("document.body.innerHTML"))
    assert browser.exceptions() == []
