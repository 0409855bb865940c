#!/usr/bin/env python3
"""Writes panda.urdf from Franka's published modified-DH table and datasheet limits.

Kinematics: Franka Control Interface documentation, "Denavit-Hartenberg parameters"
(Craig convention: a_{i-1}, d_i, alpha_{i-1}, theta_i). Each row becomes a URDF joint
with origin xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0), axis z.

Collision: spheres placed along capsule segments that bound each link's shell. The
segments below were laid out from the link dimensions (DH offsets, housing radii of
roughly 60 mm for joints 1-4 and 50-55 mm for joints 5-7, hand 200 x 60 x 70 mm,
fingers 20 x 20 x 45 mm); spheres are spaced at most 1.25 radii apart, so that the
union covers the capsule's core to at least 0.78 of its radius; a sphere that lies inside
one already placed on the link is skipped. Visual geometry: one cylinder per segment (boxes for the
hand and fingers).

Run from this folder: python3 generate_panda_urdf.py > panda.urdf
"""
import math

PI_2 = math.pi / 2.0

# (name, a, d, alpha, lower, upper, effort, velocity)
DH = [
    ("panda_joint1", 0.0, 0.333, 0.0, -2.8973, 2.8973, 87.0, 2.1750),
    ("panda_joint2", 0.0, 0.0, -PI_2, -1.7628, 1.7628, 87.0, 2.1750),
    ("panda_joint3", 0.0, 0.316, PI_2, -2.8973, 2.8973, 87.0, 2.1750),
    ("panda_joint4", 0.0825, 0.0, PI_2, -3.0718, -0.0698, 87.0, 2.1750),
    ("panda_joint5", -0.0825, 0.384, -PI_2, -2.8973, 2.8973, 12.0, 2.6100),
    ("panda_joint6", 0.0, 0.0, PI_2, -0.0175, 3.7525, 12.0, 2.6100),
    ("panda_joint7", 0.088, 0.0, PI_2, -2.8973, 2.8973, 12.0, 2.6100),
]
FLANGE_D = 0.107
TCP_D = 0.1034
FINGER_Z = 0.0584

# Capsule segments (p0, p1, radius) in each link's frame, and mass for the inertial.
SEGMENTS = {
    "panda_link0": [((-0.09, 0.0, 0.05), (0.0, 0.0, 0.05), 0.085), ((0.0, 0.0, 0.05), (0.0, 0.0, 0.13), 0.08)],
    "panda_link1": [((0.0, 0.0, -0.19), (0.0, 0.0, 0.0), 0.065), ((0.0, -0.055, 0.0), (0.0, 0.0, 0.0), 0.06)],
    "panda_link2": [((0.0, 0.0, -0.055), (0.0, 0.0, 0.055), 0.06), ((0.0, 0.0, 0.0), (0.0, -0.15, 0.0), 0.06)],
    "panda_link3": [((0.0, 0.0, -0.16), (0.0, 0.0, -0.02), 0.06), ((0.0, 0.0, 0.0), (0.0825, 0.0, 0.0), 0.055),
                    ((0.0825, -0.05, 0.0), (0.0825, 0.05, 0.0), 0.055)],
    "panda_link4": [((0.0, 0.0, -0.05), (0.0, 0.0, 0.05), 0.055), ((0.0, 0.0, 0.0), (-0.0825, 0.1, 0.0), 0.055)],
    "panda_link5": [((0.0, 0.0, -0.27), (0.0, 0.0, -0.02), 0.06), ((0.0, 0.075, -0.23), (0.0, 0.075, -0.1), 0.045)],
    "panda_link6": [((0.0, 0.0, -0.045), (0.0, 0.0, 0.03), 0.055), ((0.0, 0.0, 0.0), (0.088, 0.0, 0.0), 0.05)],
    "panda_link7": [((0.0, 0.0, -0.03), (0.0, 0.0, 0.085), 0.048), ((0.04, 0.04, 0.075), (0.04, 0.04, 0.075), 0.025)],
    "panda_hand": [((0.0, -0.075, 0.02), (0.0, 0.075, 0.02), 0.035), ((0.0, -0.07, 0.055), (0.0, 0.07, 0.055), 0.025)],
    "panda_leftfinger": [((0.0, 0.012, 0.008), (0.0, 0.012, 0.045), 0.011)],
    "panda_rightfinger": [((0.0, -0.012, 0.008), (0.0, -0.012, 0.045), 0.011)],
}
MASS = {"panda_link0": 2.9, "panda_link1": 2.7, "panda_link2": 2.7, "panda_link3": 2.4, "panda_link4": 2.4,
        "panda_link5": 2.7, "panda_link6": 1.5, "panda_link7": 0.5, "panda_hand": 0.7,
        "panda_leftfinger": 0.015, "panda_rightfinger": 0.015}


def f(x):
    s = f"{x:.10f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def vec(v):
    return " ".join(f(x) for x in v)


def spheres(p0, p1, r):
    length = math.dist(p0, p1)
    n = max(1, math.ceil(length / (1.25 * r))) + 1 if length > 1e-9 else 1
    if n == 1:
        return [(p0, r)]
    return [(tuple(a + (b - a) * i / (n - 1) for a, b in zip(p0, p1)), r) for i in range(n)]


