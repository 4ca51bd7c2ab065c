"""Drake's Meshcat: a live scene on localhost and a self-contained offline replay.

The live scene is `pydrake.geometry.Meshcat` (Drake's own server, not the old `meshcat`
package). A replay is Meshcat's animation of a recorded run, written with
`Meshcat.StaticHtml()`: one HTML file that embeds meshcat.js (about 2.2 MB) and every
scene command as base64 `data:` URLs, so it opens from disk with no server and no network.

Typical use (what the CLI's `--record FILE.html` does):

    meshcat = StartMeshcat()
    handles = AddMeshcatVisualization(
        builder,
        scene_graph.get_query_output_port(),
        meshcat,
        contact_results=plant.get_contact_results_output_port(),
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    start_recording(handles)
    simulator.AdvanceTo(t_final)
    size = write_replay(handles, "run.html")

or, equivalently, `with RecordReplay(handles, "run.html"): simulator.AdvanceTo(t_final)`.
"""

from __future__ import annotations

import logging
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
)
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import DiagramBuilder, OutputPort

from workbench.errors import bad_value

# Drake's own default: 64 frames per second of replay.
DEFAULT_PUBLISH_PERIOD = 1.0 / 64.0


def StartMeshcat(port: int | None = None) -> Meshcat:
    """Starts Drake's Meshcat server on localhost and returns it.

    Serving on "localhost" (not all interfaces) keeps the scene off the network. Nothing is
    printed: Drake's "Meshcat listening ..." log line is silenced so the caller (the CLI)
    decides what to print, normally `meshcat.web_url()`.

    Args:
        port: TCP port; None takes the first free port in 7000–7999, 0 an ephemeral port.

    Raises:
        WorkbenchInputError: the port is out of range or already in use.
    """
    valid_port = (
        isinstance(port, int)
        and not isinstance(port, bool)
        and (port == 0 or 1024 <= port <= 65535)
    )
    if port is not None and not valid_port:
        # Drake aborts the process (a failed precondition, not an exception) below 1024.
        raise bad_value("port", port, "None, 0 (ephemeral) or an integer in 1024..65535")
    drake_logger = logging.getLogger("drake")
    previous_level = drake_logger.level
    drake_logger.setLevel(logging.WARNING)
    try:
        return Meshcat(MeshcatParams(host="localhost", port=port))
    except RuntimeError as error:
        raise bad_value("port", port, f"a free port on localhost ({error})") from error
    finally:
        drake_logger.setLevel(previous_level)


@dataclass(frozen=True)
class MeshcatHandles:
    """The visualizer systems that `AddMeshcatVisualization` added to a Diagram.

    Attributes:
        meshcat: the Meshcat instance all of them draw into.
        illustration: MeshcatVisualizer for the illustration role, prefix "visualizer".
        proximity: MeshcatVisualizer for the proximity (collision) role, prefix "proximity",
            hidden until toggled in the Meshcat control panel; None if not requested.
        contact: ContactVisualizer (point and hydroelastic contact forces), prefix
            "contact_forces"; None if not requested.
    """

    meshcat: Meshcat
    illustration: MeshcatVisualizer
    proximity: MeshcatVisualizer | None = None
    contact: ContactVisualizer | None = None

    def visualizers(self) -> list[MeshcatVisualizer]:
        """The geometry visualizers, which own Meshcat's recording controls."""
        return [v for v in (self.illustration, self.proximity) if v is not None]


