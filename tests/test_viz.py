"""Tests of the Meshcat replay (hexdyn.viz): frames, scene, HTML export and live server.

The browser tests drive Debian's headless Chromium (``/usr/bin/chromium``, from the apt package
``chromium``) over the DevTools protocol on a pipe (``--remote-debugging-pipe``: no port is
opened), render with SwiftShader's software WebGL, take screenshots and record every network
request the page makes. Where no Chromium is installed they are skipped with the reason.
"""

from __future__ import annotations

import math
import os
import re
import socket
import sys
import threading
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from chromium import Browser, start_browser
from hexdyn.errors import InputError, ViewerError
from hexdyn.kinematics import leg_kinematics
from hexdyn.model import example_robot_urdf, load_robot
from hexdyn.viz import compute_frames, replay, run_replay_cli
from hexdyn.viz.frames import convex_hull_xy

pytestmark = pytest.mark.filterwarnings(
    "ignore:zmq.eventloop.ioloop is deprecated:DeprecationWarning"  # meshcat 0.3.2's import
)

TRUNK_RGB = (0.95, 0.45, 0.10)  # urdf/hexapod.urdf, material trunk_orange
TRIPOD_A = (1, 4, 5)


# --------------------------------------------------------------------------- synthetic cycle
def synthetic_analysis(robot, *, period_s=2.0, rate_hz=100.0, mu=0.5, force_n=13.0):
    """An alternating-tripod cycle: base at z = 0.13 m moving along +x, feet by IK."""
    kin = leg_kinematics(robot)
    t = np.arange(0.0, period_s + 1e-9, 1.0 / rate_hz)
    stride, lift = 0.06, 0.03
    q = np.tile(robot.neutral_configuration(), (len(t), 1))
    q[:, 0] = stride / (0.5 * period_s) * t
    q[:, 2] = 0.13
    n_legs = len(robot.legs)
    contact = np.zeros((len(t), n_legs), dtype=bool)
    forces = np.zeros((len(t), n_legs, 3))
    for i, leg in enumerate(robot.legs):
        phase = (t / period_s + (0.0 if leg.number in TRIPOD_A else 0.5)) % 1.0
        stance = phase < 0.5
        u = np.where(stance, phase / 0.5, (phase - 0.5) / 0.5)
        x = np.where(
            stance, stride / 2 - stride * u, -stride / 2 + stride * (1 - np.cos(np.pi * u)) / 2
        )
        z = np.where(stance, 0.0, lift * np.sin(np.pi * u))
        y = 0.193 if leg.side == "left" else -0.193
        p_leg = np.stack([x, np.full_like(x, y), -0.14 + z], axis=-1)
        q[:, list(leg.idx_q)] = kin[i].ik(p_leg)
        contact[:, i] = stance
        forces[stance, i] = (0.0, 0.0, force_n)
    return SimpleNamespace(robot=robot, t=t, q=q, contact=contact, foot_forces=forces, mu=mu)


@pytest.fixture(scope="module")
def hexapod(robot):
    return robot  # the session's default hexapod (tests/conftest.py)


@pytest.fixture(scope="module")
def cycle(hexapod):
    return synthetic_analysis(hexapod)


