"""Writes puma560.sdf: the PUMA 560 (PM-01) with the massage tool, dissertation chapter 1.

Run from anywhere: ``python sdf/puma560/make_puma560_sdf.py``; it rewrites ``puma560.sdf``
beside itself. The .sdf is committed; this script records where every number comes from.

Sources:
- Kinematics: Table 1 (standard DH of Fu, Gonzalez & Lee 1987), A_i = Rz(θi)·Tz(di)·Tx(ai)·Rx(αi).
  Each link's frame is DH frame i. At q = 0 the link frames are the DH frames with θ = 0, so
  link i sits at Tz(di)·Tx(ai)·Rx(αi) in link i−1 and joint i turns about z of link i−1.
- Masses and CoM-centred diagonal inertias: Table 2 (= Armstrong, Khatib & Burdick 1986, in
  their own link frames).
- Centres of mass: Armstrong, Khatib & Burdick 1986 (as tabulated in Corke's Robotics Toolbox
  model ``mdl_puma560akb``), given in their modified-DH (Craig) frames. Those frames differ from
  Table 1's, so both the CoMs and the inertia axes are mapped, see `_armstrong_to_table1`.
- Joint ranges: the same numbers as `workbench.kinematics.puma.JOINT_LIMITS` (Corke's
  mdl_puma560 / Wang & Chen 1991, mapped into Table 1's convention); they agree with Fu,
  Gonzalez & Lee 1987's PUMA 560 ranges and are centred on "upper arm up" (θ2 = −90°) and
  "elbow stretched" (θ3 ≈ 90°).
"""

from pathlib import Path

import numpy as np
from scipy.integrate import quad

# Table 1: (alpha_i [deg], a_i [m], d_i [m]).
TABLE1 = [
    (-90.0, 0.0, 0.0),
    (0.0, 0.4318, 0.14909),
    (90.0, -0.02032, 0.0),
    (-90.0, 0.0, 0.43307),
    (90.0, 0.0, 0.0),
    (0.0, 0.0, 0.05625),
]

# Armstrong et al. 1986 modified DH: (alpha_{i-1} [deg], a_{i-1} [m], d_i [m]). Their lengths
# differ from Table 1 by ≤ 1 mm (d2 + d3 = 0.1501 vs 0.14909, d4 = 0.4331 vs 0.43307, a3 =
# -0.0203 vs -0.02032). We keep Armstrong's frame-2 origin (d2 = 0.2435 along the shoulder axis,
# the physical reference of link 2's CoM) and take the other lengths from Table 1, so that each
# Armstrong frame is a fixed frame of the same physical link of THIS arm.
ARMSTRONG_MDH = [
    (0.0, 0.0, 0.0),
    (-90.0, 0.0, 0.2435),
    (0.0, 0.4318, 0.14909 - 0.2435),
    (90.0, -0.02032, 0.43307),
    (-90.0, 0.0, 0.0),
    (90.0, 0.0, 0.0),
]
# Armstrong et al. 1986 CoMs [m] in their frame i.
ARMSTRONG_COM = [
    None,  # link 1: not given (its mass does not enter the dynamics)
    (0.068, 0.006, -0.016),
    (0.0, -0.070, 0.014),
    (0.0, 0.0, -0.019),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.032),
]
# Table 2 (Armstrong's frames): (Ixx, Iyy, Izz) [kg·m²] about the CoM, and mass [kg].
TABLE2_INERTIA = [
    (None, None, 0.35),
    (0.130, 0.524, 0.539),
    (0.066, 0.0125, 0.086),
    (1.8e-3, 1.8e-3, 1.3e-3),
    (0.3e-3, 0.3e-3, 0.4e-3),
    (0.15e-3, 0.15e-3, 0.04e-3),
]
TABLE2_MASS = [None, 17.4, 4.8, 0.82, 0.34, 0.09]

# Free choices for link 1 (Table 2 leaves them open; link 1 only turns about the fixed vertical
# joint-1 axis through its CoM, so neither enters the arm's dynamics, only the base reaction).
LINK1_MASS = 13.0  # kg, a plausible waist/shoulder housing
LINK1_HORIZONTAL_MOMENT = 0.35  # kg·m², both horizontal moments, set equal to the vertical one