def cylinder_visual(p0, p1, r):
    length = math.dist(p0, p1)
    mid = tuple((a + b) / 2 for a, b in zip(p0, p1))
    if length < 1e-9:
        return f'      <visual>\n        <origin xyz="{vec(mid)}" rpy="0 0 0"/>\n        <geometry><sphere radius="{f(r)}"/></geometry>\n      </visual>\n'
    d = [(b - a) / length for a, b in zip(p0, p1)]
    # Rotation taking z onto d: roll about x then pitch about y (URDF rpy = fixed-axis XYZ).
    roll = math.atan2(-d[1], math.hypot(d[0], d[2]))
    pitch = math.atan2(d[0], d[2])
    return (f'      <visual>\n        <origin xyz="{vec(mid)}" rpy="{f(roll)} {f(pitch)} 0"/>\n'
            f'        <geometry><cylinder radius="{f(r)}" length="{f(length)}"/></geometry>\n'
            f'        <material name="panda_white"/>\n      </visual>\n')


def link(name):
    out = [f'  <link name="{name}">\n']
    m = MASS.get(name)
    if m:
        i = m * 0.003
        out.append(f'    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="{f(m)}"/>\n'
                   f'      <inertia ixx="{f(i)}" ixy="0" ixz="0" iyy="{f(i)}" iyz="0" izz="{f(i)}"/>\n    </inertial>\n')
    for p0, p1, r in SEGMENTS.get(name, []):
        out.append(cylinder_visual(p0, p1, r).replace("      <", "    <").replace("        <", "      <"))
    count = 0
    placed = []
    for p0, p1, r in SEGMENTS.get(name, []):
        for c, rr in spheres(p0, p1, r):
            if any(math.dist(c, pc) + rr <= pr + 1e-9 for pc, pr in placed):
                continue
            placed.append((c, rr))
            out.append(f'    <collision name="{name}_sphere{count}">\n      <origin xyz="{vec(c)}" rpy="0 0 0"/>\n'
                       f'      <geometry><sphere radius="{f(rr)}"/></geometry>\n    </collision>\n')
            count += 1
    out.append("  </link>\n")
    return "".join(out), count


def joint(name, jtype, parent, child, xyz, rpy, axis=None, limit=None, mimic=None):
    s = f'  <joint name="{name}" type="{jtype}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    s += f'    <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>\n'
    if axis:
        s += f'    <axis xyz="{vec(axis)}"/>\n'
    if limit:
        lo, hi, eff, vel = limit
        s += f'    <limit lower="{f(lo)}" upper="{f(hi)}" effort="{f(eff)}" velocity="{f(vel)}"/>\n'
    if mimic:
        s += f'    <mimic joint="{mimic}" multiplier="1" offset="0"/>\n'
    return s + "  </joint>\n"


def main():
    parts = ['<?xml version="1.0"?>\n',
             "<!-- Franka Emika Panda, written by imagine-tamp's generate_panda_urdf.py from Franka's\n"
             "     published modified-DH table and datasheet limits. Collision geometry: spheres.\n"
             "     Acceleration limits (rad/s^2, not expressible in URDF): 15 7.5 10 12.5 15 20 20. -->\n",
             '<robot name="panda">\n',
             '  <material name="panda_white"><color rgba="0.9 0.9 0.9 1"/></material>\n']
    total = 0
    names = ["panda_link0"] + [f"panda_link{i}" for i in range(1, 9)] + ["panda_hand", "panda_hand_tcp",
                                                                       "panda_leftfinger", "panda_rightfinger"]
    for n in names:
        text, c = link(n)
        parts.append(text)
        total += c
    for i, (name, a, d, alpha, lo, hi, eff, vel) in enumerate(DH):
        xyz = (a, -d * math.sin(alpha), d * math.cos(alpha))
        parts.append(joint(name, "revolute", f"panda_link{i}", f"panda_link{i + 1}", xyz, (alpha, 0, 0),
                           axis=(0, 0, 1), limit=(lo, hi, eff, vel)))
    parts.append(joint("panda_joint8", "fixed", "panda_link7", "panda_link8", (0, 0, FLANGE_D), (0, 0, 0)))
    parts.append(joint("panda_hand_joint", "fixed", "panda_link8", "panda_hand", (0, 0, 0), (0, 0, -math.pi / 4)))
    parts.append(joint("panda_hand_tcp_joint", "fixed", "panda_hand", "panda_hand_tcp", (0, 0, TCP_D), (0, 0, 0)))
    parts.append(joint("panda_finger_joint1", "prismatic", "panda_hand", "panda_leftfinger", (0, 0, FINGER_Z),
                       (0, 0, 0), axis=(0, 1, 0), limit=(0.0, 0.04, 70.0, 0.05)))
    parts.append(joint("panda_finger_joint2", "prismatic", "panda_hand", "panda_rightfinger", (0, 0, FINGER_Z),
                       (0, 0, 0), axis=(0, -1, 0), limit=(0.0, 0.04, 70.0, 0.05), mimic="panda_finger_joint1"))
    parts.append(f"  <!-- {total} collision spheres -->\n</robot>\n")
    print("".join(parts), end="")


if __name__ == "__main__":
    main()
