"""A real browser (headless Chromium) renders the exported HTML of a walk.

Screenshots are kept under results/browser/ as artifacts (results/ is not committed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitplan.model.params import FootParams, GaitParams
from gaitplan.viz.viewer import RobotVisual, export_html, gait_walk

CHROMIUM = Path("/usr/bin/chromium")
RESULTS = Path(__file__).resolve().parents[1] / "results" / "browser"
WIDTH, HEIGHT = 800, 600

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="/usr/bin/chromium is absent (apt-get install -y chromium chromium-driver; CI does)",
)

# World-space points of every robot node, projected to pixels with the page's camera.
# scene_tree.find() creates missing nodes, so a node without a mesh inside is an error.
_PROJECT = """(paths) => paths.map((p) => {
  const o = viewer.scene_tree.find(p.split("/").filter((s) => s.length)).object;
  let meshes = 0;
  o.traverse((c) => { if (c.isMesh) meshes++; });
  if (meshes === 0) throw new Error("no mesh under " + p);
  o.updateWorldMatrix(true, true);
  const v = o.getWorldPosition(o.position.clone()).project(viewer.camera);
  return [(v.x + 1) / 2 * window.innerWidth, (1 - v.y) / 2 * window.innerHeight];
})"""

_TWO_FRAMES = "new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)))"

_COUNT_MESHES = """(paths) => paths.map((p) => {
  let meshes = 0;
  viewer.scene_tree.find(p.split("/").filter((s) => s.length)).object.traverse(
    (c) => { if (c.isMesh) meshes++; });
  return meshes;
})"""


def _png(data: bytes) -> np.ndarray:
    """RGB array of a PNG screenshot (matplotlib's reader, no extra dependency)."""
    import io

    import matplotlib.image as mpimg

    return (mpimg.imread(io.BytesIO(data), format="png")[..., :3] * 255.0).astype(float)


def _region(points: list[list[float]], pad: int = 12) -> tuple[slice, slice]:
    pts = np.asarray(points)
    x0, y0 = np.floor(pts.min(axis=0)).astype(int) - pad
    x1, y1 = np.ceil(pts.max(axis=0)).astype(int) + pad
    return slice(max(y0, 0), min(y1, HEIGHT)), slice(max(x0, 0), min(x1, WIDTH))


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(
            executable_path=str(CHROMIUM),
            args=["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
        )
        try:
            yield b
        finally:
            b.close()


def test_exported_html_shows_the_robot_walking(tmp_path, browser):
    """In the exported page, rendered offline by Chromium, the pixels where the robot
    stands differ from the same scene without the robot at two animation times, and they
    differ between the two times (the robot moves)."""
    walk = gait_walk(GaitParams(0.4, 0.3, 0.72), FootParams(), n_steps=4, n_samples=60)
    visual = RobotVisual.load()
    robot_html, info = export_html(tmp_path / "walk.html", walk, visual)
    empty_html, _ = export_html(tmp_path / "empty.html", walk, visual, show_robot=False)
    times = (0.25 * info.duration, 0.75 * info.duration)
    RESULTS.mkdir(parents=True, exist_ok=True)
    shots: dict[tuple[str, float], np.ndarray] = {}
    regions: dict[float, tuple[slice, slice]] = {}
    for name, html in (("robot", robot_html), ("empty", empty_html)):
        page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
        external: list[str] = []

        def route(r, external=external):
            if r.request.url.startswith("file:"):
                r.continue_()
            else:  # the page must not need the network
                external.append(r.request.url)
                r.abort()

        page.route("**/*", route)
        page.goto(html.resolve().as_uri())
        page.wait_for_function("window.gaitplan && window.gaitplan.ready", timeout=20000)
        assert page.evaluate("window.gaitplan.failed") == []
        assert external == []
        assert page.evaluate("viewer.animator.duration") == pytest.approx(info.duration, abs=1e-3)
        for t in times:
            page.evaluate(f"viewer.animator.pause(); viewer.animator.seek({t})")
            page.evaluate(_TWO_FRAMES)  # the viewer's render loop has drawn the seek
            data = page.screenshot()
            (RESULTS / f"{name}_t{t:.2f}.png").write_bytes(data)
            shots[name, t] = _png(data)
            if name == "robot":
                regions[t] = _region(page.evaluate(_PROJECT, list(info.robot_nodes)))
        page.close()

    def diff(a: np.ndarray, b: np.ndarray, region: tuple[slice, slice]) -> float:
        return float(np.abs(a[region] - b[region]).mean())

    t1, t2 = times
    for t in times:
        # The robot is drawn where it stands: tens of grey levels, not noise (< 1).
        assert diff(shots["robot", t], shots["empty", t], regions[t]) > 10.0
    both = _region(
        [[regions[t][1].start, regions[t][0].start] for t in times]
        + [[regions[t][1].stop, regions[t][0].stop] for t in times],
        pad=0,
    )
    moved = diff(shots["robot", t1], shots["robot", t2], both)
    stage = diff(shots["empty", t1], shots["empty", t2], both)  # only the markers move
    assert moved > 5.0 and moved > 3.0 * stage
    assert regions[t1] != regions[t2]  # it walked


def test_live_server_page_receives_the_scene_and_plays(browser):
    """The page served by the viewer on 127.0.0.1 gets the whole scene over its websocket:
    every robot visual is a mesh in the page, and the animation, as long as the walk at
    the speed factor, is playing."""
    from gaitplan.viz.viewer import show_walk

    walk = gait_walk(GaitParams(0.4, 0.3, 0.72), FootParams(), n_steps=2, n_samples=40)
    with show_walk(walk, RobotVisual.load(), speed_factor=2.0) as viewer:
        page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
        page.goto(viewer.url)
        page.wait_for_function("viewer.animator.duration > 0", timeout=20000)
        assert page.evaluate("viewer.animator.duration") == pytest.approx(
            viewer.info.duration, abs=1e-3
        )
        assert viewer.info.duration == pytest.approx((walk.t[-1] - walk.t[0]) / 2.0, abs=2.0 / 30)
        assert page.evaluate("viewer.animator.playing")
        meshes = page.evaluate(_COUNT_MESHES, list(viewer.info.robot_nodes))
        assert len(meshes) > 0 and all(n == 1 for n in meshes)  # one shape per visual
        RESULTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(RESULTS / "live.png"))
        page.close()
