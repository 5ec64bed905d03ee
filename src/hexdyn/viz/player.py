"""Replay a gait cycle in Meshcat: live on 127.0.0.1, or as one self-contained HTML file."""

from __future__ import annotations

import os
import sys
import time
import warnings
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict, overload

from hexdyn.errors import ViewerError
from hexdyn.fileio import atomic_write
from hexdyn.viz.frames import ReplayFrames, compute_frames
from hexdyn.viz.meshes import EmbeddedMesh, MeshPath

if TYPE_CHECKING:  # pragma: no cover
    from typing_extensions import Unpack


def _require_meshcat() -> Any:
    """Import meshcat, or say how to get it."""
    try:
        with warnings.catch_warnings():
            # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
            warnings.filterwarnings(
                "ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning
            )
            import meshcat
            import meshcat.geometry
    except ImportError as exc:
        raise ViewerError(f"replay needs meshcat: pip install meshcat ({exc})") from exc
    return meshcat


def _display_available() -> bool:
    """Whether a browser window can be opened here (a desktop session on Linux/BSD)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


@dataclass(frozen=True)
class HtmlExport:
    """A replay written as one self-contained HTML file.

    Attributes:
        path: the file written.
        size_bytes: its size, bytes.
        n_frames: frames of the animation.
        fps: frames per second.
        duration_s: length of the animation, s.
        embedded_meshes: the mesh files carried in the page (also listed in its
            ``hexdyn-meta`` block), each once.
    """

    path: Path
    size_bytes: int
    n_frames: int
    fps: float
    duration_s: float
    embedded_meshes: tuple[EmbeddedMesh, ...] = ()


class LiveViewer:
    """A running replay: a Meshcat server on 127.0.0.1 in a child process, and its scene.

    Close it with :meth:`close` (or use it as a context manager); the server also stops
    when this object is garbage-collected or the Python process exits.

    Attributes:
        url: the replay page, ``http://127.0.0.1:PORT/hexdyn`` (Meshcat's own page is at
            ``/static/`` of the same server).
        zmq_url: the server's ZeroMQ address, for more ``meshcat.Visualizer(zmq_url)`` clients.
        visualizer: the ``meshcat.Visualizer`` the scene was drawn with.
        frames: what is replayed.
    """

    def __init__(
        self, process: Any, url: str, zmq_url: str, visualizer: Any, frames: ReplayFrames
    ) -> None:
        from hexdyn.viz.server import stop_server

        self._process = process
        self.url = url
        self.zmq_url = zmq_url
        self.visualizer = visualizer
        self.frames = frames
        self._finalizer = weakref.finalize(self, stop_server, process)

    @property
    def pid(self) -> int:
        """The Meshcat server's process id."""
        return int(self._process.pid)

    @property
    def running(self) -> bool:
        """Whether the server process is still running."""
        return self._process.poll() is None

    def static_html(self) -> str:
        """Meshcat's own static HTML of the live scene (``Visualizer.static_html()``)."""
        return str(self.visualizer.static_html())

    def wait(self, duration_s: float | None = None) -> None:
        """Block until ``duration_s`` has passed (forever if None) or the server stops.

        Raises:
            ViewerError: the server stopped by itself.
        """
        deadline = None if duration_s is None else time.monotonic() + float(duration_s)
        while deadline is None or time.monotonic() < deadline:
            if not self.running:
                raise ViewerError(
                    f"the Meshcat server stopped (exit status {self._process.returncode})"
                )
            left = 0.5 if deadline is None else min(0.5, deadline - time.monotonic())
            time.sleep(max(left, 0.0))

    def close(self) -> None:
        """Stop the server (idempotent)."""
        window = getattr(self.visualizer, "window", None)
        if window is not None and hasattr(window, "close"):
            window.close()
        self._finalizer()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _title(frames: ReplayFrames, robot: Any) -> str:
    name = getattr(getattr(robot, "model", None), "name", "") or "robot"
    return (
        f"hexdyn replay: {name}, {frames.duration_s:.2f} s, {frames.n_frames} frames at "
        f"{frames.fps:g} fps"
    )


def _write_atomic(path: Path, text: str) -> int:
    """Write ``text`` to ``path`` atomically; returns the number of bytes."""
    data = text.encode("utf-8")
    with atomic_write(path, "wb", error=ViewerError) as handle:
        handle.write(data)
    return len(data)


class _ReplayOptions(TypedDict, total=False):
    """The keyword options of :func:`replay` but ``html``, with their types (see there)."""

    open_browser: bool
    loop: bool
    fps: float
    force_scale_m_per_N: float | None
    cone_height_m: float | None
    port: int | None
    mesh_path: MeshPath
    package_dirs: MeshPath
    quiet: bool
    simulation: Any


@overload
def replay(
    analysis: Any, *, html: None = None, **options: Unpack[_ReplayOptions]
) -> LiveViewer: ...


