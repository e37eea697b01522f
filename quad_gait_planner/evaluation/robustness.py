"""Robustness of planned gaits: model error in the plant and a push at the most critical phase.

ROS-free.  One trial is: a plan made with the nominal robot model (the planner never sees the
error) executed in ``PlantSimulator`` whose dynamics use a perturbed copy of the model
(``perturbed_model``: body mass, link masses, body centre of mass), with a lateral push on the
base (``critical_push``) over a short window centred where the planned ZMP margin is smallest,
toward the nearest edge of the support polygon there.  The controller (PD gains, the plan's
inverse-dynamics feed-forward, slip and fall thresholds) stays nominal, as a real controller's
would.  A trial succeeds when the run has no tip, slip or fall.

Units SI; forces in world axes (REP 103: x forward, y left, z up); the body's centre-of-mass
offset in the base frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import pinocchio as pin

from ..sim.execution import cop_margins
from ..sim.config import PlantConfig
from ..sim.contact_schedule import ContactSchedule
from ..sim.events import STATUS_OK, EventKind
from ..sim.engines import plant_engine
from ..sim.targets import JointTrajectoryTarget
from ..planning.planner import GaitPlan
from ..model.robot_model import RobotModel

ROOT_JOINT = 1
"""pinocchio joint id of the free-flyer: the inertia on it is the body's."""


# --- model error ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ModelErrorBounds:
    """The largest model error drawn: body mass +- body_mass (fraction), each link's mass
    +- link_mass (fraction), the body's centre of mass moved up to body_com_offset [m]."""

    body_mass: float = 0.20
    link_mass: float = 0.10
    body_com_offset: float = 0.02


@dataclass(frozen=True)
class ModelError:
    """How the plant's model differs from the nominal one.

    body_mass_scale [-]: factor on the body's mass and rotational inertia (the same shape,
    denser or lighter); link_mass_scales [-] (12, robot joint order): the same per leg link
    (the body moved by each joint); body_com_offset [m] (3, base frame): where the body's
    centre of mass moves, its rotational inertia about it unchanged.
    """

    body_mass_scale: float = 1.0
    link_mass_scales: tuple[float, ...] = (1.0,) * 12
    body_com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        scales = (self.body_mass_scale,) + tuple(self.link_mass_scales)
        if len(self.link_mass_scales) != 12 or not all(
            math.isfinite(s) and s > 0.0 for s in scales
        ):
            raise ValueError(
                f"link_mass_scales: expected 12 positive factors (and a positive "
                f"body_mass_scale), got {self.body_mass_scale}, {self.link_mass_scales}"
            )
        if len(self.body_com_offset) != 3 or not all(
            math.isfinite(c) for c in self.body_com_offset
        ):
            raise ValueError(
                f"body_com_offset: expected 3 finite numbers, got {self.body_com_offset}"
            )

    @classmethod
    def draw(
        cls, rng: np.random.Generator, bounds: ModelErrorBounds = ModelErrorBounds()
    ) -> "ModelError":
        """A random error within ``bounds``: uniform mass factors; the COM offset horizontal
        (the part that moves the ZMP), in a uniformly random direction, its length uniform in
        [0, bounds.body_com_offset]."""
        body = 1.0 + rng.uniform(-bounds.body_mass, bounds.body_mass)
        links = tuple(float(x) for x in 1.0 + rng.uniform(-bounds.link_mass, bounds.link_mass, 12))
        angle, length = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(0.0, bounds.body_com_offset)
        return cls(float(body), links, (length * math.cos(angle), length * math.sin(angle), 0.0))

    def describe(self) -> str:
        """One line: body mass, link mass range, COM offset."""
        offset = np.asarray(self.body_com_offset)
        return (
            f"body mass x{self.body_mass_scale:.3f}, links x{min(self.link_mass_scales):.3f}.."
            f"{max(self.link_mass_scales):.3f}, body COM +({offset[0] * 1e3:.1f}, "
            f"{offset[1] * 1e3:.1f}, {offset[2] * 1e3:.1f}) mm"
        )


def perturbed_model(robot: RobotModel, error: ModelError) -> pin.Model:
    """A copy of ``robot.model`` with ``error`` applied to its inertias; ``robot`` is untouched."""
    model = pin.Model(robot.model)
    body = model.inertias[ROOT_JOINT]
    model.inertias[ROOT_JOINT] = pin.Inertia(
        body.mass * error.body_mass_scale,
        body.lever + np.asarray(error.body_com_offset, dtype=float),
        body.inertia * error.body_mass_scale,
    )
    joints = [joint for leg in robot.leg_joint_ids for joint in leg]  # robot joint order
    for joint, scale in zip(joints, error.link_mass_scales):
        link = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(link.mass * scale, link.lever, link.inertia * scale)
    return model


# --- the push ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Push:
    """A constant force [N] (3, world axes) on the base over [start, start + duration) [s]."""

    start: float
    duration: float
    force: tuple[float, float, float]

    @property
    def impulse(self) -> float:
        """|force| x duration [N s]."""
        return float(np.linalg.norm(self.force)) * self.duration

    def force_at(self, time: float) -> np.ndarray:
        """The force [N] (3) at ``time`` [s]: zero outside the window."""
        if self.start <= time < self.start + self.duration:
            return np.array(self.force, dtype=float)
        return np.zeros(3)