# Link 3's moments violate the triangle inequality: in Table 1's frame 3 they are
# (0.066, 0.086, 0.0125) about (x3, y3, z3 = forearm axis), and 0.066 + 0.0125 < 0.086. Drake
# refuses that (a warning, and then NOT the given inertia, by default; an error under strict
# parsing). Raise the smallest (axial) one to 0.086 − 0.066 + 0.001: the 1e-3 kg·m² margin keeps
# Drake's check clear of round-off. Why the smallest: the forearm-axis moment is seen only by
# joint 1 (joints 2, 3 turn about axes normal to the forearm; joints 4–6 do not move link 3),
# whose mass-matrix entry is M11 = 1.57…4.53 kg·m², so +0.0085 changes it by ≤ 0.55 %; lowering
# 0.086 (about the joint-3 axis) instead would change M33 = 0.37…0.45 kg·m² by up to 2 %.
LINK3_AXIAL_MOMENT_ADJUSTED = 0.021

# Tool (massage tool, Table "Tool and work surfaces"): aluminium shaft (ρ = 2700 kg/m³),
# cylinder r = 20 mm, h = 90 mm from the flange, and a solid polyacetal (POM, ρ = 1410 kg/m³)
# ball r = 30 mm centred on the far end face; the shaft's part inside the ball is ball material.
TOOL_CYLINDER_RADIUS = 0.02
TOOL_CYLINDER_LENGTH = 0.09
TOOL_SPHERE_RADIUS = 0.03
TOOL_TIP_OFFSET = TOOL_CYLINDER_LENGTH + TOOL_SPHERE_RADIUS
ALUMINIUM_DENSITY = 2700.0
POM_DENSITY = 1410.0
TOOL_STROKE = 0.03  # m, tool_joint ∈ [−0.03, +0.03]

# PUMA 560 joint ranges [deg] in Table 1's convention (= workbench.kinematics.puma.JOINT_LIMITS).
JOINT_LIMITS_DEG = [(-160, 160), (-225, 45), (-45, 225), (-110, 170), (-100, 100), (-266, 266)]
# The drive M = b1·u − b2·θ̇ (eq. 8) has no saturation; Drake's PD actuators clamp at the effort
# limit, so make it far above anything the drive produces (stiffness 4e5 N·m/rad · 0.1 rad =
# 4e4 N·m).
ARM_EFFORT_LIMIT = 1e6  # N·m
TOOL_EFFORT_LIMIT = 1e5  # N, far above the 1–100 N massage forces

FLOOR_BELOW_SHOULDER = 0.66  # m, pedestal height (visual only)


