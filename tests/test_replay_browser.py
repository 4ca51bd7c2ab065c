"""Meshcat live scene and offline replay, down to the pixels a headless Chromium draws.

The browser test builds its own small scene (a red table and a green block welded to the
world, a blue ball dropped onto the table), records 0.5 s with SAP at h = 1 ms, writes the
replay HTML and screenshots it with network access blocked. A blank canvas, a replay whose
animation was not recorded, or a page that needs a CDN would each fail it.
"""

import base64
import logging
import os
import re
import signal
import subprocess
import time
import urllib.request
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from pydrake.geometry import Box, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from workbench.errors import WorkbenchInputError
from workbench.viz.meshcat_tools import (
    AddMeshcatVisualization,
    MeshcatHandles,
    RecordReplay,
    StartMeshcat,
    write_replay,
)

RED, GREEN, BLUE = (0.9, 0.05, 0.05, 1.0), (0.05, 0.8, 0.05, 1.0), (0.05, 0.05, 0.9, 1.0)
BALL_START_HEIGHT = 1.2  # [m]; comes to rest at 0.4 m on the 0.3 m table.
SIMULATED_TIME = 0.5  # [s]
WINDOW = (800, 600)  # [px]

# Hosts meshcat.js names but never fetches for a replay viewed on screen: documentation links
# in messages and the WebXR controller models (loaded only inside a VR session). A new host
# here means a Drake update changed what the page may load: look before adding it.
KNOWN_UNFETCHED_HOSTS = {
    "beej.us",
    "cdn.jsdelivr.net",
    "developer.mozilla.org",
    "immersiveweb.dev",
    "www.w3.org",
}


