"""Writes mango.sdf: one ManGo SCARA-like pneumatic robot, dissertation chapter 2.

Run from anywhere: ``python sdf/mango/make_mango_sdf.py``; it rewrites ``mango.sdf`` beside
itself. The .sdf is committed; this script records where every number comes from.

Kinematics: Table 3 (modified DH, Craig: frame i in frame i−1 = Rx(α_{i−1})·Tx(a_{i−1})·
Rz(θi)·Tz(di)), all α = 0. Link i's frame is DH frame i, so the gripper frame (link4) at the
origin of frame 4 is the point of FK (16)–(18): p = (l cos θ1 + l cos(θ1+θ2),
l sin θ1 + l sin(θ1+θ2), d3 + 2d + d_min), yaw θ1 + θ2 + θ4.

- base (frame 0 = B): the robot's mounting point on the work plane, z up along joint 1.
- link1: Tz(d)·Rz(θ1) in base; joint1 (revolute, actuated by cylinder 1).
- link2: Tx(l)·Tz(d)·Rz(θ2) in link1; joint2 (revolute, actuated by cylinder 2).
- link3: Tx(l)·Tz(d3) in link2; joint3 (prismatic z, the vertical cylinder's piston rod).
- link4: Tz(d_min)·Rz(θ4) in link3; joint4 (revolute, PASSIVE: effort limit 0, so Drake gives
  it no actuator; "the rod turns freely in its cylinder"). link4 is the gripper.

Joint ranges of θ1, θ2 are those the 0–150 mm cylinder strokes allow, derived here from the
mounts as `workbench.kinematics.mango.JOINT_LIMITS` derives them (tests/test_mango_model.py
checks they agree); d3's range is an assumption (`D3_LIMITS`); θ4 is unlimited.

Masses: the dissertation gives none. Each link is a sum of simple parts, estimated for a
plausible build (see PARTS): aluminium (2700 kg/m³) rectangular tube arms 40 × 20 mm, 2 mm
wall; aluminium bearing hubs; the pneumatic cylinders' own mass lumped on the links that carry
them (Pneumax ISO 6432-class cylinders, bore 25 mm, stroke 150 mm: about 0.40 kg barrel,
0.10 kg rod and clevis). Cylinder 1 runs from the base (pin at a = 313.71 mm from joint 1) to
link 1 (pin at b = 110 mm): its barrel stays on the base (no mass in the model), its rod end is
lumped on link 1 at b. Cylinder 2 runs from link 1 (pin n = 340 mm behind joint 2) to link 2
(pin m = 83.11 mm past joint 2), eq. (19)–(22): its barrel is lumped on link 1 at the barrel's
centre (D2/2 = 125 mm from its pin, towards joint 2), its rod end on link 2 at m. The cylinder
pins' small lateral offsets from the arm axis are ignored. Inertias are the parts' own central
inertias (solid/thin-walled shapes) moved to the link's CoM by the parallel-axis theorem.
"""

from pathlib import Path

import numpy as np

# Table 3 [m].
L = 0.45  # link length l
D = 0.035  # joint offset d
D_MIN = -0.06  # d_min of row 4: the gripper point below the prismatic rod's frame

# Cylinder mounts (19)–(22) [m]: joint 1 turned by a cylinder pinned at a on the base and b on
# link 1, joint 2 by one pinned n behind joint 2 on link 1 and m past it on link 2.
A_MOUNT, B_MOUNT, M_MOUNT, N_MOUNT = 0.31371, 0.110, 0.08311, 0.340
D_RETRACTED = 0.25  # D1 = D2, retracted pin-to-pin length
CYLINDER_STROKE = 0.15


def _stroke_range(k: float, p: float) -> tuple[float, float]:
    """θ range [rad] on the as-built branch θ ∈ (0, π] that strokes 0 … 150 mm reach:
    h² = k² + p² + 2kp·cos θ (21)–(22), h ∈ [max(D, |k − p|), min(D + stroke, k + p)]."""
    h_lo = max(D_RETRACTED, abs(k - p))
    h_hi = min(D_RETRACTED + CYLINDER_STROKE, k + p)
    cos = [(h * h - k * k - p * p) / (2 * k * p) for h in (h_hi, h_lo)]
    return tuple(float(np.arccos(np.clip(c, -1.0, 1.0))) for c in cos)


