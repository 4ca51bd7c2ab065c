"""Chapter 2's pneumatic drive as plain Python: the orifice, the N cylinders with their valves,
the stroke controller's law and the linkages' strokes — no Drake systems, no contexts (this
package does not import pydrake).

- `orifice`: `orifice_flow_function`, `orifice_mass_flow`, `valve_effective_area`,
  `balanced_pressures`;
- `cylinders`: `CylinderBank`, the N cylinders' constants and their update and outputs;
- `stroke_law`: `StrokeLaw` (its gains as plain lists, `GAIN_NAMES`), `check_stroke_reference`;
- `linkage`: `LinkageGeometry`, strokes and moment arms of the hinged triangles.

The LeafSystems are thin shells around these objects (they declare the ports, the state and
the parameters, and call them): `PneumaticCylinder` holds a `CylinderBank`, `StrokeController`
a `StrokeLaw`, and the merged `PneumaticDrive` one of each and a `LinkageGeometry`. The
model and its reasons are in those systems' module docstrings
(workbench/systems/pneumatic_cylinder.py: conventions, pressure dynamics, the discrete flow
step, friction, end stops; workbench/systems/stroke_controller.py: the law and its gains).
In short, for cylinder i at stroke s ∈ [0, L]:

- V1 = V01 + A1·s (cap side), V2 = V02 + A2·(L − s) (rod side), pressures absolute [Pa];
- F = p1·A1 − p2·A2 − p_atm·A_rod − F_c·tanh(ṡ/v_s) − b·ṡ (+ end stops), > 0 extending;
- with no flow p·V^n is constant (the air spring): the state holds p_ref at s_ref and
  p = p_ref·(V(s_ref)/V(s))^n; u > 0 opens chamber 1 to supply and chamber 2 to exhaust
  through A_e·|u|, u < 0 the reverse, u = 0 closes both;
- a flow step p ← p + h·f(p)/(1 − h·f′(p)), f = (n·R·T/V)·ṁ(p), kept between p and the
  pressure it flows from.

Everything is lists of floats and scalar loops over the 2N ≤ ~10 chambers: this is the hot
path of the chapter's simulation, where that beats numpy by several times.
"""

from workbench.pneumatics.cylinders import CylinderBank
from workbench.pneumatics.linkage import LinkageGeometry
from workbench.pneumatics.orifice import (
    balanced_pressures,
    orifice_flow_function,
    orifice_mass_flow,
    valve_effective_area,
)
from workbench.pneumatics.stroke_law import (
    GAIN_NAMES,
    INTEGRAL_ZONE,
    StrokeLaw,
    check_stroke_reference,
)

__all__ = [
    "GAIN_NAMES",
    "INTEGRAL_ZONE",
    "CylinderBank",
    "LinkageGeometry",
    "StrokeLaw",
    "balanced_pressures",
    "check_stroke_reference",
    "orifice_flow_function",
    "orifice_mass_flow",
    "valve_effective_area",
]
