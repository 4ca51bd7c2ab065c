"""How far the arm's links stay from the tunnel walls, and whether they touch them (3.2.3, C7).

`ClearanceMonitor` asks the scene graph for the signed distance of every link–wall pair of
collision geometry (QueryObject.ComputeSignedDistancePairwiseClosestPoints; the links are
capsules, the walls boxes and vertical cylinders, pairs Drake's distance query supports for
double: box–capsule to ~3·10⁻⁶ m, capsule–cylinder to ~10⁻⁵ m in its own accuracy table).
`ContactForceMonitor` reads the plant's contact results at every plant step and keeps the
largest contact force seen. `centerline_clearance` is the plain planar geometry (link centre
lines against wall polylines) for the plan, independent of Drake.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from workbench.systems.lifetime import weak_method


class ClearanceMonitor(LeafSystem):
    """The least signed distance between any link and any wall [m] (< 0: penetration).

    .. pydrake_system::

        name: ClearanceMonitor
        input_ports:
        - query_object
        output_ports:
        - clearance
        - link_clearance

    ``clearance`` is the minimum over all link–wall pairs (size 1); ``link_clearance`` the
    minimum per link (size n). Both are evaluated on demand (e.g. by a logger), not per step.
    Distances saturate at `max_distance`: the query's broadphase then culls far pairs, which
    makes it ~10× cheaper for 17 links (benchmarks/bench_snake.py), and a link with no wall
    that near reads `max_distance`.

    Args:
        link_geometries: the links' collision geometry ids, link 1 … n.
        wall_geometries: the walls' collision geometry ids.
        max_distance: the distance beyond which pairs are not resolved [m] (e.g. the tunnel's
            narrowest width: inside the corridor every link has a wall nearer than that).
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(
        self,
        link_geometries: list[GeometryId],
        wall_geometries: list[GeometryId],
        max_distance: float = np.inf,
    ):
        super().__init__()
        self._link_of = {g: k for k, g in enumerate(link_geometries)}
        self._walls = set(wall_geometries)
        self._n = len(link_geometries)
        self._max_distance = float(max_distance)
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject())
        )
        self.clearance = self.DeclareVectorOutputPort(
            "clearance",
            1,
            weak_method(self._CalcClearance),
            prerequisites_of_calc={self._query.ticket()},
        )
        self.link_clearance = self.DeclareVectorOutputPort(
            "link_clearance",
            self._n,
            weak_method(self._CalcLinkClearance),
            prerequisites_of_calc={self._query.ticket()},
        )

    def get_query_object_input_port(self):
        return self._query

    def link_distances(self, context: Context) -> np.ndarray:
        """Least signed distance of each link to any wall [m], at most max_distance, (n,)."""
        query: QueryObject = self._query.Eval(context)
        out = np.full(self._n, self._max_distance)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(self._max_distance):
            a, b = pair.id_A, pair.id_B
            if a in self._link_of and b in self._walls:
                k = self._link_of[a]
            elif b in self._link_of and a in self._walls:
                k = self._link_of[b]
            else:
                continue
            out[k] = min(out[k], pair.distance)
        return out

    def _CalcClearance(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, float(self.link_distances(context).min()))

    def _CalcLinkClearance(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self.link_distances(context))


def largest_contact_force(results: ContactResults) -> float:
    """The largest contact force magnitude of any contact pair [N] (0 with no contact)."""
    largest = 0.0
    for i in range(results.num_hydroelastic_contacts()):
        force = results.hydroelastic_contact_info(i).F_Ac_W().translational()
        largest = max(largest, float(np.linalg.norm(force)))
    for i in range(results.num_point_pair_contacts()):
        force = results.point_pair_contact_info(i).contact_force()
        largest = max(largest, float(np.linalg.norm(force)))
    return largest


class ContactForceMonitor(LeafSystem):
    """The contact force on the arm now, and the largest one since the start [N].

    .. pydrake_system::

        name: ContactForceMonitor
        input_ports:
        - contact_results
        output_ports:
        - contact_force
        - max_contact_force

    ``contact_force`` is the largest pair force magnitude in the current contact results;
    ``max_contact_force`` its running maximum, updated every `period` (the plant's step, so
    a brief touch between two log samples is not missed).
    """

    __slots__ = ()  # collectable: see workbench.systems.lifetime

    def __init__(self, period: float):
        super().__init__()
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._max = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._Update
        )
        self.contact_force = self.DeclareVectorOutputPort(
            "contact_force",
            1,
            weak_method(self._CalcContactForce),
            prerequisites_of_calc={self._results.ticket()},
        )
        self.max_contact_force = self.DeclareVectorOutputPort(
            "max_contact_force",
            1,
            weak_method(self._CalcMaxContactForce),
            prerequisites_of_calc={self.discrete_state_ticket(self._max)},
        )

    def get_contact_results_input_port(self):
        return self._results

    def _CalcContactForce(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, largest_contact_force(self._results.Eval(context)))

    def _CalcMaxContactForce(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._max).value())

    def _Update(self, context: Context, state) -> None:
        results: ContactResults = self._results.Eval(context)
        if results.num_hydroelastic_contacts() == 0 and results.num_point_pair_contacts() == 0:
            return
        now = largest_contact_force(results)
        previous = context.get_discrete_state(self._max).GetAtIndex(0)
        state.get_mutable_vector(self._max).SetAtIndex(0, max(previous, now))


def _point_segment(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    dx, dy = px - ax, py - ay
    t = np.clip((dx * abx + dy * aby) / (abx * abx + aby * aby), 0.0, 1.0)
    ex, ey = dx - t * abx, dy - t * aby
    return np.sqrt(ex * ex + ey * ey)


def _cross(ux, uy, vx, vy):
    return ux * vy - uy * vx


def centerline_clearance(joints: np.ndarray, walls: list[np.ndarray]) -> np.ndarray:
    """Least planar distance between any link centre line (consecutive joints) and any wall
    polyline segment, per sample: joints (T, n + 1, 2) → (T,) [m]; 0 where they cross."""
    segments = [np.asarray(w, float) for w in walls]
    a = np.concatenate([w[:-1] for w in segments])
    b = np.concatenate([w[1:] for w in segments])
    # x and y as arrays of their own, (T, n, S) by broadcasting: numpy is several times
    # faster on these than on (…, 2) arrays reduced over their short last axis.
    ax, ay, bx, by = (c[None, None, :] for c in (a[:, 0], a[:, 1], b[:, 0], b[:, 1]))
    joints = np.asarray(joints, float)
    px, py = joints[:, :-1, 0, None], joints[:, :-1, 1, None]
    qx, qy = joints[:, 1:, 0, None], joints[:, 1:, 1, None]
    ux, uy = qx - px, qy - py
    wx, wy = bx - ax, by - ay
    crossing = (_cross(ux, uy, ax - px, ay - py) * _cross(ux, uy, bx - px, by - py) < 0) & (
        _cross(wx, wy, px - ax, py - ay) * _cross(wx, wy, qx - ax, qy - ay) < 0
    )
    nearest = np.minimum.reduce(
        [
            _point_segment(px, py, ax, ay, bx, by),
            _point_segment(qx, qy, ax, ay, bx, by),
            _point_segment(ax, ay, px, py, qx, qy),
            _point_segment(bx, by, px, py, qx, qy),
        ]
    )
    return np.where(crossing, 0.0, nearest).min(axis=(1, 2))
