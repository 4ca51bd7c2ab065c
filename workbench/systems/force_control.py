"""The force controller of chapter 1's "fictitious 7th joint" (dissertation 1.2.7–1.2.8, (11)–(14)).

Sign convention (one axis, the surface normal at the contact):

- x [m] is the tool's travel along the *inward* normal −ν, i.e. its penetration into the
  tissue; ẋ [m/s] > 0 moves the tool INTO the tissue.
- f_e [N] ≥ 0 is the normal force of the tissue on the tool, which pushes it OUT (along +ν);
  for the pure-spring environment of (11) with a slow approach, f_e = k_p·x for x > 0.
- f [N] is the drive's force on the tool along −ν: f > 0 pushes the tool into the tissue.

So the tool obeys m·ẍ = f − f_e (11), and f_e rises with x. On the PUMA the prismatic
``tool_joint`` translates along the flange z axis, which points from the flange to the tool tip,
so with the tool axis along the surface normal (as the text plans it) f is the joint's
actuation. The Diagram feeds ẋ from `ToolNormalVelocity`: the tool sphere's velocity into the
tissue along the normal, which includes the arm's motion (the penetration rate, not only ḋ7).
If a joint's axis points out of the tissue instead, negate both ẋ and f.

Why the law is memoryless: (12) is a partitioned controller — a model-based part (m/k_p)·(·) + f_e
that cancels the tool-plus-spring dynamics, and a PD servo on the force error — with no integral
term. The derivative ė_f comes from the measured tool velocity (ė_f = ḟ_d − k_p·ẋ, the text's
"velocity sensor instead of differentiating force"), so nothing needs to be remembered between
steps and the output is an algebraic, direct-feedthrough function of its inputs.

How it is used and what the discrete plant does to it. In force mode the tool joint has no PD
actuator gains (its desired state is not driven), so the plant's ``actuation`` for the tool is f
and nothing else acts along the joint but contact. The plant is discrete (SAP, h = 1 ms). The
measured f_e comes from the plant's contact results, which a discrete plant *samples*
(MultibodyPlantConfig.use_sampled_output_ports, the default, and the only way that does not
close an algebraic loop through the actuation): the value read at t_n is the contact force of
the step that ended at t_n, SAP's implicit k_p·x_n (to 10⁻¹³ N in the tests). The step
t_n → t_(n+1) thus cancels the spring with the one-step-old k_p·x_n while SAP applies the
implicit k_p·x_(n+1):

    m·(v_(n+1) − v_n) = h·(f_n − k_p·x_(n+1)),   x_(n+1) = x_n + h·v_(n+1),
    f_n − k_p·x_(n+1) = m·[(k_pf/k_p)·e_n − k_vf·v_n] − h·k_p·v_(n+1),

so the law meets a viscous force of coefficient h·k_p [N·s/m] it does not know about. To first
order in h the force error then obeys

    ë_f + (k_vf + h·k_p/m)·ė_f + k_pf·e_f = 0      instead of (13).

It is extra damping, so it does not destabilise the loop (the step's spectral radius stays
below 1 for k_pf = 400 s⁻² up to k_p = 10⁷ N/m; a stiffer environment only makes the loop
sluggish), but it is not small. The condition k_p·h²/m ≪ 1 (here 0.027) keeps SAP's implicit
spring step accurate; the designed response (13) needs the stronger h·k_p/m ≪ k_vf: the
contact's own ω_e² = k_p/m times h. With the chapter's numbers (m = 0.375 kg, k_p = 10⁴ N/m,
h = 1 ms) h·k_p/m = 26.6 s⁻¹, against k_vf = 2√k_pf = 20–80 s⁻¹ for k_pf = 100–1600 s⁻²:
critical gains behave with damping ratio 1.3–2.3, and the force error departs from (13) by
6–57 % of f_d (tests/test_force_control.py; < 1 % from the shifted form above). Remedies, left
to the studies: a step with h·k_p/m ≪ k_vf (0.1 ms: 2.7 s⁻¹), or commanding
k_vf − h·k_p/m when that is ≥ 0. A measured force one step older still (an extra hold)
would double the extra damping.
"""

from __future__ import annotations

import math

from pydrake.systems.framework import BasicVector, Context, LeafSystem, NumericParameterIndex

from workbench.errors import bad_value
from workbench.systems.contexts import own_context
from workbench.systems.lifetime import weak_method