# Joint ranges: θ1, θ2 [rad] as the cylinder strokes allow (= workbench.kinematics.mango.
# JOINT_LIMITS: 44.19°–134.08° and 48.44°–180°); d3 [m]: the text gives no range — assumed a
# 100 mm vertical cylinder, mounted so that fully extended (d3 = −0.01) the gripper point
# (z = d3 + 2d + d_min = d3 + 0.01) is on the work plane; θ4: passive, unlimited (None).
D3_LIMITS = (-0.01, 0.09)
JOINT_LIMITS = (_stroke_range(A_MOUNT, B_MOUNT), _stroke_range(M_MOUNT, N_MOUNT), D3_LIMITS, None)

ACTIVE_EFFORT_LIMIT = 1e4  # N·m (joints 1, 2) and N (joint 3): far above the pneumatic drive's
# (a 25 mm bore at 6 bar pushes ≈ 295 N, ≈ 30 N·m on the 0.1 m levers), so Drake's PD
# actuators never clip the drive model's output.

ALUMINIUM_DENSITY = 2700.0  # kg/m³
STEEL_DENSITY = 7850.0  # kg/m³

# Cylinder masses [kg] (estimates, see the module docstring).
CYLINDER_BARREL_MASS = 0.40
CYLINDER_ROD_END_MASS = 0.10

ARM_TUBE = (0.49, 0.040, 0.020, 0.002)  # length (0.45 between axes + 2 × 20 mm), w, h, wall
HUB = (0.025, 0.035, 0.15)  # radius, length [m], mass [kg]: one bearing housing per joint


def _tube_mass(length, width, height, wall) -> float:
    return ALUMINIUM_DENSITY * length * (width * height - (width - 2 * wall) * (height - 2 * wall))


def _box_inertia(mass, size) -> np.ndarray:
    x, y, z = size
    return mass / 12 * np.diag([y**2 + z**2, x**2 + z**2, x**2 + y**2])


def _cylinder_z_inertia(mass, radius, length) -> np.ndarray:
    transverse = mass * (3 * radius**2 + length**2) / 12
    return np.diag([transverse, transverse, mass * radius**2 / 2])


def _cylinder_x_inertia(mass, radius, length) -> np.ndarray:
    transverse = mass * (3 * radius**2 + length**2) / 12
    return np.diag([mass * radius**2 / 2, transverse, transverse])


def _tube_inertia(mass, length, width, height, wall) -> np.ndarray:
    # Thin-walled rectangular tube along x: outer box minus inner box, scaled to `mass`.
    outer = _box_inertia(1.0, (length, width, height)) * (length * width * height)
    inner_size = (length, width - 2 * wall, height - 2 * wall)
    inner = _box_inertia(1.0, inner_size) * np.prod(inner_size)
    return mass * (outer - inner) / (length * width * height - np.prod(inner_size))


def _parts() -> dict[str, list[tuple[str, float, np.ndarray, np.ndarray]]]:
    """Per link: (part, mass [kg], centre in the link frame [m], central inertia [kg·m²])."""
    tube_mass = _tube_mass(*ARM_TUBE)
    tube_inertia = _tube_inertia(tube_mass, *ARM_TUBE)
    hub_r, hub_len, hub_mass = HUB
    hub_inertia = _cylinder_z_inertia(hub_mass, hub_r, hub_len)
    barrel_inertia = _cylinder_x_inertia(CYLINDER_BARREL_MASS, 0.017, D_RETRACTED)
    point = np.zeros((3, 3))
    rod_r, rod_len = 0.005, 0.15  # z cylinder's piston rod, steel
    rod_mass = STEEL_DENSITY * np.pi * rod_r**2 * rod_len + 0.02  # + piston
    z_cylinder = (0.020, 0.10, 0.20)  # radius, length, mass: compact bore-16 vertical cylinder
    gripper = ((0.04, 0.04, 0.04), 0.15)
    return {
        "link1": [
            ("arm tube", tube_mass, np.array([L / 2, 0, 0]), tube_inertia),
            ("joint-1 hub", hub_mass, np.zeros(3), hub_inertia),
            ("joint-2 bearing housing", hub_mass, np.array([L, 0, 0]), hub_inertia),
            (
                "cylinder 1 rod end (pin at b)",
                CYLINDER_ROD_END_MASS,
                np.array([B_MOUNT, 0, 0]),
                point,
            ),
            (
                "cylinder 2 barrel (pin at l - n, centre D2/2 on)",
                CYLINDER_BARREL_MASS,
                np.array([L - N_MOUNT + D_RETRACTED / 2, 0, 0]),
                barrel_inertia,
            ),
        ],
        "link2": [
            ("arm tube", tube_mass, np.array([L / 2, 0, 0]), tube_inertia),
            (
                "cylinder 2 rod end (pin at m)",
                CYLINDER_ROD_END_MASS,
                np.array([M_MOUNT, 0, 0]),
                point,
            ),
            (
                "vertical (z) cylinder",
                z_cylinder[2],
                np.array([L, 0, 0]),
                _cylinder_z_inertia(z_cylinder[2], z_cylinder[0], z_cylinder[1]),
            ),
        ],
        "link3": [
            (
                "piston rod and piston, steel",
                rod_mass,
                np.array([0, 0, D_MIN + rod_len / 2]),
                _cylinder_z_inertia(rod_mass, rod_r, rod_len),
            ),
        ],
        "link4": [
            ("gripper", gripper[1], np.zeros(3), _box_inertia(gripper[1], gripper[0])),
        ],
    }