@pytest.fixture(scope="module")
def exported(cycle, tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "cycle.html"
    return replay(cycle, html=path)


# --------------------------------------------------------------------------- frames
def test_frames_sample_at_fps_and_match_pinocchio(cycle, hexapod):
    import pinocchio as pin

    frames = compute_frames(cycle, fps=30)
    assert frames.n_frames == 61  # 2 s at 30 fps, both ends
    np.testing.assert_allclose(frames.t_s, np.arange(61) / 30, atol=1e-12)
    np.testing.assert_allclose(cycle.t[frames.sample_index], frames.t_s, atol=0.005 + 1e-12)
    model, data = hexapod.model, hexapod.model.createData()
    k = 17
    q = cycle.q[frames.sample_index[k]]
    pin.framesForwardKinematics(model, data, q)
    for i, leg in enumerate(hexapod.legs):
        np.testing.assert_allclose(
            frames.foot_world[k, i], data.oMf[leg.foot_frame_id].translation, atol=1e-12
        )
    np.testing.assert_allclose(frames.com_world[k], pin.centerOfMass(model, data, q), atol=1e-12)
    # support feet stand on the ground the synthetic cycle puts at z = 0
    assert frames.ground_z_m == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(frames.foot_world[..., 2][frames.contact], 0.0, atol=1e-9)
    assert {s.kind for s in frames.shapes} == {"box", "cylinder", "sphere"}
    assert len(frames.shapes) == 25 and frames.skipped == ()
    trunk = next(s for s in frames.shapes if s.name.startswith("trunk"))
    np.testing.assert_allclose(trunk.rgba[:3], TRUNK_RGB, atol=1e-6)


def test_support_polygon_is_the_support_tripod(cycle, hexapod):
    frames = compute_frames(cycle, fps=30)
    for f in (0, 10, 40):
        corners = frames.support_polygon[f]
        corners = corners[corners >= 0]
        support = {hexapod.legs[i].number for i in np.flatnonzero(frames.contact[f])}
        assert {hexapod.legs[i].number for i in corners} == support
        assert support in ({1, 4, 5}, {2, 3, 6})
        xy = frames.foot_world[f, corners, :2]
        x, y = xy[:, 0], xy[:, 1]
        signed_area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        assert signed_area > 0.0  # counter-clockwise


@pytest.mark.parametrize(
    ("points", "expected"),
    [
        ([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], [0, 1, 2, 3]),
        ([[0, 0], [2, 0], [1, 0]], [0, 1]),  # collinear: a segment
        ([[1, 1], [1, 1]], [0]),
        ([[3, 4]], [0]),
    ],
)
def test_convex_hull_xy(points, expected):
    assert sorted(convex_hull_xy(np.array(points, dtype=float))) == expected


def test_bad_inputs_raise_input_error(cycle):
    bad_q = SimpleNamespace(**{**vars(cycle), "q": cycle.q[:, :-1]})
    with pytest.raises(InputError, match=r"analysis.q must have shape \(N, nq\)"):
        compute_frames(bad_q)
    bad_contact = SimpleNamespace(**{**vars(cycle), "contact": cycle.contact[:, :5]})
    with pytest.raises(InputError, match=r"analysis\.contact must have shape"):
        compute_frames(bad_contact)
    nan_forces = cycle.foot_forces.copy()
    nan_forces[3, 2, 1] = np.nan
    with pytest.raises(InputError, match="foot_forces contains NaN"):
        compute_frames(SimpleNamespace(**{**vars(cycle), "foot_forces": nan_forces}))
    with pytest.raises(InputError, match="mu must be > 0"):
        compute_frames(SimpleNamespace(**{**vars(cycle), "mu": -0.1}))
    with pytest.raises(InputError, match="no attribute 'foot_forces'"):
        compute_frames(
            SimpleNamespace(robot=cycle.robot, t=cycle.t, q=cycle.q, contact=cycle.contact)
        )
    with pytest.raises(InputError, match="fps must be a positive"):
        compute_frames(cycle, fps=0)


# --------------------------------------------------------------------------- scene
def _animation(cycle, **kwargs):
    from meshcat import Visualizer

    from hexdyn.viz.page import RecordingWindow
    from hexdyn.viz.scene import ReplayStyle, draw_scene

    frames = compute_frames(cycle, fps=30)
    style = ReplayStyle.for_frames(frames, **kwargs)
    window = RecordingWindow()
    animation = draw_scene(Visualizer(window=window), frames, style)
    clips = {entry["path"]: entry["clip"] for entry in animation.lower()}
    return frames, style, window, clips


def _array(field):
    """A track's times or values: a float32 msgpack extension, or a plain list."""
    data = getattr(field, "data", None)
    return np.frombuffer(data, dtype="<f4") if data is not None else np.asarray(field)


def _values(track):
    return _array(track["values"])


def _visible_at(track, t_s):
    index = np.searchsorted(_array(track["times"]), t_s + 1e-6, side="right") - 1
    return np.asarray(track["values"])[index]


def test_overlays_follow_contact_and_force(cycle, hexapod):
    frames, style, _, clips = _animation(cycle, force_scale_m_per_N=0.01)
    assert style.force_scale_m_per_N == 0.01
    for i, leg in enumerate(hexapod.legs):
        name = f"{leg.number}_{leg.name}"
        shaft = {tr["name"]: tr for tr in clips[f"/meshcat/forces/{name}/shaft"]["tracks"]}
        cone = {tr["name"]: tr for tr in clips[f"/meshcat/friction_cones/{name}"]["tracks"]}
        support = frames.contact[:, i]
        np.testing.assert_array_equal(_visible_at(shaft[".visible"], frames.t_s), support)
        np.testing.assert_array_equal(_visible_at(cone[".visible"], frames.t_s), support)
        position = _values(shaft[".position"]).reshape(-1, 3)
        np.testing.assert_allclose(position, frames.foot_world[:, i], atol=1e-6)
        # shaft + head = |F| * scale = 13 N * 0.01 m/N in support
        shaft_len = _values(shaft[".scale"]).reshape(-1, 3)[:, 2]
        head = {tr["name"]: tr for tr in clips[f"/meshcat/forces/{name}/head"]["tracks"]}
        head_pos = _values(head[".position"]).reshape(-1, 3)
        head_len = 0.04 * style.marker_m
        np.testing.assert_allclose(shaft_len[support] + head_len, 0.13, rtol=1e-5)
        np.testing.assert_allclose(
            head_pos[support, 2] - frames.foot_world[support, i, 2], shaft_len[support], rtol=1e-5
        )
    # every clip ends on the last frame, so that all loop in step
    ends = {round(float(_array(tr["times"])[-1]), 5) for c in clips.values() for tr in c["tracks"]}
    assert ends == {2.0}


def test_one_sample_is_drawn_still(cycle, tmp_path):
    single = SimpleNamespace(
        **{
            **vars(cycle),
            "t": cycle.t[:1],
            "q": cycle.q[:1],
            "contact": cycle.contact[:1],
            "foot_forces": cycle.foot_forces[:1],
        }
    )
    export = replay(single, html=tmp_path / "one.html")
    assert export.n_frames == 1 and export.duration_s == 0.0
    _, _, _, clips = _animation(single)
    ends = {round(float(_array(tr["times"])[-1]), 5) for c in clips.values() for tr in c["tracks"]}
    assert ends == {round(1 / 30, 5)}  # shown as two equal frames


def test_mesh_robot_exports_its_meshes(tmp_path):
    robot = load_robot(example_robot_urdf("solo12"))
    n = 11
    q = np.tile(robot.neutral_configuration(), (n, 1))
    q[:, 2] = 0.3
    analysis = SimpleNamespace(
        robot=robot,
        t=np.linspace(0.0, 1.0, n),
        q=q,
        contact=np.ones((n, len(robot.legs)), dtype=bool),
        foot_forces=np.tile([0.0, 0.0, 25.0], (n, len(robot.legs), 1)),
        mu=None,
    )
    frames = compute_frames(analysis)
    assert frames.shapes and {s.kind for s in frames.shapes} == {"mesh"}
    assert all(s.mesh_path.suffix.lower() == ".stl" for s in frames.shapes)
    assert all(s.mesh_path.is_file() for s in frames.shapes)
    export = replay(analysis, html=tmp_path / "solo.html")
    assert export.size_bytes > 1e6  # the STL meshes are embedded


def test_unloadable_mesh_format_is_skipped_with_a_warning(tmp_path, hexapod):
    urdf = Path(hexapod.urdf_path).read_text(encoding="utf-8")
    (tmp_path / "part.ply").write_text(  # one triangle: coal loads it, Meshcat cannot
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n0.01 0 0\n0 0.01 0\n3 0 1 2\n",
        encoding="utf-8",
    )
    sphere = '<sphere radius="0.008"/>'
    urdf = urdf.replace(sphere, '<mesh filename="part.ply"/>', 1)
    (tmp_path / "robot.urdf").write_text(urdf, encoding="utf-8")
    robot = load_robot(tmp_path / "robot.urdf")
    analysis = synthetic_analysis(robot, period_s=1.0, rate_hz=20.0)
    with pytest.warns(UserWarning, match=r"replay skips visual .*\.ply"):
        frames = compute_frames(analysis)
    assert len(frames.shapes) == 24 and len(frames.skipped) == 1


def test_missing_mesh_draws_a_skeleton_with_a_warning(tmp_path, hexapod):
    """A mesh file left out used to end the replay with a ViewerError."""
    urdf = Path(hexapod.urdf_path).read_text(encoding="utf-8")
    urdf = urdf.replace('<sphere radius="0.008"/>', '<mesh filename="missing.stl"/>', 1)
    (tmp_path / "robot.urdf").write_text(urdf, encoding="utf-8")
    robot = load_robot(tmp_path / "robot.urdf")
    analysis = synthetic_analysis(robot, period_s=1.0, rate_hz=20.0)
    with pytest.warns(UserWarning, match=r"(?s)skeleton: 1 mesh file\(s\) not found.*missing\.stl"):
        export = replay(analysis, html=tmp_path / "skeleton.html")
    assert export.path.is_file() and export.embedded_meshes == ()


@pytest.mark.parametrize(("loop", "repetitions"), [(True, math.inf), (False, 1)])
def test_loop_sets_the_repetitions(cycle, loop, repetitions):
    import umsgpack
    from meshcat import Visualizer

    from hexdyn.viz.page import RecordingWindow
    from hexdyn.viz.scene import ReplayStyle, draw_scene

    frames = compute_frames(cycle)
    window = RecordingWindow()
    draw_scene(Visualizer(window=window), frames, ReplayStyle.for_frames(frames), loop=loop)
    command = umsgpack.unpackb(window.commands()[-1])
    assert command["type"] == "set_animation"
    assert command["options"] == {"play": True, "repetitions": repetitions}


PAYLOAD_KG = 2.0
PAYLOAD_COM_M = (0.03, -0.02, 0.05)


def _rotate(v: np.ndarray, quat_xyzw: np.ndarray) -> np.ndarray:
    """v (3,) turned by unit quaternions (F, 4), x y z w: v + 2 w (u x v) + 2 u x (u x v)."""
    u, w = quat_xyzw[:, :3], quat_xyzw[:, 3:]
    uv = np.cross(u, v)
    return v + 2.0 * w * uv + 2.0 * np.cross(u, uv)


@pytest.fixture(scope="module")
def payload_cycle(cycle):
    """The synthetic cycle carrying a payload, its trunk rolling, pitching and yawing."""
    phase = 2.0 * np.pi * cycle.t / 2.0
    half = 0.5 * np.stack([0.15 * np.sin(phase), 0.1 * np.cos(phase), 0.2 * phase / np.pi], -1)
    angle = np.linalg.norm(half, axis=1)
    axis = half / angle[:, None]
    q = cycle.q.copy()
    q[:, 3:6] = axis * np.sin(angle)[:, None]
    q[:, 6] = np.cos(angle)
    info = {"payload_kg": PAYLOAD_KG, "payload_com_m": list(PAYLOAD_COM_M)}
    return SimpleNamespace(**{**vars(cycle), "q": q, "info": info})


def _commands(page_or_window) -> list[dict]:
    import base64

    import umsgpack

    if isinstance(page_or_window, str):  # an exported page: its base64 drawing commands
        found = re.findall(r'hexdynCommand\("([A-Za-z0-9+/=]+)"\)', page_or_window)
        return [umsgpack.unpackb(base64.b64decode(b)) for b in found]
    return [umsgpack.unpackb(c) for c in page_or_window.commands()]


def _payload_tracks(commands: list[dict]) -> dict[str, np.ndarray]:
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    (entry,) = [a for a in animation["animations"] if a["path"] == "/meshcat/payload"]
    return {tr["name"]: _values(tr) for tr in entry["clip"]["tracks"]}


def test_payload_is_a_cube_fixed_to_the_trunk(payload_cycle, hexapod):
    import pinocchio as pin

    # the hexapod's trunk frame is its free-flyer's frame: its pose is q's x y z, qx qy qz qw
    trunk = hexapod.model.frames[hexapod.model.getFrameId(hexapod.trunk_frame)]
    assert trunk.parentJoint == 1 and trunk.placement.isIdentity()
    assert hexapod.model.joints[1].shortname() == "JointModelFreeFlyer"
    frames, _, window, _ = _animation(payload_cycle)
    commands = _commands(window)
    tracks = _payload_tracks(commands)
    q = payload_cycle.q[frames.sample_index]
    assert np.ptp(q[:, 3:7], axis=0).max() > 0.1  # the trunk turns
    expected = q[:, :3] + _rotate(np.array(PAYLOAD_COM_M), q[:, 3:7])
    position = tracks[".position"].reshape(-1, 3)
    assert position.shape == (frames.n_frames, 3)
    np.testing.assert_allclose(position, expected, atol=2e-6)
    # it turns with the trunk (a quaternion and its opposite are the same turn)
    quaternion = tracks[".quaternion"].reshape(-1, 4)
    np.testing.assert_allclose(np.abs(np.sum(quaternion * q[:, 3:7], axis=1)), 1.0, atol=1e-6)
    # a cube of water: 2 kg is 2e-3 m^3, a side of 0.126 m
    (cube,) = [c for c in commands if c["type"] == "set_object" and "/payload" in c["path"]]
    geometry = cube["object"]["geometries"][0]
    side = (PAYLOAD_KG / 1000.0) ** (1.0 / 3.0)
    assert geometry["type"] == "BoxGeometry"
    np.testing.assert_allclose([geometry[k] for k in ("width", "height", "depth")], side)
    # with Pinocchio at one sample: the trunk frame's placement applied to the centre
    data = hexapod.model.createData()
    pin.framesForwardKinematics(hexapod.model, data, q[7])
    world = data.oMf[hexapod.model.getFrameId(hexapod.trunk_frame)].act(np.array(PAYLOAD_COM_M))
    np.testing.assert_allclose(position[7], world, atol=2e-6)


def test_no_payload_object_without_a_payload(cycle, payload_cycle):
    for info in (None, {}, {"payload_kg": 0.0, "payload_com_m": [0.0, 0.0, 0.0]}):
        analysis = SimpleNamespace(**{**vars(payload_cycle), "info": info})
        _, _, window, clips = _animation(analysis)
        assert not any("payload" in path for path in clips)
        assert not any("payload" in c["path"] for c in _commands(window))
    _, _, window, clips = _animation(cycle)
    assert not any("payload" in c["path"] for c in _commands(window))


def test_unreadable_payload_is_an_input_error(payload_cycle):
    bad = ({"payload_kg": -1.0}, ">= 0 kg"), ({"payload_kg": 1.0, "payload_com_m": [1]}, "3 finite")
    for info, word in bad:
        with pytest.raises(InputError, match=word):
            compute_frames(SimpleNamespace(**{**vars(payload_cycle), "info": info}))


@pytest.fixture(scope="module")
def payload_export(payload_cycle, tmp_path_factory):
    return replay(payload_cycle, html=tmp_path_factory.mktemp("payload") / "payload.html")


def test_html_export_draws_the_payload(payload_cycle, payload_export):
    page = payload_export.path.read_text(encoding="utf-8")
    commands = _commands(page)
    paths = {c["path"] for c in commands if c["type"] == "set_object"}
    assert "/meshcat/payload/shape" in paths
    frames = compute_frames(payload_cycle)
    q = payload_cycle.q[frames.sample_index]
    expected = q[:, :3] + _rotate(np.array(PAYLOAD_COM_M), q[:, 3:7])
    position = _payload_tracks(commands)[".position"].reshape(-1, 3)
    np.testing.assert_allclose(position, expected, atol=2e-6)
    assert "payload 2 kg" in page  # the legend says what the cube is


def test_no_friction_cones_without_mu(cycle):
    _, _, _, clips = _animation(SimpleNamespace(**{**vars(cycle), "mu": None}))
    assert not any("friction_cones" in path for path in clips)
    assert any("support_polygon" in path for path in clips)


# --------------------------------------------------------------------------- HTML export
def test_html_export_is_self_contained_and_small(exported):
    text = exported.path.read_text(encoding="utf-8")
    assert exported.size_bytes == exported.path.stat().st_size
    assert "MeshCat.Viewer" in text and "hexdynCommand(" in text
    # nothing is loaded from anywhere: no src/href attributes, imports or fetches of URLs
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.IGNORECASE)
    assert not re.search(r"<link\b", text, re.IGNORECASE)
    external = re.compile(
        r"""(?:\bsrc\s*=|\bhref\s*=|\bimport\s*\(?|\bfetch\s*\(|\burl\s*\(|XMLHttpRequest|"""
        r"""new\s+WebSocket\s*\()\s*["'`]?\s*(?:https?:|wss?:)?//""",
        re.IGNORECASE,
    )
    assert not external.search(text)
    hosts = set(re.findall(r"(?:https?|wss?)://([^/\s\"'`)]+)", text))
    # XML namespace names inside three.js (never fetched), and the page's own host in
    # Meshcat's viewer.connect(), which the export never calls
    assert hosts <= {"www.w3.org", "${location.host}"}


