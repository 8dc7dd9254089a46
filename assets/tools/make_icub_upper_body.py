#!/usr/bin/env python3
"""Generates assets/robots/icub_upper_body/: a 17-DOF iCub upper body (URDF + meshes).

Torso (3) + right arm (7) + left arm (7) on a fixed root (the waist,
`root_link`); head, neck and legs are rigid.  The kinematic and inertial
numbers are facts of the iCub v2.5 description (the public iCub model,
CC BY-SA 4.0; see README.md): joint origins and axes, link masses, centres of
mass and inertias.  What the script adds on its own:

* every moving link is one rigid body: the links the public description
  fixes to it (the upper arm's force/torque-sensor link, the neck and head
  with the neck joints at 0) are merged into it, the composite mass, centre
  of mass and inertia tensor (parallel-axis theorem) written in the link's
  own axes (no rotated inertial frames);
* axes are unit length;
* collision and visual geometry: closed cylinders, boxes and spheres sized to
  the links, written as binary STL in the link's frame;
* position limits (docs/PAPER.md section 6.1) and torque limits (an
  assumption, README.md).

Run from anywhere:

    python3 assets/tools/make_icub_upper_body.py

Output is deterministic (byte-identical on every run).
"""
import math
import pathlib
import struct
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from make_kuka_lwr4 import binary_stl, fmt  # noqa: E402  (STL writer, shortest round-trip number text)

OUT = pathlib.Path(__file__).resolve().parent.parent / "robots" / "icub_upper_body"

