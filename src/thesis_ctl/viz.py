"""Animations of a run: a self-contained HTML file of the arm following its recorded motion.

The file is meshcat's static export (the three.js viewer inlined, the scene and a keyframe
animation embedded as msgpack blobs): no server, no network, it opens offline in any browser
with WebGL. The arm is drawn from its URDF's ``<visual>`` elements — the meshes example-robot-data
ships, or the primitives of the thesis arms — through Pinocchio's
:class:`~pinocchio.visualize.MeshcatVisualizer`; an arm whose URDF has no visual geometry gets
simple link geometry (a sphere at each joint origin, a cylinder from each joint to the next).

Rather than start meshcat's ZMQ/websocket server only to ask it for the static HTML, the
commands the visualizer sends are recorded in memory (:class:`_Recorder`) and written into the
same page template meshcat's server uses for ``static_html()``.

The page reads an optional ``#t=SECONDS`` in its URL: it then pauses the animation at that time
(the browser test uses it to compare two poses). ``window.thesisCtl`` exposes ``seek(t)``,
``duration`` and ``ready``.

Needs the ``viz`` extra (``pip install -e ".[viz]"``, i.e. meshcat); without it
:func:`animate` raises :class:`VizExtraMissing`.
"""

from __future__ import annotations

import base64
import json
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from thesis_ctl.errors import ConfigError, ThesisCtlError

if TYPE_CHECKING:
    from thesis_ctl.result import SimulationResult
    from thesis_ctl.robot import Robot

__all__ = ["VizExtraMissing", "animate", "animation_html", "require_extra", "visual_model"]

#: Colours (RGBA) of the solid arms when several runs are overlaid; the first run keeps the
#: URDF's own colours.
_SOLID_COLOURS = [
    (0.85, 0.33, 0.10, 1.0),
    (0.47, 0.67, 0.19, 1.0),
    (0.49, 0.18, 0.56, 1.0),
    (0.93, 0.69, 0.13, 1.0),
    (0.30, 0.75, 0.93, 1.0),
]
_GHOST_COLOUR = (0.35, 0.55, 1.0, 0.3)
_GHOST_SCALE = 1.03
_STICK_COLOUR = (0.75, 0.75, 0.78, 1.0)


class VizExtraMissing(ThesisCtlError, ImportError):
    """The animation needs the optional ``viz`` extra (meshcat), which is not installed."""

    def __init__(self, missing: str):
        super().__init__(
            f"animation needs the 'viz' extra ({missing} is not installed): "
            'pip install -e ".[viz]" (or pip install meshcat)'
        )


def _meshcat() -> Any:
    try:
        import meshcat
        import meshcat.animation
        import meshcat.geometry
        import umsgpack  # noqa: F401  (meshcat's own dependency; the recorder packs with it)
    except ImportError as exc:
        raise VizExtraMissing(exc.name or "meshcat") from None
    return meshcat


def require_extra() -> None:
    """Raise :class:`VizExtraMissing` unless the ``viz`` extra (meshcat) is importable: the CLI
    checks this before it simulates, so a missing extra fails at once."""
    _meshcat()


class _Recorder:
    """Stands in for meshcat's ``ViewerWindow``: keeps every command, packed, in order."""

    def __init__(self) -> None:
        self.blobs: list[bytes] = []

    def send(self, command: Any) -> None:
        import umsgpack

        self.blobs.append(umsgpack.packb(command.lower()))

    def get_image(self) -> None:  # pinocchio checks the attribute exists
        return None


# ---------------------------------------------------------------------------- geometry
def _package_dirs(urdf_path: Path) -> list[str]:
    """Every ancestor folder of the URDF: ``package://PKG/...`` resolves against the one that
    holds ``PKG`` (for example-robot-data, its ``share`` folder)."""
    return [str(p) for p in urdf_path.resolve().parents]


def _urdf_path(robot: Robot) -> Path | None:
    src = robot.source
    m = re.fullmatch(r".* \((.+)\)", src)
    cand = Path(m.group(1) if m else src)
    return cand if cand.is_file() else None


