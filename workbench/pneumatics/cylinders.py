"""N double-acting cylinders with their proportional valves as plain Python: `CylinderBank`,
the constants worked out once and the update and outputs on lists of floats (the model:
workbench/systems/pneumatic_cylinder.py)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from workbench.errors import bad_value
from workbench.pneumatic_params import PneumaticDriveParams
from workbench.pneumatics.orifice import (
    _orifice_constants,
    balanced_pressures,
    valve_effective_area,
)


def _check_period(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise bad_value(name, value, "finite and > 0 s")


def _check_count(name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise bad_value(name, value, "an integer ≥ 1")


def _shared_air(params: list[PneumaticDriveParams]):
    """The cylinders' one air (they share it, and the valves' laminar ratio), else raises."""
    air0 = params[0].air
    for name in (
        "gas_constant",
        "heat_capacity_ratio",
        "temperature",
        "polytropic_exponent",
        "atmospheric_pressure",
    ):
        if any(getattr(p.air, name) != getattr(air0, name) for p in params):
            raise bad_value(
                f"pneumatic[i].air.{name}",
                [getattr(p.air, name) for p in params],
                "one value for all cylinders (they share the air)",
            )
    if any(
        p.valve.laminar_pressure_ratio != params[0].valve.laminar_pressure_ratio for p in params
    ):
        raise bad_value(
            "pneumatic[i].valve.laminar_pressure_ratio",
            [p.valve.laminar_pressure_ratio for p in params],
            "one value for all cylinders",
        )
    return air0


class CylinderBank:
    """N double-acting cylinders, each with a proportional 5/3 valve (Richer & Hurmuzlu 2000;
    `workbench.systems.pneumatic_cylinder` for the model): their constants, worked out once,
    and the update and outputs as functions of the state.

    The state x is a list of size 5N, [p_ref (2N, Pa); s_ref (N, m); supplied (N, kg);
    exhausted (N, kg)]: the chamber pressures [p1 (N); p2 (N)] holding at the strokes s_ref,
    and the air drawn from the supply and vented to the exhaust since t = 0.

    Args:
        params: one `PneumaticDriveParams` for all N cylinders, or a sequence of N.
        num_cylinders: N (ignored when `params` is a sequence).
        time_step: the update period [s] `chamber_update` covers.
        substeps: linearly-implicit Euler steps of the flow per period (≥ 1).

    Raises:
        WorkbenchInputError: a parameter fails `PneumaticDriveParams.validate`, the cylinders
            do not share their air and laminar ratio, or num_cylinders, time_step or substeps
            is not a positive number.
    """

    def __init__(
        self,
        params: PneumaticDriveParams | Sequence[PneumaticDriveParams] | None = None,
        num_cylinders: int = 1,
        *,
        time_step: float = 1e-3,
        substeps: int = 1,
    ):
        params = PneumaticDriveParams() if params is None else params
        if isinstance(params, PneumaticDriveParams):
            _check_count("num_cylinders", num_cylinders)
            params = [params] * num_cylinders
        params = list(params)
        if not params:
            raise bad_value("params", params, "one PneumaticDriveParams per cylinder (≥ 1)")
        for i, p in enumerate(params):
            p.validate(prefix=f"pneumatic[{i}]" if len(params) > 1 else "pneumatic")
        _check_period("time_step", time_step)
        _check_count("substeps", substeps)
        air0 = _shared_air(params)
        self._n = len(params)
        self._params = params
        self._time_step = float(time_step)
        self._h = float(time_step) / substeps
        self._substeps = substeps
        cyl = [p.cylinder for p in params]
        # Per cylinder, as plain floats: the update and outputs loop over 2N ≤ ~10 chambers
        # in scalar Python, several times cheaper than numpy on arrays this small.
        self._geometry = [
            (
                c.stroke,
                c.cap_area,
                c.annulus_area,
                c.rod_area,
                c.dead_volume_cap,
                c.dead_volume_rod,
                c.coulomb_friction,
                c.viscous_friction,
                c.friction_velocity_scale,
                c.end_stop_stiffness,
                c.end_stop_damping,
            )
            for c in cyl
        ]
        self._stroke_length = np.array([c.stroke for c in cyl])
        self._area_e = [valve_effective_area(p.valve, p.air) for p in params]
        self._p_atm = air0.atmospheric_pressure
        self._poly = air0.polytropic_exponent
        self._rt = air0.gas_constant * air0.temperature
        self._gain_per_volume = self._h * self._poly * self._rt
        # Ψ(r) constants, R folded in: ṁ = A·p_up·Ψ(r)/√T.
        k = air0.heat_capacity_ratio
        c1, c2, r_crit = _orifice_constants(k)
        self._c1 = c1 / math.sqrt(air0.gas_constant)
        self._c2 = c2 / math.sqrt(air0.gas_constant)
        self._r_crit, self._k = r_crit, k
        self._beta = (k - 1.0) / k
        r_lam = params[0].valve.laminar_pressure_ratio
        self._r_lam = r_lam
        psi_lam = self._c2 * r_lam ** (1.0 / k) * math.sqrt(1.0 - r_lam**self._beta)
        self._lam_slope = psi_lam / (1.0 - r_lam)  # −dΨ/dr on the laminar end
        self._inv_sqrt_t = 1.0 / math.sqrt(air0.temperature)

    # ------------------------------------------------------------------ constants

    @property
    def num_cylinders(self) -> int:
        return self._n

    @property
    def params(self) -> list[PneumaticDriveParams]:
        """The N cylinders' parameters (a copy of the list)."""
        return list(self._params)

    @property
    def time_step(self) -> float:
        """The period [s] one `chamber_update` covers."""
        return self._time_step

    @property
    def substeps(self) -> int:
        return self._substeps

    @property
    def atmospheric_pressure(self) -> float:
        """p_atm [Pa absolute], the exhaust's and the rod end's."""
        return self._p_atm

    @property
    def stroke_lengths(self) -> np.ndarray:
        """L per cylinder [m]."""
        return self._stroke_length.copy()

    @property
    def effective_areas(self) -> list[float]:
        """The valve's full-open orifice area C_f·A per cylinder [m²]."""
        return list(self._area_e)

    def chamber_volumes(self, stroke) -> np.ndarray:
        """[V1; V2] [m³], size 2N, at `stroke` (clipped to [0, L])."""
        s = np.clip(np.asarray(stroke, dtype=float).reshape(-1), 0.0, self._stroke_length)
        g = np.array(self._geometry).T  # rows: L, A1, A2, A_rod, V01, V02, ...
        return np.concatenate([g[4] + g[1] * s, g[5] + g[2] * (g[0] - s)])

    def balanced_pressures(self, rod_side_pressure: float | None = None) -> tuple[list, list]:
        """([p1 (N)], [p2 (N)]) [Pa absolute] of zero piston force at rest, per cylinder
        (`balanced_pressures` of each one's parameters)."""
        pairs = [balanced_pressures(p, rod_side_pressure) for p in self._params]
        return [p1 for p1, _ in pairs], [p2 for _, p2 in pairs]

    def supply_pressures(self) -> list[float]:
        """The absolute supply pressure per cylinder [Pa], from the parameters."""
        return [float(p.air.supply_pressure) for p in self._params]

    def initial_state(self) -> list[float]:
        """The default state: both chambers at atmospheric pressure at mid-stroke (an
        unpressurised drive), no air used."""
        n = self._n
        return [self._p_atm] * (2 * n) + (0.5 * self._stroke_length).tolist() + [0.0] * (2 * n)

    def with_chamber_pressures(self, x, p_cap, p_rod, stroke) -> np.ndarray:
        """State `x` (size 5N) with chamber pressures [Pa absolute] holding at `stroke` [m]
        (each size N or a scalar for all), as a new array; the air used is x's."""
        n = self._n
        p = np.concatenate(
            [
                np.broadcast_to(np.asarray(p_cap, float), (n,)),
                np.broadcast_to(np.asarray(p_rod, float), (n,)),
            ]
        )
        s = np.broadcast_to(np.asarray(stroke, dtype=float), (n,))
        if not np.all(np.isfinite(p) & (p > 0)):
            raise bad_value("chamber pressures", p.tolist(), "finite and > 0 Pa absolute")
        if not np.all((s >= 0) & (s <= self._stroke_length)):
            raise bad_value("stroke", s.tolist(), f"within [0, {self._stroke_length.tolist()}] m")
        x = np.array(x, dtype=float)
        x[: 2 * n], x[2 * n : 3 * n] = p, s
        return x

    # ------------------------------------------------------------------ the model

    def _chamber_pressures(self, i: int, x: list, stroke: float) -> tuple[float, float]:
        """(p1, p2) [Pa] of cylinder i at `stroke` (clipped) from the state's p_ref at s_ref."""
        n, poly = self._n, self._poly
        length, a1, a2, _, v01, v02 = self._geometry[i][:6]
        s = min(max(stroke, 0.0), length)
        s_ref = x[2 * n + i]
        p1 = x[i] * ((v01 + a1 * s_ref) / (v01 + a1 * s)) ** poly
        p2 = x[n + i] * ((v02 + a2 * (length - s_ref)) / (v02 + a2 * (length - s))) ** poly
        return p1, p2

    def _pressures_of(self, i: int, x: list, stroke: float, pressures: list | None):
        """(p1, p2) of cylinder i: from `pressures` (a `pressure_list`) if given, else worked
        out from the state."""
        if pressures is None:
            return self._chamber_pressures(i, x, stroke)
        return pressures[i], pressures[self._n + i]

    def _psi(self, r: float) -> tuple[float, float]:
        """Ψ(r) and dΨ/dr, the scalar twin of `orifice_flow_function` (faster on 2N ≤ ~10
        chambers than numpy; the tests hold the two equal)."""
        if r <= self._r_crit:
            return self._c1, 0.0
        if r > self._r_lam:
            return self._lam_slope * (1.0 - r), -self._lam_slope
        k, beta = self._k, self._beta
        r_beta = r**beta
        root = math.sqrt(1.0 - r_beta)
        r_pow = r ** (1.0 / k)
        psi = self._c2 * r_pow * root
        return psi, self._c2 * r_pow / r * (root / k - beta * r_beta / (2.0 * root))

    def _flow(self, p: float, p_source: float, area: float) -> tuple[float, float]:
        """Mass flow into a chamber at p from p_source [kg/s] and its slope ∂ṁ/∂p ≤ 0."""
        scale = area * self._inv_sqrt_t
        if p_source >= p:  # Filling: ṁ = A·p_s·Ψ(p/p_s)/√T, ∂ṁ/∂p = A·Ψ′/√T.
            psi, d_psi = self._psi(p / p_source)
            return scale * p_source * psi, scale * d_psi
        # Venting: ṁ = −A·p·Ψ(p_s/p)/√T, ∂ṁ/∂p = −A·(Ψ − r·Ψ′)/√T.
        r = p_source / p
        psi, d_psi = self._psi(r)
        return -scale * p * psi, -scale * (psi - r * d_psi)

    def _step(self, p: float, p_source: float, area: float, volume: float) -> float:
        """The chamber pressure after one period of flow at constant volume: `substeps`
        linearly-implicit Euler steps, each kept between p and p_source."""
        if area == 0.0:
            return p
        gain = self._gain_per_volume / volume  # h_s·n·R·T/V
        for _ in range(self._substeps):
            m_dot, slope = self._flow(p, p_source, area)
            p_next = p + gain * m_dot / (1.0 - gain * slope)
            p = min(max(p_next, p), p_source) if p_source >= p else min(max(p_next, p_source), p)
        return p

    # ------------------------------------------------------------------ list kernels
    # The update and outputs on plain lists (x the state as a list), run by both
    # `PneumaticCylinder` and the merged `PneumaticDrive`.

    def chamber_update(
        self, x: list, strokes: list, commands: list, supply: list, pressures: list | None = None
    ) -> list:
        """The state after one period (list of size 5N) from state `x`, the sampled strokes
        [m], valve commands (clipped to [−1, 1]) and absolute supply pressures [Pa];
        `pressures`, if given, is `pressure_list(x, strokes)` already worked out."""
        n = self._n
        x_next = list(x)
        mass_per_pv = 1.0 / (self._poly * self._rt)
        for i in range(n):
            length, a1, a2, _, v01, v02 = self._geometry[i][:6]
            s = min(max(strokes[i], 0.0), length)
            p1, p2 = self._pressures_of(i, x, s, pressures)
            u = min(max(commands[i], -1.0), 1.0)
            area = self._area_e[i] * abs(u)
            source1, source2 = (supply[i], self._p_atm) if u > 0.0 else (self._p_atm, supply[i])
            v1, v2 = v01 + a1 * s, v02 + a2 * (length - s)
            p1_next = self._step(p1, source1, area, v1)
            p2_next = self._step(p2, source2, area, v2)
            # Mass booked as it entered at constant volume, V·Δp/(n·R·T) (= Σ h_s·ṁ).
            dm1, dm2 = v1 * (p1_next - p1) * mass_per_pv, v2 * (p2_next - p2) * mass_per_pv
            supplied, exhausted = (dm1, -dm2) if u > 0.0 else (dm2, -dm1)
            x_next[i], x_next[n + i], x_next[2 * n + i] = p1_next, p2_next, s
            x_next[3 * n + i] += supplied
            x_next[4 * n + i] += exhausted
        return x_next

    def piston_forces(
        self, x: list, strokes: list, velocities: list, pressures: list | None = None
    ) -> list:
        """F [N] per cylinder (the ``force`` output) at state `x`, strokes and velocities
        (`pressures` as in `chamber_update`)."""
        force = [0.0] * self._n
        for i, (s, v) in enumerate(zip(strokes, velocities)):
            length, a1, a2, a_rod, _, _, f_c, b, v_s, k_stop, c_stop = self._geometry[i]
            p1, p2 = self._pressures_of(i, x, s, pressures)
            f = p1 * a1 - p2 * a2 - self._p_atm * a_rod - f_c * math.tanh(v / v_s) - b * v
            if s < 0.0:
                f += max(0.0, -k_stop * s - c_stop * v)  # pushes out, never pulls
            elif s > length:
                f += min(0.0, -k_stop * (s - length) - c_stop * v)
            force[i] = f
        return force

    def pressure_list(self, x: list, strokes: list) -> list:
        """[p1 (N); p2 (N)] [Pa] (the ``chamber_pressures`` output) at state `x`, strokes."""
        pressures = [self._chamber_pressures(i, x, s) for i, s in enumerate(strokes)]
        return [p[0] for p in pressures] + [p[1] for p in pressures]

    def supply_flows(
        self, x: list, strokes: list, commands: list, supply: list, pressures: list | None = None
    ) -> list:
        """Mass flow from the supply [kg/s] per cylinder (the ``supply_mass_flow`` output;
        `pressures` as in `chamber_update`)."""
        flow = [0.0] * self._n
        for i, (s, u) in enumerate(zip(strokes, commands)):
            u = min(max(u, -1.0), 1.0)
            if u != 0.0:
                p1, p2 = self._pressures_of(i, x, s, pressures)
                p = p1 if u > 0.0 else p2
                flow[i] = self._flow(p, supply[i], self._area_e[i] * abs(u))[0]
        return flow


__all__ = ["CylinderBank"]
