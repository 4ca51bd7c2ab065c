"""The typed scenario of chapter 2: N ManGo robots carry the 0.6 kg box along a straight line.

Defaults are the dissertation's two-robot problem (2.2.2–2.3, Appendix 1): the box from
(−0.545, 0.175) to (−0.175, 0.545) m in {S} by the cubic 0.0444t² − 0.00592t³ (5 s), yaw
fixed, both robots gripping it at the centres of two opposite side faces, robot 1's base at
{S} and robot 2's turned by π about the path's midpoint (`workbench.planning.cooperative`).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.schema import Rotation

from workbench.drake_configs import (
    SAP_APPROXIMATIONS,
    MultibodyPlantConfig,
    SimulatorConfig,
    Transform,
    check_plant_config,
    check_simulator_config,
    planar_pose_of,
)
from workbench.errors import bad_value
from workbench.fields import check_fields, quantity
from workbench.mango_model import mango_plant_config
from workbench.planning.cooperative import APPENDIX1_START_XY, APPENDIX1_TRAVEL
from workbench.pneumatic_params import (
    PneumaticDriveParams,
    StrokeControllerGains,
    validate_gains,
)
from workbench.sampling import whole_steps

DRIVE_KINDS = ("pneumatic", "ideal")
CONTACT_APPROXIMATIONS = SAP_APPROXIMATIONS
MAX_ROBOTS = 8
"""The most robots in `robots`: a 0.1 m box has room for few grasps, and each robot adds a
plant, two cylinders and their loggers."""
PLANE_EXTENT = 5.0
"""[m] |x|, |y| bound of every position in {S} (path, bases): ManGo reaches 0.8 m, so a few
metres covers any layout of a few robots."""


def mango_scenario_plant_config() -> MultibodyPlantConfig:
    """Chapter 2's plant: `mango_plant_config` at a 1 ms step with the "lagged" friction cone."""
    config = mango_plant_config(0.001)
    config.discrete_contact_approximation = "lagged"
    return config


def _finite_list(name: str, value, size: int, unit: str) -> None:
    if len(value) != size or not all(math.isfinite(v) for v in value):
        raise bad_value(name, value, f"a list of {size} finite numbers [{unit}]")


@dataclass
class MangoPathConfig:
    """The body's straight-line motion in {S} (Appendix 1's cubic, `BodyPath`)."""

    start: list[float] = quantity(
        unit="m",
        at_least=-PLANE_EXTENT,
        at_most=PLANE_EXTENT,
        noun="coordinate",
        default_factory=lambda: list(APPENDIX1_START_XY),
    )
    """Body centre (x, y) at the start [m] (Appendix 1: p_x(0) = −0.545, p_y(0) = 0.175)."""
    travel: list[float] = quantity(
        unit="m",
        at_least=-2 * PLANE_EXTENT,
        at_most=2 * PLANE_EXTENT,
        noun="displacement",
        default_factory=lambda: [APPENDIX1_TRAVEL] * 2,
    )
    """Displacement (Δx, Δy) [m] (Appendix 1: 0.37 m along each axis)."""
    duration: float = quantity(5.0, "s", at_least=0.1, at_most=60.0, noun="time")
    """Time of the move [s] (Appendix 1: the cubic stops at t = 5 s); the start's
    acceleration 6·travel/T² grows without bound as T → 0 (220 m/s² at 0.1 s)."""
    start_time: float = quantity(0.0, "s", at_least=0.0, at_most=60.0, noun="time")
    """Rest before the move starts [s]."""
    yaw: float = quantity(-45.0, "deg", at_least=-360.0, at_most=360.0, noun="angle")
    """The set orientation of the body frame G about z [deg] (ours: G's x axis normal to the
    path, so the two grasps face the two robots; the text shows it only in Fig. 2.11)."""
    lift: float = quantity(0.0, "m", at_least=0.0, at_most=0.06, noun="height")
    """Height of the box above the table [m]: 0 = the text's box lying on the work plane
    (sliding on it with friction); > 0 = carried in the air (no contact)."""

    def validate(self) -> None:
        check_fields(self, "path.")
        _finite_list("path.start", self.start, 2, "m")
        _finite_list("path.travel", self.travel, 2, "m")


