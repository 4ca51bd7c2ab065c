"""Drake's own config types in the scenarios: `MultibodyPlantConfig` and `SimulatorConfig`.

Every chapter's scenario has a `plant:` and a `simulator:` field of these types, so
`--set plant.time_step=0.002` or `--set simulator.target_realtime_rate=1` reach what the
builders and the Simulator use. Drake checks their strings only when the plant is built; the
checks here say the same before any work, as one line naming the key.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.schema import Rotation, Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from workbench.errors import bad_value

CONTACT_MODELS = ("hydroelastic_with_fallback", "hydroelastic", "point")
SAP_APPROXIMATIONS = ("sap", "similar", "lagged")
"""The discrete approximations SAP solves: the joint PD controllers and the constraints of
every chapter need one of them (TAMSI supports neither)."""
SURFACE_REPRESENTATIONS = ("polygon", "triangle")
INTEGRATION_SCHEMES = tuple(GetIntegrationSchemes())


def _choice(key: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise bad_value(key, value, f"one of {', '.join(allowed)}")


def _positive(key: str, value: float, unit: str, *, upper: float) -> None:
    if not (math.isfinite(value) and 0.0 < value <= upper):
        raise bad_value(key, value, f"a value in (0, {upper:g}] {unit}")


def check_plant_config(
    config: MultibodyPlantConfig,
    *,
    max_time_step: float,
    approximations: tuple[str, ...] = SAP_APPROXIMATIONS,
    sampled_ports: bool | None = None,
    why_ports: str = "",
    key: str = "plant",
) -> None:
    """Raises one line naming `plant.<field>` if `config` is not one the chapter can run.

    Args:
        max_time_step: the largest discrete step the chapter's accuracy allows [s]
            (the plant must be discrete: SAP is a discrete solver).
        approximations: the discrete contact approximations the chapter allows.
        sampled_ports: the `use_sampled_output_ports` the chapter's Diagram needs (None: any).
        why_ports: the reason, said with a wrong `use_sampled_output_ports`.
    """
    _positive(f"{key}.time_step", config.time_step, "s", upper=max_time_step)
    _choice(
        f"{key}.discrete_contact_approximation",
        config.discrete_contact_approximation,
        approximations,
    )
    _choice(f"{key}.contact_model", config.contact_model, CONTACT_MODELS)
    _choice(
        f"{key}.contact_surface_representation",
        config.contact_surface_representation,
        SURFACE_REPRESENTATIONS,
    )
    _positive(f"{key}.penetration_allowance", config.penetration_allowance, "m", upper=0.1)
    _positive(f"{key}.stiction_tolerance", config.stiction_tolerance, "m/s", upper=1.0)
    _positive(f"{key}.sap_near_rigid_threshold", config.sap_near_rigid_threshold, "", upper=100.0)
    if sampled_ports is not None and config.use_sampled_output_ports != sampled_ports:
        raise bad_value(
            f"{key}.use_sampled_output_ports",
            config.use_sampled_output_ports,
            f"{str(sampled_ports).lower()} for this chapter ({why_ports})",
        )


def pose_of(key: str, transform: Transform) -> RigidTransform:
    """The RigidTransform of a scenario's schema Transform; raises one line naming `key` if it
    is not a fixed pose in the world frame (a random one, or one on another frame)."""
    if transform.base_frame not in (None, "", "world"):
        raise bad_value(f"{key}.base_frame", transform.base_frame, "the world frame (omit it)")
    if not transform.IsDeterministic():
        raise bad_value(key, "a random pose", "a fixed pose (translation and !Rpy or !AngleAxis)")
    X = transform.GetDeterministicValue()
    if not np.all(np.isfinite(X.GetAsMatrix4())):
        raise bad_value(key, X.translation().tolist(), "a pose of finite numbers")
    return X


def planar_pose_of(key: str, transform: Transform) -> RigidTransform:
    """X of a base standing on the work plane z = 0, turned about z only; raises one line
    naming `key` otherwise. A yaw given in degrees (!Rpy) is turned exactly as
    RotationMatrix.MakeZRotation turns it."""
    X = pose_of(key, transform)
    R = X.rotation().matrix()
    if X.translation()[2] != 0.0 or abs(R[2, 2] - 1.0) > 1e-12:
        raise bad_value(
            key,
            X.translation().tolist(),
            "a pose on the work plane: translation [x, y, 0] m, rotation !Rpy {deg: [0, 0, yaw]}",
        )
    value = transform.rotation.value
    if isinstance(value, Rotation.Rpy):
        yaw = math.radians(float(value.deg[2]))
        return RigidTransform(RotationMatrix.MakeZRotation(yaw), X.translation())
    return X


def check_simulator_config(config: SimulatorConfig, key: str = "simulator") -> None:
    """Raises one line naming `simulator.<field>` if `config` cannot run a scenario.

    The chapters' plants are discrete, so the integrator settings matter only for any
    continuous state a user's system adds; they are still checked.
    """
    _choice(f"{key}.integration_scheme", config.integration_scheme, INTEGRATION_SCHEMES)
    _positive(f"{key}.max_step_size", config.max_step_size, "s", upper=1.0)
    _positive(f"{key}.accuracy", config.accuracy, "", upper=1.0)
    if config.start_time != 0.0:
        raise bad_value(
            f"{key}.start_time", config.start_time, "0 s (the planned programmes start at t = 0)"
        )
    rate = config.target_realtime_rate
    if not (math.isfinite(rate) and 0.0 <= rate <= 1000.0):
        raise bad_value(
            f"{key}.target_realtime_rate", rate, "a rate in [0, 1000] (0 = as fast as possible)"
        )


__all__ = [
    "CONTACT_MODELS",
    "INTEGRATION_SCHEMES",
    "SAP_APPROXIMATIONS",
    "check_plant_config",
    "check_simulator_config",
    "planar_pose_of",
    "pose_of",
    "Transform",
    "MultibodyPlantConfig",
    "SimulatorConfig",
]
