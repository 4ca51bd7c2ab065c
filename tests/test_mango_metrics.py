"""workbench.mango_metrics against closed forms."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from workbench.errors import WorkbenchInputError
from workbench.mango_metrics import (
    forces_in_frame,
    inertial_force,
    mirror_asymmetry,
    normal_density,
    normal_litres,
    pose_tracking_error,
    range_against_limits,
    signed_peak,
    sliding_friction,
    yaw_rotation,
)


def test_normal_litres():
    # Dry air at 0 °C, 1.01325 bar: ρ_N = 1.2923 kg/m³ (DIN 1343 tables: 1.2922–1.2930).
    assert normal_density() == pytest.approx(1.2923, abs=1e-4)
    assert normal_litres(1.2923e-3) == pytest.approx(1.0, rel=1e-4)
    assert_allclose(normal_litres([0.0, 2 * normal_density() * 1e-3]), [0.0, 2.0])


def test_the_two_start_loads_of_appendix1():
    # a(0) = 2·0.0444 m/s² per axis; 0.6 kg → 0.0533 N; μ·m·g = 0.3·0.6·9.81 = 1.7658 N.
    assert_allclose(inertial_force(0.6, [0.0888, 0.0888]), [0.05328, 0.05328])
    assert sliding_friction(0.6, 0.3) == pytest.approx(1.7658)


def test_pose_tracking_error():
    t = np.linspace(0, 1, 11)
    planned = np.column_stack([t, 2 * t, np.zeros_like(t), np.full_like(t, np.pi - 0.01)])
    pose = planned.copy()
    pose[:, 0] += 0.003
    pose[:, 1] -= 0.004  # |(Δx, Δy)| = 5 mm
    pose[5, 3] = -np.pi + 0.01  # 0.02 rad across the ±π cut, not 2π − 0.02
    pose[-1, 2] += 1e-4
    e = pose_tracking_error(pose, planned)
    assert e["max_position_error_m"] == pytest.approx(0.005)
    assert e["rms_position_error_m"] == pytest.approx(0.005)
    assert e["max_yaw_error_rad"] == pytest.approx(0.02)
    assert e["max_height_error_m"] == pytest.approx(1e-4)
    with pytest.raises(WorkbenchInputError):
        pose_tracking_error(pose[:, :3], planned[:, :3])


def test_signed_peak_keeps_sign_and_time():
    t = np.linspace(0, 2, 201)
    y = np.sin(2 * np.pi * t) * np.exp(-t)  # largest |y| is the first, positive, lobe
    p = signed_peak(t, y)
    assert p["value"] == y.max() > 0 and p["time"] == t[np.argmax(y)]
    q = signed_peak(t, y, (0.5, 1.0))  # only the negative lobe
    assert q["value"] < 0 and 0.5 <= q["time"] <= 1.0
    assert q["value"] == pytest.approx(y[(t >= 0.5) & (t <= 1.0)].min())
    with pytest.raises(WorkbenchInputError):
        signed_peak(t, y, (5.0, 6.0))


def test_forces_in_frame_is_the_inverse_rotation():
    f_S = np.array([[1.0, 0.0, 2.0], [0.0, 1.0, 0.0]])
    # Frame G yawed by −45°: S's x axis is (x_G + y_G)/√2 there.
    f_G = forces_in_frame(f_S, yaw_rotation(-np.pi / 4))
    assert_allclose(
        f_G,
        [[1 / np.sqrt(2), 1 / np.sqrt(2), 2.0], [-1 / np.sqrt(2), 1 / np.sqrt(2), 0.0]],
        atol=1e-15,
    )
    # A base turned by π reads both horizontal components with the other sign.
    assert_allclose(forces_in_frame(f_S, yaw_rotation(np.pi)), f_S * [-1, -1, 1], atol=1e-15)
    # One rotation per sample broadcasts.
    R = yaw_rotation(np.array([0.0, np.pi / 2]))
    assert_allclose(forces_in_frame(f_S, R), [[1, 0, 2], [1, 0, 0]], atol=1e-15)


def test_ranges_and_mirror_images():
    r = range_against_limits([0.01, 0.2], 0.0, 0.15)
    assert r["within"] is False and r["margin_high"] == pytest.approx(-0.05)
    assert range_against_limits([0.01, 0.1], 0.0, 0.15)["within"] is True
    a = np.sin(np.linspace(0, 3, 50))
    assert mirror_asymmetry(a, -a) == 0.0
    assert mirror_asymmetry(a, a) == pytest.approx(2.0)