def test_html_of_a_six_second_cycle_stays_under_10_mb(hexapod, tmp_path):
    analysis = synthetic_analysis(hexapod, period_s=6.0)
    export = replay(analysis, html=tmp_path / "six.html", fps=30)
    print(f"6 s cycle at 30 fps: {export.n_frames} frames, {export.size_bytes / 1e6:.2f} MB")
    assert export.n_frames == 181
    assert export.size_bytes < 10e6


def test_export_without_the_viewer_folder_uses_the_built_in_page(cycle, tmp_path, monkeypatch):
    from hexdyn.viz import page

    monkeypatch.setattr(page, "viewer_asset", lambda name: None)
    export = replay(cycle, html=tmp_path / "plain.html")
    text = export.path.read_text(encoding="utf-8")
    assert 'id="hexdyn-legend"' in text and "support polygon" in text
    names = ("TITLE", "STYLE", "LEGEND", "MESHCAT_JS", "SCENE")
    assert all("{{" + name + "}}" not in text for name in names)


def test_run_replay_cli_html_prints_path_and_size(cycle, tmp_path, capsys):
    target = tmp_path / "cli.html"
    run_replay_cli(cycle, str(target), None)
    out = capsys.readouterr().out
    assert str(target) in out and re.search(r"\d+\.\d\d MB", out)
    assert target.is_file()


