"""Drive + position controller of chapter 1 (dissertation eq. 8), realised implicitly in Drake.

The text's motor (8) and PD regulator combine to the joint torque

    M = b1·u − b2·θ̇,   u = −k1·Δφ − k2·Δφ̇,   Δφ = φ − φ*
      = −(b1·k1)·(φ − φ*) − (b1·k2)·(φ̇ − φ̇*) − b2·φ̇            (elementwise, per joint)

With the values of 1.2.5 that is a joint stiffness b1·k1 = 3.6–4·10⁵ N·m/rad and a damping
b1·k2 + b2 = 1200–1800 N·m·s/rad. On the wrist joints (inertia I ~ 10⁻⁴–10⁻³ kg·m²) the
damping pole (b1·k2 + b2)/I lies near 10⁶ s⁻¹; a torque computed from the state once per
1 ms step and held over the step multiplies the velocity by 1 − h·(b1·k2 + b2)/I ≈ −10³
per step, so the explicit loop diverges at once (tests/test_drive_systems.py shows it).
UM ran the original on stiff integrators.

Here the stiff part is made implicit by letting the discrete MultibodyPlant apply the law
itself, with terms its SAP solver evaluates at the end of the step:

    Drake PD-controlled actuator   τ_pd = −Kp·(q − qd) − Kd·(v − vd),   Kp = b1·k1, Kd = b1·k2,
                                   qd = φ*, vd = φ̇*  (the plant's desired_state input)
    Drake joint damping            τ_d  = −d·v,                         d  = b2
    sum                            τ_pd + τ_d = M  (the same algebra, term by term)

Why b2 becomes joint damping rather than being folded into the PD (Kd' = b1·k2 + b2 with a
desired velocity scaled by b1·k2/(b1·k2 + b2)): the back-EMF is a viscous torque of the motor
that acts whatever the voltage — with u = 0, (8) still gives M = −b2·θ̇ — and joint damping
is exactly that, present even when the PD is disarmed (desired-state port unconnected).
Folding would make the plant's desired_state carry a velocity that is not the programmed
trajectory, need an extra gain block in every Diagram, and put the back-EMF under the
actuator's effort-limit clamp. SAP treats joint damping implicitly too, so nothing is lost.

What the discrete realisation costs, measured on the 2-link test arm of
tests/test_drive_systems.py (text gains of joints 1 and 6, sine programme, h = 1 ms) against
the explicit chain on a continuous plant under radau3: the plant's step uses the desired
state sampled at its start, so the response lags by one step (h·φ̇*, a few mrad); with that
shift removed the joint angles agree to 5·10⁻⁵ rad, against tracking errors of ~10⁻² rad.

`AddDriveMonitor` adds the text's Simulink chain PdRegulator → DcMotor, fed from the plant
state and the desired state, whose ``torque`` output reports M for logging. It samples the
desired state with a zero-order hold at the plant's step, because the plant's step
t_n → t_(n+1) uses φ*(t_n) with the state at t_(n+1); with the hold, the monitor's torque at
t_(n+1) equals the torque the plant applied over that step (net actuation − b2·v).
Without it the log would be off by ≈ b1·k1·h·φ̇* (≈ 400 N·m per rad/s at h = 1 ms).
"""

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuator, PdControllerGains
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import MatrixGain, ZeroOrderHold

from workbench.errors import bad_value
from workbench.fields import check_fields, quantity
from workbench.systems.dc_motor import DcMotor
from workbench.systems.pd_regulator import PdRegulator


