#!/usr/bin/env python3
"""Writes models/human.urdf: a 15-joint 3D human for gait optimisation, rooted at the pelvis.

    python3 models/make_human.py > models/human.urdf

Bodies: pelvis; trunk (head and both arms lumped in, arms hanging); thighs; shanks; feet.
Joints: 3-DoF lumbar and hips, knees, 2-DoF ankles (15 in all). Each 3-DoF joint is a chain of
revolute joints through massless links, flexion-adduction-rotation (the ISB joint coordinate
order). The standing pose is q = 0. Frames follow ROS REP-103: x forward, y left, z up.
Sole frames `left_sole` and `right_sole` lie on the ground under the ankle joint centres,
axes as the world's when standing: a gait stands the model on one of them with
`gait_model!("models/human.urdf", root = "left_sole")`.

Signs are the clinical ones, positive for: flexion of hip, knee and lumbar spine; dorsiflexion
of the ankle; adduction and internal rotation of the hip; inversion of the ankle; lumbar
bending to the right; lumbar rotation to the left.

Sources
- Segment masses, lengths, centres of mass and radii of gyration: P. de Leva, "Adjustments to
  Zatsiorsky-Seluyanov's segment inertia parameters", J. Biomech. 29(9):1223-1230, 1996,
  Table 4 (males: stature 1.741 m, mass 73.0 kg). Masses are scaled to the paper's 75 kg,
  lengths and radii by 1.75 / 1.741 (stature 1.75 m). Radii: "sagittal" about the
  anteroposterior axis (x), "transverse" about the mediolateral axis (y), "longitudinal"
  about the segment's long axis (z; x for the foot).
- Ankle height (0.039 stature) and foot width (0.055 stature): the Drillis-Contini segment
  proportions, as tabulated in D. A. Winter, "Biomechanics and Motor Control of Human
  Movement", 4th ed., Wiley 2009, Fig. 4.1.
- Hip joint centres: 36 % of the inter-ASIS width lateral of the mid-line (A. L. Bell,
  D. R. Pedersen, R. A. Brand, J. Biomech. 23(6):617-621, 1990), with an inter-ASIS width
  of 0.25 m (assumed, a typical adult male value).
- Joint ranges: American Academy of Orthopaedic Surgeons, "Joint Motion: Method of Measuring
  and Recording", 1965 (as tabulated in D. P. Greene and S. L. Heckman, "The Clinical
  Measurement of Joint Motion", AAOS 1994).
- Joint torque capacities (`effort`): round numbers at the scale of the peak isometric torques
  of young adult men, the stronger direction of each axis: 250 N m for hip and knee
  flexion-extension, 200 N m for the ankle's, the order of the values measured by
  D. E. Anderson, M. L. Madigan and M. A. Nussbaum, J. Biomech. 40(14):3105-3113, 2007. The
  frontal, transverse and lumbar values (150, 80, 50 and 250 N m) are our estimates of the same
  scale, not measurements. They bound |tau| in a gait specification (the paper's actuation
  capacities).
- Joint speeds (`velocity`): 20 rad/s for every joint, above the peak angular velocities of
  sprinting, so that walking never meets it.

Assumptions (not in the sources): the ankle joint lies above 25 % of the foot length from the
heel; the foot's centre of mass is half the ankle height above the sole; the shoulder joint
centres are 0.05 m below cervicale and 0.17 m either side of the mid-line. de Leva's segment
lengths leave out the neck, so the model's vertex stands below the stated stature (the URDF's
header comment gives its heights).
"""
import math

STATURE, MASS = 1.75, 75.0
SCALE = STATURE / 1.741
DEG = math.pi / 180.0

