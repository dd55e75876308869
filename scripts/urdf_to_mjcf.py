#!/usr/bin/env python3
"""Write an MJCF model equivalent to one of the project's URDFs (robots/<name>/<name>.urdf).

Used by scripts/mujoco_bench.py to run the same robot in MuJoCo as in our rapier simulation, for a
side-by-side speed and contact-quality comparison (docs/mujoco.md). Plain xml.etree, no converter
library, so every modelling choice is visible here:

* Links joined by fixed joints are merged into the nearest moving ancestor (as Pinocchio and our
  RobotModel do): their inertials are added with the parallel-axis theorem, their collision
  shapes become geoms of that body, and every URDF link (merged or not) gets a site at its frame
  origin named after the link, so feet (FL_foot, ...) can be read back as site positions.
* Inertials: mass, COM and the full inertia about the COM (`fullinertia`) in the body frame.
* Revolute -> hinge (with range), continuous -> unlimited hinge, prismatic -> slide. Zero damping,
  armature and friction loss: our rapier model has none.
* One motor actuator per moving joint, gear 1, ctrlrange = +-effort (the torque limit).
* Primitive collision geoms (box, sphere, cylinder, capsule). No self-collision: robot geoms have
  contype 2 / conaffinity 0 and the floor contype 1 / conaffinity 2, so robot-robot pairs never
  pass MuJoCo's contype/conaffinity test and every robot geom can touch the floor.
  `--floor-contacts feet-base` additionally switches off every geom that belongs neither to a foot
  nor to the root link (contype = conaffinity = 0).
* Floor: an infinite plane; floor and robot geoms carry the same sliding friction (MuJoCo takes the
  max of the pair), condim 3 (no torsional / rolling friction, like rapier's Coulomb contacts).
* Floating base: a freejoint on the root body; `--fixed-base Z` welds the root at height Z instead.
* Timestep 0.001 s, integrator Euler (semi-implicit: velocities first, then positions with the new
  velocities -- the same scheme as rapier). implicitfast would only add value for velocity-dependent
  forces MuJoCo knows about (joint damping, position/velocity actuators); here there are none, the
  PD torques are computed outside and applied through motor actuators, so Euler is the faithful and
  cheaper choice.

Usage:
  python scripts/urdf_to_mjcf.py robots/go2/go2.urdf --friction 0.7 --out /tmp/go2.xml
"""

from __future__ import annotations

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class UrdfError(ValueError):
    """The URDF cannot be converted; the message names the element and what was expected."""


@dataclass
class Inertial:
    """Mass properties in some frame: mass, COM position and inertia about the COM."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3, about the COM, axes of the frame


@dataclass
class Shape:
    """One collision shape of a link, pose in the link frame."""

    kind: str  # box | sphere | cylinder | capsule
    size: list[float]  # MJCF size values
    pos: np.ndarray
    rot: np.ndarray


@dataclass
class Link:
    """A URDF link as read."""

    name: str
    inertial: Inertial | None
    shapes: list[Shape] = field(default_factory=list)


@dataclass
class Joint:
    """A URDF joint as read."""

    name: str
    kind: str
    parent: str
    child: str
    pos: np.ndarray
    rot: np.ndarray
    axis: np.ndarray
    lower: float | None
    upper: float | None
    effort: float | None


def _floats(text: str | None, n: int, what: str) -> np.ndarray:
    if text is None:
        return np.zeros(n)
    try:
        vals = [float(t) for t in text.split()]
    except ValueError as exc:
        raise UrdfError(f"{what}: expected {n} numbers, got {text!r}") from exc
    if len(vals) != n:
        raise UrdfError(f"{what}: expected {n} numbers, got {text!r}")
    return np.array(vals)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Rotation matrix -> unit quaternion (w, x, y, z), MuJoCo's order."""
    tr = np.trace(m)
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _origin(el: ET.Element | None, what: str) -> tuple[np.ndarray, np.ndarray]:
    if el is None:
        return np.zeros(3), np.eye(3)
    return _floats(el.get("xyz"), 3, f"{what} origin xyz"), rpy_to_matrix(_floats(el.get("rpy"), 3, f"{what} origin rpy"))


