#!/usr/bin/env python3
"""Generates assets/robots/icub/: the whole-body iCub (29 DOF, URDF + meshes).

The 17-DOF upper body of make_icub_upper_body.py (torso, both arms; neck and
head rigid with the chest) plus both legs: hip pitch, roll and yaw, knee,
ankle pitch and roll per leg.  The root link is the iCub's `root_link` (the
waist: x backward, y to the robot's right, z up); whether it is fixed or free
is the scenario's choice, not the file's.

The leg numbers are facts of the iCub v2.5 description (the public iCub
model, CC BY-SA 4.0; see README.md), treated as for the upper body:

* every moving link is one rigid body: the links the public description fixes
  to it (the hip's third link and the leg force/torque-sensor link into the
  hip-roll body; the foot, its sensor link and the sole into the ankle-roll
  body) are merged into it: composite mass, mass-weighted centre and inertia
  (parallel-axis theorem), written in the link's own axes;
* where a fixed link stands between two joints, the fixed transforms are
  composed into one joint origin;
* axes are unit length, round-off dust (< 1e-15) written as 0;
* position, torque and velocity limits of the leg joints are the public
  description's own (it publishes them for the legs, unlike for the arms).

What the script adds on its own: collision and visual geometry, closed boxes,
cylinders and spheres sized to the links (README.md), among them a flat sole
plate under each foot.

Run from anywhere:

    python3 assets/tools/make_icub.py

Output is deterministic (byte-identical on every run).
"""
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import make_icub_upper_body as upper  # noqa: E402  (the upper body's tables and primitive writers)
from make_kuka_lwr4 import fmt  # noqa: E402

OUT = pathlib.Path(__file__).resolve().parent.parent / "robots" / "icub"