@dataclass
class MangoRobotConfig:
    """One robot: where its base stands and where it grips the body."""

    base: Transform = field(default_factory=Transform)
    """X_SB in {S} as Drake's schema Transform, the base on the work plane:
    `translation: [x, y, 0]` [m], `rotation: !Rpy {deg: [0, 0, yaw]}`."""
    grasp: list[float] = quantity(
        unit="m",
        at_least=-0.5,
        at_most=0.5,
        noun="offset",
        default_factory=lambda: [0.05, 0.0, 0.0],
    )
    """The grasp point ^G r_i in the body frame G [m] (G at the box's centre): within half a
    metre of a 0.1 m box."""
    elbow: int = quantity(1, at_least=-1, at_most=1, integer=True)
    """The sign of (23): +1 the as-built arm (θ2 ≥ 0), −1 its mirror image."""

    def validate(self, index: int) -> None:
        key = f"robots[{index}]"
        # Before check_fields: its "an integer in [-1, 1]" would hide that 0 is no elbow.
        if self.elbow not in (1, -1) or isinstance(self.elbow, bool):
            raise bad_value(f"{key}.elbow", self.elbow, "+1 or −1")
        check_fields(self, f"{key}.")
        X = planar_pose_of(f"{key}.base", self.base)
        xy = X.translation()[:2]
        if not np.all(np.abs(xy) <= PLANE_EXTENT):
            raise bad_value(
                f"{key}.base.translation",
                X.translation().tolist(),
                f"[x, y, 0] with |x|, |y| ≤ {PLANE_EXTENT:g} m",
            )
        yaw = _base_yaw_deg(self.base)
        if yaw is not None and not abs(yaw) <= 360.0:
            raise bad_value(f"{key}.base.rotation", yaw, "a yaw in [-360, 360] deg")
        _finite_list(f"{key}.grasp", self.grasp, 3, "m")


def _base_yaw_deg(base: Transform) -> float | None:
    """The yaw a base's rotation is written with [deg] (!Rpy's third angle, !AngleAxis's
    angle), or None for the identity."""
    value = base.rotation.value
    if isinstance(value, Rotation.Rpy):
        return float(value.deg[2])
    if isinstance(value, Rotation.AngleAxis):
        return float(value.angle_deg)
    return None


@dataclass
class IdealDriveConfig:
    """drive.kind = ideal: joints 1 and 2 under a joint-space PD servo (SAP's implicit PD),
    i.e. a drive with no dynamics of its own — the reference the pneumatic drive is judged by.
    Stiff enough to track the plan to ~0.1 mrad (tests/test_grasp_forces.py uses the same)."""

    kp: list[float] = quantity(
        unit="N·m/rad",
        at_least=1.0,
        at_most=1.0e6,
        noun="gain",
        default_factory=lambda: [2000.0, 2000.0],
    )
    """Stiffness of θ1, θ2 [N·m/rad]."""
    kd: list[float] = quantity(
        unit="N·m·s/rad",
        at_least=0.0,
        at_most=1.0e4,
        noun="gain",
        default_factory=lambda: [40.0, 40.0],
    )
    """Damping of θ1, θ2 [N·m·s/rad]."""

    def validate(self) -> None:
        check_fields(self, "drive.ideal.")
        _finite_list("drive.ideal.kp", self.kp, 2, "N·m/rad")
        _finite_list("drive.ideal.kd", self.kd, 2, "N·m·s/rad")


@dataclass
class ZServoConfig:
    """The vertical axis d3. The text's ManGo has a (pneumatic) cylinder there too — its rod
    turns freely, which is the passive θ4 (2, intro) — but gives it no role in the carry: the
    body stays in the work plane. Ours is a position servo, a PD on d3 (SAP's implicit PD)
    with the rod's weight (links 3–4) as feedforward, under both drive kinds."""

    kp: float = quantity(2.0e4, "N/m", at_least=100.0, at_most=1.0e7, noun="stiffness")
    """Stiffness [N/m]: the box's half weight (2.9 N) sags a held gripper by 0.15 mm."""
    kd: float = quantity(400.0, "N·s/m", at_least=0.0, at_most=1.0e5, noun="damping")
    """Damping [N·s/m]."""
    gravity_feedforward: bool = True
    """Add the weight of links 3–4 to the d3 actuator (the box's share is left to the PD)."""

    def validate(self) -> None:
        check_fields(self, "drive.z.")


@dataclass
class MangoDriveConfig:
    """Joints 1 and 2: "pneumatic" — cylinders through the hinged triangles (τ = F·dq/dθ) under
    a stroke position controller on proportional valves (`workbench.systems`); "ideal" — a
    joint PD servo. d3 is a PD position servo (`ZServoConfig`); θ4 is passive."""

    kind: str = "pneumatic"
    """"pneumatic" or "ideal"."""
    ideal: IdealDriveConfig = field(default_factory=IdealDriveConfig)
    z: ZServoConfig = field(default_factory=ZServoConfig)
    pneumatic: PneumaticDriveParams = field(default_factory=PneumaticDriveParams)
    """Cylinder (Festo DSBC-32-150), valve (MPYE-5-1/8-HF), air and supply: every value's
    source is in workbench/pneumatic_params.py. The same drive on every cylinder."""
    stroke_gains: StrokeControllerGains = field(default_factory=StrokeControllerGains)
    """k_p, k_d, k_ff, k_f of the stroke controller (workbench/systems/stroke_controller.py)."""
    substeps: int = quantity(1, at_least=1, at_most=100, integer=True)
    """Flow steps of the chambers per plant step (linearly-implicit Euler each; the strokes
    carried on at their sampled rates within the step, `PneumaticDrive`)."""
    control_period: float = quantity(0.001, "s", above=0.0, at_most=0.02, noun="period")
    """[s] The stroke controller's sampling period (1 kHz; its command held in between), a
    whole multiple of time_step/substeps: the controller's own, whatever the plant's step."""

    def validate(self) -> None:
        check_fields(self, "drive.")
        if self.kind not in DRIVE_KINDS:
            raise bad_value("drive.kind", self.kind, f"one of {', '.join(DRIVE_KINDS)}")
        self.ideal.validate()
        self.z.validate()
        self.pneumatic.validate(prefix="drive.pneumatic")
        validate_gains(self.stroke_gains, prefix="drive.stroke_gains")


