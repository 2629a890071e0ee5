"""The animation (thesis_ctl.viz): page content, geometry, the missing-extra error, and a real
browser rendering it (headless Chromium; skipped only when no browser is installed)."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import thesis_ctl
from thesis_ctl.controllers import make
from thesis_ctl.trajectories import make_reference

meshcat = pytest.importorskip("meshcat", reason="the viz extra (meshcat) is not installed")
umsgpack = pytest.importorskip("umsgpack")

from thesis_ctl import viz  # noqa: E402


def _run(name: str = "thesis_3dof", duration: float = 1.0, law: str = "pd_gravity", **gains):
    plant = thesis_ctl.load_robot(name)
    ref = make_reference(
        "sines:frequency=0.5", plant.n, lower=plant.lower, upper=plant.upper, centre=plant.q_home
    )
    ctl = make(law, plant.copy(), **gains)
    return plant, thesis_ctl.simulate(plant, ctl, ref, duration=duration, dt=2e-3)


@pytest.fixture(scope="module")
def run3():
    # soft gains: the arm lags its reference visibly, and moves a lot in 1 s
    return _run(Kp=5.0)


def _commands(html: str) -> list[dict]:
    blobs = json.loads(re.search(r"var blobs = (\[.*?\]);", html, re.S).group(1))
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_page_is_self_contained(run3, tmp_path):
    plant, res = run3
    out = res.animate(tmp_path / "a.html", robot=plant)
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>")
    # nothing fetched from anywhere: no script/link/img pointing at a URL or another file
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.I)
    assert not re.search(r"<link[^>]*\bhref\s*=", html, re.I)
    assert not re.search(r"""\b(?:src|href)\s*=\s*["']?(?:https?:)?//""", html, re.I)
    assert "MeshCat.Viewer" in html


def test_keyframes_place_the_links_where_the_kinematics_does(run3, tmp_path):
    """Each joint sphere of the stick figure sits, at every keyframe, at the joint origin
    Pinocchio's forward kinematics gives for the run's q interpolated at that time."""
    plant, res = run3
    robot = thesis_ctl.Robot.from_model(plant.model, name="bare")  # no URDF: link geometry
    geom, from_urdf = viz.visual_model(robot)
    assert not from_urdf
    spheres = [g.name for g in geom.geometryObjects if g.name.startswith("joint_")]
    assert len(spheres) == robot.n
    html = viz.animation_html(robot, [("plant", res.t, res.q, False)], fps=10)
    (anim,) = [c for c in _commands(html) if c["type"] == "set_animation"]
    tracks = {a["path"]: a["clip"]["tracks"] for a in anim["animations"]}
    data = robot.model.createData()
    for j in range(1, robot.model.njoints):
        pos = next(
            t for t in tracks[f"/meshcat/plant/visuals/joint_{j}"] if t["name"] == ".position"
        )
        assert len(pos["keys"]) == len(np.arange(0.0, res.t[-1] + 0.05, 0.1))
        for key in pos["keys"][::3]:
            q = np.array([np.interp(key["time"] / 10, res.t, res.q[:, i]) for i in range(3)])
            pin.forwardKinematics(robot.model, data, q)
            np.testing.assert_allclose(key["value"], data.oMi[j].translation, atol=1e-9)


def test_long_runs_get_fewer_keyframes(run3):
    plant, res = run3
    t = np.array([0.0, 1000.0])
    html = viz.animation_html(plant, [("p", t, res.q[[0, -1]], False)], max_frames=500)
    (anim,) = [c for c in _commands(html) if c["type"] == "set_animation"]
    keys = anim["animations"][0]["clip"]["tracks"][0]["keys"]
    assert len(keys) <= 500 and keys[-1]["time"] / anim["animations"][0]["clip"]["fps"] > 999


def test_meshes_come_from_the_urdf():
    ur5 = thesis_ctl.load_robot("ur5")
    geom, from_urdf = viz.visual_model(ur5)
    assert from_urdf
    paths = [g.meshPath for g in geom.geometryObjects]
    assert paths and all(p.endswith(".dae") and os.path.isfile(p) for p in paths)


def test_compare_overlay_has_ghost_and_every_plant(run3):
    plant, res = run3
    _, res2 = _run(Kp=50.0)
    html = viz.animation_html(
        plant,
        [
            ("reference", res.t, res.r, True),
            ("a", res.t, res.q, False),
            ("b", res2.t, res2.q, False),
        ],
    )
    objs = [c for c in _commands(html) if c["type"] == "set_object"]
    roots = {c["path"].split("/")[2] for c in objs}
    assert {"reference", "a", "b"} <= roots
    ghost = [c for c in objs if c["path"].startswith("/meshcat/reference/")]
    assert ghost and all(c["object"]["materials"][0]["transparent"] for c in ghost)