def critical_sample(plan: GaitPlan) -> int:
    """Index of the plan's sample with the smallest ZMP margin (the most critical instant)."""
    return int(np.argmin(plan.margin))


def outward_lateral(plan: GaitPlan, sample: int) -> float:
    """+1 (push to the left, +y) or -1: the lateral side of the support polygon's edge nearest
    to the planned ZMP at ``sample``, i.e. the push that eats that margin."""
    normals, offsets = plan.samples.support_polygon(sample).edge_halfplanes()
    distances = normals @ plan.zmp[sample] - offsets
    outward = -normals[int(np.argmin(distances))]  # the normals point inward
    # An edge parallel to y (a pure fore-aft margin) cannot be pushed laterally: push left.
    return -1.0 if outward[1] < 0.0 else 1.0


def critical_push(plan: GaitPlan, impulse: float, duration: float = 0.1) -> Push:
    """A lateral push of ``impulse`` [N s] over ``duration`` [s] centred on the plan's most
    critical sample (kept inside the plan's time span), toward the nearest polygon edge."""
    if not (impulse >= 0.0 and duration > 0.0):
        raise ValueError(
            f"impulse: must be >= 0 over a positive duration, got {impulse}, {duration}"
        )
    sample = critical_sample(plan)
    time = plan.samples.time
    start = min(
        max(float(time[sample]) - 0.5 * duration, float(time[0])), float(time[-1]) - duration
    )
    side = outward_lateral(plan, sample)
    return Push(start, duration, (0.0, side * impulse / duration, 0.0))


# --- one trial -----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PreparedPlan:
    """What executing a plan needs, computed once from the nominal model: the joint target with
    the plan's inverse-dynamics feed-forward (as the plant node's 'plan' mode), its contact
    schedule and the initial state."""

    plan: GaitPlan
    target: JointTrajectoryTarget
    schedule: ContactSchedule
    initial_q: np.ndarray
    initial_v: np.ndarray

    @classmethod
    def of(cls, robot: RobotModel, plan: GaitPlan) -> "PreparedPlan":
        if not plan.success:
            raise ValueError(f"plan: only a successful plan can be executed ({plan.reason})")
        target = JointTrajectoryTarget.from_motion(robot, plan.motion, plan.samples.stance)
        return cls(
            plan,
            target,
            ContactSchedule.from_samples(plan.samples),
            plan.motion.q[0].copy(),
            plan.motion.v[0].copy(),
        )


@dataclass(frozen=True)
class TrialResult:
    """success: no tip, slip or fall (and a finite state); the counts; status and reason of the
    run; first: the first problem ("kind leg at t s") or ""; min_cop_margin [m]: the measured
    centre of pressure's smallest margin with three or four feet down; walked [m]: base x."""

    success: bool
    tips: int
    slips: int
    falls: int
    status: str
    reason: str
    first: str
    min_cop_margin: float
    walked: float


_PROBLEMS = (EventKind.TIP, EventKind.SLIP, EventKind.FALL)


def run_trial(
    robot: RobotModel,
    prepared: PreparedPlan,
    error: Optional[ModelError] = None,
    push: Optional[Push] = None,
    config: PlantConfig = PlantConfig(),
    physics: str = "pinocchio",
) -> TrialResult:
    """Execute ``prepared`` in the plant with ``error`` (None: the nominal model) and ``push``;
    physics: one of ``sim.engines.PHYSICS``."""
    plant_model = None if error is None else perturbed_model(robot, error)
    simulator = plant_engine(physics)(robot, config, plant_model=plant_model)
    report = simulator.run(
        prepared.target,
        prepared.schedule,
        prepared.initial_q,
        prepared.initial_v,
        base_force=None if push is None else push.force_at,
    )
    problems = [e for e in report.events if e.kind in _PROBLEMS]
    counts = {kind: sum(e.kind == kind for e in problems) for kind in _PROBLEMS}
    first = ""
    if problems:
        e = problems[0]
        first = f"{e.kind.value} {e.leg_name or ''} at {e.time:.3f} s".replace("  ", " ")
    # The plant node's own account of the CoP margin, over the steps with three or four feet down.
    margins = cop_margins(report)
    margins = margins[(report.contact.sum(axis=1) >= 3) & np.isfinite(margins)]
    return TrialResult(
        success=not problems and report.status == STATUS_OK,
        tips=counts[EventKind.TIP],
        slips=counts[EventKind.SLIP],
        falls=counts[EventKind.FALL] + int(report.status not in (STATUS_OK, "fell")),
        status=report.status,
        reason=report.reason,
        first=first,
        min_cop_margin=float(margins.min()) if len(margins) else math.nan,
        walked=float(report.q[-1, 0] - report.initial_q[0]),
    )


# --- a sweep's bookkeeping -----------------------------------------------------------------


@dataclass(frozen=True)
class Scenario:
    """The disturbances of a sweep: model_count model errors drawn within ``bounds`` from
    ``seed``, and push impulses [N s] over push_duration [s]."""

    impulses: tuple[float, ...]
    model_count: int = 8
    seed: int = 0
    push_duration: float = 0.1
    bounds: ModelErrorBounds = field(default_factory=ModelErrorBounds)

    def model_errors(self) -> list[ModelError]:
        rng = np.random.default_rng(self.seed)
        return [ModelError.draw(rng, self.bounds) for _ in range(self.model_count)]