def visual_model(robot: Robot) -> tuple[pin.GeometryModel, bool]:
    """The geometry to draw ``robot`` with.

    Returns
    -------
    geometry : pinocchio.GeometryModel
        The URDF's ``<visual>`` elements (meshes resolved through ``package://`` against the
        URDF's folders), built on ``robot.model``; or, when the URDF has none (or they cannot
        be loaded), simple link geometry: a sphere at every joint origin and a cylinder from
        each joint to its child joints (to the end of its body, for a leaf).
    from_urdf : bool
        True for the URDF's own geometry.
    """
    model = robot.model
    xml = robot.urdf_xml.decode() if robot.urdf_xml else None
    if xml and "<visual" in xml:
        path = _urdf_path(robot)
        dirs = _package_dirs(path) if path is not None else []
        try:
            geom = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL, None, dirs)
        except Exception:  # unreadable mesh, unknown package: fall back to link geometry
            geom = None
        if geom is not None and geom.ngeoms > 0:
            return geom, True
    return _link_geometry(robot), False


def _segment(name: str, joint: int, a: np.ndarray, b: np.ndarray, radius: float):
    import coal

    d = b - a
    length = float(np.linalg.norm(d))
    rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d / length).matrix()
    placement = pin.SE3(rot, 0.5 * (a + b))
    return pin.GeometryObject(name, joint, placement, coal.Cylinder(radius, length))


def _link_geometry(robot: Robot) -> pin.GeometryModel:
    import coal

    model = robot.model
    children: dict[int, list[np.ndarray]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(np.array(model.jointPlacements[j].translation))
    for f in model.frames:  # end effectors, tool frames
        if f.parentJoint > 0 and np.linalg.norm(f.placement.translation) > 1e-6:
            children[f.parentJoint].append(np.array(f.placement.translation))
    ends = [np.linalg.norm(p) for c in children.values() for p in c]
    scale = max(max(ends, default=0.0), 0.05)
    radius = 0.06 * scale
    geom = pin.GeometryModel()
    for j in range(model.njoints):
        tips = [p for p in children[j] if np.linalg.norm(p) > 1e-6]
        if j > 0 and not tips:  # a leaf with no frame beyond it: out to twice its centre of mass
            lever = np.array(model.inertias[j].lever)
            if np.linalg.norm(lever) > 1e-6:
                tips = [2.0 * lever]
        for k, tip in enumerate(tips):
            geom.addGeometryObject(_segment(f"link_{j}_{k}", j, np.zeros(3), tip, radius))
        if j > 0:
            ball = coal.Sphere(1.6 * radius)
            geom.addGeometryObject(pin.GeometryObject(f"joint_{j}", j, pin.SE3.Identity(), ball))
    for g in geom.geometryObjects:
        g.meshColor = np.array(_STICK_COLOUR)
    return geom


# ---------------------------------------------------------------------------- the scene
def _placements(robot: Robot, geom: pin.GeometryModel, q: np.ndarray) -> list[np.ndarray]:
    """Homogeneous transforms of every geometry object at ``q`` (mesh scale applied, as
    Pinocchio's MeshcatVisualizer does)."""
    data = robot.model.createData()
    gdata = pin.GeometryData(geom)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, geom, gdata)
    out = []
    for i, g in enumerate(geom.geometryObjects):
        T = gdata.oMg[i].homogeneous @ np.diag([*np.asarray(g.meshScale).ravel(), 1.0])
        out.append(T)
    return out