# Fixed base `root_link` (the waist; x backward, y to the robot's right, z up):
# mass [kg], centre of mass (3) [m], inertia about it (ixx ixy ixz iyy iyz izz) [kg m^2].
# Numbers of iCub v2.5 (root_link), inertia rotated into the link's axes.
BASE = (5.09143, 0.0248821, 0.000103947, -0.0440806, 0.0249124, -1.55458e-05, 0.00170968, 0.0139679, 5.93488e-06, 0.0202112)
# One row per actuated joint, in the order the URDF lists them:
# (joint, child link, parent link, origin xyz [m], origin rpy [rad] (in the
#  parent link's frame), unit axis (in the child's frame), composite mass
#  [kg], its centre of mass [m] and inertia about it (ixx ixy ixz iyy iyz izz)
#  [kg m^2], both in the child's frame).  Source: iCub v2.5; the merged links
#  of the public description are named after each row.
JOINTS = [
    ('torso_pitch', 'torso_1', 'root_link', (0.0, 0.0270463, 0.0), (1.57079632679, 0.0, -1.57079632679), (1.0, 0.0, 0.0), 0.67144, (0.0270921359, 0.02914798, -0.0004398), (0.00040911, -1.04522e-06, -1.02516e-06, 0.000384141, 6.50708e-06, 0.000299445)),  # torso_1
    ('torso_roll', 'torso_2', 'torso_1', (0.0270462998093, 0.032, -0.0573446), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 0.425685, (-0.000113507809265, 0.0361525, 0.0570963), (0.000829234, 2.37006e-08, 9.25231e-08, 0.000436517, -1.74814e-07, 0.000604802)),  # torso_2
    ('torso_yaw', 'chest', 'torso_2', (0.0, 0.05, 0.0628421), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 9.44779, (6.01897570427e-05, 0.109172382992, -0.0384357778657), (0.106414005811, 0.000207839890695, 0.000299615773137, 0.0536125556182, -0.0127012139136, 0.0843074147579)),  # chest + neck_1 + neck_2 + head
    ('r_shoulder_pitch', 'r_shoulder_1', 'chest', (-0.120015999809, 0.0928, 0.0079693), (0.0, -0.523598883792, 3.14159265359), (-0.965925775374, 0.0, 0.258819235119), 0.114862, (-0.0122656014133, 3.2e-05, -0.00321064290449), (2.24541e-05, -1.65173e-08, -3.55626e-06, 2.29582e-05, -6.13337e-08, 1.00116e-05)),  # r_shoulder_1
    ('r_shoulder_roll', 'r_shoulder_2', 'r_shoulder_1', (-0.00758046573227, 0.0, 0.0142102463639), (-0.270597611583, -0.252680154648, -1.50155680035), (-0.258818959594, 0.0, -0.965925849201), 0.238162, (-0.0214141709438, 0.000271725272551, -0.0194402344535), (0.000158626, -1.12091e-07, 1.02574e-05, 0.000206526, 1.19785e-06, 0.000104956)),  # r_shoulder_2
    ('r_shoulder_yaw', 'r_shoulder_3', 'r_shoulder_2', (-0.0253460713232, 2.32750427306e-07, -0.00538764806457), (-0.252689546175, 0.0085186183214, 0.067039889142), (0.965925843882, 0.0, -0.258818979447), 1.104234, (-0.0632158328557, 8.2744412869e-05, 0.02561368217), (0.000715257799036, 3.29446878123e-06, 0.000249446646967, 0.00163688875633, 8.78260935562e-07, 0.00145834153045)),  # r_shoulder_3 + r_upper_arm
    ('r_elbow', 'r_elbow_1', 'r_shoulder_3', (-0.127456584153, -0.0224999, 0.0496810219315), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.267903, (-0.00673912932843, 0.0188019, -0.00465769236154), (8.13344e-05, 7.36974e-06, -1.04536e-05, 5.86947e-05, 3.92498e-06, 9.68353e-05)),  # r_elbow_1
    ('r_wrist_prosup', 'r_forearm', 'r_elbow_1', (-0.0384624299027, 0.0224999, -0.00522316819403), (0.0, 0.0, 0.0), (0.965925843882, 0.0, -0.258818979447), 0.6347, (-0.0404391133886, -0.000328, 0.00532733448387), (0.000370044, -1.65419e-06, 0.00010538, 0.000672279, 1.1456e-06, 0.000553637)),  # r_forearm
    ('r_wrist_pitch', 'r_wrist_1', 'r_forearm', (-0.103505208873, 7.00000000002e-06, 0.0251977029936), (0.0, 0.0, 0.0), (0.258818979447, 0.0, 0.965925843882), 0.0362615, (0.000986101955547, -0.001176, 0.00410132736724), (5.57722e-06, -3.10462e-08, -9.44554e-07, 5.29845e-06, -1.59685e-07, 1.87724e-06)),  # r_wrist_1
    ('r_wrist_yaw', 'r_hand', 'r_wrist_1', (0.000634106499644, -0.0194999, 0.00236651831751), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 0.248289, (-0.064668163717, 0.0056002, 0.0226812940918), (0.000162381, -2.3536e-06, 3.61526e-05, 0.00043138, 2.07146e-05, 0.00030575)),  # r_hand
    ('l_shoulder_pitch', 'l_shoulder_1', 'chest', (0.120016000191, 0.0928, 0.0079693), (0.0, 0.0, 0.0), (0.965925849201, 0.0, 0.258818959594), 0.114882, (-0.008985, -3.3e-05, -0.0088998), (2.24676e-05, -1.77064e-08, 3.55951e-06, 2.29712e-05, 6.57597e-08, 1.00139e-05)),  # l_shoulder_1
    ('l_shoulder_roll', 'l_shoulder_2', 'l_shoulder_1', (-0.013671, 0.0, 0.0085204), (0.270597317916, 0.252680177542, -1.50155688559), (-0.258818959594, 0.0, 0.965925849201), 0.238162, (0.0214745951272, 0.000268957899687, -0.0194107361535), (0.000159621, 1.19701e-07, -1.29687e-05, 0.000222574, 1.20112e-06, 0.000120056)),  # l_shoulder_2
    ('l_shoulder_yaw', 'l_shoulder_3', 'l_shoulder_2', (0.0253143468312, 1.11636438205e-07, -0.00540061656265), (-0.252689546175, -0.0085186183214, -0.067039889142), (0.965925843882, 0.0, 0.258818979447), 1.105929, (0.0633194023772, 0.000122430039361, 0.025613972547), (0.000715590512711, -3.60194355486e-06, -0.000249646486134, 0.00164141586116, 2.42204533298e-06, 0.00146226773135)),  # l_shoulder_3 + l_upper_arm
    ('l_elbow', 'l_elbow_1', 'l_shoulder_3', (0.127489425631, -0.0339999, 0.0496898217768), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 0.267903, (0.00673912932843, 0.0303019, -0.00465769236154), (8.13352e-05, -7.37159e-06, 1.04505e-05, 5.86823e-05, 3.9319e-06, 9.68469e-05)),  # l_elbow_1
    ('l_wrist_prosup', 'l_forearm', 'l_elbow_1', (0.0384624299027, 0.0339999, -0.00522316819403), (0.0, 0.0, 0.0), (0.965925843882, 0.0, 0.258818979447), 0.636185, (0.0404511828823, -0.000686, 0.00532363214379), (0.000371447, 4.34562e-06, -0.000105871, 0.000674229, 4.05222e-06, 0.000557115)),  # l_forearm
    ('l_wrist_pitch', 'l_wrist_1', 'l_forearm', (0.103427563179, 7.00000000002e-06, 0.0254874807467), (0.0, 0.0, 0.0), (0.258818979447, 0.0, -0.965925843882), 0.0362152, (-0.000981313804428, -0.001178, 0.00408345773913), (5.56774e-06, 3.08362e-08, 9.42153e-07, 5.28838e-06, -1.58924e-07, 1.87579e-06)),  # l_wrist_1
    ('l_wrist_yaw', 'l_hand', 'l_wrist_1', (-0.000634106499644, -0.0194999, 0.00236651831751), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.247806, (0.0647680204057, 0.0056304, 0.0226602208449), (0.000162491, 2.96453e-06, -3.68906e-05, 0.000430657, 2.06885e-05, 0.000304729)),  # l_hand
]
# Massless frames for tasks and check points: (name, link, xyz [m], rpy [rad]).
# r_hand_dh_frame / l_hand_dh_frame: the palm frames (iCub v2.5); head: the
# head link's frame with the neck at 0; r_upper_arm / l_upper_arm: the frames
# of the merged upper-arm links.
FRAMES = [
    ('r_hand_dh_frame', 'r_hand', (-0.0576542978428, -0.0055568, 0.0136938323083), (-1.57079632679, -0.261799319827, 3.14159265359)),
    ('l_hand_dh_frame', 'l_hand', (0.0576542978428, -0.0055568, 0.0136938323083), (-1.57079632679, -0.261799319827, 0.0)),
    ('head', 'chest', (0.0, 0.159953, 0.0053118), (0.0, 0.0, 0.0)),
    ('r_upper_arm', 'r_shoulder_3', (-0.0508973017665, 0.0, 0.0291670296206), (0.0, -1.30899700697, 0.0)),
    ('l_upper_arm', 'l_shoulder_3', (0.0509301432452, 0.0, 0.0291758294659), (0.0, -1.30899700697, 3.14159265359)),
]

