"""Force-tracking metrics of chapter 1's position–force studies (C2, C4).

Errors are relative to the desired force f_d; windows are (t0, t1) in seconds.
"""

import math

import numpy as np

from workbench.errors import bad_value
from workbench.metrics import window_mask


def relative_force_error(t, f, f_desired: float, window) -> dict[str, float]:
    """max and RMS of |f − f_d| / f_d over the window (claim C2's measure)."""
    if not f_desired > 0:
        raise bad_value("f_desired", f_desired, "a force > 0 N")
    e = (np.asarray(f)[window_mask(t, window)] - f_desired) / f_desired
    return {
        "max_rel": float(np.max(np.abs(e))),
        "rms_rel": float(np.sqrt(np.mean(e**2))),
        "mean_rel": float(np.mean(e)),
    }


def force_tracking(t, f, f_desired: float, window) -> dict[str, float]:
    """C2-style tracking metrics of a normal-force record over a window: the relative error
    (`relative_force_error`), the peak and least force, and the share of samples out of
    contact (f ≤ 0)."""
    inside = np.asarray(f)[window_mask(t, window)]
    error = relative_force_error(t, f, f_desired, window)
    return {
        "max_rel_error": error["max_rel"],
        "rms_rel_error": error["rms_rel"],
        "mean_rel_error": error["mean_rel"],
        "peak_normal_force_N": float(np.max(inside)),
        "min_normal_force_N": float(np.min(inside)),
        "out_of_contact_share": float(np.mean(inside <= 0.0)),
    }


def step_response(t, f, f_final: float, t_step: float, band: float = 0.02) -> dict[str, float]:
    """Overshoot, settling time into ±band·f_final, and steady error of a force step at t_step.

    The response starts at its value at t_step; overshoot is the largest excursion past
    f_final in the direction of the step, relative to the step size; the settling time is
    the last time the response is outside the band, measured from t_step (NaN if it never
    settles within the record); the steady error is the mean relative error over the last
    10 % of the record.
    """
    t, f = np.asarray(t, dtype=float), np.asarray(f, dtype=float)
    after = t >= t_step
    if after.sum() < 3:
        raise bad_value("t_step", t_step, f"a time before the record's end {t[-1]} s")
    t, f = t[after], f[after]
    start = f[0]
    size = f_final - start
    if size == 0:
        raise bad_value("f_final", f_final, "must differ from the force at the step")
    excursion = (f - f_final) * math.copysign(1.0, size)
    overshoot = max(0.0, float(np.max(excursion)) / abs(size))
    outside = np.abs(f - f_final) > band * abs(f_final)
    if not outside.any():
        settling = 0.0
    elif outside[-1]:
        settling = float("nan")
    else:
        settling = float(t[np.nonzero(outside)[0][-1] + 1] - t_step)
    tail = t >= t[-1] - 0.1 * (t[-1] - t[0])
    steady = float(np.mean(f[tail] - f_final) / f_final)
    return {"overshoot": overshoot, "settling_time": settling, "steady_error_rel": steady}


def critical_settling_time(k_pf: float, band: float = 0.02) -> float:
    """2 % settling time of e(t) = e0(1 + ωt)e^(−ωt), ω = √k_pf: ω·t_s = 5.834 for 2 %."""
    # Solve (1 + x)e^(−x) = band by Newton from x = 6.
    x = 6.0
    for _ in range(50):
        g = (1 + x) * math.exp(-x) - band
        x -= g / (-x * math.exp(-x))
    return x / math.sqrt(k_pf)


# ---- closed forms and a discrete model of the force loop (C4, study puma-force-gains) -------


def effective_damping_ratio(
    k_pf: float,
    k_vf: float,
    *,
    stiffness: float,
    damping: float = 0.0,
    mass: float = 1.0,
    time_step: float = 0.0,
) -> float:
    """ζ_eff = (k_vf + k_pf·k_v/k_p + h·k_p/m) / (2√k_pf) of the force loop (13) as built.

    Law (14) damps the tool with k_vf only if f_e = k_p·x; the tissue's f_e = k_p·x + k_v·ẋ
    (11) feeds k_pf·(k_v/k_p)·ẋ more through the e_f term, and a discrete plant's one-step-old
    sampled f_e adds h·k_p/m (see workbench/systems/force_control.py). First order in h.
    """
    for name, value in (("k_pf", k_pf), ("stiffness", stiffness), ("mass", mass)):
        if not (math.isfinite(value) and value > 0):
            raise bad_value(name, value, "finite and > 0")
    for name, value in (("k_vf", k_vf), ("damping", damping), ("time_step", time_step)):
        if not (math.isfinite(value) and value >= 0):
            raise bad_value(name, value, "finite and ≥ 0")
    return (k_vf + k_pf * damping / stiffness + time_step * stiffness / mass) / (
        2.0 * math.sqrt(k_pf)
    )