# de Leva (1996), Table 4, males: length (mm), mass (%), CM (% of length from the first
# endpoint), radii of gyration (% of length): sagittal, transverse, longitudinal.
DE_LEVA = {
    "head": (203.3, 6.94, 59.76, 36.2, 37.6, 31.2),          # vertex -> cervicale
    "upper_trunk": (170.7, 15.96, 29.99, 71.6, 45.4, 65.9),  # cervicale -> xiphoid
    "mid_trunk": (215.5, 16.33, 45.02, 48.2, 38.3, 46.8),    # xiphoid -> omphalion
    "lower_trunk": (145.7, 11.17, 61.15, 61.5, 55.1, 58.7),  # omphalion -> mid-hip
    "upper_arm": (281.7, 2.71, 57.72, 28.5, 26.9, 15.8),     # shoulder -> elbow
    "forearm": (268.9, 1.62, 45.74, 27.6, 26.5, 12.1),       # elbow -> wrist
    "hand": (86.2, 0.61, 79.00, 62.8, 51.3, 40.1),           # wrist -> 3rd metacarpale
    "thigh": (422.2, 14.16, 40.95, 32.9, 32.9, 14.9),        # hip -> knee
    "shank": (434.0, 4.33, 44.59, 25.5, 24.9, 10.3),         # knee -> lateral malleolus
    "foot": (258.1, 1.37, 44.15, 25.7, 24.5, 12.4),          # heel -> toe tip
}


def segment(name):
    """Length (m), mass (kg), CM fraction, and the principal moments (kg m^2) about x, y, z."""
    length, pct, cm, r_sag, r_tr, r_lo = DE_LEVA[name]
    length *= SCALE / 1000.0
    m = MASS * pct / 100.0
    moments = [m * (r * length / 100.0) ** 2 for r in (r_sag, r_tr, r_lo)]
    return length, m, cm / 100.0, moments


def lump(parts):
    """Mass, CM and inertia about the CM of point-placed parts [(mass, cm_xyz, diag_moments)]."""
    m = sum(p[0] for p in parts)
    c = [sum(p[0] * p[1][k] for p in parts) / m for k in range(3)]
    inertia = [[0.0] * 3 for _ in range(3)]
    for mass, pos, diag in parts:
        d = [pos[k] - c[k] for k in range(3)]
        dd = sum(x * x for x in d)
        for a in range(3):
            inertia[a][a] += diag[a]
            for b in range(3):
                inertia[a][b] += mass * ((dd if a == b else 0.0) - d[a] * d[b])
    return m, c, inertia


links, joints = [], []


def f(x):
    return f"{x:.6g}"


def link(name, mass=None, com=(0, 0, 0), inertia=None):
    if mass is None:
        links.append(f'  <link name="{name}"/>')
        return
    i = inertia
    links.append(
        f'  <link name="{name}">\n    <inertial>\n'
        f'      <origin xyz="{f(com[0])} {f(com[1])} {f(com[2])}" rpy="0 0 0"/>\n'
        f'      <mass value="{f(mass)}"/>\n'
        f'      <inertia ixx="{f(i[0][0])}" ixy="{f(i[0][1])}" ixz="{f(i[0][2])}" '
        f'iyy="{f(i[1][1])}" iyz="{f(i[1][2])}" izz="{f(i[2][2])}"/>\n'
        f'    </inertial>\n  </link>')


def joint(name, parent, child, xyz=(0, 0, 0), axis=None, limit=None, effort=None):
    kind = "fixed" if axis is None else "revolute"
    text = (f'  <joint name="{name}" type="{kind}">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{f(xyz[0])} {f(xyz[1])} {f(xyz[2])}" rpy="0 0 0"/>\n')
    if axis is not None:
        lo, hi = limit
        text += (f'    <axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>\n'
                 f'    <limit lower="{f(lo * DEG)}" upper="{f(hi * DEG)}" effort="{effort}" '
                 f'velocity="20"/>\n')
    joints.append(text + "  </joint>")


def diag(m):
    return [[m[0], 0, 0], [0, m[1], 0], [0, 0, m[2]]]


# Pelvis (de Leva's lower trunk), frame at the mid-hip point; omphalion above it.
l_low, m_low, c_low, i_low = segment("lower_trunk")
link("pelvis", m_low, (0, 0, l_low * (1 - c_low)), diag(i_low))

