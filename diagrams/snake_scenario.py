"""The typed scenario of chapter 3: the SnakeMan arm follows the tunnel planner's path."""

from dataclasses import dataclass, field

import numpy as np

from workbench.drake_configs import (
    MultibodyPlantConfig,
    SimulatorConfig,
    check_plant_config,
    check_simulator_config,
)
from workbench.errors import bad_value
from workbench.fields import check_fields, quantity
from workbench.planning.tunnel import LINK_LENGTHS

GRAVITY_DIRECTIONS = ("in_plane", "normal")


def snake_plant_config() -> MultibodyPlantConfig:
    """Chapter 3's plant: 1 ms steps of SAP, hydroelastic contact with point fallback."""
    return MultibodyPlantConfig(
        time_step=0.001,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


DRIVE_KINDS = ("computed_torque", "pd")
MAX_LINKS = 200
"""The most links: chapter 3's arms have 7 and 17; 200 plans in ~20 s, and the plant, the
reference and the logs all grow with n."""
MAX_JOINT_SAMPLES = 5_000_000
"""The most (sample × joint) values of the FTL reference (horizon / motion.reference_period
samples of n + 3 joints) and of the logs (duration / log_period samples): each array of
q, q̇, q̈ then stays under 40 MB and the plan under ~1.5 min (~6·10⁴ values/s)."""


@dataclass
class SnakeArmConfig:
    """The arm: n links of lengths l_i and masses m_i (chapter 3; 3.3's UM run: 17 × 1 m ×
    1.5 kg; the lab SnakeMan: 7 × 0.1 m × 0.15 kg)."""

    links: int = quantity(7, at_least=1, at_most=MAX_LINKS, integer=True)
    """n, the number of links."""
    link_length: float = quantity(
        0.1, "m", at_least=LINK_LENGTHS[0], at_most=LINK_LENGTHS[1], noun="length"
    )
    """l_i of every link [m], unless `link_lengths` lists them (millimetre to 10 m links)."""
    link_mass: float = quantity(0.15, "kg", at_least=1e-3, at_most=1000.0, noun="mass")
    """m_i of every link [kg], unless `link_masses` lists them."""
    link_lengths: list[float] = quantity(
        unit="m",
        at_least=LINK_LENGTHS[0],
        at_most=LINK_LENGTHS[1],
        noun="length",
        default_factory=list,
    )
    """Per-link lengths l_1 … l_n [m]; empty = all `link_length`."""
    link_masses: list[float] = quantity(
        unit="kg", at_least=1e-3, at_most=1000.0, noun="mass", default_factory=list
    )
    """Per-link masses m_1 … m_n [kg]; empty = all `link_mass`."""
    link_radius: float = quantity(0.008, "m", at_least=1e-4, at_most=1.0, noun="radius")
    """Radius ρ of each link's collision capsule [m] (ours: the text gives no link section),
    below half the shortest link (`validate`)."""
    carriage_mass: float = quantity(0.5, "kg", at_least=0.01, at_most=1.0e4, noun="mass")
    """Mass of the planar carriage carrying the base [kg] (ours: see workbench/snake_model.py)."""

    def lengths(self) -> np.ndarray:
        return np.asarray(self.link_lengths or [self.link_length] * self.links, dtype=float)

    def masses(self) -> np.ndarray:
        return np.asarray(self.link_masses or [self.link_mass] * self.links, dtype=float)

    def validate(self) -> None:
        check_fields(self, "arm.")
        if self.link_lengths and len(self.link_lengths) != self.links:
            raise bad_value(
                "arm.link_lengths", self.link_lengths, f"{self.links} lengths (arm.links)"
            )
        if self.link_masses and len(self.link_masses) != self.links:
            raise bad_value("arm.link_masses", self.link_masses, f"{self.links} masses (arm.links)")
        shortest = self.lengths().min()
        if not self.link_radius < shortest / 2:
            raise bad_value(
                "arm.link_radius",
                self.link_radius,
                f"a radius below half the shortest link, {shortest / 2:.4g} m",
            )


@dataclass
class SnakeTunnelConfig:
    """The tunnel and its walls' collision geometry."""

    name: str = "appendix2"
    """A tunnel file: a name in workbench/planning/tunnels/ (appendix2 = Appendix 2's, in m;
    appendix2_x10 = the same ×10, the UM run of 3.3) or a path to a YAML file. Its limits are
    checked against the arm's longest link, not the file's `link_length`."""
    wall_thickness: float = quantity(0.002, "m", at_least=1e-4, at_most=1.0, noun="thickness")
    """Walls' thickness w [m] (Appendix 2's walls are lines; ours: thin fins)."""
    wall_height: float = quantity(0.05, "m", at_least=1e-3, at_most=10.0, noun="height")
    """Walls' height along the plane's normal [m] (centred on the plane)."""

    def validate(self) -> None:
        check_fields(self, "tunnel.")
        if not self.name:
            raise bad_value("tunnel.name", self.name, "a tunnel file name or path")


@dataclass
class SnakePathConfig:
    """The planner's settings (3.2, eq. 34)."""

    radius: float = quantity(0.057, "m", above=0.0, at_most=100.0, noun="radius")
    """r, the circles' radius about the corners [m], l/2 < r < the narrowest width. Default:
    Appendix 2's r_4 = l/2 + 0.007, the one of its nine (appendix2_radii) whose planned
    centre-line clearance is largest (0.023 m: r_1 passes 0.010 m from the fin tips)."""
    lead_out: float = quantity(0.05, "m", at_least=0.0, at_most=100.0, noun="length")
    """Straight length after the last arc that the tip runs out onto [m]."""
    fold: bool = True
    """Start from the arm lying straight and folding into the mouth
    (workbench.planning.folding, 3.2 step 5) when that module is present; False, or without
    it: start with the arm on a straight lead-in of its own length below the mouth."""

    def validate(self, longest_link: float) -> None:
        check_fields(self, "path.")
        if not self.radius > longest_link / 2:
            raise bad_value(
                "path.radius",
                self.radius,
                f"must exceed half the longest link, l/2 = {longest_link / 2:.4g} m",
            )


@dataclass
class SnakeMotionConfig:
    """The tip's time law: its arc length goes rest to rest from s_start (arm folded in or on
    the lead-in) to s_end (the path's end) along the quintic blend 10u³ − 15u⁴ + 6u⁵
    (workbench.planning.time_laws), peak speed 1.875·(s_end − s_start)/traverse_time."""

    traverse_time: float = quantity(10.0, "s", at_least=0.1, at_most=3600.0, noun="time")
    """Time of the tip's travel [s] (ours: the text gives no speed)."""
    hold_time: float = quantity(0.5, "s", at_least=0.0, at_most=3600.0, noun="time")
    """Rest at the end before the run stops [s]."""
    reference_period: float = quantity(0.002, "s", at_least=1e-4, at_most=0.05, noun="period")
    """Sampling period of the FTL reference (q, q̇, q̈ from the exact geometry), which a
    cubic Hermite spline interpolates for Drake [s]; at most `MAX_JOINT_SAMPLES` values over
    the run (`SnakeScenario.validate`)."""

    def validate(self) -> None:
        check_fields(self, "motion.")


@dataclass
class SnakeDriveConfig:
    """The joint drives (the carriage's two axes included).

    "computed_torque" (default): Drake's InverseDynamicsController on an exact copy of the
    arm, τ = M(q)(q̈* + k_d ė + k_p e) + C(q, q̇)q̇ − τ_g(q), with the FTL reference
    accelerations q̈*. It is the default because chapter 3's claim (C9) is about the drive
    torques the *motion* needs: along the planned path this τ is the arm's inverse dynamics,
    independent of gains, and the tracking error stays far below the clearance.
    "pd": servo-like PD per joint, Drake's PD-controlled actuators (implicit in SAP), gains
    k_p,i = ω²·M_ii(q0), k_d,i = 2ζω·M_ii(q0) scaled by each joint's own inertia at the start,
    no feedforward, clamped at the torque/force limits (the lab robot's servos).
    """

    kind: str = "computed_torque"
    """"computed_torque" or "pd"."""
    natural_frequency: float = quantity(20.0, "rad/s", at_least=0.1, at_most=1000.0, noun="rate")
    """ω of the error dynamics [rad/s]: k_p = ω², k_d = 2ζω (per unit inertia)."""
    damping_ratio: float = quantity(1.0, at_least=0.01, at_most=10.0, noun="ratio")
    """ζ."""
    torque_limit: float | None = quantity(None, "N·m", at_least=1e-3, at_most=1.0e5, noun="limit")
    """|τ| limit of the revolute joints' PD drives [N·m] (pd only); None = unlimited. The
    dissertation's bound for the lab arm is 45 kgf·cm = 4.41 N·m."""
    force_limit: float | None = quantity(None, "N", at_least=1e-3, at_most=1.0e6, noun="limit")
    """|F| limit of the carriage's PD drives [N] (pd only); None = unlimited."""

    def validate(self, time_step: float) -> None:
        check_fields(self, "drive.")
        if self.kind not in DRIVE_KINDS:
            raise bad_value("drive.kind", self.kind, f"one of {', '.join(DRIVE_KINDS)}")
        if self.kind == "computed_torque" and self.natural_frequency * time_step > 0.2:
            # The controller acts on the state sampled at each step: explicit in ω·h.
            raise bad_value(
                "drive.natural_frequency",
                self.natural_frequency,
                f"at most 0.2/plant.time_step = {0.2 / time_step:.4g} rad/s for the "
                "explicit computed-torque loop",
            )


@dataclass
class SnakeContactConfig:
    """Hydroelastic contact of the compliant links with the rigid walls (there should be
    none: the planner keeps every link clear, 3.2.3)."""

    hydroelastic_modulus: float = quantity(
        5e6, "Pa", at_least=1.0e3, at_most=1.0e12, noun="modulus"
    )
    """Links' hydroelastic modulus [Pa] (foam to steel)."""
    dissipation: float = quantity(1.0, "s/m", at_least=0.0, at_most=100.0, noun="dissipation")
    """Hunt–Crossley dissipation [s/m]."""
    friction: float = quantity(0.3, at_least=0.0, at_most=3.0, noun="coefficient")
    """Coulomb friction coefficient."""

    def validate(self) -> None:
        check_fields(self, "contact.")


@dataclass
class SnakeScenario:
    """One run of chapter 3: the arm follows the planned path through the tunnel."""

    description: str = ""
    """One line shown by `workbench list`."""
    duration: float | None = quantity(None, "s", at_least=1e-3, at_most=3600.0, noun="time")
    """Simulated time [s]; None = motion.traverse_time + motion.hold_time."""
    plant: MultibodyPlantConfig = field(default_factory=snake_plant_config)
    """Drake's plant settings: a discrete step (`plant.time_step` [s], 1 ms by default) solved
    by SAP, hydroelastic contact with point-contact fallback."""
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    """Drake's Simulator settings."""
    log_period: float = quantity(0.01, "s", above=0.0, at_most=1.0, noun="period")
    """Sampling period of the logged signals, the clearance query included [s], at least
    plant.time_step and at most `MAX_JOINT_SAMPLES` values over the run."""
    gravity: float = quantity(9.81, "m/s²", at_least=0.0, at_most=100.0, noun="gravity")
    """|g| [m/s²] (0: no gravity), as in every chapter."""
    gravity_direction: str = "in_plane"
    """Where gravity points: "in_plane" (−y, the tunnel's "down": its mouth is at the bottom)
    or "normal" (−z, normal to the arm's plane: the φ joints carry no weight, ψ1 does). The
    text does not say (digest, Results); in-plane is the default because it loads the φ
    joints, which the torque claims (C9) are about."""
    tunnel: SnakeTunnelConfig = field(default_factory=SnakeTunnelConfig)
    arm: SnakeArmConfig = field(default_factory=SnakeArmConfig)
    path: SnakePathConfig = field(default_factory=SnakePathConfig)
    motion: SnakeMotionConfig = field(default_factory=SnakeMotionConfig)
    drive: SnakeDriveConfig = field(default_factory=SnakeDriveConfig)
    contact: SnakeContactConfig = field(default_factory=SnakeContactConfig)

    def validate(self) -> None:
        check_fields(self, "")
        check_plant_config(self.plant, max_time_step=0.01)
        check_simulator_config(self.simulator)
        if not self.time_step <= self.log_period:
            raise bad_value(
                "log_period",
                self.log_period,
                f"a period in [plant.time_step = {self.time_step}, 1] s",
            )
        if self.gravity_direction not in GRAVITY_DIRECTIONS:
            raise bad_value(
                "gravity_direction",
                self.gravity_direction,
                f"one of {', '.join(GRAVITY_DIRECTIONS)}",
            )
        self.tunnel.validate()
        self.arm.validate()
        self.path.validate(float(self.arm.lengths().max()))
        self.motion.validate()
        self.drive.validate(self.time_step)
        self.contact.validate()
        self._check_sample_counts()

    def _check_sample_counts(self) -> None:
        """The reference and the logs under `MAX_JOINT_SAMPLES`, named by the period that sets
        each (a long run of a many-link arm at a fine period would plan, or log, for hours)."""
        joints = self.arm.links + 3
        duration = self.sim_duration
        horizon = max(duration, self.motion.traverse_time + self.motion.hold_time)
        for key, period, span in (
            ("motion.reference_period", self.motion.reference_period, horizon),
            ("log_period", self.log_period, duration),
        ):
            if (span / period + 1) * joints > MAX_JOINT_SAMPLES:
                least = span * joints / (MAX_JOINT_SAMPLES - joints)
                raise bad_value(
                    key,
                    period,
                    f"at least {least:.3g} s: {span:g} s of {joints} joints (arm.links + 3) in "
                    f"at most {MAX_JOINT_SAMPLES:,} samples × joints",
                )

    @property
    def time_step(self) -> float:
        """The plant's discrete step [s] (`plant.time_step`)."""
        return self.plant.time_step

    @property
    def sim_duration(self) -> float:
        if self.duration is not None:
            return self.duration
        return self.motion.traverse_time + self.motion.hold_time

    @property
    def gravity_vector(self) -> np.ndarray:
        """g in the world [m/s²] (the tunnel plane is x–y)."""
        direction = {"in_plane": [0.0, -1.0, 0.0], "normal": [0.0, 0.0, -1.0]}
        return self.gravity * np.array(direction[self.gravity_direction])

    @property
    def gravity_setting(self) -> str:
        """ "off" without gravity, else `gravity_direction`."""
        return "off" if self.gravity == 0 else self.gravity_direction

    @property
    def gravity_label(self) -> str:
        """The gravity setting in words, stated with every result."""
        if self.gravity == 0:
            return "off"
        where = (
            "in the arm's plane, along −y"
            if self.gravity_direction == "in_plane"
            else "normal to the arm's plane, along −z"
        )
        return f"{self.gravity_direction}: {self.gravity:g} m/s² {where}"