_PARAMETER_RULES = {
    # name: (lower bound, bound is inclusive, units and meaning for the message)
    "mass": (0.0, False, "finite and > 0 kg (the tool's mass m)"),
    "environment_stiffness": (0.0, False, "finite and > 0 N/m (the tissue stiffness k_p)"),
    "k_pf": (0.0, False, "finite and > 0 1/s² (force-error stiffness gain k_pf)"),
    "k_vf": (0.0, True, "finite and ≥ 0 1/s (force-error damping gain k_vf)"),
}


def _checked(name: str, value) -> float:
    """Returns `value` as a float, or raises WorkbenchInputError naming force_control.`name`."""
    lower, inclusive, allowed = _PARAMETER_RULES[name]
    if isinstance(value, bool):
        raise bad_value(f"force_control.{name}", value, f"must be {allowed}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise bad_value(f"force_control.{name}", value, f"must be {allowed}") from None
    if not math.isfinite(x) or x < lower or (x == lower and not inclusive):
        raise bad_value(f"force_control.{name}", value, f"must be {allowed}")
    return x


def critical_damping(k_pf: float) -> float:
    """Returns k_vf = 2·√k_pf [1/s], critical damping of (13) (dissertation 1.2.8)."""
    return 2.0 * math.sqrt(_checked("k_pf", k_pf))


class ForceControlLaw(LeafSystem):
    """Position–force control law of the tool's prismatic joint (dissertation (12) and (14)).

    .. pydrake_system::

        name: ForceControlLaw
        input_ports:
        - desired_force
        - measured_force
        - tool_velocity
        - desired_force_rate (general=True only)
        - desired_force_accel (general=True only)
        output_ports:
        - tool_force

    - ``desired_force`` f_d [N], size 1: the normal force to hold (the text: 20 N).
    - ``measured_force`` f_e [N], size 1: the tissue's normal force on the tool, ≥ 0, pushing
      the tool OUT of the tissue (e.g. ``normal`` of `ToolContactForce`).
    - ``tool_velocity`` ẋ [m/s], size 1: the tool's velocity along the surface normal, > 0
      INTO the tissue (the tool joint's velocity ḋ7).
    - ``desired_force_rate`` ḟ_d [N/s], ``desired_force_accel`` f̈_d [N/s²], size 1 each,
      declared only with ``general=True``.
    - ``tool_force`` f [N], size 1: the actuation of the prismatic tool joint, > 0 pushing the
      tool INTO the tissue.

    With e_f = f_d − f_e the default law is (14), for a constant desired force:

        f = m·[(k_pf/k_p)·e_f − k_vf·ẋ] + f_e.

    With ``general=True`` it is the partitioned controller (12),

        f = (m/k_p)·[f̈_d + k_vf·ė_f + k_pf·e_f] + f_e,   ė_f = ḟ_d − k_p·ẋ,

    which reduces to (14) for ḟ_d = f̈_d = 0. On the tool of (11), m·ẍ = f − f_e with
    f_e = k_p·x, either gives ë_f + k_vf·ė_f + k_pf·e_f = 0 (13). The system has no state, and
    ``tool_force`` is direct-feedthrough from every input (see the module docstring for why,
    and for what the discrete plant's sampled contact force does to (13)).

    m, k_p, k_pf and k_vf are numeric parameters (indices 0–3), so one built Diagram serves a
    gain sweep: `set_gains` per context.

    Args:
        mass: the tool's mass m [kg] (the PUMA tool: 0.375 kg).
        environment_stiffness: the tissue stiffness k_p the law assumes [N/m] (10⁴ in the text).
        k_pf: force-error stiffness gain [1/s²], > 0.
        k_vf: force-error damping gain [1/s], ≥ 0; None (default) gives critical damping
            2·√k_pf.
        general: True for the general form (12) with the two desired-force-derivative inputs.

    Raises:
        WorkbenchInputError: m, k_p or k_pf not finite and > 0, or k_vf not finite and ≥ 0.
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        mass: float,
        environment_stiffness: float,
        k_pf: float,
        k_vf: float | None = None,
        *,
        general: bool = False,
    ):
        super().__init__()
        if not isinstance(general, bool):
            raise bad_value("force_control.general", general, "must be True or False")
        values = {
            "mass": _checked("mass", mass),
            "environment_stiffness": _checked("environment_stiffness", environment_stiffness),
            "k_pf": _checked("k_pf", k_pf),
        }
        values["k_vf"] = critical_damping(k_pf) if k_vf is None else _checked("k_vf", k_vf)
        self._general = general
        self._parameter_index = {
            name: self.DeclareNumericParameter(BasicVector([value]))
            for name, value in values.items()
        }
        self._desired_force = self.DeclareVectorInputPort(name="desired_force", size=1)
        self._measured_force = self.DeclareVectorInputPort(name="measured_force", size=1)
        self._tool_velocity = self.DeclareVectorInputPort(name="tool_velocity", size=1)
        inputs = [self._desired_force, self._measured_force, self._tool_velocity]
        if general:
            self._desired_force_rate = self.DeclareVectorInputPort(
                name="desired_force_rate", size=1
            )
            self._desired_force_accel = self.DeclareVectorInputPort(
                name="desired_force_accel", size=1
            )
            inputs += [self._desired_force_rate, self._desired_force_accel]
        self._tool_force = self.DeclareVectorOutputPort(
            name="tool_force",
            size=1,
            calc=weak_method(self._CalcToolForce),
            prerequisites_of_calc={port.ticket() for port in inputs}
            | {
                self.numeric_parameter_ticket(NumericParameterIndex(index))
                for index in self._parameter_index.values()
            },
        )

    @property
    def general(self) -> bool:
        """True when the system implements the general form (12)."""
        return self._general

    def _value(self, context: Context, name: str) -> float:
        return float(context.get_numeric_parameter(self._parameter_index[name]).GetAtIndex(0))

    def _set(self, context: Context, name: str, value: float) -> None:
        context.get_mutable_numeric_parameter(self._parameter_index[name]).SetAtIndex(0, value)

    def set_gains(self, context: Context, k_pf: float, k_vf: float | None = None) -> None:
        """Sets k_pf [1/s²] and k_vf [1/s] (None: critical, 2·√k_pf) in `context` (this
        system's context or a root context containing it); other contexts keep theirs."""
        k_pf = _checked("k_pf", k_pf)
        k_vf = critical_damping(k_pf) if k_vf is None else _checked("k_vf", k_vf)
        context = own_context(self, context)
        self._set(context, "k_pf", k_pf)
        self._set(context, "k_vf", k_vf)

    def get_gains(self, context: Context) -> tuple[float, float]:
        """Returns (k_pf [1/s²], k_vf [1/s]) in `context` (own or root)."""
        context = own_context(self, context)
        return self._value(context, "k_pf"), self._value(context, "k_vf")

    def set_model(
        self,
        context: Context,
        *,
        mass: float | None = None,
        environment_stiffness: float | None = None,
    ) -> None:
        """Sets the law's model of tool mass m [kg] and tissue stiffness k_p [N/m] in `context`
        (own or root); an argument left None keeps its value."""
        updates = {
            name: _checked(name, value)
            for name, value in (("mass", mass), ("environment_stiffness", environment_stiffness))
            if value is not None
        }
        context = own_context(self, context)
        for name, value in updates.items():
            self._set(context, name, value)

    def get_model(self, context: Context) -> tuple[float, float]:
        """Returns (m [kg], k_p [N/m]) in `context` (own or root)."""
        context = own_context(self, context)
        return self._value(context, "mass"), self._value(context, "environment_stiffness")

    def _CalcToolForce(self, context: Context, output: BasicVector) -> None:
        m = self._value(context, "mass")
        k_p = self._value(context, "environment_stiffness")
        k_pf = self._value(context, "k_pf")
        k_vf = self._value(context, "k_vf")
        f_d = self._desired_force.Eval(context)[0]
        f_e = self._measured_force.Eval(context)[0]
        x_dot = self._tool_velocity.Eval(context)[0]
        e_f = f_d - f_e
        if self._general:
            f_d_dot = self._desired_force_rate.Eval(context)[0]
            f_d_ddot = self._desired_force_accel.Eval(context)[0]
            e_f_dot = f_d_dot - k_p * x_dot
            f = (m / k_p) * (f_d_ddot + k_vf * e_f_dot + k_pf * e_f) + f_e
        else:
            f = m * ((k_pf / k_p) * e_f - k_vf * x_dot) + f_e
        output.SetAtIndex(0, f)


__all__ = ["ForceControlLaw", "critical_damping"]
