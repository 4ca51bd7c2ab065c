"""The switches S, S′ of Fig. 1.16: the tool joint from position mode to force mode."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from workbench.errors import bad_value
from workbench.systems.lifetime import weak_method

POSITION_MODE, FORCE_MODE = 0.0, 1.0


class ToolModeSwitch(LeafSystem):
    """Latches from position mode to force mode, on first contact or on a schedule.

    .. pydrake_system::

        name: ToolModeSwitch
        input_ports:
        - force_command
        - measured_force
        output_ports:
        - tool_actuation
        - mode

    In position mode (mode = 0) `tool_actuation` is `hold_force`, which keeps the tool on
    its end stop (rigid: the plant treats joint limits as near-rigid constraints); in force
    mode (mode = 1) it passes `force_command` (law (14)). The mode is discrete state,
    updated every `period` (the plant's step): it becomes 1 once `measured_force` ≥
    `contact_threshold` (switch = "contact") or once t ≥ `switch_time` ("schedule"), and
    stays 1. The handover has no contact-force jump: the contact force depends on the
    tool's position, which is continuous; only the joint's drive force changes, from the
    hold to the law, whose feedthrough term starts it at f ≈ f_e.

    Timing: chapter 1's plant has Drake's sampled output ports, and an update at the plant's
    instants reads them after the plant's step, so the update at t compares the contact
    force at t + h (while the law feeding the step reads the force at t): the contact switch
    acts on the first step that starts at or above the threshold. Measured against a switch
    on the pre-step force: one 1 ms step earlier (0.424 against 0.425 s), 0.1 N apart at the
    switch, nothing lasting (the mode latches and the law has no memory). Unsampled ports,
    which chapter 2 needs, would make the force loop algebraic here.

    Args:
        period: update period [s] (the plant's time step).
        switch: "contact" or "schedule".
        contact_threshold: first-contact force [N].
        switch_time: schedule time [s].
        hold_force: the tool joint's force in position mode [N].
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        period: float,
        switch: str = "contact",
        contact_threshold: float = 1.0,
        switch_time: float = 0.0,
        hold_force: float = 0.0,
    ):
        super().__init__()
        if switch not in ("contact", "schedule"):
            raise bad_value("switch", switch, "one of contact, schedule")
        if not (math.isfinite(period) and period > 0):
            raise bad_value("period", period, "a period > 0 s")
        self._switch = switch
        self._threshold = float(contact_threshold)
        self._switch_time = float(switch_time)
        self._hold = float(hold_force)
        self._command = self.DeclareVectorInputPort("force_command", 1)
        self._measured = self.DeclareVectorInputPort("measured_force", 1)
        self._mode = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._update
        )
        self.DeclareVectorOutputPort(
            "tool_actuation",
            BasicVector(1),
            weak_method(self._calc_actuation),
            prerequisites_of_calc={self._command.ticket(), self.xd_ticket()},
        )
        self.DeclareVectorOutputPort(
            "mode",
            BasicVector(1),
            weak_method(self._calc_mode),
            prerequisites_of_calc={self.xd_ticket()},
        )

    def _update(self, context, discrete_state):
        if context.get_discrete_state(self._mode).GetAtIndex(0) == FORCE_MODE:
            return
        if self._switch == "schedule":
            switch = context.get_time() >= self._switch_time
        else:
            switch = self._measured.Eval(context)[0] >= self._threshold
        if switch:
            discrete_state.get_mutable_vector(self._mode).SetAtIndex(0, FORCE_MODE)

    def _calc_actuation(self, context, output):
        mode = context.get_discrete_state(self._mode).GetAtIndex(0)
        output.SetAtIndex(0, self._command.Eval(context)[0] if mode == FORCE_MODE else self._hold)

    def _calc_mode(self, context, output):
        output.SetFromVector(np.array([context.get_discrete_state(self._mode).GetAtIndex(0)]))