def _shape(coll: ET.Element, link: str) -> Shape:
    pos, rot = _origin(coll.find("origin"), f"link {link} collision")
    geom = coll.find("geometry")
    if geom is None or len(geom) != 1:
        raise UrdfError(f"link {link}: collision needs exactly one <geometry> child")
    g = geom[0]
    what = f"link {link} collision {g.tag}"
    if g.tag == "box":
        return Shape("box", list(_floats(g.get("size"), 3, what) / 2), pos, rot)
    if g.tag == "sphere":
        return Shape("sphere", [float(_floats(g.get("radius"), 1, what)[0])], pos, rot)
    if g.tag in ("cylinder", "capsule"):
        radius = float(_floats(g.get("radius"), 1, what)[0])
        length = float(_floats(g.get("length"), 1, what)[0])
        return Shape(g.tag, [radius, length / 2], pos, rot)
    raise UrdfError(f"{what}: only box, sphere, cylinder and capsule are supported (no meshes)")


def _inertial(el: ET.Element | None, link: str) -> Inertial | None:
    if el is None:
        return None
    com, rot = _origin(el.find("origin"), f"link {link} inertial")
    mass_el, in_el = el.find("mass"), el.find("inertia")
    if mass_el is None or in_el is None:
        raise UrdfError(f"link {link}: <inertial> needs <mass> and <inertia>")
    mass = float(_floats(mass_el.get("value"), 1, f"link {link} mass")[0])
    try:
        i = {k: float(in_el.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    except ValueError as exc:
        raise UrdfError(f"link {link}: inertia values must be numbers") from exc
    local = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]])
    return Inertial(mass, com, rot @ local @ rot.T)


def parse_urdf(text: str) -> tuple[str, dict[str, Link], list[Joint]]:
    """Robot name, links by name, joints in file order."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(f"not XML: {exc}") from exc
    if root.tag != "robot":
        raise UrdfError(f"root element: expected <robot>, got <{root.tag}>")
    links: dict[str, Link] = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise UrdfError("a <link> has no name")
        links[name] = Link(name, _inertial(el.find("inertial"), name), [_shape(c, name) for c in el.findall("collision")])
    joints = []
    for el in root.findall("joint"):
        name, kind = el.get("name"), el.get("type")
        parent, child = el.find("parent"), el.find("child")
        if not name or parent is None or child is None:
            raise UrdfError(f"joint {name!r}: needs a name, <parent> and <child>")
        pos, rot = _origin(el.find("origin"), f"joint {name}")
        axis = _floats(el.find("axis").get("xyz") if el.find("axis") is not None else "1 0 0", 3, f"joint {name} axis")
        lim = el.find("limit")
        lower = upper = effort = None
        if lim is not None:
            lower = float(lim.get("lower")) if lim.get("lower") is not None else None
            upper = float(lim.get("upper")) if lim.get("upper") is not None else None
            effort = float(lim.get("effort")) if lim.get("effort") is not None else None
        if kind not in ("revolute", "continuous", "prismatic", "fixed"):
            raise UrdfError(f"joint {name}: type {kind!r} not supported (revolute, continuous, prismatic, fixed)")
        j = Joint(name, kind, parent.get("link", ""), child.get("link", ""), pos, rot, axis / np.linalg.norm(axis), lower, upper, effort)
        for end in (j.parent, j.child):
            if end not in links:
                raise UrdfError(f"joint {name}: link {end!r} does not exist")
        joints.append(j)
    return root.get("name", "robot"), links, joints


@dataclass
class Body:
    """An MJCF body: a moving URDF link plus the fixed-joint links merged into it."""

    link: str
    joint: Joint | None
    pos: np.ndarray  # in the parent body frame
    rot: np.ndarray
    mass: float = 0.0
    first_moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia_origin: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))  # about body origin
    geoms: list[tuple[str, Shape]] = field(default_factory=list)  # (source link, shape in body frame)
    sites: list[tuple[str, np.ndarray]] = field(default_factory=list)
    children: list["Body"] = field(default_factory=list)

    def add(self, inertial: Inertial | None, pos: np.ndarray, rot: np.ndarray) -> None:
        """Add a link's inertial given that link's pose (pos, rot) in this body's frame."""
        if inertial is None:
            return
        c = pos + rot @ inertial.com
        ic = rot @ inertial.inertia @ rot.T
        self.mass += inertial.mass
        self.first_moment += inertial.mass * c
        self.inertia_origin += ic + inertial.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))

    def com_inertia(self) -> tuple[np.ndarray, np.ndarray]:
        """COM and inertia about the COM, body frame."""
        if self.mass <= 0:
            return np.zeros(3), self.inertia_origin.copy()
        c = self.first_moment / self.mass
        return c, self.inertia_origin - self.mass * (np.dot(c, c) * np.eye(3) - np.outer(c, c))