@dataclass
class DriveConfig:
    """Drive and PD constants per joint (dissertation eq. 8 and the values of 1.2.5).

    A plain-typed dataclass, so it can be a field of a scenario loaded with
    `pydrake.common.yaml.yaml_load_typed`. Joint i uses entry i of every list.
    """

    # The upper bounds are a hundred to ten thousand times the text's values, yet keep the
    # joint stiffness b1·k1 ≤ 10¹² N·m/rad (b1 = 1e308 made Drake's PD gain infinite) and the
    # run with every bound at its top solvable by SAP (with b2 up to 1e6 under force control
    # it is not: the 10⁻⁴ kg·m² wrist under 10⁶ N·m·s/rad of back-EMF).

    # b_i1 = Cm/R, torque per volt [N·m/V]; the text uses 4000 for every joint.
    b1: list[float] = quantity(
        unit="N·m/V",
        at_least=1e-3,
        at_most=1e6,
        noun="torque per volt",
        default_factory=lambda: [4000.0] * 6,
    )
    # b_i2 = Cm·Cω/R, back-EMF damping [N·m·s/rad]; the text uses 1000 for every joint.
    b2: list[float] = quantity(
        unit="N·m·s/rad",
        at_least=0.0,
        at_most=1e5,
        noun="back-EMF damping",
        default_factory=lambda: [1000.0] * 6,
    )
    # k_i1, PD proportional gain [V/rad]; (100, 100, 100, 90, 90, 90) in 1.2.5.
    k1: list[float] = quantity(
        unit="V/rad",
        at_least=0.0,
        at_most=1e6,
        noun="proportional gain",
        default_factory=lambda: [100.0, 100.0, 100.0, 90.0, 90.0, 90.0],
    )
    # k_i2, PD derivative gain [V·s/rad]; (0.2, 0.17, 0.14, 0.11, 0.08, 0.05) in 1.2.5.
    k2: list[float] = quantity(
        unit="V·s/rad",
        at_least=0.0,
        at_most=1e3,
        noun="derivative gain",
        default_factory=lambda: [0.2, 0.17, 0.14, 0.11, 0.08, 0.05],
    )

    @property
    def num_joints(self) -> int:
        return len(self.b1)

    def validate(self, num_joints: int | None = None) -> None:
        """Raises WorkbenchInputError unless every list has `num_joints` entries (default:
        as many as b1) and every entry is within its field's range."""
        check_fields(self, "drive.")
        expected = self.num_joints if num_joints is None else num_joints
        for name in ("b1", "b2", "k1", "k2"):
            values = list(getattr(self, name))
            if len(values) != expected:
                raise bad_value(
                    f"drive.{name}", values, f"a list with one value per joint ({expected} joints)"
                )


def plant_pd_gains(config: DriveConfig) -> tuple[np.ndarray, np.ndarray]:
    """Returns (Kp, Kd) = (b1·k1, b1·k2) [N·m/rad, N·m·s/rad] for Drake's PD actuators."""
    config.validate()
    b1 = np.asarray(config.b1, dtype=float)
    return b1 * np.asarray(config.k1, dtype=float), b1 * np.asarray(config.k2, dtype=float)


def joint_damping(config: DriveConfig) -> np.ndarray:
    """Returns the joint damping d = b2 [N·m·s/rad] that realises the back-EMF term."""
    config.validate()
    return np.asarray(config.b2, dtype=float)


def _check_actuators(actuators: Sequence[JointActuator], config: DriveConfig) -> None:
    config.validate(num_joints=len(actuators))
    for i, actuator in enumerate(actuators):
        if actuator.joint().num_velocities() != 1:
            raise bad_value(
                f"actuators[{i}]", actuator.name(), "must actuate a 1-DOF joint (eq. 8 is scalar)"
            )
        # The plant's desired_state input is ordered by JointActuatorIndex; keeping the
        # list in that order makes config entry i, desired entry i and actuator i the same.
        if i > 0 and not int(actuators[i - 1].index()) < int(actuator.index()):
            raise bad_value(
                "actuators", [a.name() for a in actuators], "in increasing JointActuatorIndex order"
            )


def ApplyDrivePdGains(
    plant: MultibodyPlant, actuators: Sequence[JointActuator], config: DriveConfig
) -> None:
    """Makes `plant` apply the drive + PD law (8) implicitly on `actuators`, before Finalize.

    Sets each actuator's PdControllerGains(p = b1·k1, d = b1·k2) and replaces its joint's
    default damping by b2 (see the module docstring for the algebra). `actuators[i]` takes
    entry i of the config; list them in increasing JointActuatorIndex order, the order of
    the plant's desired_state input. The plant must be discrete (Drake's PD actuators are).
    Equality with M of (8) holds while |τ_pd| stays under the actuators' effort limits
    (infinite by default; the text's motor has none).
    """
    if plant.is_finalized():
        raise bad_value("plant", "finalized", "ApplyDrivePdGains must run before Finalize()")
    if plant.time_step() <= 0:
        raise bad_value(
            "plant.time_step", plant.time_step(), "> 0: PD-controlled actuators need SAP"
        )
    _check_actuators(actuators, config)
    kp, kd = plant_pd_gains(config)
    damping = joint_damping(config)
    for actuator, p, d, b2 in zip(actuators, kp, kd, damping):
        actuator.set_controller_gains(PdControllerGains(p=float(p), d=float(d)))
        actuator.joint().set_default_damping_vector([float(b2)])


