#!/usr/bin/env python3
"""Cross-check the graspbench hand URDF with an independent parser (yourdfpy, PyPI).

Loads assets/hand/graspbench_hand.urdf with yourdfpy, validates it (yourdfpy's own checks plus
the structure graspbench relies on: revolute joints with limits, primitive collisions, one
fingertip sphere per distal link) and compares yourdfpy's forward kinematics of every link and
fingertip centre against tests/hand/fk_reference.json, which the Rust test
`hand::kinematics::fk_reference` checks against graspbench's own FK.

Usage (from the repository root):
    python3 -m venv /tmp/yvenv && /tmp/yvenv/bin/pip install yourdfpy
    /tmp/yvenv/bin/python tests/hand/check_urdf.py
Exit status 0 on success; prints the worst deviation.
"""
import json
import pathlib
import sys

import numpy as np
import yourdfpy

ROOT = pathlib.Path(__file__).resolve().parents[2]
TOL = 1e-12  # m and rotation-matrix entries; both sides use double precision


def main() -> int:
    ref = json.loads((ROOT / "tests/hand/fk_reference.json").read_text())
    urdf_path = ROOT / ref["urdf"]
    robot = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=True, load_meshes=False)
    errors = []
    if not robot.validate():
        errors.append(f"yourdfpy.validate() failed: {robot.errors if hasattr(robot, 'errors') else ''}")

    # Structure graspbench relies on.
    if robot.base_link != "palm":
        errors.append(f"base link is {robot.base_link!r}, expected 'palm'")
    for j in robot.robot.joints:
        if j.type != "revolute":
            errors.append(f"joint {j.name}: type {j.type}")
        elif j.limit is None or not (j.limit.lower < j.limit.upper) or not j.limit.effort or not j.limit.velocity:
            errors.append(f"joint {j.name}: missing or degenerate <limit>")
    for link in robot.robot.links:
        for c in link.collisions:
            g = c.geometry
            if g.mesh is not None:
                errors.append(f"link {link.name}: mesh collision")
        if link.inertial is None or link.inertial.mass <= 0:
            errors.append(f"link {link.name}: no positive mass")
        else:
            ev = np.linalg.eigvalsh(link.inertial.inertia)
            if ev.min() <= 0 or ev.max() > ev.sum() - ev.max() + 1e-12:
                errors.append(f"link {link.name}: non-physical inertia {ev}")
    links = {l.name: l for l in robot.robot.links}
    for tip in ref["fingertips"]:
        spheres = [c for c in links[tip["distal_link"]].collisions if c.geometry.sphere is not None]
        if len(spheres) != 1:
            errors.append(f"{tip['distal_link']}: {len(spheres)} sphere collisions, expected 1")
            continue
        s = spheres[0]
        if abs(s.geometry.sphere.radius - tip["radius"]) > TOL:
            errors.append(f"{tip['distal_link']}: tip radius {s.geometry.sphere.radius} vs {tip['radius']}")
        origin = s.origin if s.origin is not None else np.eye(4)
        if np.abs(origin[:3, 3] - np.array(tip["p_D"])).max() > TOL:
            errors.append(f"{tip['distal_link']}: tip centre {origin[:3, 3]} vs {tip['p_D']}")

    worst = 0.0
    for ci, cfg in enumerate(ref["configurations"]):
        robot.update_cfg(cfg["joints"])
        for name, want in cfg["link_poses"].items():
            got = robot.get_transform(frame_to=name, frame_from="palm")
            d = float(np.abs(np.array(want) - got).max())
            worst = max(worst, d)
            if d > TOL:
                errors.append(f"config {ci}, link {name}: max deviation {d:.3e}")
        for fi, tip in enumerate(ref["fingertips"]):
            X = robot.get_transform(frame_to=tip["distal_link"], frame_from="palm")
            c = X[:3, :3] @ np.array(tip["p_D"]) + X[:3, 3]
            want = np.array(cfg["tip_centres"][f"finger{fi}"])
            d = float(np.abs(c - want).max())
            worst = max(worst, d)
            if d > TOL:
                errors.append(f"config {ci}, finger {fi} tip centre: {c} vs {want} ({d:.3e})")

    n = len(ref["configurations"])
    if errors:
        print(f"FAIL ({len(errors)} problems):\n  " + "\n  ".join(errors))
        return 1
    print(f"OK: yourdfpy {getattr(yourdfpy, '__version__', '?')} loads {urdf_path.name}; "
          f"FK of {len(robot.robot.links)} links and 3 fingertips at {n} configurations "
          f"matches graspbench to {worst:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