@overload
def replay(
    analysis: Any, *, html: str | os.PathLike[str], **options: Unpack[_ReplayOptions]
) -> HtmlExport: ...


def replay(
    analysis: Any,
    *,
    html: str | os.PathLike[str] | None = None,
    open_browser: bool = False,
    loop: bool = True,
    fps: float = 30.0,
    force_scale_m_per_N: float | None = None,
    cone_height_m: float | None = None,
    port: int | None = None,
    mesh_path: MeshPath = None,
    package_dirs: MeshPath = None,
    quiet: bool = False,
    simulation: Any = None,
) -> LiveViewer | HtmlExport:
    """Replay a gait cycle in Meshcat, live on 127.0.0.1 or as a self-contained HTML file.

    The robot, its foot forces, friction cones, support polygon and centre of mass, as an
    animation with play, pause and time controls.

    Args:
        analysis: the cycle: ``robot``, ``t``, ``q``, ``contact``, ``foot_forces``, ``mu``
            (see :mod:`hexdyn.viz` for the shapes and units).
        html: write the replay to this HTML file (self-contained: no network, no server)
            instead of serving it live.
        open_browser: live mode: also open the page in the desktop's web browser.
        loop: repeat the cycle forever, else play it once.
        fps: frames per second of the animation; each frame shows the nearest sample.
        force_scale_m_per_N: length of a force arrow per newton, m/N; by default the
            largest foot force is drawn a quarter of the robot's footprint long.
        cone_height_m: height of the friction cones, m; by default 0.12 of the footprint.
        port: live mode: the web port on 127.0.0.1; by default the first free one from 7000.
        mesh_path: folders, besides the URDF's own, that meshes may be read from and where
            ``package://NAME/...`` is looked up (``DIR/NAME``, or ``DIR`` named ``NAME``);
            one folder or several. Meshes elsewhere, and files that are not meshes, are
            left out with a warning (see :mod:`hexdyn.viz.meshes`).
        package_dirs: the former name of ``mesh_path``; its folders are added to it.
        quiet: live mode: do not print the URL.
        simulation: a :class:`~hexdyn.simulation.Simulation` of this analysis: its robot is
            drawn ghosted over the plan, with MuJoCo's contact forces (see
            :mod:`hexdyn.viz.simulated`).

    Returns:
        Live mode (``html=None``): a running :class:`LiveViewer` (close it when done).
        HTML mode: the :class:`HtmlExport` written.

    Raises:
        ViewerError: meshcat is not installed, no free port, the server does not start, no
            display to open a browser on, the file cannot be written, a mesh cannot be read.
        InputError: the analysis arrays have wrong shapes or hold NaN/inf, or ``fps <= 0``.
    """
    if html is None and open_browser and not _display_available():
        raise ViewerError(
            "cannot open a browser: no display (DISPLAY and WAYLAND_DISPLAY are unset); "
            "open the printed URL yourself, or write a file with html="
        )
    if html is not None:
        page, frames = replay_page(
            analysis,
            loop=loop,
            fps=fps,
            force_scale_m_per_N=force_scale_m_per_N,
            cone_height_m=cone_height_m,
            mesh_path=mesh_path,
            package_dirs=package_dirs,
            simulation=simulation,
        )
        path = Path(html)
        size = _write_atomic(path, page)
        return HtmlExport(path, size, frames.n_frames, frames.fps, frames.duration_s, frames.meshes)

    meshcat = _require_meshcat()
    from hexdyn.viz.page import legend_html, page_meta, render_page
    from hexdyn.viz.scene import ReplayStyle, draw_scene

    frames, ghost = _frames(analysis, simulation, fps, mesh_path, package_dirs)
    style = ReplayStyle.for_frames(frames, force_scale_m_per_N, cone_height_m)
    title = _title(frames, analysis.robot)
    legend = legend_html(frames, style, title, simulated=ghost is not None)

    from hexdyn.viz.server import ZmqWindow, start_server, stop_server

    process, zmq_url, url = start_server(port)
    try:
        window = ZmqWindow(zmq_url, url)
        vis = meshcat.Visualizer(window=window)
        window.set_page(
            render_page(
                title,
                legend,
                '<script src="/static/main.min.js"></script>',
                "viewer.connect();",
                meta=page_meta(frames),
            )
        )
        draw_scene(vis, frames, style, loop=loop, simulated=ghost)
    except BaseException:
        stop_server(process)
        raise
    viewer = LiveViewer(process, url, zmq_url, vis, frames)
    if not quiet:
        print(f"Meshcat replay (127.0.0.1 only): {url}", flush=True)
    if open_browser:
        import webbrowser

        try:
            opened = webbrowser.open(url, new=2)
        except webbrowser.Error:
            opened = False
        if not opened:
            viewer.close()
            raise ViewerError(f"no web browser could be started here; open {url} yourself")
    return viewer