def _rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _transform(R=None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = np.eye(3) if R is None else R
    X[:3, 3] = p
    return X


def table1_frames(q) -> list[np.ndarray]:
    """X_0i for i = 1..6 by the standard-DH product of Table 1."""
    X, frames = np.eye(4), []
    for (alpha, a, d), theta in zip(TABLE1, q):
        X = (
            X
            @ _transform(_rot_z(theta))
            @ _transform(p=(a, 0, d))
            @ _transform(_rot_x(np.radians(alpha)))
        )
        frames.append(X)
    return frames


def armstrong_frames(q) -> list[np.ndarray]:
    """X_0i for Armstrong's modified-DH frames on this arm's lengths."""
    X, frames = np.eye(4), []
    for (alpha, a, d), theta in zip(ARMSTRONG_MDH, q):
        X = (
            X
            @ _transform(_rot_x(np.radians(alpha)), (a, 0, 0))
            @ _transform(_rot_z(theta), (0, 0, d))
        )
        frames.append(X)
    return frames


def _armstrong_to_table1() -> list[np.ndarray]:
    """X_SA per link: Armstrong's frame i (A) in Table 1's frame i (S), both fixed in link i.

    With joint angles taken equal (θ_Armstrong = θ_Table1) and both z0 up, the two chains put
    every joint axis on the same line with the same sense (the shoulder offset d2 + d3 > 0, the
    forearm d4 > 0 and the flange side of z6 agree); the relative pose is then the same at every
    q. Both are checked here. A wrist π-flip would change nothing below: links 4–6 have their
    CoMs on their joint axes and equal transverse moments in Armstrong's data.
    """
    rng = np.random.default_rng(0)
    qs = [np.zeros(6)] + [rng.uniform(-np.pi, np.pi, 6) for _ in range(5)]
    per_q = [
        [np.linalg.inv(S) @ A for S, A in zip(table1_frames(q), armstrong_frames(q))] for q in qs
    ]
    for other in per_q[1:]:
        assert all(np.allclose(x, y, atol=1e-12) for x, y in zip(per_q[0], other))
    for q in qs:  # joint i's axis: z of Table 1 frame i-1 and z of Armstrong frame i
        S = [np.eye(4)] + table1_frames(q)[:-1]
        for X_0S, X_0A in zip(S, armstrong_frames(q)):
            z_axis, offset = X_0S[:3, 2], X_0A[:3, 3] - X_0S[:3, 3]
            assert np.allclose(z_axis, X_0A[:3, 2], atol=1e-12)  # same line, same sense
            assert np.allclose(np.cross(z_axis, offset), 0, atol=1e-12)
    return [np.round(X, 12) for X in per_q[0]]


def arm_inertials() -> list[tuple[float, np.ndarray, np.ndarray]]:
    """(mass, p_LcmL, diag moments about the CoM) of links 1..6 in Table 1's frames."""
    out = []
    for i, X_SA in enumerate(_armstrong_to_table1()):
        R_SA, p_SA = X_SA[:3, :3], X_SA[:3, 3]
        moments_A = np.array([m if m is not None else np.nan for m in TABLE2_INERTIA[i]])
        if i == 0:  # only the vertical moment is given; the other two are free
            moments_A = np.where(np.isnan(moments_A), LINK1_HORIZONTAL_MOMENT, moments_A)
        I_S = R_SA @ np.diag(moments_A) @ R_SA.T
        assert np.allclose(I_S, np.diag(np.diag(I_S)))  # signed permutation of axes
        moments_S = np.diag(I_S).copy()
        com_A = np.zeros(3) if ARMSTRONG_COM[i] is None else np.array(ARMSTRONG_COM[i])
        com_S = R_SA @ com_A + p_SA
        mass = LINK1_MASS if i == 0 else TABLE2_MASS[i]
        if i == 2:
            axial = int(np.argmin(moments_S))
            assert axial == 2 and moments_S[0] + moments_S[2] < moments_S[1]
            moments_S[axial] = LINK3_AXIAL_MOMENT_ADJUSTED
        out.append((mass, np.round(com_S, 6), moments_S))
    return out


def tool_inertial() -> tuple[float, float, float, float]:
    """(mass, z_cm, I_transverse, I_axial) of the tool about its CoM; tool frame at the flange.

    Ball: closed form. Shaft minus ball = full cylinder minus the lens C ∩ B = {r ≤ a,
    h − w(r) ≤ z ≤ h}, w = √(R² − r²), whose moments are 1-D integrals over r (quad, ~1e-15).
    """
    R, a, h = TOOL_SPHERE_RADIUS, TOOL_CYLINDER_RADIUS, TOOL_CYLINDER_LENGTH
    m_ball = POM_DENSITY * 4 / 3 * np.pi * R**3

    def w(r):
        return np.sqrt(R**2 - r**2)

    def lens(f) -> float:  # ∫∫ f(r, z) 2πr dz dr over the lens, with f's z-antiderivative
        return quad(
            lambda r: 2 * np.pi * r * (f(r, h) - f(r, h - w(r))), 0, a, epsabs=0, epsrel=1e-13
        )[0]

    v_lens = lens(lambda r, z: z)
    z1_lens = lens(lambda r, z: z**2 / 2)
    z2_lens = lens(lambda r, z: z**3 / 3)
    r2_lens = lens(lambda r, z: r**2 * z)
    v_cyl = np.pi * a**2 * h
    rho = ALUMINIUM_DENSITY
    m_shaft = rho * (v_cyl - v_lens)
    mass = m_ball + m_shaft
    z_cm = (m_ball * h + rho * (v_cyl * h / 2 - z1_lens)) / mass
    r2 = rho * (v_cyl * a**2 / 2 - r2_lens)  # ∫ r² dm over the shaft
    z2 = rho * (v_cyl * h**2 / 3 - z2_lens)  # ∫ z² dm over the shaft
    axial = 0.4 * m_ball * R**2 + r2
    transverse_origin = 0.4 * m_ball * R**2 + m_ball * h**2 + r2 / 2 + z2
    return mass, z_cm, transverse_origin - mass * z_cm**2, axial


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """SDFormat roll-pitch-yaw with R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    pitch = np.arcsin(-np.clip(R[2, 0], -1, 1))
    if abs(np.cos(pitch)) < 1e-9:
        return 0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])
    return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])


def _fmt(values) -> str:
    return " ".join(f"{0.0 if abs(v) < 1e-12 else v:.12g}" for v in values)


def _pose(X: np.ndarray) -> str:
    return _fmt(list(X[:3, 3]) + list(_rpy(X[:3, :3])))


# Cylinder axis along a base axis at q = 0 (SDF cylinders are along their z).
_ALONG = {"x": _rot_y(np.pi / 2), "y": _rot_x(-np.pi / 2), "z": np.eye(3)}

# Visuals described in frame 0 at q = 0 (the "L" pose: upper arm along +x0, shoulder offset
# along +y0, forearm up +z0). Each entry: (link index, name, shape, size, axis, centre).
_W = table1_frames(np.zeros(6))
_ELBOW = _W[1][:3, 3]
_FOREARM_XY = _W[2][:3, 3]
_WRIST = _W[3][:3, 3]
_FLANGE = _W[5][:3, 3]
VISUALS = [
    (
        0,
        "pedestal",
        "cylinder",
        (0.1, FLOOR_BELOW_SHOULDER - 0.2),
        "z",
        (0, 0, -0.2 - (FLOOR_BELOW_SHOULDER - 0.2) / 2),
    ),
    (0, "floor_plate", "box", (0.4, 0.4, 0.02), "z", (0, 0, -FLOOR_BELOW_SHOULDER + 0.01)),
    (1, "trunk", "cylinder", (0.09, 0.2), "z", (0, 0, -0.1)),
    (1, "shoulder", "cylinder", (0.09, 0.14), "y", (0, 0.0, 0)),
    (2, "upper_arm", "box", (0.50, 0.07, 0.12), "z", (0.4318 / 2, 0.105, 0)),
    (2, "elbow", "cylinder", (0.06, 0.08), "y", (_ELBOW[0], 0.105, 0)),
    (3, "forearm", "cylinder", (0.04, 0.40), "z", (_FOREARM_XY[0], _FOREARM_XY[1], 0.17)),
    (4, "wrist_housing", "cylinder", (0.035, 0.04), "z", (_WRIST[0], _WRIST[1], _WRIST[2] - 0.04)),
    (5, "wrist_bend", "cylinder", (0.03, 0.07), "y", tuple(_WRIST)),
    (6, "flange", "cylinder", (0.03, 0.02), "z", (_FLANGE[0], _FLANGE[1], _FLANGE[2] - 0.01)),
]
_COLORS = [
    "0.35 0.35 0.38 1",
    "0.85 0.85 0.8 1",
    "0.85 0.85 0.8 1",
    "0.85 0.85 0.8 1",
    "0.3 0.3 0.3 1",
    "0.3 0.3 0.3 1",
    "0.6 0.6 0.65 1",
]


def _geometry(shape: str, size) -> str:
    if shape == "cylinder":
        return f"<cylinder><radius>{size[0]:g}</radius><length>{size[1]:g}</length></cylinder>"
    if shape == "sphere":
        return f"<sphere><radius>{size[0]:g}</radius></sphere>"
    return f"<box><size>{_fmt(size)}</size></box>"


def _visuals_of(link: int) -> str:
    X_0L = np.eye(4) if link == 0 else _W[link - 1]
    lines = []
    for index, name, shape, size, axis, centre in VISUALS:
        if index != link:
            continue
        X_LV = np.linalg.inv(X_0L) @ _transform(_ALONG[axis], centre)
        lines.append(
            f'    <visual name="{name}">\n      <pose>{_pose(X_LV)}</pose>\n'
            f"      <geometry>{_geometry(shape, size)}</geometry>\n"
            f"      <material><diffuse>{_COLORS[link]}</diffuse></material>\n    </visual>"
        )
    return "\n".join(lines)


def _inertial(mass: float, com, moments, comment: str) -> str:
    ixx, iyy, izz = moments
    return (
        f"    <!-- {comment} -->\n"
        f"    <inertial>\n      <pose>{_fmt(com)} 0 0 0</pose>\n      <mass>{mass:.12g}</mass>\n"
        f"      <inertia><ixx>{ixx:.12g}</ixx><ixy>0</ixy><ixz>0</ixz><iyy>{iyy:.12g}</iyy>"
        f"<iyz>0</iyz><izz>{izz:.12g}</izz></inertia>\n    </inertial>"
    )


_INERTIA_NOTES = [
    "link 1: Izz = 0.35 about the joint-1 axis (Table 2) is Iyy here (y1 = -z0); mass 13 kg "
    "and the two horizontal moments 0.35 are free choices (Table 2: 'chosen freely'); CoM on "
    "the joint-1 axis at the shoulder. None of these enter the arm's dynamics.",
    "link 2: m, I from Table 2 (Armstrong frame 2 is parallel to DH frame 2, no remap of I). "
    "CoM: Armstrong (0.068, 0.006, -0.016) in his frame 2 (on the shoulder axis, 0.2435 from "
    "the joint-1 axis) = (-0.3638, 0.006, 0.07841) here (frame 2 sits at the elbow, 0.14909 "
    "along the shoulder axis).",
    "link 3: m from Table 2. Armstrong axes (x, y, z) = (x3, -z3, y3) here, so Table 2's "
    "(0.066, 0.0125, 0.086) become (0.066, 0.086, 0.0125); 0.066 + 0.0125 < 0.086 breaks the "
    "triangle inequality, which Drake rejects, so the smallest (axial, about the forearm z3) "
    "is raised to 0.021 (= 0.086 - 0.066 + 1e-3 margin): that moment is felt only by joint 1, "
    "whose mass-matrix entry M11 is 1.57 to 4.53 kg m^2, so it changes by at most 0.55 %; "
    "lowering 0.086 instead would change M33 (0.37 to 0.45 kg m^2) by up to 2 %. CoM: Armstrong "
    "(0, -0.070, 0.014) = (0.02032, 0.014, 0.070) here.",
    "link 4: m from Table 2; Armstrong z4 (forearm axis) = y4 here, so (1.8, 1.8, 1.3)e-3 "
    "become (1.8, 1.3, 1.8)e-3. CoM: Armstrong (0, 0, -0.019) = (0, 0.019, 0) here "
    "(19 mm from the wrist centre towards the elbow).",
    "link 5: m from Table 2; Armstrong z5 = y5 here, so (0.3, 0.3, 0.4)e-3 become "
    "(0.3, 0.4, 0.3)e-3. CoM at the wrist centre (Armstrong).",
    "link 6: m, I from Table 2 (frames parallel). CoM: Armstrong 0.032 along z6 from the wrist "
    "centre = -0.02425 here (DH frame 6 is the flange, d6 = 0.05625 out).",
]


def make_sdf() -> str:
    inertials = arm_inertials()
    m_tool, z_tool, i_transverse, i_axial = tool_inertial()
    links, joints = [], []
    links.append(
        '  <link name="link0">\n'
        "    <!-- Pedestal, frame = DH frame 0 at the shoulder (z0 up along joint 1). Welded "
        "to the world by the loader; massless because its mass never enters the dynamics. -->\n"
        "    <inertial><mass>0</mass><inertia><ixx>0</ixx><ixy>0</ixy><ixz>0</ixz><iyy>0</iyy>"
        "<iyz>0</iyz><izz>0</izz></inertia></inertial>\n"
        f"{_visuals_of(0)}\n  </link>"
    )
    for i, ((alpha, a, d), (mass, com, moments)) in enumerate(zip(TABLE1, inertials), start=1):
        links.append(
            f'  <link name="link{i}">\n'
            f"    <!-- DH frame {i} at theta = 0: Tz(d{i}) Tx(a{i}) Rx(alpha{i}) in link{i - 1}, "
            f"Table 1 (alpha = {alpha:g} deg, a = {a:g} m, d = {d:g} m). -->\n"
            f'    <pose relative_to="link{i - 1}" degrees="true">{_fmt((a, 0, d, alpha, 0, 0))}'
            "</pose>\n"
            f"{_inertial(mass, com, moments, _INERTIA_NOTES[i - 1])}\n"
            f"{_visuals_of(i)}\n  </link>"
        )
        lower, upper = np.radians(JOINT_LIMITS_DEG[i - 1])
        joints.append(
            f'  <joint name="joint{i}" type="revolute">\n'
            f"    <!-- theta{i} about z of DH frame {i - 1}; range {JOINT_LIMITS_DEG[i - 1]} "
            "deg (= kinematics.puma.JOINT_LIMITS). -->\n"
            f"    <parent>link{i - 1}</parent>\n    <child>link{i}</child>\n"
            f'    <pose relative_to="link{i - 1}"/>\n'
            "    <axis>\n      <xyz>0 0 1</xyz>\n"
            f"      <limit><lower>{lower:.12g}</lower><upper>{upper:.12g}</upper>"
            f"<effort>{ARM_EFFORT_LIMIT:g}</effort></limit>\n    </axis>\n  </joint>"
        )
    tool = f"""  <link name="tool">
    <!-- Massage tool: cylinder h = {TOOL_CYLINDER_LENGTH:g} m, r = {TOOL_CYLINDER_RADIUS:g} m
         from the flange along +z, ball r = {TOOL_SPHERE_RADIUS:g} m centred on its far end face.
         Frame = flange frame shifted by tool_joint along z. Mass and inertia: aluminium shaft
         (2700 kg/m^3) outside a solid POM ball (1410 kg/m^3), integrated by
         make_puma560_sdf.tool_inertial: m = {m_tool:.4f} kg (0.159 kg ball). No collision
         geometry here: the contact module registers the ball with its contact properties in
         code. -->
    <pose relative_to="link6"/>
{
        _inertial(
            m_tool,
            (0, 0, z_tool),
            (i_transverse, i_transverse, i_axial),
            "tool inertia about its CoM on the tool axis",
        )
    }
    <visual name="tool_cylinder">
      <pose>0 0 {TOOL_CYLINDER_LENGTH / 2:g} 0 0 0</pose>
      <geometry>{_geometry("cylinder", (TOOL_CYLINDER_RADIUS, TOOL_CYLINDER_LENGTH))}</geometry>
      <material><diffuse>0.75 0.75 0.78 1</diffuse></material>
    </visual>
    <visual name="tool_sphere">
      <pose>0 0 {TOOL_CYLINDER_LENGTH:g} 0 0 0</pose>
      <geometry>{_geometry("sphere", (TOOL_SPHERE_RADIUS,))}</geometry>
      <material><diffuse>0.95 0.95 0.9 1</diffuse></material>
    </visual>
  </link>
  <joint name="tool_joint" type="prismatic">
    <!-- The "fictitious 7th joint" of 1.2.7: translation d7 along the flange z axis, stroke
         +-{TOOL_STROKE:g} m; effort limit {TOOL_EFFORT_LIMIT:g} N, far above massage forces. -->
    <parent>link6</parent>
    <child>tool</child>
    <pose relative_to="link6"/>
    <axis>
      <xyz>0 0 1</xyz>
      <limit><lower>{-TOOL_STROKE:g}</lower><upper>{TOOL_STROKE:g}</upper>
        <effort>{TOOL_EFFORT_LIMIT:g}</effort></limit>
    </axis>
  </joint>
  <frame name="tool_sphere_center" attached_to="tool">
    <pose relative_to="tool">0 0 {TOOL_CYLINDER_LENGTH:g} 0 0 0</pose>
  </frame>
  <frame name="tool_tip" attached_to="tool">
    <pose relative_to="tool">0 0 {TOOL_TIP_OFFSET:g} 0 0 0</pose>
  </frame>"""
    header = f"""<?xml version="1.0"?>
<!-- GENERATED by make_puma560_sdf.py (edit that, then rerun it). PUMA 560 (PM-01) with the
     massage tool, dissertation chapter 1. Link i's frame = DH frame i of Table 1 (standard DH,
     A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)); joint i turns about z of DH frame i-1 and
     its variable is theta_i itself, so q = 0 is the "L" pose. The model frame is link0 = DH
     frame 0 at the shoulder; the pedestal visual reaches the floor {FLOOR_BELOW_SHOULDER:g} m
     below.
     Masses / inertias: Table 2 (Armstrong, Khatib & Burdick 1986); CoMs: Armstrong et al. 1986
     (their modified-DH frames, mapped into Table 1's frames with joint angles equal: see each
     link's note). Inertias are about the CoM along the link-frame axes. Arm effort limits are
     {ARM_EFFORT_LIMIT:g} N m so that Drake's PD actuators never clip the unsaturated drive of
     eq. (8). -->
<sdf version="1.9">
<model name="puma560">
"""
    actuators = ""  # Drake creates a JointActuator for every joint with a nonzero effort limit.
    body = "\n".join(links) + "\n" + "\n".join(joints) + "\n" + tool + actuators
    return header + body + "\n</model>\n</sdf>\n"


if __name__ == "__main__":
    path = Path(__file__).with_name("puma560.sdf")
    path.write_text(make_sdf())
    print(f"wrote {path}")