def _build_scene(
    meshcat, *, with_bodies: bool, **visualization_options
) -> tuple[Simulator, MeshcatHandles]:
    """The test scene with Meshcat visualisation; the ball starts BALL_START_HEIGHT up."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"), builder
    )
    friction = CoulombFriction(0.5, 0.5)
    ball = None
    if with_bodies:
        world = plant.world_body()
        for name, shape, X_WG, color in (
            ("table", Box(0.6, 0.6, 0.3), RigidTransform([0.0, 0.0, 0.15]), RED),
            ("block", Box(0.3, 0.3, 0.5), RigidTransform([0.7, 0.0, 0.25]), GREEN),
        ):
            plant.RegisterVisualGeometry(world, X_WG, shape, name, np.array(color))
            plant.RegisterCollisionGeometry(world, X_WG, shape, name, friction)
        ball = plant.AddRigidBody("ball", SpatialInertia.SolidSphereWithMass(0.5, 0.1))
        plant.RegisterVisualGeometry(ball, RigidTransform(), Sphere(0.1), "ball", np.array(BLUE))
        plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(0.1), "ball", friction)
    plant.Finalize()
    handles = AddMeshcatVisualization(
        builder,
        scene_graph.get_query_output_port(),
        meshcat,
        contact_results=plant.get_contact_results_output_port(),
        **visualization_options,
    )
    simulator = Simulator(builder.Build())
    if ball is not None:
        plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        plant.SetFreeBodyPose(plant_context, ball, RigidTransform([0.0, 0.0, BALL_START_HEIGHT]))
    return simulator, handles


def _record_scene(
    *, with_bodies: bool, path: Path, **visualization_options
) -> tuple[MeshcatHandles, int]:
    """Records SIMULATED_TIME seconds of the scene and writes the replay to path."""
    simulator, handles = _build_scene(
        StartMeshcat(port=0), with_bodies=with_bodies, **visualization_options
    )
    with RecordReplay(handles, path) as replay:
        simulator.AdvanceTo(SIMULATED_TIME)
    return handles, replay.bytes_written


def _embedded_commands(html: str) -> list[bytes]:
    """The msgpack scene commands StaticHtml embeds as base64 data: URLs."""
    blobs = re.findall(r'"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [base64.b64decode(blob) for blob in blobs]


def _screenshot(chromium: str, html: Path, png: Path, *, virtual_time_ms: int) -> float:
    """Renders html in headless Chromium with no network; returns the wall time [s]."""
    command = [
        chromium,
        "--headless=new",
        "--no-sandbox",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        f"--virtual-time-budget={virtual_time_ms}",
        "--host-resolver-rules=MAP * ~NOTFOUND",  # proves the replay needs no network
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={png.parent / (png.stem + '-profile')}",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        f"--screenshot={png}",
        html.as_uri(),
    ]
    start = time.monotonic()
    # Own session, so a hung browser is killed with its renderer and GPU children.
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True
    )
    try:
        output, _ = process.communicate(timeout=45)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        pytest.fail(f"chromium did not finish within 45 s: {command}")
    elapsed = time.monotonic() - start
    assert png.is_file(), output.decode(errors="replace")[-2000:]
    return elapsed


def _colour_masks(png: Path) -> dict[str, np.ndarray]:
    """Pixels whose hue is clearly that of each scene colour, whatever the shading."""
    rgb = matplotlib.image.imread(png)[..., :3]
    assert rgb.shape == (WINDOW[1], WINDOW[0], 3)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return {
        "red": (r > 0.4) & (r > g + 0.3) & (r > b + 0.3),
        "green": (g > 0.4) & (g > r + 0.3) & (g > b + 0.3),
        "blue": (b > 0.4) & (b > r + 0.3) & (b > g + 0.3),
    }


def test_live_meshcat_serves_its_page_on_localhost():
    meshcat = StartMeshcat(port=0)
    url = meshcat.web_url()
    assert url.startswith(("http://localhost:", "http://127.0.0.1:")), url
    assert meshcat.port() != 0 and url.endswith(f":{meshcat.port()}")
    # Bypass any proxy from the environment: the server must answer on this machine.
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url, timeout=10) as response:
        page = response.read().decode()
    assert "meshcat" in page.lower()


def test_start_meshcat_prints_and_logs_nothing(capsys, caplog):
    # Drake would log "Meshcat listening for connections at ..." at INFO; the CLI prints the URL.
    with caplog.at_level(logging.INFO, logger="drake"):
        StartMeshcat(port=0)
    assert not [r for r in caplog.records if "Meshcat" in r.getMessage()]
    assert capsys.readouterr() == ("", "")


@pytest.mark.parametrize("port", [80, 1023, -1, 65536, "7000", 7000.0, True])
def test_start_meshcat_rejects_bad_ports(port):
    with pytest.raises(WorkbenchInputError, match="port"):
        StartMeshcat(port=port)


def test_start_meshcat_rejects_a_port_in_use():
    first = StartMeshcat(port=0)
    with pytest.raises(WorkbenchInputError, match=f"port = {first.port()}"):
        StartMeshcat(port=first.port())


def test_replay_is_self_contained_and_holds_the_recording(tmp_path):
    path = tmp_path / "replay.html"
    handles, size = _record_scene(with_bodies=True, path=path)
    assert size == path.stat().st_size
    assert size > 1_000_000  # meshcat.js itself is embedded, not linked
    assert sorted(os.listdir(tmp_path)) == ["replay.html"]  # no temp file left behind

    html = path.read_text()
    assert not re.search(r"<(script|link|img|iframe)\b[^>]*\b(src|href)\s*=", html, re.I)
    hosts = set(re.findall(r"https?://([A-Za-z0-9.-]+)", html))
    assert hosts <= KNOWN_UNFETCHED_HOSTS, hosts - KNOWN_UNFETCHED_HOSTS

    # The animation must carry the ball's motion and the contact arrows (ContactVisualizer
    # has no recording API of its own; it records through Meshcat's animation).
    animations = [c for c in _embedded_commands(html) if b"set_animation" in c[:64]]
    assert len(animations) == 1
    assert b"/drake/visualizer/ball" in animations[0]
    assert b"/drake/contact_forces" in animations[0]

    # Overwriting goes through os.replace too and leaves one file.
    assert write_replay(handles, path) == path.stat().st_size
    assert sorted(os.listdir(tmp_path)) == ["replay.html"]


def test_optional_layers_are_added_and_recorded_only_when_asked(tmp_path):
    handles, _ = _record_scene(
        with_bodies=True,
        path=tmp_path / "layers.html",
        show_proximity=True,
        show_contact_forces=False,
    )
    assert handles.proximity is not None and handles.contact is None
    assert handles.proximity.get_name() == "meshcat_proximity"
    commands = _embedded_commands((tmp_path / "layers.html").read_text())
    (animation,) = [c for c in commands if b"set_animation" in c[:64]]
    assert b"/drake/proximity/ball" in animation
    assert b"/drake/contact_forces" not in animation


@pytest.mark.parametrize("period", [0.0, -1 / 64, float("nan"), "1/64"])
def test_publish_period_must_be_positive(period):
    with pytest.raises(WorkbenchInputError, match="publish_period"):
        _build_scene(StartMeshcat(port=0), with_bodies=False, publish_period=period)


@pytest.mark.parametrize("name", ["missing_dir/replay.html", "."])
def test_replay_path_must_be_a_file_in_an_existing_directory(tmp_path, name):
    _, handles = _build_scene(StartMeshcat(port=0), with_bodies=False)
    with pytest.raises(WorkbenchInputError, match="record"):
        RecordReplay(handles, tmp_path / name)
    with pytest.raises(WorkbenchInputError, match="record"):
        write_replay(handles, tmp_path / name)


def test_replay_renders_the_scene_in_headless_chromium(tmp_path, chromium_path):
    scene_html, empty_html = tmp_path / "scene.html", tmp_path / "empty.html"
    _, scene_bytes = _record_scene(with_bodies=True, path=scene_html)
    _record_scene(with_bodies=False, path=empty_html)

    # 8 s of page time: the 0.5 s animation has played out and clamps on its last frame.
    seconds = _screenshot(chromium_path, scene_html, tmp_path / "scene.png", virtual_time_ms=8000)
    _screenshot(chromium_path, empty_html, tmp_path / "empty.png", virtual_time_ms=8000)
    print(f"replay {scene_bytes} bytes; chromium took {seconds:.1f} s")

    scene = _colour_masks(tmp_path / "scene.png")
    blank = _colour_masks(tmp_path / "empty.png")
    for colour in ("red", "green", "blue"):
        # Meshcat's world axes draw a few red and blue pixels even in the empty scene.
        assert scene[colour].sum() > 300, f"{colour} body not drawn"
        assert scene[colour].sum() > 5 * blank[colour].sum(), f"{colour}: scene ~ empty scene"
    # Image rows grow downwards: the falling ball sits higher early in the replay than at
    # rest on the table. A replay without the recorded animation shows the final pose only,
    # at any page time. Chromium's virtual time runs on a little while the page loads, by a
    # varying amount on a busy machine, so the early frame is taken at shorter times until
    # one shows the ball still high.
    final_row = np.nonzero(scene["blue"])[0].mean()
    early_rows = []
    for page_ms in (100, 50, 20, 5):
        _screenshot(chromium_path, scene_html, tmp_path / "early.png", virtual_time_ms=page_ms)
        early = _colour_masks(tmp_path / "early.png")["blue"]
        early_rows.append(np.nonzero(early)[0].mean() if early.any() else float("nan"))
        if final_row - early_rows[-1] > 30:
            break
    assert final_row - early_rows[-1] > 30, (early_rows, final_row)


def test_cli_replay_of_the_massage_scenario_is_drawn(tmp_path, chromium_path):
    """`workbench run puma-sphere-position --record r.html` gives a replay Chromium draws."""
    from workbench.cli import main

    replay = tmp_path / "r.html"
    code = main(
        [
            "run",
            "puma-sphere-position",
            "--duration",
            "0.3",
            "--set",
            "contact.model=kelvin_voigt",
            "--record",
            str(replay),
        ]
    )
    assert code == 0 and replay.stat().st_size > 1_000_000
    empty_html = tmp_path / "empty.html"
    _record_scene(with_bodies=False, path=empty_html)
    _screenshot(chromium_path, replay, tmp_path / "scene.png", virtual_time_ms=8000)
    _screenshot(chromium_path, empty_html, tmp_path / "empty.png", virtual_time_ms=8000)
    scene = matplotlib.image.imread(tmp_path / "scene.png")[..., :3]
    empty = matplotlib.image.imread(tmp_path / "empty.png")[..., :3]
    changed = np.abs(scene - empty).max(axis=-1) > 0.1
    assert changed.mean() > 0.01, (
        f"only {changed.mean():.2%} of the pixels differ from an empty scene"
    )

    # The tissue sphere's skin colour (workbench.contact.tissue) is on screen.
    def skin(rgb):
        r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
        return ((r > g + 0.05) & (g > b + 0.02) & (r > 0.5)).sum()

    # Meshcat's red world axis passes the test on a few pixels of the empty scene too.
    assert skin(scene) > max(500, 5 * skin(empty)), (skin(scene), skin(empty))
