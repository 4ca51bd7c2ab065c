"""The typed scenario of chapter 1: a PUMA 560 with the massage tool on compliant tissue."""

from dataclasses import dataclass, field

from workbench.contact.config import ContactConfig
from workbench.drake_configs import (
    MultibodyPlantConfig,
    SimulatorConfig,
    Transform,
    check_plant_config,
    check_simulator_config,
    pose_of,
)
from workbench.errors import bad_value
from workbench.fields import check_fields, quantity
from workbench.planning.surface_paths import SurfacePathConfig, make_surface
from workbench.systems.drive import DriveConfig

SWITCH_MODES = ("contact", "schedule")

TIME_LIMIT = 3600.0
"""The longest duration or switch time [s]: an hour of simulated massage."""


def puma_plant_config() -> MultibodyPlantConfig:
    """Chapter 1's plant: 1 ms steps of SAP (the drives' implicit PD, (8)), hydroelastic
    tissue with point-contact fallback, sampled output ports (Drake's default)."""
    return MultibodyPlantConfig(
        time_step=0.001,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


VELOCITY_SENSORS = ("tool", "relative")


@dataclass
class ToolJointConfig:
    """The tool's prismatic joint (the "fictitious 7th joint" of 1.2.7).

    Position mode holds the tool on its retracted end stop (d = 0) with a preload, as a
    spring-loaded sleeve would: Drake's SAP solver treats joint limits as near-rigid
    constraints, so the tool is rigid against any contact force (which pushes it the same
    way). Force mode moves it within [0, stroke] under law (14).
    """

    stroke: float = quantity(0.03, "m", at_least=0.001, at_most=0.1, noun="travel")
    """Travel from the retracted stop [m]."""
    preload: float = quantity(30.0, "N", at_least=1.0, at_most=1e4, noun="force")
    """Force holding the tool on its stop in position mode [N] (more than its 3.7 N weight)."""
    standoff: float = quantity(0.01, "m", at_least=0.0, below=0.1, noun="extension")
    """Under force control, the extension at which the arm's programme puts the tip on the
    path [m]: room to retract and to extend around it."""

    def validate(self) -> None:
        check_fields(self, "tool.")
        if not 0 <= self.standoff < self.stroke:
            raise bad_value(
                "tool.standoff", self.standoff, f"in [0, tool.stroke = {self.stroke}) m"
            )


@dataclass
class ForceControlConfig:
    """Position–force control (1.2.7–1.2.8): the tool's prismatic joint under law (14).

    Joints 1–6 stay under position control throughout. The tool joint is in position mode
    (held on its stop, see ToolJointConfig) until the switches S, S′ of Fig. 1.16 hand it to
    the force law: at `switch_time` ("schedule"; 0 = from the start, the tool then rests on
    its far stop until it meets the tissue) or on first contact, once the normal force
    reaches `contact_threshold` ("contact"; useful when the programme presses too little,
    since from its retracted stop the tool can only extend).
    """

    enabled: bool = False
    """False: pure position control, the tool joint locked for the whole run."""
    desired_force: float = quantity(20.0, "N", at_least=0.01, at_most=1e4, noun="force")
    """f_d [N] (1.2.9: 20 N)."""
    # The study puma-force-gains sweeps 100–40000; 1e8 is a loop at 10⁴ rad/s, far past what
    # a 1 ms step can follow, still a finite law.
    k_pf: float = quantity(2500.0, "1/s²", at_least=1e-3, at_most=1e8, noun="gain")
    """Force loop gain k_pf [1/s²]; the loop's natural frequency is √k_pf (eq. 13). The text
    found its gains numerically without printing them; see study puma-force-gains."""
    k_vf: float | None = quantity(None, "1/s", at_least=0.0, at_most=1e6, noun="gain")
    """Force loop damping k_vf [1/s]; None = critical damping 2√k_pf."""
    environment_stiffness: float | None = quantity(
        None, "N/m", at_least=1.0, at_most=1e8, noun="stiffness"
    )
    """k_p of (14) [N/m]; None = the contact model's c."""
    switch: str = "schedule"
    """When S, S′ switch to force mode: "schedule" or "contact" (first contact)."""
    switch_time: float = quantity(0.0, "s", at_least=0.0, at_most=TIME_LIMIT, noun="time")
    """Switch time for switch = "schedule" [s]."""
    contact_threshold: float = quantity(1.0, "N", at_least=1e-3, at_most=1e4, noun="force")
    """Normal force that counts as first contact [N]."""
    velocity_sensor: str = "tool"
    """ẋ of (14): "tool" — the tool's own velocity along the normal, what a sensor on the tool
    measures (it cannot see the tissue move); "relative" — an ideal sensor of the rate into
    the tissue, tool velocity minus the breathing tissue's. The same when the tissue rests."""
    gravity_compensation: bool = True
    """Add the tool's weight along its axis (from the planned orientation) to the force
    command; law (14) has no gravity term, and the tool's 3.7 N would otherwise stand as a
    steady force error of 3.7·k_p/k_pf/m N."""

    def validate(self) -> None:
        check_fields(self, "force_control.")
        if self.switch not in SWITCH_MODES:
            raise bad_value(
                "force_control.switch", self.switch, f"one of {', '.join(SWITCH_MODES)}"
            )
        if self.velocity_sensor not in VELOCITY_SENSORS:
            raise bad_value(
                "force_control.velocity_sensor",
                self.velocity_sensor,
                f"one of {', '.join(VELOCITY_SENSORS)}",
            )


@dataclass
class BreathingConfig:
    """The patient breathes (1.2.7's first reason for force control, never simulated there):
    the tissue moves as a whole along the outward normal at the path's middle knot, by
    d(t) = amplitude·sin(2π·frequency·t)."""

    amplitude: float = quantity(0.0, "m", at_least=0.0, at_most=0.02, noun="amplitude")
    """Amplitude [m]; 0 = the tissue stands still."""
    frequency: float = quantity(0.25, "Hz", at_least=1e-3, at_most=10.0, noun="rate")
    """Breathing rate [Hz] (≈ 15 breaths a minute; the study puma-breathing sweeps 0.1–0.5)."""

    def validate(self) -> None:
        check_fields(self, "breathing.")


@dataclass
class PumaScenario:
    """One run of chapter 1: the arm tracks a knot-point path on a tissue surface."""

    description: str = ""
    """One line shown by `workbench list`."""
    duration: float | None = quantity(None, "s", at_least=1e-3, at_most=TIME_LIMIT, noun="time")
    """Simulated time [s]; None = the path's own duration."""
    plant: MultibodyPlantConfig = field(default_factory=puma_plant_config)
    """Drake's plant settings: a discrete step (`plant.time_step` [s], 1 ms by default) solved
    by SAP, hydroelastic contact with point-contact fallback."""
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    """Drake's Simulator settings (`simulator.target_realtime_rate=1` runs at wall-clock pace
    for watching in Meshcat)."""
    # From a small asteroid's to ten times the Earth's.
    gravity: float = quantity(9.81, "m/s²", at_least=0.1, at_most=100.0, noun="gravity")
    """Gravity along −z [m/s²]."""
    log_period: float = quantity(0.01, "s", at_least=1e-5, at_most=1.0, noun="period")
    """Sampling period of the logged signals [s]. Each sample evaluates the Python monitor
    and sensor systems (≈ 0.1 ms), so 100 Hz keeps them near 10 % of a run's cost
    (benchmarks/bench_puma_diagram.py)."""
    robot_base: Transform = field(default_factory=lambda: Transform(translation=[0.0, 0.0, 0.66]))
    """Pose X_WB of the arm's base frame 0 (the shoulder, Table 1) in the world, as Drake's
    schema Transform (`translation: [x, y, z]` [m], `rotation: !Rpy {deg: [r, p, y]}`). The text
    places the sphere at (0.4, 0, 0.3) without saying where the arm stands; we put the
    shoulder 0.66 m above the floor (z = 0), the height of a PUMA 560 on its pedestal (our
    assumption), so both surfaces lie below and in front of it."""
    path: SurfacePathConfig = field(default_factory=SurfacePathConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    tool: ToolJointConfig = field(default_factory=ToolJointConfig)
    breathing: BreathingConfig = field(default_factory=BreathingConfig)
    force_control: ForceControlConfig = field(default_factory=ForceControlConfig)

    def validate(self) -> None:
        check_fields(self, "")
        pose_of("robot_base", self.robot_base)
        check_plant_config(
            self.plant,
            max_time_step=0.01,
            approximations=("sap",),
            sampled_ports=True,
            why_ports="the force loop reads the contact force of the step before; unsampled, "
            "the loop is algebraic",
        )
        check_simulator_config(self.simulator)
        if not self.time_step <= self.log_period:
            raise bad_value(
                "log_period",
                self.log_period,
                f"a period in [plant.time_step = {self.time_step}, 1] s",
            )
        self.path.validate()
        self.contact.validate(make_surface(self.path.surface))
        self.drive.validate()
        self.tool.validate()
        self.breathing.validate()
        self.force_control.validate()

    @property
    def time_step(self) -> float:
        """The plant's discrete step [s] (`plant.time_step`)."""
        return self.plant.time_step

    @property
    def sim_duration(self) -> float:
        return self.duration if self.duration is not None else self.path.duration