# The right leg, one row per joint as in make_icub_upper_body.JOINTS:
# (joint, child, parent, origin xyz [m], origin rpy [rad], unit axis (child
#  frame), composite mass [kg], its centre [m] and inertia about it
#  (ixx ixy ixz iyy iyz izz) [kg m^2] in the child's frame), then the position
# limits [rad], torque limit [N m] and velocity limit [rad/s].  Source: iCub
# v2.5; the merged links of the public description are named after each row.
RIGHT_LEG = [
    ('r_hip_pitch', 'r_hip_1', 'root_link', (0.0064515, 0.026, -0.119913), (0.0, 0.0, -3.14159265359), (0.0, -1.0, 0.0), 0.919978, (-0.0005145, -0.0380753, -7.1e-05), (0.000580025, 1.11055e-06, -7.69474e-07, 0.000404268, -1.26852e-06, 0.000574741), (-0.7853981633974483, 2.3387411976724017), 55.5, 5.1),  # r_hip_1
    ('r_hip_roll', 'r_hip_2', 'r_hip_1', (0.0, -0.0441, 0.0), (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), 0.539454, (-0.000961400405966, 7.5504592792e-05, -0.0537484727039), (0.000477694297467, 7.03947634364e-08, 2.90121943899e-06, 0.000643085751722, 1.28453040334e-06, 0.000334113303965), (-0.3490658503988659, 2.0943951023931953), 37.0, 7.64),  # r_hip_2 + r_hip_3
    ('r_hip_yaw', 'r_upper_leg', 'r_hip_2', (-0.0009363, 1.39e-05, -0.0887), (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 1.8035, (0.0034, -2.91e-05, -0.078954), (0.00646720823813, 5.48205094739e-06, -0.000136613086875, 0.00647751422999, 0.000129579429588, 0.0014593786411), (-1.3962634015954636, 1.3962634015954636), 37.0, 7.64),  # r_upper_leg
    ('r_knee', 'r_lower_leg', 'r_upper_leg', (0.0, 0.0, -0.145825), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 1.472, (0.0012364, -0.0035131, -0.088794), (0.00457358584206, -5.55646459453e-05, -0.000264132979243, 0.00423993167478, 0.000228814548854, 0.00152095043447), (-2.1642082724729685, 0.06981317007977318), 37.0, 7.64),  # r_lower_leg
    ('r_ankle_pitch', 'r_ankle_1', 'r_lower_leg', (0.0, 0.0, -0.2005), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.6803, (0.0151436, -0.0008686, 4.2e-05), (0.000308235939139, -3.01349467691e-05, 2.5726697409e-06, 0.000404618848932, 7.49819286945e-07, 0.000448633654664), (-0.6108652381980153, 0.6108652381980153), 37.0, 7.64),  # r_ankle_1
    ('r_ankle_roll', 'r_ankle_2', 'r_ankle_1', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), 0.647988, (0.0182530595131, -0.00317253317376, -0.0508292516806), (0.000497050033654, -3.34440940941e-05, 8.23919256204e-05, 0.00173600672188, -1.7215569481e-05, 0.00179853870517), (-0.4363323129985824, 0.4363323129985824), 37.0, 7.64),  # r_ankle_2 + r_foot
]
# The left leg (iCub v2.5; its masses and centres differ slightly from the
# mirror image of the right one, so it is listed in full).
LEFT_LEG = [
    ('l_hip_pitch', 'l_hip_1', 'root_link', (0.0064515, -0.026, -0.119913), (0.0, 0.0, -3.14159265359), (0.0, -1.0, 0.0), 0.919725, (-0.0005108, 0.0380923, -8.3e-05), (0.000578982, -9.64514e-07, -1.06028e-06, 0.000404539, 1.18502e-06, 0.000573315), (-0.7853981633974483, 2.3387411976724017), 55.5, 5.1),  # l_hip_1
    ('l_hip_roll', 'l_hip_2', 'l_hip_1', (0.0, 0.0441, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.542199, (-0.00107063841007, 9.64910763391e-05, -0.0535229175155), (0.000483597023552, -7.67490146074e-08, 7.3452412293e-06, 0.000651649989213, 1.82369586585e-06, 0.000336837179709), (-0.3490658503988659, 2.0943951023931953), 37.0, 7.64),  # l_hip_2 + l_hip_3
    ('l_hip_yaw', 'l_upper_leg', 'l_hip_2', (-0.0008302, 7.52e-05, -0.0887), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.8084, (0.0033869, 0.0001018, -0.078916), (0.00647619242046, -3.97399421479e-06, -0.00013681806888, 0.00648512673084, -0.00012421121424, 0.00146250529833), (-1.3962634015954636, 1.3962634015954636), 37.0, 7.64),  # l_upper_leg
    ('l_knee', 'l_lower_leg', 'l_upper_leg', (0.0, 0.0, -0.145825), (0.0, 0.0, 0.0), (0.0, -1.0, 0.0), 1.4724, (0.0009998, 0.0034969, -0.088567), (0.00457007183207, 6.76166218238e-05, -0.00023314283575, 0.00423698606499, -0.000239615181423, 0.00152221313636), (-2.1642082724729685, 0.06981317007977318), 37.0, 7.64),  # l_lower_leg
    ('l_ankle_pitch', 'l_ankle_1', 'l_lower_leg', (0.0, 0.0, -0.2005), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.6798, (0.0151531, 0.000902, 4.2e-05), (0.000307603045377, 3.04665105776e-05, 2.57265834141e-06, 0.000404474297345, -1.13226038781e-06, 0.00044788735407), (-0.6108652381980153, 0.6108652381980153), 37.0, 7.64),  # l_ankle_1
    ('l_ankle_roll', 'l_ankle_2', 'l_ankle_1', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.64809, (0.0182944382919, 0.00317677018192, -0.0508205475906), (0.000497184585092, 3.35610412215e-05, 8.26961550075e-05, 0.00173948336343, 1.7095033115e-05, 0.00180187992748), (-0.4363323129985824, 0.4363323129985824), 37.0, 7.64),  # l_ankle_2 + l_foot
]

# Sole plate (in the ankle-roll body's frame, the right foot; the left one is
# its mirror image in y): the part of the public foot mesh below the
# description's sole frame, a flat plate x in [-0.0684, 0.1305] m (heel to
# toe), y in [-0.053, 0.045] m, z in [-0.075, -0.0645] m.  Its lower face is
# the contact surface; the frame `r_sole_contact` is at its centre.
SOLE_CENTRE = (0.03105, -0.004, -0.06975)
SOLE_HALF = (0.09945, 0.049, 0.00525)

# Massless frames: the public description's sole frames (z = -0.0645 in the
# ankle-roll body, above the plate) and the centres of the plates' lower faces.
FRAMES = [
    ('r_sole', 'r_ankle_2', (0.0, 0.0, -0.0645), (0.0, 0.0, 0.0)),
    ('l_sole', 'l_ankle_2', (0.0, 0.0, -0.0645), (0.0, 0.0, 0.0)),
    ('r_sole_contact', 'r_ankle_2', (SOLE_CENTRE[0], SOLE_CENTRE[1], SOLE_CENTRE[2] - SOLE_HALF[2]), (0.0, 0.0, 0.0)),
    ('l_sole_contact', 'l_ankle_2', (SOLE_CENTRE[0], -SOLE_CENTRE[1], SOLE_CENTRE[2] - SOLE_HALF[2]), (0.0, 0.0, 0.0)),
]


def mirror(shapes):
    """The same primitives reflected in y (left leg from right leg)."""
    def m(p):
        return p if isinstance(p, str) else (p[0], -p[1], p[2])
    out = []
    for s in shapes:
        if s[0] == "cyl":
            out.append(("cyl", m(s[1]), m(s[2]), s[3]))
        else:
            out.append((s[0], m(s[1]), s[2]))
    return out


# Leg primitives, sized to the bounding boxes of the public meshes of each
# body (right leg, in each body's frame; the left leg mirrors them).
RIGHT_LEG_SHAPES = {
    "r_hip_1": [("cyl", (0.0, -0.07, 0.0), (0.0, 0.015, 0.0), 0.038)],
    "r_hip_2": [("box", (-0.0055, 0.0, -0.0437), (0.041, 0.0315, 0.0647))],
    "r_upper_leg": [("cyl", (0.0045, 0.0, 0.05), (0.0045, 0.0, -0.145825), 0.055)],
    "r_lower_leg": [("cyl", (0.0065, 0.0, 0.0), (0.0065, 0.0, -0.2005), 0.05)],
    "r_ankle_1": [("box", (0.0014, 0.0, 0.001), (0.052, 0.0375, 0.0325))],
    "r_ankle_2": [("box", (0.004, 0.0, -0.0182), (0.0505, 0.025, 0.042)),
                  ("box", SOLE_CENTRE, SOLE_HALF)],
}
SHAPES = dict(upper.SHAPES)
SHAPES["root_link"] = [upper.SHAPES["root_link"][0]]  # the pelvis box; the legs are links of their own now
SHAPES.update(RIGHT_LEG_SHAPES)
SHAPES.update({"l" + link[1:]: mirror(shapes) for link, shapes in RIGHT_LEG_SHAPES.items()})


def point(link, p):
    """A literal point, or the origin of a child joint / frame of `link`."""
    return upper.point(link, p, upper.JOINTS + RIGHT_LEG + LEFT_LEG, upper.FRAMES + FRAMES)


def geometry(link):
    return upper.geometry(link, SHAPES, point, OUT)


def main():
    (OUT / "meshes").mkdir(parents=True, exist_ok=True)
    for old in (OUT / "meshes").glob("*.stl"):
        old.unlink()
    lines = ['<?xml version="1.0"?>',
             "<!-- Generated by assets/tools/make_icub.py; sources in README.md. Do not edit. -->",
             '<robot name="icub">',
             '  <link name="root_link">'] + upper.inertial(upper.BASE[0], upper.BASE[1:4], upper.BASE[4:]) + \
        geometry("root_link") + ['  </link>']
    lines += upper.arm_and_torso_lines(geometry)
    for row in RIGHT_LEG + LEFT_LEG:
        lines += upper.revolute_lines(*row, geometry(row[1]))
    lines += upper.frame_lines(upper.FRAMES + FRAMES)
    lines += ['</robot>', '']
    (OUT / "icub.urdf").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