def AddMeshcatVisualization(
    builder: DiagramBuilder,
    query_port: OutputPort,
    meshcat: Meshcat,
    *,
    contact_results: OutputPort | None = None,
    show_contact_forces: bool = True,
    show_proximity: bool = False,
    publish_period: float = DEFAULT_PUBLISH_PERIOD,
) -> MeshcatHandles:
    """Adds named Meshcat visualizers for a scene's geometry and its plant's contact forces.

    Adds "meshcat_illustration" (illustration geometry), optionally "meshcat_proximity"
    (collision geometry, hidden by default) and "meshcat_contact_forces" (a ContactVisualizer,
    which draws point-contact forces and hydroelastic force/moment arrows alike).

    Args:
        builder: the DiagramBuilder that holds the ports' systems (a station Diagram exports
            them as ``scene_graph.query`` and ``plant.contact_results``).
        query_port: the SceneGraph's query output, which the visualizers read.
        meshcat: from `StartMeshcat`.
        contact_results: the MultibodyPlant's contact results output, for the contact
            forces (with `show_contact_forces`).
        show_contact_forces: add the ContactVisualizer (needs `contact_results`).
        show_proximity: add the hidden proximity-geometry layer; off by default because
            every recorded layer adds to the replay.
        publish_period: seconds between frames, for the live view and the replay alike.

    Raises:
        WorkbenchInputError: publish_period is not a positive number.
    """
    if not isinstance(publish_period, int | float) or not publish_period > 0.0:
        raise bad_value("publish_period", publish_period, "a positive number of seconds")

    def _add_geometry_visualizer(name: str, params: MeshcatVisualizerParams) -> MeshcatVisualizer:
        visualizer = builder.AddNamedSystem(name, MeshcatVisualizer(meshcat, params))
        builder.Connect(query_port, visualizer.query_object_input_port())
        return visualizer

    illustration = _add_geometry_visualizer(
        "meshcat_illustration",
        MeshcatVisualizerParams(
            role=Role.kIllustration, prefix="visualizer", publish_period=publish_period
        ),
    )
    proximity = None
    if show_proximity:
        proximity = _add_geometry_visualizer(
            "meshcat_proximity",
            MeshcatVisualizerParams(
                role=Role.kProximity,
                prefix="proximity",
                publish_period=publish_period,
                visible_by_default=False,
            ),
        )
    contact = None
    if show_contact_forces:
        if contact_results is None:
            raise bad_value("contact_results", None, "the plant's contact results output port")
        contact = builder.AddNamedSystem(
            "meshcat_contact_forces",
            ContactVisualizer(meshcat, ContactVisualizerParams(publish_period=publish_period)),
        )
        builder.Connect(contact_results, contact.contact_results_input_port())
        builder.Connect(query_port, contact.query_object_input_port())
    return MeshcatHandles(
        meshcat=meshcat, illustration=illustration, proximity=proximity, contact=contact
    )


def start_recording(handles: MeshcatHandles) -> None:
    """Starts recording a replay; call before `Simulator.AdvanceTo`.

    Meshcat keeps one animation. Each MeshcatVisualizer must be told to record its poses
    (StartRecording, at 1/publish_period frames per second); the ContactVisualizer has no
    recording API of its own but passes the time to every Meshcat SetTransform/SetProperty,
    so once Meshcat is recording its arrows land in the same animation. The live view keeps
    updating while recording.
    """
    for visualizer in handles.visualizers():
        visualizer.StartRecording()


def check_replay_path(path: str | os.PathLike[str]) -> Path:
    """Returns `path` as a Path if a replay can be written there; call it before a long run.

    Raises:
        WorkbenchInputError: `path` is a directory or its directory does not exist.
    """
    target = Path(path)
    if target.is_dir() or not target.parent.is_dir():
        raise bad_value("record", str(path), "a file path in an existing directory")
    return target


def write_replay(handles: MeshcatHandles, path: str | os.PathLike[str]) -> int:
    """Stops recording, publishes the animation and writes the self-contained replay HTML.

    The file is written to a temporary file beside `path` and moved into place with
    `os.replace`, so a reader never sees a half-written replay.

    Returns:
        The number of bytes written.

    Raises:
        WorkbenchInputError: `path` is a directory or its directory does not exist.
    """
    target = check_replay_path(path)
    for visualizer in handles.visualizers():
        visualizer.StopRecording()
    # One animation per Meshcat, so one PublishRecording sends it (and the contact arrows).
    handles.illustration.PublishRecording()
    data = handles.meshcat.StaticHtml().encode("utf-8")
    file_descriptor, temp_name = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
    )
    try:
        with os.fdopen(file_descriptor, "wb") as temp_file:
            temp_file.write(data)
        # mkstemp makes the file private (0600); a replay is meant to be shared.
        os.chmod(temp_name, 0o644)
        os.replace(temp_name, target)
    except BaseException:
        Path(temp_name).unlink(missing_ok=True)
        raise
    return len(data)


class RecordReplay:
    """Context manager: records the run inside the `with` block and writes the replay.

        with RecordReplay(handles, "run.html") as replay:
            simulator.AdvanceTo(5.0)
        print(replay.bytes_written)

    The path is checked on entry, before the run. If the block raises, recording stops and
    no file is written.
    """

    def __init__(self, handles: MeshcatHandles, path: str | os.PathLike[str]) -> None:
        self._handles = handles
        self._path = check_replay_path(path)
        self.bytes_written: int | None = None

    def __enter__(self) -> RecordReplay:
        start_recording(self._handles)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.bytes_written = write_replay(self._handles, self._path)
        else:
            for visualizer in self._handles.visualizers():
                visualizer.StopRecording()