@dataclass
class MangoScenario:
    """One run of chapter 2: N robots carry the box along the planned straight line."""

    description: str = ""
    """One line shown by `workbench list`."""
    duration: float | None = quantity(None, "s", at_least=1e-3, at_most=120.0, noun="time")
    """Simulated time [s]; None = the move's end plus `settle_time`."""
    settle_time: float = quantity(0.5, "s", at_least=0.0, at_most=60.0, noun="time")
    """Time simulated after the move ends when `duration` is None [s]."""
    plant: MultibodyPlantConfig = field(default_factory=mango_scenario_plant_config)
    """Drake's plant settings. `plant.time_step` is the discrete step of the plant (SAP) and
    of the pneumatic drive's update [s] (the chambers take `drive.substeps` flow steps in it;
    the controller keeps `drive.control_period`). `plant.discrete_contact_approximation`:
    all three choices are solved by SAP (which the grasp constraints need). "sap" and
    "similar" make a sliding box glide: their convex friction cone lifts it off the table by
    ~h·μ·v_t (tens of µm here), handing its weight to the grippers; "lagged" (friction cone
    from the previous step's normal force, the default) does not. The output ports stay
    unsampled (`workbench.mango_model.mango_plant_config`)."""
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    """Drake's Simulator settings."""
    log_period: float = quantity(0.01, "s", above=0.0, at_most=1.0, noun="period")
    """Sampling period of the logged signals [s], a whole multiple of time_step, at most
    `workbench.scenario_io.MAX_LOG_SAMPLES` over the run. (The plant's output ports are unsampled,
    `mango_plant_config`: a log between two steps would solve a step from the held state at a
    later time, forces that no step applies, at the cost of an extra solve.)"""
    gravity: float = quantity(9.81, "m/s²", at_least=0.0, at_most=100.0, noun="gravity")
    """Gravity along −z [m/s²]."""
    path: MangoPathConfig = field(default_factory=MangoPathConfig)
    robots: list[MangoRobotConfig] = field(default_factory=list)
    """The robots (at most `MAX_ROBOTS`); empty = Appendix 1's two (`appendix1_bases`,
    `appendix1_grasps`)."""
    drive: MangoDriveConfig = field(default_factory=MangoDriveConfig)

    def validate(self) -> None:
        check_fields(self, "")
        check_plant_config(
            self.plant,
            max_time_step=0.005,
            sampled_ports=False,
            why_ports="the drive's update must read the state the plant's step starts from",
        )
        check_simulator_config(self.simulator)
        if not whole_steps(self.log_period, self.time_step):
            raise bad_value(
                "log_period",
                self.log_period,
                f"a whole multiple of plant.time_step = {self.time_step:g} s, at most 1 s "
                "(set the two together)",
            )
        self.path.validate()
        if len(self.robots) == 1:
            raise bad_value("robots", "1 robot", "at least two (or empty for Appendix 1's two)")
        if len(self.robots) > MAX_ROBOTS:
            raise bad_value("robots", f"{len(self.robots)} robots", f"at most {MAX_ROBOTS}")
        for i, robot in enumerate(self.robots):
            robot.validate(i)
        self.drive.validate()
        if self.drive.kind == "pneumatic":
            flow_step = self.time_step / self.drive.substeps
            if not whole_steps(self.drive.control_period, flow_step):
                raise bad_value(
                    "drive.control_period",
                    self.drive.control_period,
                    f"a whole multiple of plant.time_step/drive.substeps = {flow_step:g} s",
                )

    @property
    def time_step(self) -> float:
        """The plant's discrete step [s] (`plant.time_step`)."""
        return self.plant.time_step

    @property
    def move_end(self) -> float:
        return self.path.start_time + self.path.duration

    @property
    def steps_per_log(self) -> int:
        """log_period in plant steps (a whole number: `validate`)."""
        return whole_steps(self.log_period, self.time_step)

    @property
    def sim_duration(self) -> float:
        return self.duration if self.duration is not None else self.move_end + self.settle_time

    @property
    def num_robots(self) -> int:
        return len(self.robots) or 2

    def yaw_rad(self) -> float:
        return float(np.radians(self.path.yaw))


__all__ = [
    "CONTACT_APPROXIMATIONS",
    "DRIVE_KINDS",
    "MAX_ROBOTS",
    "PLANE_EXTENT",
    "IdealDriveConfig",
    "MangoDriveConfig",
    "MangoPathConfig",
    "MangoRobotConfig",
    "MangoScenario",
    "ZServoConfig",
]