def build_tree(links: dict[str, Link], joints: list[Joint], merge_fixed: bool = True) -> Body:
    """Bodies after merging fixed joints, children in URDF file order (Pinocchio's joint order).

    merge_fixed=False keeps fixed-joint links as jointless child bodies (MuJoCo welds them and does
    the mass composition itself): a cross-check of the merge, see mujoco_bench.py --check-model.
    """
    children: dict[str, list[Joint]] = {name: [] for name in links}
    has_parent = set()
    for j in joints:
        children[j.parent].append(j)
        if j.child in has_parent:
            raise UrdfError(f"link {j.child} has two parent joints")
        has_parent.add(j.child)
    roots = [n for n in links if n not in has_parent]
    if len(roots) != 1:
        raise UrdfError(f"expected one root link, got {roots}")
    root = Body(roots[0], None, np.zeros(3), np.eye(3))

    def visit(body: Body, link: str, pos: np.ndarray, rot: np.ndarray) -> None:
        body.add(links[link].inertial, pos, rot)
        for s in links[link].shapes:
            body.geoms.append((link, Shape(s.kind, s.size, pos + rot @ s.pos, rot @ s.rot)))
        body.sites.append((link, pos))
        for j in children[link]:
            jpos, jrot = pos + rot @ j.pos, rot @ j.rot
            if j.kind == "fixed" and merge_fixed:
                visit(body, j.child, jpos, jrot)
            else:
                child = Body(j.child, j, jpos, jrot)
                body.children.append(child)
                visit(child, j.child, np.zeros(3), np.eye(3))

    visit(root, root.link, np.zeros(3), np.eye(3))
    return root


def _fmt(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.atleast_1d(v))


def _is_identity(rot: np.ndarray) -> bool:
    return bool(np.allclose(rot, np.eye(3), atol=1e-15))