def _reach(robot: Robot, geom: pin.GeometryModel, q: np.ndarray) -> float:
    """How far from the base the arm reaches at ``q``: joint origins, frames, and each
    primitive's centre plus its size (meshes count by their centre)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    pts = [float(np.linalg.norm(data.oMi[j].translation)) for j in range(robot.model.njoints)]
    pts += [float(np.linalg.norm(f.translation)) for f in data.oMf]
    gdata = pin.GeometryData(geom)
    pin.updateGeometryPlacements(robot.model, data, geom, gdata)
    for i, g in enumerate(geom.geometryObjects):
        size = 0.0
        for attr in ("halfLength", "radius"):
            size += float(getattr(g.geometry, attr, 0.0))
        pts.append(float(np.linalg.norm(gdata.oMg[i].translation)) + size)
    return max(0.3, max(pts))


def animation_html(
    robot: Robot,
    trajectories: Sequence[tuple[str, np.ndarray, np.ndarray, bool]],
    *,
    fps: float = 30.0,
    title: str = "thesis_ctl",
    max_frames: int = 3000,
) -> str:
    """The page showing ``robot`` following each trajectory.

    Parameters
    ----------
    robot
        The arm (its ``model`` places the geometry; see :func:`visual_model`).
    trajectories
        ``(name, t, q, ghost)`` per arm drawn: times ``t`` (N,), positions ``q`` (N, n); a ghost
        arm is translucent blue (e.g. the reference), the others solid (the first in the URDF's
        colours, the next ones tinted).
    fps
        Keyframes per second of animation (the run is resampled; playback is in real time).
    title
        The page title.
    max_frames
        At most this many keyframes (a long run gets a lower ``fps``): keeps the file small.

    Returns
    -------
    str
        The HTML text (viewer, scene and animation inlined; no external resource).
    """
    mc = _meshcat()
    from pinocchio.visualize import MeshcatVisualizer

    if not trajectories:
        raise ConfigError("animation: nothing to draw (no trajectory)")
    if not np.isfinite(fps) or fps <= 0:
        raise ConfigError(f"animation: fps must be positive, got {fps}")
    t_end = max(float(t[-1]) for _, t, _, _ in trajectories)
    if t_end > 0:
        fps = min(fps, max(1, max_frames - 1) / t_end)
    frames = np.arange(0.0, t_end + 0.5 / fps, 1.0 / fps) if t_end > 0 else np.zeros(1)

    geom, _ = visual_model(robot)
    rec = _Recorder()
    vis = mc.Visualizer(window=rec)
    anim = mc.animation.Animation(default_framerate=fps)
    solid = 0
    for name, t, q, ghost in trajectories:
        q = np.asarray(q, dtype=float)
        t = np.asarray(t, dtype=float)
        if q.ndim != 2 or q.shape[1] != robot.model.nq or len(t) != len(q) or len(t) == 0:
            raise ConfigError(
                f"animation: trajectory {name!r} has q of shape {q.shape} and {len(t)} times; "
                f"expected (N, {robot.model.nq}) with N = len(t) > 0"
            )
        finite = np.all(np.isfinite(q), axis=1)
        t, q = t[finite], q[finite]  # a diverged run: show it up to its last finite sample
        if len(t) == 0:
            raise ConfigError(f"animation: trajectory {name!r} has no finite sample")
        node = re.sub(r"[^A-Za-z0-9_.-]", "_", name)
        colour = None
        if ghost:
            colour = _GHOST_COLOUR
        elif solid > 0:
            colour = _SOLID_COLOURS[(solid - 1) % len(_SOLID_COLOURS)]
        solid += 0 if ghost else 1
        drawn = geom.copy()
        if colour is not None:  # a material of our own replaces the meshes' (Collada) ones
            for g in drawn.geometryObjects:
                g.meshColor = np.array(colour)
                g.overrideMaterial = True
                if ghost:  # a slightly larger envelope: no z-fighting where it coincides
                    g.meshScale = np.asarray(g.meshScale) * _GHOST_SCALE
        mv = MeshcatVisualizer(robot.model, None, drawn)
        mv.initViewer(viewer=vis)
        mv.loadViewerModel(rootNodeName=node)
        qs = np.stack([np.interp(frames, t, q[:, i]) for i in range(q.shape[1])], axis=1)
        names = [mv.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in drawn.geometryObjects]
        for k, qk in enumerate(qs):
            with anim.at_frame(vis, k) as frame:
                for nm, T in zip(names, _placements(robot, drawn, qk), strict=True):
                    frame[nm].set_transform(T)
        mv.display(qs[0])
    q_all = np.asarray(trajectories[0][2], dtype=float)
    q_all = q_all[np.all(np.isfinite(q_all), axis=1)]
    reach = max(_reach(robot, geom, qk) for qk in q_all[:: max(1, len(q_all) // 20)])
    # meshcat's camera frame is y-up; this looks at the base from the front-right, above
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [1.9 * reach, 0.9 * reach, 0.6 * reach]
    )
    vis.set_animation(anim, play=True, repetitions=1)
    return _page(rec.blobs, title=title, duration=float(frames[-1]))


_HOOK = """
window.thesisCtl = {duration: %(duration)s, ready: false,
  seek: function (t) { viewer.animator.pause(); viewer.animator.seek(t);
                       viewer.animator.display_progress(t); }};
