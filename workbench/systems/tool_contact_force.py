"""The contact force on the tool, split into the surface-normal and friction parts."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from workbench.contact.forces import contact_forces_on_body
from workbench.systems.lifetime import weak_method

OUTPUT_NAMES = ("fx", "fy", "fz", "total", "normal", "friction")


class ToolContactForce(LeafSystem):
    """Sums every contact force that acts on the tool body and splits it along the surface.

    .. pydrake_system::

        name: ToolContactForce
        input_ports:
        - contact_results
        output_ports:
        - tool_contact_force

    The output is [F_W (3), |F|, F_n, |F_t|] [N]: F_W the total force on the tool expressed in
    the world; F_n = F·n the normal force, n the outward unit normal of the work surface at the
    contact point (the force-weighted mean of the contacts' points: the centroids of
    hydroelastic contact surfaces, the points of point contacts), positive when the surface
    pushes the tool out; F_t = F − F_n·n the friction force. It works for point contact
    (Kelvin–Voigt) and hydroelastic contact alike, and for tissue over bone (both contacts
    add). With no contact the output is zero.

    It is stateless and reads only the plant's contact results, which the plant computes for
    its own step anyway, so evaluating it (at the loggers' rate) costs a few microseconds.

    Args:
        plant: the finalised plant.
        tool_body: the body whose contact force is measured.
        normal_at: maps a world point (3,) to the surface's outward unit normal (3,).
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        plant: MultibodyPlant,
        tool_body,
        normal_at: Callable[[np.ndarray], np.ndarray],
    ):
        super().__init__()
        self._tool_index = tool_body.index()
        # Plain values: each GeometryId the plant returns keeps the plant alive through a
        # reference the collector cannot see, which would make the Diagram immortal.
        self._tool_geometries = frozenset(
            g.get_value() for g in plant.GetCollisionGeometriesForBody(tool_body)
        )
        self._normal_at = normal_at
        # The model value comes from the plant's own port so the C++ value types match.
        self._contact_results = self.DeclareAbstractInputPort(
            "contact_results", plant.get_contact_results_output_port().Allocate()
        )
        self.DeclareVectorOutputPort(
            "tool_contact_force",
            BasicVector(len(OUTPUT_NAMES)),
            weak_method(self._calc),
            prerequisites_of_calc={self._contact_results.ticket()},
        )

    def forces(self, results: ContactResults) -> list[tuple[np.ndarray, np.ndarray]]:
        """(force on the tool [N], contact point [m]) of every contact, in the world."""
        return contact_forces_on_body(results, self._tool_index, self._tool_geometries)

    def _calc(self, context, output):
        contacts = self.forces(self._contact_results.Eval(context))
        if not contacts:
            output.SetFromVector(np.zeros(len(OUTPUT_NAMES)))
            return
        if len(contacts) == 1:  # one contact (the usual case): its point is the mean
            f, p = contacts[0]
        else:
            f = np.sum([c[0] for c in contacts], axis=0)
            weights = np.array([np.linalg.norm(c[0]) for c in contacts])
            points = np.array([c[1] for c in contacts])
            p = weights @ points / weights.sum() if weights.sum() > 0 else points.mean(axis=0)
        n = self._normal_at(p)
        f_n = float(f @ n)
        f_t = f - f_n * n
        # Scalar maths: this runs every plant step under force control, where numpy's
        # per-call overhead on 3-vectors was most of the system's cost.
        output.SetFromVector(
            np.array([f[0], f[1], f[2], math.sqrt(f @ f), f_n, math.sqrt(f_t @ f_t)])
        )
