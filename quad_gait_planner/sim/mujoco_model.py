"""The MuJoCo model of a robot for ``mujoco_plant.MujocoPlant`` (the model's choices and their
measurements are in that module's docstring).

The model is compiled from ``urdf_export.robot_urdf(robot)``, the URDF of exactly the pinocchio
model: a free joint on ``base_link``, a ground plane with friction ``config.mu``, one sphere per
foot, MuJoCo's implicitfast integrator at ``config.time_step`` and NOSLIP_ITERATIONS of its
noslip post-solver.  Lengths [m], time [s].
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from ..model.robot_model import RobotModel
from ..model.urdf_export import ROOT_LINK, robot_urdf
from .config import PlantConfig

POINT_FOOT_RADIUS = 0.005
"""[m] the sphere that stands in for a point foot (see ``mujoco_plant``'s docstring)."""

NOSLIP_ITERATIONS = 10
"""MuJoCo's ``opt.noslip_iterations`` (numbers in ``mujoco_plant``'s docstring)."""

CONTACT_SOLIMP = (0.99, 0.99, 0.001)
"""MuJoCo's contact impedance: 0.99 throughout (default 0.9..0.95).  Together with the time
constant it sets how far a foot sinks: a standing robot's penetration grows with the leg's
inverse inertia at the foot (light shanks sink most); with MuJoCo's defaults (0.02 s,
0.9..0.95) the default robot stood 14.6 mm deep and sagged 18 mm; with these 0.03 mm."""

CONTACT_TIME_CONSTANT_STEPS = 2
"""The contact's solref time constant in time steps: 2, MuJoCo's smallest stable one."""


def mujoco_model(robot: RobotModel, config: PlantConfig) -> tuple[mujoco.MjModel, list[str]]:
    """The compiled MuJoCo model of ``robot`` and its foot geom names (LEG_NAMES order)."""
    root = ET.fromstring(robot_urdf(robot))
    for link in root.iter("link"):
        for child in [c for c in link if c.tag in ("visual", "collision")]:
            link.remove(child)
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    spec.compiler.fusestatic = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.balanceinertia = False
    spec.body(ROOT_LINK).add_freejoint(name="root")
    for joint in spec.joints:
        joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE  # PlantSimulator has no joint stops
    radius = robot.foot_radius if robot.foot_radius > 0.0 else POINT_FOOT_RADIUS
    lowered = radius if robot.foot_radius <= 0.0 else 0.0
    friction = [config.mu, 0.0, 0.0]
    soft = dict(
        solref=[CONTACT_TIME_CONSTANT_STEPS * config.time_step, 1.0],
        solimp=[*CONTACT_SOLIMP, 0.5, 2.0],
    )
    spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        pos=[0.0, 0.0, config.ground_height - lowered],
        friction=friction,
        contype=0,
        conaffinity=1,
        **soft,
    )
    names = []
    for frame in robot.foot_frame_ids:
        name = robot.model.frames[frame].name
        spec.body(name).add_geom(
            name=f"{name}_sphere",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[radius, 0.0, 0.0],
            friction=friction,
            condim=3,
            contype=1,
            conaffinity=0,
            **soft,
        )
        names.append(f"{name}_sphere")
    spec.option.timestep = config.time_step
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.noslip_iterations = NOSLIP_ITERATIONS
    spec.option.gravity = np.asarray(robot.model.gravity.linear, dtype=float)
    return spec.compile(), names
