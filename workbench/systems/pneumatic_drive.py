"""Chapter 2's whole pneumatic drive in one LeafSystem: linkages, stroke controllers, valves
and cylinders of N joints, one discrete update per step.

    joint_state ──θ, θ̇──► linkage (21)–(22) ──q, q̇──► StrokeController ──u──► cylinders
    desired_state [q*, q̇*] ─────────────────────────────┘                       │
    actuation ◄── τ = F·dq/dθ (+ a constant offset) ◄──── F ◄──────────────────┘

It is exactly the Diagram of `CylinderLinkage`, `StrokeController` and `PneumaticCylinder`
(plus the plant-state selector and the actuation adder around them) that chapter 2's
Diagram used to compose: the arithmetic is theirs (`CylinderLinkage.strokes_and_arms`,
`StrokeController.law`, `PneumaticCylinder.chamber_update` / `piston_forces` /
`pressure_list` / `supply_flows`), the state is the cylinders' followed by the integrators',
and the one update applies both systems' updates from the same sampled inputs, as the
Simulator does for the composition (tests/test_pneumatic_drive.py holds the two plant
trajectories equal). Why merge: each Python system costs the Simulator a context, a cache
entry per port and a Python call per evaluation — on the two-robot carry the composition's
six systems cost ~95 µs more per 1 ms step than this one (bare Diagram: 513 against 419 µs,
measured back to back on the 2-core CI machine).

The supply pressure and the controller gains are fixed at construction (the separate
systems hold them as numeric parameters, for sweeps on one Diagram).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from workbench.errors import bad_value
from workbench.pneumatic_params import PneumaticDriveParams, StrokeControllerGains
from workbench.systems.contexts import own_context
from workbench.systems.linkage import CylinderLinkage
from workbench.systems.pneumatic_cylinder import PneumaticCylinder
from workbench.systems.stroke_controller import StrokeController


def _indices(value, n: int, size: int, name: str) -> list[int]:
    out = list(range(n)) if value is None else [int(i) for i in value]
    if len(out) != n or any(not 0 <= i < size for i in out):
        raise bad_value(name, value, f"{n} indices into a vector of size {size}")
    return out


class PneumaticDrive(LeafSystem):
    """N cylinder-driven joints: linkage, stroke controller, proportional valve and cylinder
    each (module docstring), as one system.

    .. pydrake_system::

        name: PneumaticDrive
        input_ports:
        - joint_state
        - desired_state
        output_ports:
        - actuation
        - chamber_pressures
        - supply_mass_flow
        - cumulative_air_mass
        - valve_command

    - ``joint_state`` size `state_size`, holding the N driven joints' angles θ [rad] at
      `position_indices` and their rates θ̇ [rad/s] at `velocity_indices` — e.g. a
      MultibodyPlant's state [q; v] (default: [θ; θ̇], size 2N).
    - ``desired_state`` [q*; q̇*] [m; m/s], size 2N: the reference strokes, then their rates.
    - ``actuation`` size `actuation_size`: `actuation_offset` plus the joint torques
      τ = F·dq/dθ [N·m] added at `actuation_indices` (default: τ, size N) — e.g. a
      MultibodyPlant's actuation input. Direct-feedthrough from ``joint_state`` (the air
      spring and friction act on the present stroke, as in `PneumaticCylinder`).
    - ``chamber_pressures`` [p1; p2] [Pa absolute], size 2N, as `PneumaticCylinder`'s.
    - ``supply_mass_flow`` [kg/s], size N, as `PneumaticCylinder`'s.
    - ``cumulative_air_mass`` [kg], size 2N: [drawn from the supply; vented], since t = 0.
    - ``valve_command`` u ∈ [−1, 1], size N, as `StrokeController`'s.

    Joint and cylinder i are mounts[i]'s; strokes, commands and pressures are in that order.

    State: one discrete group of size 6N, [the 5N of `PneumaticCylinder`; the N stroke-error
    integrals z of `StrokeController`], updated every `time_step`. The default is both
    chambers at atmospheric pressure at mid-stroke and z = 0; pre-charge with
    `SetChamberPressures`.

    Args:
        params: one `PneumaticDriveParams` for all cylinders, or a sequence of N.
        gains: one `StrokeControllerGains` for all, or a sequence of N.
        mounts: (N, 3) linkage rows (k, p, D) [m] (`workbench.systems.linkage.mango_mounts`).
        time_step: the update period [s] (the plant's step).
        substeps: the cylinders' linearly-implicit Euler steps per period.
        state_size, position_indices, velocity_indices: the layout of ``joint_state``.
        actuation_size, actuation_indices, actuation_offset: the layout of ``actuation``.

    Raises:
        WorkbenchInputError: anything the three component systems reject, or indices that do
            not fit their vectors.
    """

    def __init__(
        self,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams],
        gains: StrokeControllerGains | Sequence[StrokeControllerGains],
        mounts,
        *,
        time_step: float = 1e-3,
        substeps: int = 1,
        state_size: int | None = None,
        position_indices: Sequence[int] | None = None,
        velocity_indices: Sequence[int] | None = None,
        actuation_size: int | None = None,
        actuation_indices: Sequence[int] | None = None,
        actuation_offset=None,
    ):
        super().__init__()
        # The component systems own the arithmetic; they are never added to a Diagram.
        self._linkage = CylinderLinkage(mounts)
        n = self._linkage.num_joints
        self._n = n
        self._cylinders = PneumaticCylinder(params, n, time_step=time_step, substeps=substeps)
        if self._cylinders.num_cylinders != n:
            raise bad_value("params", self._cylinders.num_cylinders, f"one or {n} (one per mount)")
        self._controller = StrokeController(gains, params, n, time_step=time_step)
        self._gains = self._controller._gains(self._controller.CreateDefaultContext())
        cylinder_context = self._cylinders.CreateDefaultContext()
        self._supply = self._cylinders._supply_list(cylinder_context)
        x0 = self._cylinders._state_list(cylinder_context)
        self._num_cylinder_states = len(x0)

        state_size = 2 * n if state_size is None else int(state_size)
        self._q_index = _indices(position_indices, n, state_size, "position_indices")
        self._v_index = _indices(range(n, 2 * n) if velocity_indices is None else velocity_indices,
                                 n, state_size, "velocity_indices")
        actuation_size = n if actuation_size is None else int(actuation_size)
        self._u_index = _indices(actuation_indices, n, actuation_size, "actuation_indices")
        offset = np.zeros(actuation_size) if actuation_offset is None else np.asarray(
            actuation_offset, dtype=float).reshape(-1)
        if offset.shape != (actuation_size,) or not np.all(np.isfinite(offset)):
            raise bad_value("actuation_offset", offset.tolist(), f"{actuation_size} finite numbers")
        self._offset = offset.tolist()

        self._state_index = self.DeclareDiscreteState(np.concatenate([x0, np.zeros(n)]))
        self._joint_state = self.DeclareVectorInputPort(name="joint_state", size=state_size)
        self._desired_state = self.DeclareVectorInputPort(name="desired_state", size=2 * n)
        state = self.xd_ticket()
        joint, desired = self._joint_state.ticket(), self._desired_state.ticket()
        self.DeclareVectorOutputPort(name="actuation", size=actuation_size,
                                     calc=self._CalcActuation,
                                     prerequisites_of_calc={joint, state})
        self.DeclareVectorOutputPort(name="chamber_pressures", size=2 * n,
                                     calc=self._CalcPressures,
                                     prerequisites_of_calc={joint, state})
        self.DeclareVectorOutputPort(name="supply_mass_flow", size=n, calc=self._CalcSupplyFlow,
                                     prerequisites_of_calc={joint, desired, state})
        self.DeclareVectorOutputPort(name="cumulative_air_mass", size=2 * n,
                                     calc=self._CalcAirMass, prerequisites_of_calc={state})
        self.DeclareVectorOutputPort(name="valve_command", size=n, calc=self._CalcValveCommand,
                                     prerequisites_of_calc={joint, desired, state})
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=float(time_step), offset_sec=0.0, update=self._Update
        )

    @property
    def num_joints(self) -> int:
        return self._n

    @property
    def cylinders(self) -> PneumaticCylinder:
        """The cylinder model whose arithmetic this system runs (not part of any Diagram)."""
        return self._cylinders

    def SetChamberPressures(self, context: Context, p_cap, p_rod, stroke) -> None:
        """Sets chamber pressures [Pa absolute] holding at `stroke` [m] (each size N or a
        scalar), as `PneumaticCylinder.SetChamberPressures`, in `context` (own or root)."""
        own = self._cylinders.CreateDefaultContext()
        self._cylinders.SetChamberPressures(own, p_cap, p_rod, stroke)
        context = own_context(self, context)
        x = context.get_discrete_state(self._state_index).get_value().copy()
        x[: self._num_cylinder_states] = own.get_discrete_state_vector().CopyToVector()
        context.SetDiscreteState(self._state_index, x)

    # ------------------------------------------------------------------ evaluation

    def _sample(self, context: Context):
        """(cylinder state, z, q, q̇, dq/dθ) as lists."""
        x = context.get_discrete_state(self._state_index).get_value().tolist()
        joint = self._joint_state.Eval(context).tolist()
        strokes, arms = self._linkage.strokes_and_arms([joint[i] for i in self._q_index])
        rates = [a * joint[i] for a, i in zip(arms, self._v_index)]
        m = self._num_cylinder_states
        return x[:m], x[m:], strokes, rates, arms

    def _law(self, context: Context, x, z, strokes, rates):
        pressures = self._cylinders.pressure_list(x, strokes)
        return self._controller.law(self._desired_state.Eval(context).tolist(), strokes + rates,
                                    pressures, self._gains, z)

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x, z, strokes, rates, _ = self._sample(context)
        command, z_next = self._law(context, x, z, strokes, rates)
        x_next = self._cylinders.chamber_update(x, strokes, command, self._supply)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x_next + z_next)

    def _CalcActuation(self, context: Context, output: BasicVector) -> None:
        x, _, strokes, rates, arms = self._sample(context)
        force = self._cylinders.piston_forces(x, strokes, rates)
        out = list(self._offset)
        for i, arm, f in zip(self._u_index, arms, force):
            out[i] += arm * f
        output.SetFromVector(out)

    def _CalcPressures(self, context: Context, output: BasicVector) -> None:
        x, _, strokes, _, _ = self._sample(context)
        output.SetFromVector(self._cylinders.pressure_list(x, strokes))

    def _CalcSupplyFlow(self, context: Context, output: BasicVector) -> None:
        x, z, strokes, rates, _ = self._sample(context)
        command, _ = self._law(context, x, z, strokes, rates)
        output.SetFromVector(self._cylinders.supply_flows(x, strokes, command, self._supply))

    def _CalcAirMass(self, context: Context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._state_index).get_value()
        output.SetFromVector(x[3 * self._n: self._num_cylinder_states])

    def _CalcValveCommand(self, context: Context, output: BasicVector) -> None:
        x, z, strokes, rates, _ = self._sample(context)
        output.SetFromVector(self._law(context, x, z, strokes, rates)[0])


__all__ = ["PneumaticDrive"]