def link_inertial(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, CoM, inertia about the CoM in link axes) of a sum of parts."""
    mass = sum(m for _, m, _, _ in parts)
    com = sum(m * c for _, m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for _, m, c, I_c in parts:
        r = c - com
        inertia += I_c + m * (r @ r * np.eye(3) - np.outer(r, r))
    return mass, com, inertia


def _fmt(values) -> str:
    return " ".join(f"{0.0 if abs(v) < 1e-12 else v:.12g}" for v in values)


def _inertial_xml(link: str) -> str:
    parts = _parts()[link]
    mass, com, inertia = link_inertial(parts)
    listing = "; ".join(f"{name} {m:.3f} kg at ({_fmt(c)})" for name, m, c, _ in parts)
    return (
        f"    <!-- {listing}. -->\n"
        f"    <inertial>\n      <pose>{_fmt(com)} 0 0 0</pose>\n      <mass>{mass:.12g}</mass>\n"
        f"      <inertia><ixx>{inertia[0, 0]:.12g}</ixx><ixy>{inertia[0, 1]:.12g}</ixy>"
        f"<ixz>{inertia[0, 2]:.12g}</ixz><iyy>{inertia[1, 1]:.12g}</iyy>"
        f"<iyz>{inertia[1, 2]:.12g}</iyz><izz>{inertia[2, 2]:.12g}</izz></inertia>\n"
        "    </inertial>"
    )


def _visual(name: str, pose, geometry: str, color: str) -> str:
    pose = tuple(pose) + (0.0,) * (6 - len(pose))
    return (
        f'    <visual name="{name}">\n      <pose>{_fmt(pose)}</pose>\n'
        f"      <geometry>{geometry}</geometry>\n"
        f"      <material><diffuse>{color}</diffuse></material>\n    </visual>"
    )


def _box(size) -> str:
    return f"<box><size>{_fmt(size)}</size></box>"


def _cylinder(radius, length) -> str:
    return f"<cylinder><radius>{radius:g}</radius><length>{length:g}</length></cylinder>"


_ALU, _DARK = "0.8 0.8 0.82 1", "0.25 0.25 0.28 1"
_STEEL, _BLUE = "0.6 0.6 0.62 1", "0.2 0.35 0.7 1"


def _link(name: str, parent: str | None, pose, note: str, visuals: list[str]) -> str:
    pose_xml = "" if parent is None else f'    <pose relative_to="{parent}">{_fmt(pose)}</pose>\n'
    inertial = (
        "    <inertial><mass>0</mass><inertia><ixx>0</ixx><ixy>0</ixy><ixz>0</ixz><iyy>0</iyy>"
        "<iyz>0</iyz><izz>0</izz></inertia></inertial>"
        if parent is None
        else _inertial_xml(name)
    )
    return (
        f'  <link name="{name}">\n    <!-- {note} -->\n{pose_xml}{inertial}\n'
        + "\n".join(visuals)
        + "\n  </link>"
    )


def _joint(name: str, kind: str, parent: str, child: str, limits, effort: float, note: str) -> str:
    limit = (
        ""
        if limits is None
        else (f"<lower>{limits[0]:.12g}</lower><upper>{limits[1]:.12g}</upper>")
    )
    return (
        f'  <joint name="{name}" type="{kind}">\n    <!-- {note} -->\n'
        f"    <parent>{parent}</parent>\n    <child>{child}</child>\n"
        f'    <pose relative_to="{child}"/>\n'
        "    <axis>\n      <xyz>0 0 1</xyz>\n"
        f"      <limit>{limit}<effort>{effort:g}</effort></limit>\n    </axis>\n  </joint>"
    )


def make_sdf() -> str:
    tube_len, tube_w, tube_h, _ = ARM_TUBE
    hub_r, hub_len, _ = HUB
    links = [
        _link(
            "base",
            None,
            None,
            "Frame 0 = B: the mounting point on the work plane, z up along joint 1. Welded "
            "to the world by AddMango; massless because its mass never enters the dynamics.",
            [_visual("column", (0, 0, D / 2), _cylinder(0.03, D), _DARK)],
        ),
        _link(
            "link1",
            "base",
            (0, 0, D, 0, 0, 0),
            "DH frame 1 at theta1 = 0: Tz(d) in base (Table 3 row 1).",
            [
                _visual("arm", (L / 2, 0, 0), _box((tube_len, tube_w, tube_h)), _ALU),
                _visual("hub1", (0, 0, 0), _cylinder(hub_r, hub_len), _DARK),
                _visual(
                    "cylinder2_barrel",
                    (L - N_MOUNT + D_RETRACTED / 2, 0.03, 0, 0, np.pi / 2, 0),
                    _cylinder(0.017, D_RETRACTED),
                    _BLUE,
                ),
            ],
        ),
        _link(
            "link2",
            "link1",
            (L, 0, D, 0, 0, 0),
            "DH frame 2 at theta2 = 0: Tx(l) Tz(d) in link1 (Table 3 row 2).",
            [
                _visual("arm", (L / 2, 0, 0), _box((tube_len, tube_w, tube_h)), _ALU),
                _visual("hub2", (0, 0, 0), _cylinder(hub_r, hub_len), _DARK),
                _visual("z_cylinder", (L, 0, 0), _cylinder(0.02, 0.10), _BLUE),
            ],
        ),
        _link(
            "link3",
            "link2",
            (L, 0, 0, 0, 0, 0),
            "DH frame 3 at d3 = 0: Tx(l) in link2 (Table 3 row 3); the piston rod.",
            [_visual("rod", (0, 0, D_MIN / 2), _cylinder(0.005, abs(D_MIN)), _STEEL)],
        ),
        _link(
            "link4",
            "link3",
            (0, 0, D_MIN, 0, 0, 0),
            "DH frame 4 at theta4 = 0: Tz(d_min) in link3 (Table 3 row 4); the gripper. "
            "Its origin is the gripper point of FK (16)-(18), where the grasp is made.",
            [_visual("gripper", (0, 0, 0.01), _box((0.04, 0.04, 0.02)), _DARK)],
        ),
    ]
    names = ["base", "link1", "link2", "link3", "link4"]
    kinds = ["revolute", "revolute", "prismatic", "revolute"]
    notes = [
        "theta1 about z of link1 (= z0), driven by cylinder 1; joint travel 95 deg.",
        "theta2 about z of link2 (= z1), driven by cylinder 2; joint travel 130 deg.",
        "d3 along z2: the vertical cylinder's rod; d3 = 0 puts the gripper at 2d + d_min.",
        "theta4, PASSIVE: effort 0 so Drake adds no actuator; the rod turns freely.",
    ]
    joints = [
        _joint(
            f"joint{i}",
            kind,
            names[i - 1],
            names[i],
            JOINT_LIMITS[i - 1],
            0.0 if i == 4 else ACTIVE_EFFORT_LIMIT,
            note,
        )
        for i, (kind, note) in enumerate(zip(kinds, notes), start=1)
    ]
    header = f"""<?xml version="1.0"?>
<!-- GENERATED by make_mango_sdf.py (edit that, then rerun it). One ManGo robot, dissertation
     chapter 2: Table 3 (modified DH), l = {L:g} m, d = {D:g} m, d_min = {D_MIN:g} m. Link i's
     frame is DH frame i; the gripper frame link4 is the FK point (16)-(18). Masses are
     estimates for a plausible build (the text gives none): see make_mango_sdf.py. Active
     joints 1-3 have effort limits {ACTIVE_EFFORT_LIMIT:g} (far above the pneumatic drive);
     joint 4 is passive. No collision geometry: the robots do not touch the box (the grasp is a
     point-coincidence constraint) nor each other in the planned motions. -->
<sdf version="1.9">
<model name="mango">
"""
    return header + "\n".join(links) + "\n" + "\n".join(joints) + "\n</model>\n</sdf>\n"


if __name__ == "__main__":
    path = Path(__file__).with_name("mango.sdf")
    path.write_text(make_sdf())
    print(f"wrote {path}")