def test_unwritable_html_raises_viewer_error(cycle, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    with pytest.raises(ViewerError, match="cannot write"):
        replay(cycle, html=blocker / "x.html")


def test_html_into_a_new_folder_creates_it(cycle, tmp_path):
    export = replay(cycle, html=tmp_path / "new-folder" / "x.html")
    assert export.path.is_file() and export.size_bytes > 0


def test_missing_meshcat_raises_viewer_error(cycle, monkeypatch):
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(ViewerError, match="replay needs meshcat: pip install meshcat"):
        replay(cycle, html="never-written.html")


def test_open_browser_without_display_raises_viewer_error(cycle, monkeypatch):
    if sys.platform in ("darwin", "win32"):
        pytest.skip("a desktop always has a display there")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ViewerError, match="no display"):
        replay(cycle, open_browser=True)


# --------------------------------------------------------------------------- live server
def _listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets a process listens on (Linux /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table, family in (("/proc/net/tcp", 4), ("/proc/net/tcp6", 6)):
        if not Path(table).exists():
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] != "0A" or fields[9] not in inodes:  # 0A = LISTEN
                continue
            addr_hex, port_hex = fields[1].split(":")
            if family == 4:
                addr = socket.inet_ntop(socket.AF_INET, bytes.fromhex(addr_hex)[::-1])
            else:
                raw = bytes.fromhex(addr_hex)
                addr = socket.inet_ntop(
                    socket.AF_INET6, b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
                )
            found.append((addr, int(port_hex, 16)))
    return found


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_live_server_listens_on_loopback_only(cycle):
    with replay(cycle, quiet=True) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.url.endswith("/hexdyn")
        sockets = _listening(viewer.pid)
        web_port = int(viewer.url.split(":")[2].split("/")[0])
        zmq_port = int(viewer.zmq_url.rsplit(":", 1)[1])
        assert {port for _, port in sockets} == {web_port, zmq_port}
        assert {addr for addr, _ in sockets} == {"127.0.0.1"}
        with urllib.request.urlopen(viewer.url, timeout=10) as answer:
            page = answer.read().decode("utf-8")
        assert "viewer.connect()" in page and "/static/main.min.js" in page
        assert "hexdyn replay: hexapod" in page
        # the server keeps the whole scene: Meshcat's own static export has every object
        static = viewer.static_html()
        assert "MeshCat.Viewer" in static
        assert static.count('fetch("data:') >= len(viewer.frames.shapes) + 6 * 2 + 6 + 6 + 1
    assert not viewer.running