def test_bad_trajectory_and_missing_extra(run3, tmp_path, monkeypatch):
    plant, res = run3
    with pytest.raises(thesis_ctl.ConfigError, match="expected"):
        viz.animation_html(plant, [("x", res.t, res.q[:, :2], False)])
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(viz.VizExtraMissing, match=r"pip install -e \"\.\[viz\]\""):
        res.animate(tmp_path / "x.html", robot=plant)
    from thesis_ctl.cli import main

    code = main(
        [
            "run",
            "--robot",
            "thesis_2dof_vertical",
            "--controller",
            "pd_gravity",
            "--duration",
            "0.1",
            "--animate",
            str(tmp_path / "y.html"),
        ]
    )
    assert code == 2 and not (tmp_path / "y.html").exists()


def test_cli_run_and_compare_write_animations(tmp_path, capsys):
    from thesis_ctl.cli import main

    out = tmp_path / "run.html"
    assert (
        main(
            [
                "run",
                "--robot",
                "thesis_2dof_vertical",
                "--controller",
                "pd_gravity",
                "--duration",
                "0.2",
                "--animate",
                str(out),
            ]
        )
        == 0
    )
    assert "wrote the animation" in capsys.readouterr().out
    roots = {
        c["path"].split("/")[2]
        for c in _commands(out.read_text())
        if "path" in c and c["path"].startswith("/meshcat/")
    }
    assert {"reference", "pd_gravity"} <= roots
    out = tmp_path / "cmp.html"
    assert (
        main(
            [
                "compare",
                "--robot",
                "thesis_2dof_vertical",
                "--controllers",
                "pd_gravity,computed_torque",
                "--duration",
                "0.2",
                "--workers",
                "1",
                "--animate",
                str(out),
            ]
        )
        == 0
    )
    roots = {
        c["path"].split("/")[2]
        for c in _commands(out.read_text())
        if "path" in c and c["path"].startswith("/meshcat/")
    }
    assert {"reference", "pd_gravity", "computed_torque"} <= roots


# ------------------------------------------------------------------------------ in a browser
def _browser() -> str | None:
    for name in (
        os.environ.get("THESIS_CTL_BROWSER"),
        "chromium",
        "chromium-browser",
        "google-chrome",
    ):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def _chromium(browser: str, tmp: Path, url: str, *args: str) -> subprocess.CompletedProcess:
    profile = tmp / f"profile-{len(list(tmp.glob('profile-*')))}"
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        "--enable-unsafe-swiftshader",  # WebGL on the CPU (no GPU here)
        "--window-size=800,600",
        "--virtual-time-budget=4000",
        *args,
        url,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)


@pytest.mark.skipif(_browser() is None, reason="no Chromium installed (CI installs Debian's)")
def test_browser_renders_the_arm_moving(run3, tmp_path):
    from PIL import Image

    browser = _browser()
    assert browser is not None
    plant, res = run3
    page = res.animate(tmp_path / "arm.html", robot=plant)
    url = page.resolve().as_uri()
    dom = _chromium(browser, tmp_path, url + "#t=0.5", "--dump-dom").stdout
    body = re.search(r"<body([^>]*)>", dom).group(1)  # the page's own script ran to its end
    assert 'data-ready="1"' in body
    assert int(re.search(r'data-animated="(\d+)"', body).group(1)) >= 6  # ghost + plant links

    shots = []
    for t in (0.0, float(res.t[-1])):
        png = tmp_path / f"arm-t{t:g}.png"
        _chromium(browser, tmp_path, f"{url}#t={t}", f"--screenshot={png}")
        assert png.is_file(), f"no screenshot at t = {t}"
        shots.append(np.asarray(Image.open(png).convert("RGB")).astype(int))
    keep = os.environ.get("THESIS_CTL_KEEP_SCREENSHOTS")
    if keep:
        for png in tmp_path.glob("arm-t*.png"):
            shutil.copy(png, Path(keep) / png.name)
    a, b = shots
    for img in shots:  # not blank: the 3-D scene is drawn (many colours, not one flat page)
        assert img.shape[:2] == (600, 800)
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200
        assert img.std() > 10
    # the arm's pose differs: the same background and camera, so only the arm changes pixels
    changed = np.any(np.abs(a - b) > 30, axis=2)
    assert changed.mean() > 0.005, f"only {changed.mean():.4%} of the pixels changed"
    # ... and it changed where the arm is, near the image centre, not in the border
    assert changed[150:450, 200:600].sum() > 0.8 * changed.sum()