@dataclass
class DriveMonitor:
    """The systems `AddDriveMonitor` added; ``torque`` is M of (8) [N·m], one per actuator."""

    regulator: PdRegulator
    motor: DcMotor
    torque: OutputPort


def _state_selectors(
    plant: MultibodyPlant, actuators: Sequence[JointActuator]
) -> tuple[np.ndarray, np.ndarray]:
    """Matrices picking [φ; φ̇] and φ̇ of the actuated joints out of the plant state [q; v]."""
    n = len(actuators)
    num_q = plant.num_positions()
    S_state = np.zeros((2 * n, plant.num_multibody_states()))
    for i, actuator in enumerate(actuators):
        joint = actuator.joint()
        S_state[i, joint.position_start()] = 1.0
        S_state[n + i, num_q + joint.velocity_start()] = 1.0
    return S_state, S_state[n:].copy()


def AddDriveMonitor(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    actuators: Sequence[JointActuator],
    desired_state: OutputPort,
    config: DriveConfig,
    name: str = "drive",
    *,
    state: OutputPort | None = None,
) -> DriveMonitor:
    """Adds PdRegulator → DcMotor, fed from `plant`'s state and `desired_state` ([φ*; φ̇*],
    size 2n, the source the plant's desired_state input uses), to report M of (8).

    On a discrete plant the desired state passes a zero-order hold at the plant's time step
    (why: see the module docstring), so a logger's torque sample at t_(n+1) equals the
    torque the plant applied over [t_n, t_(n+1)]. The hold starts at zero, so the sample at
    t = 0 (before any step) means nothing — as the plant's sampled net actuation is zero
    there too. The monitor does not act on the plant. `state`: the port carrying the plant's
    whole state [q; v] (default: the plant's own, when it is in `builder`).
    """
    _check_actuators(actuators, config)
    n = len(actuators)
    S_state, S_velocity = _state_selectors(plant, actuators)
    regulator = builder.AddNamedSystem(f"{name}.pd_regulator", PdRegulator(config.k1, config.k2))
    motor = builder.AddNamedSystem(f"{name}.dc_motor", DcMotor(config.b1, config.b2))
    pick_state = builder.AddNamedSystem(f"{name}.joint_state", MatrixGain(S_state))
    pick_velocity = builder.AddNamedSystem(f"{name}.joint_velocity", MatrixGain(S_velocity))
    state = state if state is not None else plant.get_state_output_port()
    builder.Connect(state, pick_state.get_input_port())
    builder.Connect(state, pick_velocity.get_input_port())
    if plant.time_step() > 0:
        hold = builder.AddNamedSystem(
            f"{name}.desired_state_hold", ZeroOrderHold(plant.time_step(), 2 * n)
        )
        builder.Connect(desired_state, hold.get_input_port())
        desired_state = hold.get_output_port()
    builder.Connect(desired_state, regulator.GetInputPort("desired_state"))
    builder.Connect(pick_state.get_output_port(), regulator.GetInputPort("estimated_state"))
    builder.Connect(regulator.GetOutputPort("control"), motor.GetInputPort("voltage"))
    builder.Connect(pick_velocity.get_output_port(), motor.GetInputPort("joint_velocity"))
    return DriveMonitor(regulator=regulator, motor=motor, torque=motor.GetOutputPort("torque"))


__all__ = [
    "AddDriveMonitor",
    "ApplyDrivePdGains",
    "DriveConfig",
    "DriveMonitor",
    "joint_damping",
    "plant_pd_gains",
]
