"""A robot walking chained cycles of one command in the plant, without ROS.

The cycles are planned as the planner node chains them (each from the previous plan's end state,
warm-started from its answer) and executed one after another in one plant model, each from the
state in which the previous cycle left the robot, with the plan's inverse-dynamics feed-forward
(the plant node's default).  What comes out is what the README's robot table reports: the plans,
the tip, slip and fall events, and the distance walked against the planned one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..gait.crawl import GaitState, StepCommand
from ..gait.motion import quaternion_yaw
from ..planning.planner import GaitPlan, Planner
from ..sim.config import PlantConfig
from ..sim.events import STATUS_FELL, STATUS_OK, EventKind
from ..sim.engines import plant_engine
from .robustness import PreparedPlan


@dataclass(frozen=True)
class Walk:
    """plans: the cycles planned (the last one refused when ``refused``); tips, slips, falls:
    the plant's events over every executed cycle; planned [m]: the planned distance (the
    strides of the executed cycles); walked [m]: the base's x travel in the plant; status:
    the plant's last status ("ok", "fell", "diverged"; "" when nothing ran); max_slide [m]:
    the farthest a stance foot's contact slid (MuJoCo's; 0 in the pinocchio plant, whose
    contacts hold); unloaded [s]: the longest a foot the plan has in stance was out of contact;
    planned_pose and walked_pose: the base's planned and walked change of (x [m], y [m], yaw
    [rad]) over the executed cycles, world frame (the yaw unwrapped)."""

    plans: tuple[GaitPlan, ...]
    tips: int
    slips: int
    falls: int
    planned: float
    walked: float
    status: str
    max_slide: float = 0.0
    unloaded: float = 0.0
    planned_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    walked_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def refused(self) -> bool:
        return not self.plans or not self.plans[-1].success

    @property
    def clean(self) -> bool:
        """Every cycle planned and walked with no tip, slip or fall."""
        return (
            not self.refused
            and self.status == STATUS_OK
            and self.tips + self.slips + self.falls == 0
        )

    @property
    def distance_error(self) -> float:
        """(walked - planned) / planned; NaN when nothing was planned."""
        return (self.walked - self.planned) / self.planned if self.planned > 0 else math.nan


def plan_cycles(planner: Planner, command: StepCommand, cycles: int) -> tuple[GaitPlan, ...]:
    """``cycles`` chained cycles of ``command`` from standing; stops at the first refusal."""
    state, warm_start, plans = GaitState.standing(planner.robot), None, []
    for _ in range(cycles):
        plan = planner.plan(command, state, warm_start, previous=plans[-1] if plans else None)
        plans.append(plan)
        if not plan.success:
            break
        state, warm_start = plan.end_state, plan.warm_start
    return tuple(plans)


def longest_unloaded(report, schedule, time_step: float) -> float:
    """The longest run [s] of a run's steps in which a foot the schedule has in stance (at the
    step's middle) is out of contact."""
    middle = report.time - 0.5 * time_step
    unloaded = schedule.stance_at(middle) & ~np.asarray(report.contact, dtype=bool)
    longest = 0
    for leg in range(unloaded.shape[1]):
        run = 0
        for flag in unloaded[:, leg]:
            run = run + 1 if flag else 0
            longest = max(longest, run)
    return longest * time_step


def walk(
    planner: Planner,
    command: StepCommand,
    cycles: int = 3,
    config: PlantConfig = PlantConfig(),
    physics: str = "pinocchio",
) -> Walk:
    """Plan ``cycles`` cycles of ``command`` and execute the planned ones in the plant
    (physics: ``sim.engines.PHYSICS``)."""
    return execute(planner, plan_cycles(planner, command, cycles), config, physics)


def plan_route(
    planner: Planner, commands: list[StepCommand], stop: bool = True
) -> tuple[GaitPlan, ...]:
    """One cycle per command, chained from standing, and with ``stop`` the stopping motion to
    rest after the last; stops at the first refusal."""
    from ..planning.stopping import plan_stop  # stopping imports the planner

    state, warm_start, plans = GaitState.standing(planner.robot), None, []
    for command in commands:
        plan = planner.plan(command, state, warm_start, previous=plans[-1] if plans else None)
        plans.append(plan)
        if not plan.success:
            return tuple(plans)
        state, warm_start = plan.end_state, plan.warm_start
    if stop and plans:
        plans.append(plan_stop(planner, state, commands[-1]))
    return tuple(plans)


def execute(
    planner: Planner,
    plans: tuple[GaitPlan, ...],
    config: PlantConfig = PlantConfig(),
    physics: str = "pinocchio",
) -> Walk:
    """Execute the successful ones of chained ``plans`` one after another in the plant, each
    from the state the one before left the robot in."""
    robot = planner.robot
    simulator = plant_engine(physics)(robot, config)
    max_slide = unloaded = 0.0
    counts = {EventKind.TIP: 0, EventKind.SLIP: 0, EventKind.FALL: 0}
    start, state, status, turned = None, None, "", 0.0
    executed = [plan for plan in plans if plan.success]
    for plan in executed:
        prepared = PreparedPlan.of(robot, plan)
        if state is not None:
            prepared = replace(prepared, initial_q=state[0], initial_v=state[1])
        report = simulator.run(
            prepared.target, prepared.schedule, prepared.initial_q, prepared.initial_v
        )
        if state is None:
            start = report.initial_q.copy()
        # The yaw unwrapped over every step of the run (a turn may pass +-pi).
        yaws = np.unwrap(
            [quaternion_yaw(*(report.initial_q if state is None else state[0])[3:7])]
            + [quaternion_yaw(*q[3:7]) for q in report.q]
        )
        turned += float(yaws[-1] - yaws[0])
        max_slide = max(max_slide, float(np.max(getattr(simulator, "max_slide", 0.0))))
        unloaded = max(unloaded, longest_unloaded(report, prepared.schedule, config.time_step))
        for event in report.events:
            if event.kind in counts:
                counts[event.kind] += 1
        status = report.status
        state = (report.q[-1].copy(), report.v[-1].copy())
        if status != STATUS_OK:
            counts[EventKind.FALL] += status != STATUS_FELL  # diverged: counted as a fall
            break
    walked = float(state[0][0] - start[0]) if state is not None else 0.0
    walked_pose = (
        (float(state[0][0] - start[0]), float(state[0][1] - start[1]), turned)
        if state is not None
        else (0.0, 0.0, 0.0)
    )
    planned_pose = (0.0, 0.0, 0.0)
    if executed:
        first, last = executed[0].start_state, executed[-1].end_state
        planned_pose = (
            float(last.body_position[0] - first.body_position[0]),
            float(last.body_position[1] - first.body_position[1]),
            float(last.yaw - first.yaw),
        )
    return Walk(
        plans=plans,
        tips=counts[EventKind.TIP],
        slips=counts[EventKind.SLIP],
        falls=counts[EventKind.FALL],
        planned=sum(plan.command.length for plan in executed if plan.solver_status != "stop"),
        walked=walked,
        status=status,
        max_slide=max_slide,
        unloaded=unloaded,
        planned_pose=planned_pose,
        walked_pose=walked_pose,
    )