# Position limits [deg] (docs/PAPER.md section 6.1), per joint without the side prefix.
LIMITS_DEG = {
    "torso_pitch": (-20, 70), "torso_roll": (-30, 30), "torso_yaw": (-50, 50),
    "shoulder_pitch": (-95.5, 10), "shoulder_roll": (0, 160.8), "shoulder_yaw": (-37, 80),
    "elbow": (15, 106), "wrist_prosup": (-60, 60), "wrist_pitch": (-80, 25), "wrist_yaw": (-20, 25),
}
# Torque limits [N m]: ASSUMPTION (the public model publishes none): the values
# of the paper authors' own iCub model (docs/PAPER.md section 6.1).
EFFORT_NM = {
    "torso_pitch": 36, "torso_roll": 80, "torso_yaw": 80,
    "shoulder_pitch": 84, "shoulder_roll": 84, "shoulder_yaw": 34,
    "elbow": 20, "wrist_prosup": 0.45, "wrist_pitch": 0.65, "wrist_yaw": 0.65,
}
# Velocity limit [rad/s]: ASSUMPTION, the same for every joint (not used by
# the shipped scenarios, which constrain positions and torques only).
VELOCITY_RADPS = 10.0

# Collision/visual primitives, in the frame of the link they belong to:
# ("cyl", from point, to point, radius) | ("box", centre, half extents) |
# ("sphere", centre, radius).  A point is (x, y, z) or the name of a frame
# whose origin (in this link's frame) it takes: a child joint or a FRAMES row.
SHAPES = {
    # root_link: pelvis, and the two legs down to the soles (standing, rigid).
    "root_link": [("box", (-0.01, 0.0, -0.05), (0.06, 0.09, 0.07)),
                  ("cyl", (0.007, 0.07, -0.12), (0.007, 0.07, -0.62), 0.045),
                  ("cyl", (0.007, -0.07, -0.12), (0.007, -0.07, -0.62), 0.045)],
    # chest frame: x to the robot's left, y up, z forward.
    "chest": [("box", (0.0, 0.06, -0.005), (0.085, 0.08, 0.065)),
              ("sphere", (0.0, 0.225, 0.01), 0.075)],  # head (merged into the chest)
    # The short bodies between two joints (torso_1, *_shoulder_2, *_elbow_1,
    # *_wrist_1) span their own joint origin to their child joint's, with
    # the radius of the part they sit in: the waist, the upper arm, between
    # upper arm and forearm, the hand.
    "torso_1": [("cyl", (0.0, 0.0, 0.0), "torso_roll", 0.04)],
    "torso_2": [("cyl", (0.0, 0.0, 0.0), "torso_yaw", 0.06)],
    "r_shoulder_1": [("sphere", (0.0, 0.0, 0.0), 0.035)],
    "r_shoulder_2": [("cyl", (0.0, 0.0, 0.0), "r_shoulder_yaw", 0.03)],
    "r_shoulder_3": [("cyl", (0.0, 0.0, 0.0), "r_elbow", 0.03)],
    "r_elbow_1": [("cyl", (0.0, 0.0, 0.0), "r_wrist_prosup", 0.028)],
    "r_forearm": [("cyl", (0.0, 0.0, 0.0), "r_wrist_pitch", 0.026)],
    "r_wrist_1": [("cyl", (0.0, 0.0, 0.0), "r_wrist_yaw", 0.022)],
    "r_hand": [("cyl", (0.0, 0.0, 0.0), "r_hand_dh_frame", 0.022),
               ("box", "r_hand_dh_frame", (0.012, 0.012, 0.012))],
    "l_shoulder_1": [("sphere", (0.0, 0.0, 0.0), 0.035)],
    "l_shoulder_2": [("cyl", (0.0, 0.0, 0.0), "l_shoulder_yaw", 0.03)],
    "l_shoulder_3": [("cyl", (0.0, 0.0, 0.0), "l_elbow", 0.03)],
    "l_elbow_1": [("cyl", (0.0, 0.0, 0.0), "l_wrist_prosup", 0.028)],
    "l_forearm": [("cyl", (0.0, 0.0, 0.0), "l_wrist_pitch", 0.026)],
    "l_wrist_1": [("cyl", (0.0, 0.0, 0.0), "l_wrist_yaw", 0.022)],
    "l_hand": [("cyl", (0.0, 0.0, 0.0), "l_hand_dh_frame", 0.022),
               ("box", "l_hand_dh_frame", (0.012, 0.012, 0.012))],
}
SIDES = 20