def test_busy_port_raises_viewer_error(cycle):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(ViewerError, match=f"port {port} on 127.0.0.1 is in use"):
            replay(cycle, port=port, quiet=True)


def test_run_replay_cli_live_returns_after_duration(cycle, capsys):
    start = time.monotonic()
    run_replay_cli(cycle, None, 1.0)
    elapsed = time.monotonic() - start
    out = capsys.readouterr().out
    assert re.search(r"http://127\.0\.0\.1:\d+/hexdyn", out)
    assert 1.0 <= elapsed < 15.0


# --------------------------------------------------------------------------- browser
@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    yield from start_browser(tmp_path_factory)


def trunk_pixels(image: np.ndarray) -> int:
    """Pixels of the trunk's orange (hue 20-30 deg, saturated), whatever the shading."""
    rgb = image.astype(float) / 255.0
    high, low = rgb.max(axis=-1), rgb.min(axis=-1)
    chroma = high - low
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        hue = np.degrees(np.arctan2(math.sqrt(3) * (g - b), 2 * r - g - b)) % 360
        saturation = np.where(high > 0, chroma / high, 0)
    reference = np.degrees(np.arctan2(math.sqrt(3) * (0.45 - 0.10), 2 * 0.95 - 0.45 - 0.10)) % 360
    return int(np.sum((np.abs(hue - reference) < 6) & (saturation > 0.7) & (high > 0.35)))


