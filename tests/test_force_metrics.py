"""Force metrics against closed-form responses."""

import math

import numpy as np
import pytest

from workbench.errors import WorkbenchInputError
from workbench.force_metrics import (
    critical_settling_time,
    discrete_equivalent_loop,
    discrete_force_step,
    effective_damping_ratio,
    relative_force_error,
    second_order_step,
    second_order_step_metrics,
    step_response,
)


def test_relative_force_error():
    t = np.linspace(0, 2, 201)
    f = 20.0 + np.where(t < 1.0, 0.0, 2.0 * np.sin(2 * np.pi * t))
    m = relative_force_error(t, f, 20.0, (1.0, 2.0))
    assert m["max_rel"] == pytest.approx(0.1, rel=1e-3)
    assert m["rms_rel"] == pytest.approx(0.1 / math.sqrt(2), rel=1e-2)
    with pytest.raises(WorkbenchInputError, match="f_desired"):
        relative_force_error(t, f, 0.0, (0, 1))


def test_critical_settling_constant_is_5_83():
    assert critical_settling_time(1.0) == pytest.approx(5.834, abs=1e-3)
    assert critical_settling_time(400.0) == pytest.approx(5.834 / 20.0, abs=1e-4)
    x = critical_settling_time(1.0)
    assert (1 + x) * math.exp(-x) == pytest.approx(0.02, rel=1e-9)


@pytest.mark.parametrize("zeta", [0.5, 1.0, 2.0])
def test_step_response_of_a_second_order_loop(zeta):
    w = 20.0
    t = np.linspace(0.0, 3.0, 30001)
    if zeta < 1:
        wd = w * math.sqrt(1 - zeta**2)
        e = np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
        overshoot = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    elif zeta == 1:
        e = (1 + w * t) * np.exp(-w * t)
        overshoot = 0.0
    else:
        r1, r2 = -w * (zeta - math.sqrt(zeta**2 - 1)), -w * (zeta + math.sqrt(zeta**2 - 1))
        e = (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r2 - r1)
        overshoot = 0.0
    f = 20.0 * (1 - e)  # from 0 to 20 N
    m = step_response(t, f, 20.0, 0.0)
    assert m["overshoot"] == pytest.approx(overshoot, abs=1e-4)
    assert abs(m["steady_error_rel"]) < 1e-6
    if zeta == 1:
        assert m["settling_time"] == pytest.approx(critical_settling_time(w**2), abs=2e-4)


# ---- closed forms and the discrete model of the force loop ----------------------------------

K_P, K_V, M = 1.0e4, 100.0, 0.375  # tissue c, k of (9) [N/m, N·s/m]; tool mass [kg]


@pytest.mark.parametrize("tau", [0.0, 0.01])
@pytest.mark.parametrize("zeta", [0.3, 1.0, 2.0])
def test_second_order_step_is_the_transfer_functions_step(zeta, tau):
    from scipy import signal

    k_pf = 2500.0
    t = np.linspace(0.0, 0.5, 2001)
    w = math.sqrt(k_pf)
    _, y = signal.step(
        signal.lti([tau * k_pf, k_pf] if tau else [k_pf], [1.0, 2 * zeta * w, k_pf]), T=t
    )
    np.testing.assert_allclose(second_order_step(t, k_pf, zeta, tau), y, atol=1e-6)


@pytest.mark.parametrize("zeta", [0.3, 0.7])
def test_second_order_overshoot_closed_form(zeta):
    m = second_order_step_metrics(400.0, zeta)
    assert m["overshoot"] == pytest.approx(
        math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-6
    )
    assert second_order_step_metrics(400.0, 1.0)["settling_time"] == pytest.approx(
        critical_settling_time(400.0), rel=1e-4
    )


def test_the_tissue_zero_makes_a_critical_loop_overshoot():
    # ζ = 1 with the zero 1 + τs: y − 1 = e^(−u)·((τω − 1)·u − 1), u = ωt; for a = τω − 1 > 0
    # its peak is a·e^(−(a + 1)/a) at u = (a + 1)/a; for τω ≤ 1 there is none.
    k_pf, tau = 40000.0, 0.01  # τω = 2
    assert second_order_step_metrics(k_pf, 1.0, tau)["overshoot"] == pytest.approx(
        math.exp(-2.0), rel=1e-6
    )
    assert second_order_step_metrics(2500.0, 1.0, tau)["overshoot"] == 0.0  # τω = 0.5


def test_effective_damping_ratio_terms():
    assert effective_damping_ratio(400.0, 30.0, stiffness=K_P) == pytest.approx(0.75)
    # k_pf = 2500, k_vf = 100: + k_pf·k_v/k_p = 25 and h·k_p/m = 26.67 [1/s]
    assert effective_damping_ratio(
        2500.0, 100.0, stiffness=K_P, damping=K_V, mass=M, time_step=1e-3
    ) == pytest.approx((100 + 25 + 80 / 3) / 100)
    with pytest.raises(WorkbenchInputError, match="time_step"):
        effective_damping_ratio(400.0, 30.0, stiffness=K_P, time_step=-1e-3)


