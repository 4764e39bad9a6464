"""MuJoCo peer of `benches/sim.rs`: the same three-finger hand closing on the same cube.

A palm (0.14 x 0.14 x 0.01 m box), three fingers at 120 degrees on a 45 mm circle, each of three
hinge links along their z (40/30/25 mm, 20/15/10 g; 4 mm capsules, an 8 mm sphere tip), joint
damping 1e-3 N.m.s/rad, limits +-1.5 rad; a 4 cm, 100 g cube resting on the palm; gravity -z,
1 ms steps; constant joint torques (0.02, 0.01, 0.005) N.m per finger. MuJoCo's defaults
otherwise (Newton solver, pyramidal cones, elliptic off). Steps per second after 500 steps,
when the fingers are in contact, stepped in C (`mj_step(..., nstep)`), best of 5 runs.

    python benches/peers/mujoco_hand.py        # pip install mujoco
"""

import math
import time

import mujoco

LENS = [0.04, 0.03, 0.025]
MASSES = [0.02, 0.015, 0.01]


def finger(f: int) -> str:
    phi = f * 2.0 * math.pi / 3.0
    x, y = 0.045 * math.cos(phi), 0.045 * math.sin(phi)
    yaw = math.degrees(phi + math.pi)
    body = ""
    close = ""
    for k in range(3):
        m, ln = MASSES[k], LENS[k]
        it = m * (ln * ln / 12.0 + 0.006 * 0.006 / 4.0)
        pos = f"{x} {y} 0.005" if k == 0 else f"0 0 {LENS[k - 1]}"
        euler = f' euler="0 0 {yaw}"' if k == 0 else ""
        if k == 2:
            geom = f'<geom type="sphere" size="0.008" pos="0 0 {ln}" mass="0"/>'
        else:
            geom = f'<geom type="capsule" size="0.004" fromto="0 0 0 0 0 {ln}" mass="0"/>'
        body += (
            f'<body name="f{f}l{k}" pos="{pos}"{euler}>'
            f'<inertial pos="0 0 {ln / 2}" mass="{m}" diaginertia="{it} {it} {m * 1.8e-5}"/>'
            f'<joint name="f{f}j{k}" type="hinge" axis="0 1 0" range="-1.5 1.5" damping="1e-3"/>'
            f"{geom}"
        )
        close += "</body>"
    return body + close


def model() -> mujoco.MjModel:
    fingers = "".join(finger(f) for f in range(3))
    motors = "".join(
        f'<motor joint="f{f}j{k}" gear="1"/>' for f in range(3) for k in range(3)
    )
    xml = f"""
<mujoco>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="palm"><geom type="box" size="0.07 0.07 0.005" mass="0.5"/>{fingers}</body>
    <body name="cube" pos="0 0 0.0255"><freejoint/>
      <geom type="box" size="0.02 0.02 0.02" mass="0.1"/></body>
  </worldbody>
  <actuator>{motors}</actuator>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def main() -> None:
    m = model()
    d = mujoco.MjData(m)
    d.ctrl[:] = [0.02, 0.01, 0.005] * 3
    mujoco.mj_step(m, d, nstep=500)
    assert d.ncon >= 3, f"the scene must be in contact ({d.ncon} contacts)"
    n = 20_000
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n)
        best = min(best, time.perf_counter() - t0)
    print(
        f"mujoco {mujoco.__version__}: {n / best:,.0f} steps/s "
        f"({1e6 * best / n:.1f} us/step), {d.ncon} contacts"
    )


if __name__ == "__main__":
    main()