def changed_pixels(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.sum(np.abs(a - b).max(axis=-1) > 40))


def _play_checks(browser: Browser, duration_s: float, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Wait for the animation to play; two screenshots at different times, and its clock
    advancing at the speed of the page's clock.
    """
    browser.wait_for("typeof viewer !== 'undefined' && viewer.animator.actions.length > 0")
    assert browser.evaluate("viewer.animator.playing") is True
    assert browser.evaluate("viewer.animator.duration") == pytest.approx(duration_s, abs=1e-3)
    # both clocks at the start of one frame: the animation advances once per frame (Meshcat's
    # requestAnimationFrame loop), so a page clock read between frames would be ahead of it by
    # up to a frame, long on a loaded machine
    clocks = (
        "new Promise(done => requestAnimationFrame(t => "
        "done([viewer.animator.actions[0].time, t / 1000])))"
    )
    anim0, page0 = browser.evaluate(clocks)
    first = browser.screenshot(f"{name}-playing-1")
    # on a loaded machine a screenshot can take as long as the cycle: try again until the
    # second one is at another phase of the cycle (the clocks' agreement is checked each time)
    for _ in range(8):
        time.sleep(0.6)
        second = browser.screenshot(f"{name}-playing-2")
        anim1, page1 = browser.evaluate(clocks)
        played = (anim1 - anim0) % duration_s
        elapsed = (page1 - page0) % duration_s
        gap = abs(played - elapsed)
        assert min(gap, duration_s - gap) < 0.2, f"played {played:.3f} s in {elapsed:.3f} s"
        if 0.1 < played < duration_s - 0.1:
            break
    else:
        pytest.fail(f"the animation clock does not advance (played {played:.3f} s)")
    return first, second


@pytest.mark.browser
def test_browser_renders_and_plays_the_export(browser, exported, cycle, tmp_path):
    from meshcat import Visualizer

    from hexdyn.viz.page import RecordingWindow, legend_html, meshcat_viewer_js, render_page
    from hexdyn.viz.scene import ReplayStyle, draw_scene

    # the same page and camera with nothing drawn
    frames = compute_frames(cycle)
    style = ReplayStyle.for_frames(frames)
    window = RecordingWindow()
    vis = Visualizer(window=window)
    draw_scene(vis, frames, style)
    for node in ("robot", "forces", "friction_cones", "support_polygon", "com_projection"):
        vis[node].delete()
    empty_html = tmp_path / "empty.html"
    empty_html.write_text(
        render_page(
            "empty",
            legend_html(frames, style, "empty"),
            f"<script>{meshcat_viewer_js()}</script>",
            window.scene_js(),
        ),
        encoding="utf-8",
    )
    browser.open(empty_html.as_uri())
    browser.wait_for("typeof viewer !== 'undefined' && viewer.animator.actions.length > 0")
    browser.rendered()
    empty = browser.screenshot("empty")

    before = len(browser.requested_urls())
    browser.open(exported.path.as_uri())
    first, second = _play_checks(browser, exported.duration_s, "export")
    print(
        f"trunk pixels: empty {trunk_pixels(empty)}, playing {trunk_pixels(first)}; "
        f"changed: vs empty {changed_pixels(first, empty)}, 0.6 s later "
        f"{changed_pixels(first, second)}"
    )
    assert trunk_pixels(empty) == 0
    assert trunk_pixels(first) > 800, "the trunk's orange is not on the screen"
    assert changed_pixels(first, empty) > 5000
    assert changed_pixels(first, second) > 300, "two moments of the animation look the same"

    # scrubbing: the same time gives the same picture, another time another one
    browser.evaluate("viewer.animator.pause()")
    shots = []
    for t in (0.25, 1.25, 0.25):
        browser.evaluate(f"viewer.animator.seek({t})")
        browser.rendered()
        shots.append(browser.screenshot(f"export-seek-{t}"))
    print(
        f"seek 0.25 s vs 1.25 s: {changed_pixels(shots[0], shots[1])} pixels changed, "
        f"0.25 s twice: {changed_pixels(shots[0], shots[2])}"
    )
    assert changed_pixels(shots[0], shots[1]) > 300
    assert changed_pixels(shots[0], shots[2]) < 50

    urls = browser.requested_urls()[before:]
    assert urls, "no request recorded for the page itself"
    # the page itself, and images inlined as data: URLs (dat.GUI's style), nothing else
    assert all(u.startswith(("file://", "data:")) for u in urls), f"the export loaded {urls}"
    assert browser.exceptions() == []


@pytest.mark.browser
def test_browser_places_the_payload_on_the_trunk(browser, payload_export, payload_cycle):
    """In the page, paused at two frames: the cube's centre in the scene's (z-up) frame."""
    browser.open(payload_export.path.as_uri())
    browser.wait_for("typeof viewer !== 'undefined' && viewer.animator.actions.length > 0")
    browser.evaluate("viewer.animator.pause()")
    frames = compute_frames(payload_cycle)
    where = (
        "(() => { const root = viewer.scene_tree.find(['meshcat']).object;"
        " let cube = null; viewer.scene_tree.find(['meshcat', 'payload', 'shape']).object"
        ".traverse(o => { if (o.isMesh) cube = o; });"
        " root.updateMatrixWorld(true); const p = cube.position.clone();"
        " cube.getWorldPosition(p); root.worldToLocal(p);"
        " return [p.x, p.y, p.z, cube.visible, cube.geometry.parameters.width]; })()"
    )
    for f in (15, 39):
        browser.evaluate(f"viewer.animator.seek({f / frames.fps})")
        browser.rendered()
        *centre, visible, side = browser.evaluate(where)
        q = payload_cycle.q[frames.sample_index[f]]
        expected = q[:3] + _rotate(np.array(PAYLOAD_COM_M), q[None, 3:7])[0]
        np.testing.assert_allclose(centre, expected, atol=1e-4)
        assert visible is True and side == pytest.approx((PAYLOAD_KG / 1000.0) ** (1 / 3))
    assert browser.exceptions() == []


@pytest.mark.browser
def test_browser_renders_the_live_viewer(browser, cycle, capsys):
    serve_s = 20.0  # long enough for the checks on a loaded machine: the page must load first
    worker = threading.Thread(target=run_replay_cli, args=(cycle, None, serve_s), daemon=True)
    start = time.monotonic()
    worker.start()
    out = ""
    while (match := re.search(r"http://127\.0\.0\.1:\d+/hexdyn", out)) is None:
        assert time.monotonic() - start < 30, f"no URL printed: {out!r}"
        time.sleep(0.1)
        out += capsys.readouterr().out
    url = match.group(0)
    before = len(browser.requested_urls())
    browser.open(url)
    first, second = _play_checks(browser, 2.0, "live")
    print(
        f"live: trunk pixels {trunk_pixels(first)}, changed 0.6 s later "
        f"{changed_pixels(first, second)}, checked {time.monotonic() - start:.1f} s after start"
    )
    assert trunk_pixels(first) > 800
    assert changed_pixels(first, second) > 300
    origin = url.rsplit("/", 1)[0]
    urls = browser.requested_urls()[before:]
    ws_origin = origin.replace("http://", "ws://")
    assert all(u.startswith((origin + "/", ws_origin, "data:")) for u in urls), urls
    assert any(u.startswith(ws_origin) for u in urls), "the page did not open Meshcat's websocket"
    assert browser.exceptions() == []
    browser.call("Page.navigate", url="about:blank")
    worker.join(serve_s + 20)
    assert not worker.is_alive()
    assert time.monotonic() - start >= serve_s


@pytest.mark.browser
def test_browser_plays_a_real_analysis_from_the_command_line(browser, tmp_path):
    """The file `hexdyn replay --html` writes for the analyzed tripod cycle draws and moves."""
    from hexdyn.cli import main

    path = tmp_path / "tripod.html"
    assert main(["replay", "--html", str(path), "--rate", "50"]) == 0
    browser.open(path.as_uri())
    first, second = _play_checks(browser, 6.0 - 1.0 / 50.0, "analysis")
    assert trunk_pixels(first) > 800
    assert changed_pixels(first, second) > 300
