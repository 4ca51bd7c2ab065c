"""The contact forces that act on one body, read from a plant's ContactResults."""

import numpy as np
from pydrake.multibody.plant import ContactResults


def contact_forces_on_body(
    results: ContactResults, body_index, geometry_ids
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(force on the body [N], contact point [m]) of every contact it takes part in, in W.

    Point contacts are matched by body (`contact_force()` acts on body B, body A takes its
    negative); hydroelastic ones by the body's collision `geometry_ids` (`F_Ac_W` acts on the
    body of geometry M, at the contact surface's centroid, which is the point returned).
    `geometry_ids`: GeometryIds or their `get_value()` integers (what a system keeps: an id
    read from a plant keeps the plant alive).
    """
    values = {g if isinstance(g, int) else g.get_value() for g in geometry_ids}
    out = []
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        if info.bodyB_index() == body_index:
            out.append((info.contact_force(), info.contact_point()))
        elif info.bodyA_index() == body_index:
            out.append((-info.contact_force(), info.contact_point()))
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        if surface.id_M().get_value() in values:
            out.append((info.F_Ac_W().translational(), surface.centroid()))
        elif surface.id_N().get_value() in values:
            out.append((-info.F_Ac_W().translational(), surface.centroid()))
    return out
