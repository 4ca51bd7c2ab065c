"""Chapter 2's whole pneumatic drive in one LeafSystem: linkages, stroke controllers, valves
and cylinders of N joints, one discrete update per step.

    joint_state ──θ, θ̇──► linkage (21)–(22) ──q, q̇──► StrokeController ──u──► cylinders
    desired_state [q*, q̇*] ─────────────────────────────┘                       │
    actuation ◄── τ = F·dq/dθ (+ a constant offset) ◄──── F ◄──────────────────┘

With one flow step per update and the controller at the update's rate it is exactly the
Diagram of `CylinderLinkage`, `StrokeController` and `PneumaticCylinder` (plus the
plant-state selector and the actuation adder around them): the arithmetic is theirs, the
plain objects of `workbench.pneumatics` they run (`LinkageGeometry.strokes_and_arms`,
`StrokeLaw.law`, `CylinderBank.chamber_update` / `piston_forces` / `pressure_list` /
`supply_flows`; this system builds no other system), and the one update
applies both systems' updates from the same sampled inputs, as the Simulator does for the
composition (tests/test_pneumatic_drive.py holds the two plant trajectories equal). Beyond
that it lets the controller keep its own rate under a longer plant step (class docstring,
Timing). Why merge: each Python system costs the Simulator a context, a cache entry per
port and a Python call per evaluation — on the two-robot carry the composition's six
systems cost ~95 µs more per 1 ms step than this one (bare Diagram: 513 against 419 µs,
measured back to back on the 2-core CI machine). The sample (strokes, arms, pressures) is a
cache entry, worked out once per step for the plant's actuation, this system's update and
the loggers.

The supply pressure and the controller gains are fixed at construction (the separate
systems hold them as numeric parameters, for sweeps on one Diagram).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import (
    BasicVector,
    Context,
    DiscreteValues,
    LeafSystem,
    ValueProducer,
)

from workbench.errors import bad_value
from workbench.pneumatic_params import PneumaticDriveParams, StrokeControllerGains
from workbench.pneumatics import CylinderBank, LinkageGeometry, StrokeLaw
from workbench.sampling import whole_steps
from workbench.systems.contexts import own_context
from workbench.systems.lifetime import weak_method


class _Sample(NamedTuple):
    """What the update and every output share at one instant, as lists."""

    x: list  # the 5N cylinder states
    z: list  # the N stroke-error integrals
    held: list  # the N valve commands held since the last control instant
    strokes: list  # q [m]
    rates: list  # q̇ [m/s]
    arms: list  # dq/dθ [m/rad]
    pressures: list  # [p1 (N); p2 (N)] [Pa] at the strokes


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
        - signals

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
    - ``valve_command`` u ∈ [−1, 1], size N: the command the valves hold from now on — the
      law on the present sample at a control instant, else the held one.
    - ``signals`` size 6N: the four above side by side, [chamber_pressures; supply_mass_flow;
      cumulative_air_mass; valve_command], in one evaluation — for a logger (each Python
      output a logger reads costs the Simulator a call into Python per sample).

    Joint and cylinder i are mounts[i]'s; strokes, commands and pressures are in that order.

    State: one discrete group of size 7N, [the 5N of `PneumaticCylinder`; the N stroke-error
    integrals z of `StrokeController`; the N held valve commands], updated every `time_step`.
    The default is both chambers at atmospheric pressure at mid-stroke, z = 0 and the valves
    closed; pre-charge with `SetChamberPressures`.

    Timing. The controller is a sampled-data one: it runs every `control_period` T_c (its
    integral steps by T_c) and its command is held in between (zero-order hold), whatever
    the plant's step. Each update covers one `time_step` h in `substeps` flow steps of
    h/substeps; at a flow step's start τ the strokes and the reference are extrapolated from
    the sample at the update, q + q̇·τ, and the law runs there if τ is a control instant.
    With T_c = h and one substep this is exactly the composed Diagram's timing (the law on
    the sample, one flow step). Why T_c apart from h: the control rate is a property of the
    controller (1 kHz is the default), the step a numerical one; tying them made the
    controller faster or slower whenever the plant's step changed (benchmarks/
    bench_mango_time_step.py measures both). The sample must be the plant's state at the
    update's instant, the one the plant's own step starts from: a plant with Drake's sampled
    output ports hands its post-step state to this update (`mango_plant_config` turns them
    off; why, there).

    Args:
        params: one `PneumaticDriveParams` for all cylinders, or a sequence of N.
        gains: one `StrokeControllerGains` for all, or a sequence of N.
        mounts: (N, 3) linkage rows (k, p, D) [m] (`workbench.systems.linkage.mango_mounts`).
        time_step: the update period h [s] (the plant's step).
        substeps: the flow steps per period (each one linearly-implicit Euler step).
        control_period: T_c [s], a whole multiple of h/substeps (default h).
        state_size, position_indices, velocity_indices: the layout of ``joint_state``.
        actuation_size, actuation_indices, actuation_offset: the layout of ``actuation``.

    Raises:
        WorkbenchInputError: anything the three separate systems reject (`LinkageGeometry`,
            `CylinderBank` and `StrokeLaw` check it here), a time_step that is not > 0,
            substeps not an integer ≥ 1, a control_period that is not a positive whole
            multiple of time_step/substeps, or indices that do not fit their vectors.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams],
        gains: StrokeControllerGains | Sequence[StrokeControllerGains],
        mounts,
        *,
        time_step: float = 1e-3,
        substeps: int = 1,
        control_period: float | None = None,
        state_size: int | None = None,
        position_indices: Sequence[int] | None = None,
        velocity_indices: Sequence[int] | None = None,
        actuation_size: int | None = None,
        actuation_indices: Sequence[int] | None = None,
        actuation_offset=None,
    ):
        super().__init__()
        # The arithmetic: plain objects (workbench.pneumatics), those the separate systems run.
        self._linkage = LinkageGeometry(mounts)
        n = self._linkage.num_joints
        self._n = n
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise bad_value("substeps", substeps, "an integer ≥ 1")
        if not (isinstance(time_step, (int, float)) and math.isfinite(time_step) and time_step > 0):
            raise bad_value("time_step", time_step, "finite and > 0 s")
        h_flow = float(time_step) / substeps
        control_period = float(time_step) if control_period is None else control_period
        # Counted in flow steps (integers), so the control instants never drift off the grid.
        flow_steps_per_control = whole_steps(control_period, h_flow)
        if flow_steps_per_control is None:
            raise bad_value(
                "control_period",
                control_period,
                f"a positive whole multiple of time_step/substeps = {h_flow:g} s",
            )
        self._h_flow, self._substeps = h_flow, substeps
        self._time_step = float(time_step)
        self._flow_steps_per_control = flow_steps_per_control
        self._control_period = self._flow_steps_per_control * h_flow
        self._cylinders = CylinderBank(params, n, time_step=h_flow)
        if self._cylinders.num_cylinders != n:
            raise bad_value("params", self._cylinders.num_cylinders, f"one or {n} (one per mount)")
        self._stroke_law = StrokeLaw(gains, params, n, time_step=self._control_period)
        self._supply = self._cylinders.supply_pressures()
        x0 = self._cylinders.initial_state()
        self._num_cylinder_states = len(x0)

        state_size = 2 * n if state_size is None else int(state_size)
        self._q_index = _indices(position_indices, n, state_size, "position_indices")
        self._v_index = _indices(
            range(n, 2 * n) if velocity_indices is None else velocity_indices,
            n,
            state_size,
            "velocity_indices",
        )
        actuation_size = n if actuation_size is None else int(actuation_size)
        self._u_index = _indices(actuation_indices, n, actuation_size, "actuation_indices")
        offset = (
            np.zeros(actuation_size)
            if actuation_offset is None
            else np.asarray(actuation_offset, dtype=float).reshape(-1)
        )
        if offset.shape != (actuation_size,) or not np.all(np.isfinite(offset)):
            raise bad_value("actuation_offset", offset.tolist(), f"{actuation_size} finite numbers")
        self._offset = offset.tolist()

        self._declare_ports(x0, state_size, actuation_size)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=float(time_step), offset_sec=0.0, update=self._Update
        )

    def _declare_ports(self, x0: list, state_size: int, actuation_size: int) -> None:
        """The state, the ports and the sample's cache entry (class docstring)."""
        n = self._n
        self._state_index = self.DeclareDiscreteState(np.concatenate([x0, np.zeros(2 * n)]))
        self._joint_state = self.DeclareVectorInputPort(name="joint_state", size=state_size)
        self._desired_state = self.DeclareVectorInputPort(name="desired_state", size=2 * n)
        state = self.xd_ticket()
        joint, desired = self._joint_state.ticket(), self._desired_state.ticket()
        # One cache entry holds what the update and every output share, worked out once per
        # step: the plant's update asks for the actuation, then this system's update runs on
        # the same sample. (The law runs in the update; a cache entry for it cost more than
        # the loggers' own evaluations, once per log through ``signals``.)
        entry = self.DeclareCacheEntry(
            description="sample",
            value_producer=ValueProducer(
                allocate=Value[object]().Clone, calc=weak_method(self._CalcSample)
            ),
            prerequisites_of_calc={joint, state},
        )
        # Only the index is kept: the entry keeps this system alive through a reference the
        # collector cannot see, so holding it here would make the Diagram immortal.
        self._sample_index = entry.cache_index()
        sample = entry.ticket()
        self.DeclareVectorOutputPort(
            name="actuation",
            size=actuation_size,
            calc=weak_method(self._CalcActuation),
            prerequisites_of_calc={sample},
        )
        self.DeclareVectorOutputPort(
            name="chamber_pressures",
            size=2 * n,
            calc=weak_method(self._CalcPressures),
            prerequisites_of_calc={sample},
        )
        now = {sample, desired, self.time_ticket()}  # the command at a control instant or held
        self.DeclareVectorOutputPort(
            name="supply_mass_flow",
            size=n,
            calc=weak_method(self._CalcSupplyFlow),
            prerequisites_of_calc=now,
        )
        self.DeclareVectorOutputPort(
            name="cumulative_air_mass",
            size=2 * n,
            calc=weak_method(self._CalcAirMass),
            prerequisites_of_calc={state},
        )
        self.DeclareVectorOutputPort(
            name="valve_command",
            size=n,
            calc=weak_method(self._CalcValveCommand),
            prerequisites_of_calc=now,
        )
        self.DeclareVectorOutputPort(
            name="signals",
            size=6 * n,
            calc=weak_method(self._CalcSignals),
            prerequisites_of_calc=now | {state},
        )

    @property
    def num_joints(self) -> int:
        return self._n

    @property
    def control_period(self) -> float:
        return self._control_period

    @property
    def cylinders(self) -> CylinderBank:
        """The cylinder model whose arithmetic this system runs (`workbench.pneumatics`)."""
        return self._cylinders

    @property
    def stroke_law(self) -> StrokeLaw:
        """The stroke controller's law this system runs, with its gains."""
        return self._stroke_law

    def SetChamberPressures(self, context: Context, p_cap, p_rod, stroke) -> None:
        """Sets chamber pressures [Pa absolute] holding at `stroke` [m] (each size N or a
        scalar), as `PneumaticCylinder.SetChamberPressures`, in `context` (own or root); the
        cylinders' air use restarts from zero."""
        charged = self._cylinders.with_chamber_pressures(
            self._cylinders.initial_state(), p_cap, p_rod, stroke
        )
        context = own_context(self, context)
        x = context.get_discrete_state(self._state_index).get_value().copy()
        x[: self._num_cylinder_states] = charged
        context.SetDiscreteState(self._state_index, x)

    # ------------------------------------------------------------------ evaluation

    def _CalcSample(self, context: Context, value) -> None:
        x = context.get_discrete_state(self._state_index).get_value().tolist()
        joint = self._joint_state.Eval(context).tolist()
        strokes, arms = self._linkage.strokes_and_arms([joint[i] for i in self._q_index])
        rates = [a * joint[i] for a, i in zip(arms, self._v_index)]
        m, n = self._num_cylinder_states, self._n
        x_cyl = x[:m]
        value.set_value(
            _Sample(
                x_cyl,
                x[m : m + n],
                x[m + n :],
                strokes,
                rates,
                arms,
                self._cylinders.pressure_list(x_cyl, strokes),
            )
        )

    @property
    def _sample_entry(self):
        """The sample's cache entry, looked up afresh each time (see `_declare_ports`)."""
        return self.get_cache_entry(self._sample_index)

    def _sample(self, context: Context) -> _Sample:
        return self._sample_entry.Eval(context)

    def _law(self, context: Context) -> tuple[list, list]:
        """(u, z_next) of the stroke controller on the sample."""
        sample = self._sample(context)
        return self._stroke_law.law(
            self._desired_state.Eval(context).tolist(),
            sample.strokes + sample.rates,
            sample.pressures,
            sample.z,
        )

    def _is_control_instant(self, flow_step: int) -> bool:
        return flow_step % self._flow_steps_per_control == 0

    def _update_index(self, t: float) -> int | None:
        """k if t is the k-th update instant k·h, else None."""
        k = round(t / self._time_step)
        return k if abs(t - k * self._time_step) < 1e-6 * self._h_flow else None

    def _command_now(self, context: Context) -> list:
        # The law's command only where an update will run it; between updates the held one.
        k = self._update_index(context.get_time())
        if k is not None and self._is_control_instant(k * self._substeps):
            return self._law(context)[0]
        return self._sample(context).held

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x, z, command, sampled, rates, _, pressures = self._sample(context)
        desired = self._desired_state.Eval(context).tolist()
        h, n = self._h_flow, self._n
        first = round(context.get_time() / self._time_step) * self._substeps  # at k·h only
        strokes, reference = sampled, desired
        for j in range(self._substeps):
            tau = j * h
            if j > 0:  # the strokes and the reference carried on at their sampled rates
                strokes = [s + v * tau for s, v in zip(sampled, rates)]
                pressures = self._cylinders.pressure_list(x, strokes)
                reference = [q + desired[n + i] * tau for i, q in enumerate(desired[:n])] + desired[
                    n:
                ]
            if self._is_control_instant(first + j):
                command, z = self._stroke_law.law(reference, strokes + rates, pressures, z)
            x = self._cylinders.chamber_update(x, strokes, command, self._supply, pressures)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x + z + command)

    def _CalcActuation(self, context: Context, output: BasicVector) -> None:
        sample = self._sample(context)
        force = self._cylinders.piston_forces(
            sample.x, sample.strokes, sample.rates, sample.pressures
        )
        out = list(self._offset)
        for i, arm, f in zip(self._u_index, sample.arms, force):
            out[i] += arm * f
        output.SetFromVector(out)

    def _CalcPressures(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._sample(context).pressures)

    def _supply_flows(self, context: Context, command: list) -> list:
        sample = self._sample(context)
        return self._cylinders.supply_flows(
            sample.x, sample.strokes, command, self._supply, sample.pressures
        )

    def _air_mass(self, context: Context):
        x = context.get_discrete_state(self._state_index).get_value()
        return x[3 * self._n : self._num_cylinder_states]

    def _CalcSupplyFlow(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._supply_flows(context, self._command_now(context)))

    def _CalcAirMass(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._air_mass(context))

    def _CalcValveCommand(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._command_now(context))

    def _CalcSignals(self, context: Context, output: BasicVector) -> None:
        command = self._command_now(context)
        output.SetFromVector(
            np.concatenate(
                [
                    self._sample(context).pressures,
                    self._supply_flows(context, command),
                    self._air_mass(context),
                    command,
                ]
            )
        )


__all__ = ["PneumaticDrive"]