def _discrete(h, k_pf, k_vf, seconds, k_v=K_V):
    n = int(round(seconds / h))
    f = discrete_force_step(
        k_pf,
        k_vf,
        stiffness=K_P,
        damping=k_v,
        mass=M,
        time_step=h,
        f_start=10.0,
        f_desired=20.0,
        num_steps=n,
    )
    return np.arange(n + 1) * h, f


@pytest.mark.parametrize("zeta", [0.3, 1.0])
def test_discrete_model_tends_to_the_continuous_loop_with_the_tissue_zero(zeta):
    # As h → 0 the loop is ẍ + (k_vf + k_pf·k_v/k_p)ẋ + k_pf·x = k_pf·f_d/k_p with
    # F = k_p·x + k_v·ẋ: `second_order_step` with that ζ and τ = k_v/k_p. First order in h.
    k_pf = 2500.0
    k_vf = 2 * zeta * math.sqrt(k_pf)
    deviations = []
    for h in (1e-4, 1e-5):
        t, f = _discrete(h, k_pf, k_vf, 0.3)
        z = effective_damping_ratio(k_pf, k_vf, stiffness=K_P, damping=K_V)
        continuous = 10.0 + 10.0 * second_order_step(t, k_pf, z, K_V / K_P)
        deviations.append(np.max(np.abs(f - continuous)) / 10.0)
    assert deviations[1] < 0.01  # of the step
    assert deviations[0] > 5.0 * deviations[1]
    assert f[-1] == pytest.approx(20.0, abs=0.01)


def test_discrete_equivalent_poles_are_the_recursions():
    # The recursion's error d_n = f_n − f_d obeys d_(n+2) = (z1 + z2)·d_(n+1) − z1·z2·d_n with
    # z = exp(s·h) at the poles s² + 2ζ_eq·ω_eq·s + ω_eq² = 0.
    h, k_pf, k_vf = 1e-3, 2500.0, 30.0
    w, zeta = discrete_equivalent_loop(k_pf, k_vf, stiffness=K_P, damping=K_V, mass=M, time_step=h)
    assert zeta < 1
    s = complex(-zeta * w, w * math.sqrt(1 - zeta**2))
    z = np.exp(s * h)
    _, f = _discrete(h, k_pf, k_vf, 0.1)
    d = f - 20.0
    np.testing.assert_allclose(d[2:], 2 * z.real * d[1:-1] - abs(z) ** 2 * d[:-2], atol=1e-9)


def test_discrete_equivalent_ratio_is_the_first_order_shift_and_an_added_mass():
    # The step adds ≈ h·k_p/m to the damping (effective_damping_ratio). With a tissue damper
    # the implicit k_v·v⁺ against the law's one-step-old k_v·v_n also acts as a mass
    # h·k_v·(1 − m·k_pf/k_p) the law does not know, scaling ζ by √(m/M): measured at 1 ms,
    # ζ_eq = 1.375 against ζ_eff = 1.517 and 1.361 with the added mass.
    k_pf, k_vf = 2500.0, 100.0
    for h in (1e-4, 1e-5):
        shift = h * K_P / M / (2 * math.sqrt(k_pf))
        _, zeta_eq = discrete_equivalent_loop(
            k_pf, k_vf, stiffness=K_P, damping=0.0, mass=M, time_step=h
        )
        zeta_eff = effective_damping_ratio(k_pf, k_vf, stiffness=K_P, mass=M, time_step=h)
        assert abs(zeta_eq - zeta_eff) < 0.15 * shift  # 0.094 measured
        _, zeta_eq = discrete_equivalent_loop(
            k_pf, k_vf, stiffness=K_P, damping=K_V, mass=M, time_step=h
        )
        zeta_eff = effective_damping_ratio(
            k_pf, k_vf, stiffness=K_P, damping=K_V, mass=M, time_step=h
        )
        assert zeta_eq < zeta_eff - 0.4 * shift  # the added mass: −0.48 measured
        added = M + h * K_V * (1 - M * k_pf / K_P)
        assert abs(zeta_eq - zeta_eff * math.sqrt(M / added)) < 0.15 * shift  # 0.087
    assert zeta_eq == pytest.approx(1.25, abs=3e-3)  # → (k_vf + k_pf·k_v/k_p)/(2√k_pf)


def test_force_tracking_counts_lost_contact():
    from workbench.force_metrics import force_tracking

    t = np.linspace(0.0, 1.0, 101)
    f = np.where(t < 0.25, 0.0, 30.0)
    m = force_tracking(t, f, 20.0, (0.0, 1.0))
    assert m["out_of_contact_share"] == pytest.approx(25 / 101)
    assert m["peak_normal_force_N"] == 30.0 and m["min_normal_force_N"] == 0.0
    assert m["max_rel_error"] == pytest.approx(1.0)