(function () {
  var m = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (m) { window.thesisCtl.seek(parseFloat(m[1])); }
  var n = 0; viewer.scene.traverse(function () { n += 1; });
  document.body.setAttribute("data-scene-objects", String(n));
  document.body.setAttribute("data-animated", String(viewer.animator.actions.length));
  requestAnimationFrame(function () { requestAnimationFrame(function () {
    window.thesisCtl.ready = true; document.body.setAttribute("data-ready", "1"); }); });
})();
"""


def _page(blobs: list[bytes], *, title: str, duration: float) -> str:
    mc = _meshcat()
    js_path = Path(mc.__file__).parent / "viewer" / "dist" / "main.min.js"
    main_js = js_path.read_text(encoding="utf-8")
    commands = json.dumps([base64.b64encode(b).decode("ascii") for b in blobs])
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{_escape(title)}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<script>
{main_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {{
  var blobs = {commands};
  for (var i = 0; i < blobs.length; i++) {{
    var s = atob(blobs[i]), b = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) {{ b[j] = s.charCodeAt(j); }}
    try {{ viewer.handle_command_bytearray(b); }}
    catch (err) {{ console.error("thesis_ctl: scene command " + i + ": " + err); }}
  }}
}})();
{_HOOK % {"duration": repr(duration)}}
</script>
</body>
</html>
"""


def _escape(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# ---------------------------------------------------------------------------- entry point
def animate(
    result: SimulationResult | Sequence[SimulationResult],
    path: str | os.PathLike,
    *,
    robot: Robot | None = None,
    reference: bool = True,
    fps: float = 30.0,
) -> Path:
    """Write an HTML animation of one or more runs on the same arm.

    Parameters
    ----------
    result
        A :class:`~thesis_ctl.result.SimulationResult`, or several (e.g. the laws of a
        ``compare``) on the same arm: each plant is a solid arm, overlaid.
    path
        The ``.html`` file to write (folders are created).
    robot
        The arm to draw; by default it is loaded again from the run's ``meta["robot_source"]``.
    reference
        Also draw the reference trajectory ``r(t)`` of the first run as a translucent ghost arm.
    fps
        Keyframes per second.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    VizExtraMissing
        meshcat (the ``viz`` extra) is not installed.
    ConfigError
        No run, runs of different arms, or no robot to draw.
    """
    from thesis_ctl.atomic import atomic_write_text

    _meshcat()
    results: list[SimulationResult] = list(result) if isinstance(result, Sequence) else [result]
    if not results:
        raise ConfigError("animation: no result to animate")
    if robot is None:
        robot = _robot_of(results[0])
    for r in results:
        if r.q.shape[1] != robot.model.nq:
            raise ConfigError(
                f"animation: a run has {r.q.shape[1]} joints but the arm {robot.name!r} has "
                f"{robot.model.nq}"
            )
    trajectories: list[tuple[str, np.ndarray, np.ndarray, bool]] = []
    if reference:
        trajectories.append(("reference", results[0].t, results[0].r, True))
    for i, r in enumerate(results):
        name = str(r.meta.get("controller", f"run{i}"))
        if any(name == n for n, *_ in trajectories):
            name = f"{name}_{i}"
        trajectories.append((name, r.t, r.q, False))
    title = f"thesis_ctl: {robot.name}: " + ", ".join(n for n, *_ in trajectories)
    html = animation_html(robot, trajectories, fps=fps, title=title)
    out = Path(path)
    atomic_write_text(out, html)
    return out


def _robot_of(result: SimulationResult) -> Robot:
    from thesis_ctl.loading import load_robot

    src = result.meta.get("robot_source")
    if not src:
        raise ConfigError("animation: the result names no robot_source; pass robot=")
    m = re.fullmatch(r"(\S+) \((.+)\)", str(src))
    try:
        return load_robot(m.group(1) if m else str(src))
    except ThesisCtlError as exc:
        raise ConfigError(
            f"animation: cannot load the run's arm again ({exc}); pass robot="
        ) from exc