def _frames(
    analysis: Any, simulation: Any, fps: float, mesh_path: MeshPath, package_dirs: MeshPath
) -> tuple[ReplayFrames, ReplayFrames | None]:
    """The plan's frames and, with a simulation, the ghost's (over the same samples)."""
    if simulation is None:
        frames = compute_frames(analysis, fps=fps, mesh_path=mesh_path, package_dirs=package_dirs)
        return frames, None
    from hexdyn.viz.simulated import simulated_frames, simulation_inputs

    planned, simulated = simulation_inputs(analysis, simulation)
    frames = compute_frames(planned, fps=fps, mesh_path=mesh_path, package_dirs=package_dirs)
    ghost = simulated_frames(simulated, fps=fps, mesh_path=mesh_path, package_dirs=package_dirs)
    return frames, ghost


def replay_page(
    analysis: Any,
    *,
    loop: bool = True,
    fps: float = 30.0,
    force_scale_m_per_N: float | None = None,
    cone_height_m: float | None = None,
    mesh_path: MeshPath = None,
    package_dirs: MeshPath = None,
    title: str | None = None,
    simulation: Any = None,
) -> tuple[str, ReplayFrames]:
    """The self-contained replay page of an analysis, as text, and what it draws.

    The page :func:`replay` writes with ``html=``; :mod:`hexdyn.report.html` embeds it in a
    report. Arguments as :func:`replay`'s; ``title`` replaces the default title.

    Raises:
        ViewerError: meshcat is not installed, a mesh cannot be read.
        InputError: the analysis arrays have wrong shapes or hold NaN/inf, or ``fps <= 0``.
    """
    meshcat = _require_meshcat()
    from hexdyn.viz.page import (
        RecordingWindow,
        legend_html,
        meshcat_viewer_js,
        page_meta,
        render_page,
    )
    from hexdyn.viz.scene import ReplayStyle, draw_scene

    frames, ghost = _frames(analysis, simulation, fps, mesh_path, package_dirs)
    style = ReplayStyle.for_frames(frames, force_scale_m_per_N, cone_height_m)
    title = title or _title(frames, analysis.robot)
    recorder = RecordingWindow()
    draw_scene(meshcat.Visualizer(window=recorder), frames, style, loop=loop, simulated=ghost)
    page = render_page(
        title,
        legend_html(frames, style, title, simulated=ghost is not None),
        f"<script>\n{meshcat_viewer_js()}\n</script>",
        recorder.scene_js(),
        meta=page_meta(frames),
    )
    return page, frames


def _print_meshes(meshes: Sequence[EmbeddedMesh], verb: str) -> None:
    """List the mesh files a replay carries (one line each), or say there are none."""
    if not meshes:
        print(f"{verb} no mesh files", flush=True)
        return
    total = sum(m.size_bytes for m in meshes)
    print(f"{verb} {len(meshes)} mesh file(s), {total / 1e6:.2f} MB:", flush=True)
    for mesh in meshes:
        print(f"  {mesh.path} ({mesh.size_bytes} bytes)", flush=True)


def run_replay_cli(
    analysis: Any,
    html: str | None,
    duration_s: float | None,
    *,
    mesh_path: MeshPath = None,
    simulation: Any = None,
) -> None:
    """What ``hexdyn replay`` does once it has the analysis.

    Live mode (``html=None``): serve the replay on 127.0.0.1, print the URL and block until
    Ctrl-C, or return after ``duration_s`` seconds. HTML mode: write the file and print its
    path and size.

    Args:
        analysis: the gait cycle (see :mod:`hexdyn.viz`).
        html: the HTML file to write, or None for the live viewer.
        duration_s: live mode: how long to serve, s; None = until Ctrl-C.
        mesh_path: folders meshes may also be read from (see :func:`replay`).
        simulation: a simulation of the analysis, drawn ghosted over it (see :func:`replay`).

    Raises:
        ViewerError: see :func:`replay`; the CLI prints the message and exits non-zero.
        InputError: the analysis is malformed, or ``duration_s`` is negative.
    """
    from hexdyn.errors import InputError

    if duration_s is not None and not duration_s >= 0:
        raise InputError(f"duration_s must be >= 0 seconds, got {duration_s}")
    if html is not None:
        export = replay(analysis, html=html, mesh_path=mesh_path, simulation=simulation)
        _print_meshes(export.embedded_meshes, "embedded")
        print(
            f"wrote {export.path} ({export.size_bytes / 1e6:.2f} MB, {export.n_frames} frames "
            f"at {export.fps:g} fps, {export.duration_s:.2f} s)",
            flush=True,
        )
        return
    viewer = replay(analysis, mesh_path=mesh_path, simulation=simulation)
    _print_meshes(viewer.frames.meshes, "serving")
    try:
        if duration_s is None:
            print("serving; press Ctrl-C to stop", flush=True)
        else:
            print(f"serving for {duration_s:g} s", flush=True)
        viewer.wait(duration_s)
    except KeyboardInterrupt:
        print("stopped", flush=True)
    finally:
        viewer.close()