def to_mjcf(
    urdf_text: str,
    friction: float,
    fixed_base_height: float | None = None,
    floor_contacts: str = "all",
    feet: list[str] | None = None,
    timestep: float = 0.001,
    integrator: str = "Euler",
    cone: str = "pyramidal",
    merge_fixed: bool = True,
) -> str:
    """The MJCF text for a URDF; see the module docstring for the modelling choices."""
    name, links, joints = parse_urdf(urdf_text)
    root = build_tree(links, joints, merge_fixed)
    feet = feet or []
    if floor_contacts not in ("all", "feet-base"):
        raise UrdfError(f"floor_contacts: expected 'all' or 'feet-base', got {floor_contacts!r}")
    if floor_contacts == "feet-base" and not feet:
        raise UrdfError("floor_contacts 'feet-base' needs the foot link names")
    for f in feet:
        if f not in links:
            raise UrdfError(f"foot link {f!r} is not in the URDF")

    mj = ET.Element("mujoco", model=name)
    ET.SubElement(mj, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(mj, "option", timestep=f"{timestep:g}", integrator=integrator, cone=cone, gravity="0 0 -9.81")
    default = ET.SubElement(mj, "default")
    ET.SubElement(default, "joint", damping="0", armature="0", frictionloss="0")
    ET.SubElement(default, "geom", contype="2", conaffinity="0", condim="3", friction=f"{friction:g} 0 0")
    world = ET.SubElement(mj, "worldbody")
    ET.SubElement(
        world, "geom", name="floor", type="plane", size="0 0 0.05", contype="1", conaffinity="2", condim="3", friction=f"{friction:g} 0 0"
    )
    actuators: list[Joint] = []

    def emit(body: Body, parent_el: ET.Element) -> None:
        attrs = {"name": body.link, "pos": _fmt(body.pos)}
        if not _is_identity(body.rot):
            attrs["quat"] = _fmt(matrix_to_quat(body.rot))
        el = ET.SubElement(parent_el, "body", attrs)
        if body is root:
            if fixed_base_height is None:
                ET.SubElement(el, "freejoint", name="root")
        elif body.joint.kind != "fixed":
            j = body.joint
            jattrs = {"name": j.name, "type": "slide" if j.kind == "prismatic" else "hinge", "axis": _fmt(j.axis)}
            if j.kind != "continuous" and j.lower is not None and j.upper is not None:
                jattrs["range"] = f"{j.lower:.12g} {j.upper:.12g}"
            ET.SubElement(el, "joint", jattrs)
            actuators.append(j)
        com, inertia = body.com_inertia()
        if body.mass > 0 or body.inertia_origin.any() or (body.joint is not None and body.joint.kind != "fixed"):
            i = inertia
            ET.SubElement(
                el, "inertial", pos=_fmt(com), mass=f"{body.mass:.12g}",
                fullinertia=_fmt([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]),
            )
        for k, (src, s) in enumerate(body.geoms):
            gattrs = {"name": f"{src}_{s.kind}_{k}", "type": s.kind, "size": _fmt(s.size), "pos": _fmt(s.pos)}
            if not _is_identity(s.rot):
                gattrs["quat"] = _fmt(matrix_to_quat(s.rot))
            if floor_contacts == "feet-base" and src not in feet and body is not root:
                gattrs["contype"] = gattrs["conaffinity"] = "0"
            ET.SubElement(el, "geom", gattrs)
        for src, p in body.sites:
            ET.SubElement(el, "site", name=src, pos=_fmt(p), size="0.005")
        for c in body.children:
            emit(c, el)

    emit(root, world)
    if fixed_base_height is not None:
        world.find("body").set("pos", _fmt([0.0, 0.0, fixed_base_height]))
    act = ET.SubElement(mj, "actuator")
    for j in actuators:
        attrs = {"name": j.name, "joint": j.name, "gear": "1"}
        if j.effort is not None and j.effort > 0:
            attrs["ctrlrange"] = f"{-j.effort:.12g} {j.effort:.12g}"
        ET.SubElement(act, "motor", attrs)
    ET.indent(mj)
    return ET.tostring(mj, encoding="unicode") + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("urdf", type=Path)
    ap.add_argument("--out", type=Path, required=True, help="MJCF file to write")
    ap.add_argument("--friction", type=float, required=True, help="floor and robot sliding friction (Go2 0.7)")
    ap.add_argument("--fixed-base", type=float, default=None, metavar="Z", help="weld the root link at height Z (no freejoint)")
    ap.add_argument("--floor-contacts", choices=["all", "feet-base"], default="all")
    ap.add_argument("--feet", default="", help="comma-separated foot link names (for --floor-contacts feet-base)")
    ap.add_argument("--timestep", type=float, default=0.001)
    ap.add_argument("--integrator", choices=["Euler", "implicitfast", "implicit", "RK4"], default="Euler")
    ap.add_argument("--cone", choices=["pyramidal", "elliptic"], default="pyramidal", help="friction cone (MuJoCo default pyramidal)")
    args = ap.parse_args(argv)
    try:
        text = args.urdf.read_text()
        xml = to_mjcf(
            text, args.friction, args.fixed_base, args.floor_contacts,
            [f for f in args.feet.split(",") if f], args.timestep, args.integrator, args.cone,
        )
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(xml)
    except (OSError, UrdfError) as exc:
        print(f"urdf_to_mjcf: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