def point(link, p, joints=None, frames=None):
    """A literal point, or the origin of a child joint / frame of `link` (in
    `joints` and `frames`, by default this body's)."""
    if not isinstance(p, str):
        return p
    for joint, _child, parent, xyz, *_ in JOINTS if joints is None else joints:
        if joint == p and parent == link:
            return xyz
    for name, parent, xyz, _rpy in FRAMES if frames is None else frames:
        if name == p and parent == link:
            return xyz
    raise KeyError(f"{p} is not a child joint or frame of {link}")


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]


def cylinder(p0, p1, radius):
    """Triangles of a closed SIDES-gon prism from p0 to p1."""
    w = unit(sub(p1, p0))
    u = unit(cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0]))
    v = cross(w, u)
    ring = []
    for k in range(SIDES):
        c, s = math.cos(2 * math.pi * k / SIDES), math.sin(2 * math.pi * k / SIDES)
        ring.append([radius * (c * u[i] + s * v[i]) for i in range(3)])
    bottom = [[p0[i] + r[i] for i in range(3)] for r in ring]
    top = [[p1[i] + r[i] for i in range(3)] for r in ring]
    tris = []
    for k in range(SIDES):
        n = (k + 1) % SIDES
        tris += [(list(p0), bottom[n], bottom[k]), (list(p1), top[k], top[n]),
                 (bottom[k], bottom[n], top[n]), (bottom[k], top[n], top[k])]
    return tris