# Trunk: mid and upper trunk, head and both hanging arms, frame at the lumbar joint (omphalion).
l_mid, m_mid, c_mid, i_mid = segment("mid_trunk")
l_up, m_up, c_up, i_up = segment("upper_trunk")
l_head, m_head, c_head, i_head = segment("head")
parts = [
    (m_mid, (0, 0, l_mid * (1 - c_mid)), i_mid),
    (m_up, (0, 0, l_mid + l_up * (1 - c_up)), i_up),
    (m_head, (0, 0, l_mid + l_up + l_head * (1 - c_head)), i_head),
]
shoulder_z = l_mid + l_up - 0.05
for side in (1, -1):
    z = shoulder_z
    for name in ("upper_arm", "forearm", "hand"):
        length, m, c, moments = segment(name)
        parts.append((m, (0, 0.17 * side, z - c * length), moments))
        z -= length
m_trunk, c_trunk, i_trunk = lump(parts)
link("lumbar_flexion_link")
link("lumbar_bending_link")
link("trunk", m_trunk, c_trunk, i_trunk)
joint("lumbar_flexion", "pelvis", "lumbar_flexion_link", (0, 0, l_low), (0, 1, 0), (-25, 80), 250)
joint("lumbar_bending", "lumbar_flexion_link", "lumbar_bending_link", axis=(1, 0, 0),
      limit=(-35, 35), effort=150)
joint("lumbar_rotation", "lumbar_bending_link", "trunk", axis=(0, 0, 1), limit=(-45, 45),
      effort=80)

l_thigh, m_thigh, c_thigh, i_thigh = segment("thigh")
l_shank, m_shank, c_shank, i_shank = segment("shank")
l_foot, m_foot, c_foot, i_foot = segment("foot")
ankle_height = 0.039 * STATURE
heel = 0.25 * l_foot
hip_y = 0.36 * 0.25
# The foot's long axis is x: de Leva's longitudinal radius about x, sagittal about z.
i_foot_xyz = [i_foot[2], i_foot[1], i_foot[0]]
for side, s in (("left", 1), ("right", -1)):
    p = f"{side}_"
    link(p + "hip_flexion_link")
    link(p + "hip_adduction_link")
    link(p + "thigh", m_thigh, (0, 0, -c_thigh * l_thigh), diag(i_thigh))
    link(p + "shank", m_shank, (0, 0, -c_shank * l_shank), diag(i_shank))
    link(p + "ankle_link")
    link(p + "foot", m_foot, (-heel + c_foot * l_foot, 0, -ankle_height / 2), diag(i_foot_xyz))
    link(p + "sole")
    # Mirror images: adduction and internal rotation turn the other way on the right.
    joint(p + "hip_flexion", "pelvis", p + "hip_flexion_link", (0, s * hip_y, 0), (0, -1, 0),
          (-30, 120), 250)
    joint(p + "hip_adduction", p + "hip_flexion_link", p + "hip_adduction_link",
          axis=(-s, 0, 0), limit=(-45, 30), effort=150)
    joint(p + "hip_rotation", p + "hip_adduction_link", p + "thigh", axis=(0, 0, -s),
          limit=(-45, 45), effort=80)
    joint(p + "knee", p + "thigh", p + "shank", (0, 0, -l_thigh), (0, 1, 0), (0, 135), 250)
    joint(p + "ankle_dorsiflexion", p + "shank", p + "ankle_link", (0, 0, -l_shank),
          (0, -1, 0), (-50, 20), 200)
    joint(p + "ankle_inversion", p + "ankle_link", p + "foot", axis=(-s, 0, 0),
          limit=(-15, 35), effort=50)
    joint(p + "sole_joint", p + "foot", p + "sole", (0, 0, -ankle_height))

hip_height = ankle_height + l_shank + l_thigh
vertex = hip_height + l_low + l_mid + l_up + l_head
print('<?xml version="1.0"?>')
print(f"<!-- Written by models/make_human.py (sources there): {MASS:g} kg, segment lengths for "
      f"a {STATURE:g} m stature; standing hip joint centres {hip_height:.3f} m, vertex "
      f"{vertex:.3f} m above the soles. Foot {l_foot:.4f} m long ({heel:.4f} m behind the "
      f"ankle), {0.055 * STATURE:.4f} m wide. -->")
print('<robot name="human">')
print("\n".join(links))
print("\n".join(joints))
print("</robot>")