def second_order_step(t, k_pf: float, zeta: float, zero_time_constant: float = 0.0) -> np.ndarray:
    """Unit step response of ω²·(1 + τ·s)/(s² + 2ζω·s + ω²), ω = √k_pf, at times t ≥ 0.

    τ = 0 is (13)'s force for a step in f_d; τ = k_v/k_p adds the tissue's damping force
    k_v·ẋ to the measured f_e = k_p·x + k_v·ẋ (a zero at −k_p/k_v).
    """
    if not (math.isfinite(k_pf) and k_pf > 0):
        raise bad_value("k_pf", k_pf, "finite and > 0")
    if not (math.isfinite(zeta) and zeta >= 0):
        raise bad_value("zeta", zeta, "finite and ≥ 0")
    t = np.asarray(t, dtype=float)
    w = math.sqrt(k_pf)
    if abs(zeta - 1.0) < 1e-9:
        e = (1 + w * t) * np.exp(-w * t)
        g = w * w * t * np.exp(-w * t)  # impulse response = d/dt of the step response
    elif zeta < 1.0:
        wd = w * math.sqrt(1 - zeta**2)
        decay = np.exp(-zeta * w * t)
        e = decay * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
        g = w * w / wd * decay * np.sin(wd * t)
    else:
        root = math.sqrt(zeta**2 - 1)
        r1, r2 = -w * (zeta - root), -w * (zeta + root)
        e = (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)
        g = w * w * (np.exp(r1 * t) - np.exp(r2 * t)) / (r1 - r2)
    return 1.0 - e + zero_time_constant * g


def second_order_step_metrics(
    k_pf: float, zeta: float, zero_time_constant: float = 0.0, band: float = 0.02
) -> dict[str, float]:
    """Overshoot and ±band settling time of `second_order_step` (evaluated on a fine grid).

    Without the zero, overshoot = exp(−πζ/√(1 − ζ²)) for ζ < 1 and 0 otherwise.
    """
    if not zeta > 0:
        raise bad_value("zeta", zeta, "> 0 (an undamped loop never settles)")
    w = math.sqrt(k_pf)
    slowest = w * (zeta - math.sqrt(zeta**2 - 1)) if zeta > 1 else zeta * w
    t_end = 12.0 / slowest + 10.0 * zero_time_constant
    t = np.linspace(0.0, t_end, 200001)
    y = second_order_step(t, k_pf, zeta, zero_time_constant)
    m = step_response(np.concatenate([[-1.0], t]), np.concatenate([[0.0], y]), 1.0, 0.0, band)
    return {"overshoot": m["overshoot"], "settling_time": m["settling_time"]}


def discrete_force_step(
    k_pf: float,
    k_vf: float,
    *,
    stiffness: float,
    damping: float,
    mass: float,
    time_step: float,
    f_start: float,
    f_desired: float,
    num_steps: int,
) -> np.ndarray:
    """f_e after each of `num_steps` steps of law (14) on a 1-DOF tool in a discrete plant.

    The plant step as SAP takes it for the linear Kelvin–Voigt contact of (11): the law acts
    on the sampled f_n = k_p·x_n + k_v·v_n of the step just ended, then
    m·(v⁺ − v) = h·(f − k_p·x⁺ − k_v·v⁺), x⁺ = x + h·v⁺ (implicit spring and damper). Starts
    at rest in equilibrium with f_start; returns f_e at steps 0..num_steps.
    """
    m, h, k_p, k_v = mass, time_step, stiffness, damping
    x, v = f_start / k_p, 0.0
    out = np.empty(num_steps + 1)
    out[0] = f_start
    for n in range(num_steps):
        f_e = k_p * x + k_v * v
        f = m * ((k_pf / k_p) * (f_desired - f_e) - k_vf * v) + f_e
        v = (m * v + h * (f - k_p * x)) / (m + h * k_v + h * h * k_p)
        x += h * v
        out[n + 1] = k_p * x + k_v * v
    return out


def discrete_equivalent_loop(
    k_pf: float,
    k_vf: float,
    *,
    stiffness: float,
    damping: float,
    mass: float,
    time_step: float,
) -> tuple[float, float]:
    """(ω_eq [1/s], ζ_eq) of the poles of `discrete_force_step`'s recursion, mapped s = ln(z)/h.

    The exact counterpart of `effective_damping_ratio`: it also holds the terms that one
    leaves out, chiefly the tissue damper's: SAP applies the implicit k_v·v⁺ while the law
    cancels the one-step-old k_v·v_n, a mass h·k_v·(1 − m·k_pf/k_p) the law does not know
    (0.1 kg against m = 0.375 kg at h = 1 ms), which scales ζ by √(m/(m + that)). NaN if a
    pole is real and negative (no continuous equivalent).
    """
    m, h, k_p, k_v = mass, time_step, stiffness, damping
    if not h > 0:
        raise bad_value("time_step", time_step, "> 0 s")
    den = m + h * k_v + h * h * k_p
    a_x = -h * m * k_pf / den  # v⁺ per unit x
    a_v = (m + h * k_v - h * m * (k_pf * k_v / k_p + k_vf)) / den  # v⁺ per unit v
    z = np.linalg.eigvals(np.array([[1.0 + h * a_x, h * a_v], [a_x, a_v]])).astype(complex)
    if np.any((np.abs(z.imag) < 1e-14) & (z.real <= 0)):
        return float("nan"), float("nan")
    s = np.log(z) / h
    w2 = float((s[0] * s[1]).real)
    return math.sqrt(w2), float(-(s[0] + s[1]).real / (2.0 * math.sqrt(w2)))
