"""The plant's two physics engines behind one name: "pinocchio" (``simulator.PlantSimulator``:
rigid point contacts, constraint dynamics) and "mujoco" (``mujoco_plant.MujocoPlant``: MuJoCo's
soft contacts on foot spheres).  Both take (robot, config, q, v, time, plant_model) and share
``state``, ``reset``, ``run``, ``steps``, ``cancel`` and ``feedforward_torque``; MuJoCo is
imported only when it is chosen."""

from __future__ import annotations

PHYSICS = ("pinocchio", "mujoco")


def plant_engine(physics: str) -> type:
    """The simulator class of ``physics``; ValueError naming the field for another name."""
    if physics == "pinocchio":
        from .simulator import PlantSimulator

        return PlantSimulator
    if physics == "mujoco":
        from .mujoco_plant import MujocoPlant

        return MujocoPlant
    raise ValueError(f"physics: expected one of {', '.join(PHYSICS)}, got {physics!r}")