def box(c, h):
    corners = [[c[0] + sx * h[0], c[1] + sy * h[1], c[2] + sz * h[2]]
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = []
    for a, b, cc, d in faces:
        tris += [(corners[a], corners[b], corners[cc]), (corners[a], corners[cc], corners[d])]
    return tris


def sphere(c, radius, rings=8, sectors=12):
    def at(i, j):
        th, ph = math.pi * i / rings, 2 * math.pi * j / sectors
        return [c[0] + radius * math.sin(th) * math.cos(ph), c[1] + radius * math.sin(th) * math.sin(ph),
                c[2] + radius * math.cos(th)]
    tris = []
    for i in range(rings):
        for j in range(sectors):
            a, b, cc, d = at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)
            if i > 0:
                tris.append((a, b, d))
            if i < rings - 1:
                tris.append((b, cc, d))
    return tris


def stl(triangles):
    return binary_stl(triangles, b"safeprio generated primitive")


def shape_triangles(link, shape, at=point):
    """The triangles of one primitive of `link`; `at(link, p)` resolves its points."""
    if shape[0] == "cyl":
        return cylinder(at(link, shape[1]), at(link, shape[2]), shape[3])
    if shape[0] == "box":
        return box(at(link, shape[1]), shape[2])
    return sphere(at(link, shape[1]), shape[2])


def v3(x):
    return " ".join(fmt(c) for c in x)


def inertial(mass, com, inertia):
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return ['    <inertial>',
            f'      <origin xyz="{v3(com)}" rpy="0 0 0"/>',
            f'      <mass value="{fmt(mass)}"/>',
            f'      <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" iyy="{fmt(iyy)}" '
            f'iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>',
            '    </inertial>']


def geometry(link, shapes=None, at=point, out=OUT):
    """One mesh per primitive (each its own convex hull), as visual and collision,
    written to out/meshes."""
    lines = []
    for i, shape in enumerate((SHAPES if shapes is None else shapes).get(link, [])):
        name = f"{link}_{i}.stl"
        (out / "meshes" / name).write_bytes(stl(shape_triangles(link, shape, at)))
        lines += [f'    <visual><geometry><mesh filename="meshes/{name}"/></geometry></visual>',
                  f'    <collision><geometry><mesh filename="meshes/{name}"/></geometry></collision>']
    return lines


def revolute_lines(joint, child, parent, xyz, rpy, axis, mass, com, inertia, limits, effort, velocity, geometry_lines):
    """A revolute joint and its child link (inertial and geometry)."""
    lower, upper = limits
    return [f'  <joint name="{joint}" type="revolute">',
            f'    <parent link="{parent}"/><child link="{child}"/>',
            f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>',
            f'    <axis xyz="{v3(unit(axis))}"/>',
            f'    <limit lower="{fmt(lower)}" upper="{fmt(upper)}" velocity="{fmt(velocity)}" '
            f'effort="{fmt(effort)}"/>',
            '  </joint>',
            f'  <link name="{child}">'] + inertial(mass, com, inertia) + geometry_lines + ['  </link>']


def arm_and_torso_lines(geometry_of):
    """The upper body's revolute joints with the paper's limits, each with its link."""
    lines = []
    for row in JOINTS:
        joint = row[0]
        key = joint[2:] if joint[:2] in ("r_", "l_") else joint
        limits = tuple(math.radians(x) for x in LIMITS_DEG[key])
        lines += revolute_lines(*row, limits, EFFORT_NM[key], VELOCITY_RADPS, geometry_of(row[1]))
    return lines


def frame_lines(frames):
    """Fixed frames: a massless link on a fixed joint each."""
    lines = []
    for name, parent, xyz, rpy in frames:
        lines += [f'  <joint name="{name}_joint" type="fixed">',
                  f'    <parent link="{parent}"/><child link="{name}"/>',
                  f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>',
                  '  </joint>',
                  f'  <link name="{name}"/>']
    return lines


def main():
    (OUT / "meshes").mkdir(parents=True, exist_ok=True)
    for old in (OUT / "meshes").glob("*.stl"):
        old.unlink()
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by assets/tools/make_icub_upper_body.py; sources in README.md. Do not edit. -->",
             '<robot name="icub_upper_body">',
             '  <link name="root_link">'] + inertial(BASE[0], BASE[1:4], BASE[4:]) + geometry("root_link") + \
            ['  </link>']
    lines += arm_and_torso_lines(geometry) + frame_lines(FRAMES)
    lines += ['</robot>', '']
    (OUT / "icub_upper_body.urdf").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
