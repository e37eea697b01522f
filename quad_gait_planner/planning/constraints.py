"""The gait NLP's constraint families: one record per family, one registry that everything reads.

A family is a ``ConstraintFamily``: what it bounds (``quantity``, CasADi expressions built from
the symbolic model's per-sample quantities; an output of ``symbolic_model.keypoint_function``
named after the family), its slack rows (``rows``, >= 0 where it holds), how the NLP aggregates
them, a comparable amount of violation and how a failure reason names it.  ``FAMILIES`` is the
shipped registry, in order; ``NlpOptions.families`` defaults to it, and the NLP (``nlp.GaitNlp``:
its rows, its check, the worst violation), the key-point function's outputs, the planner's
1 kHz re-check and its failure reasons (``planner.Planner``) all take the families from there.

## Add a constraint

A constraint family is one `ConstraintFamily` record (`quad_gait_planner/planning/constraints.py`):
1. `quantity(s)`: what it bounds at a sample, an SX column built from the symbolic model's
   `SampleQuantities` `s` (`s.joints`, `s.body_p`, `s.feet_p`, `s.placements`, `s.zmp`, ...).
2. `rows(value, context)`: its slack rows, >= 0 where it holds, from the quantity at samples (rows
   x samples, numpy or CasADi; `stack_rows` stacks either); limits in `context.robot`, `.options`.
3. `name`, `rows_per_sample`, `unit`, `violation_unit` (a comparable violation), the aggregation
   (`SoftMinimum(sharpness)` if the gait's variables move the rows, `AtZmpSlots(length)` for one
   row per sample that needs the dynamics, else `RecheckOnly()`),
   `reason` (a format string of `{row}`, `{amount}`, `{unit}`) and `row_labels(robot)`.
4. Plan with it: `PlannerConfig(nlp=NlpOptions(families=FAMILIES + (family,)))`, or ship it in
   `FAMILIES`; `families_named("zmp", "reach", ...)` selects families by name.  The changed model
   compiles once (cached by content hash); `test/test_constraint_registry.py` adds two toy
   families.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence, Union

import casadi as ca
import numpy as np

from ..gait.support_polygon import SupportPolygon

if TYPE_CHECKING:
    from ..model.robot_model import RobotModel
    from .nlp import NlpOptions
    from .symbolic_model import SampleQuantities

EDGES = 4
"""Half-planes per support polygon (a triangle adds a spare one, see ``polygon_halfplanes``)."""
SPARE_EDGE_OFFSET = 10.0
"""[m] How far outward a triangle's spare half-plane lies."""


def polygon_halfplanes(feet: np.ndarray, stance: tuple[int, ...]) -> np.ndarray:
    """EDGES x 3 rows (n_x, n_y, offset) of the support polygon of the stance feet [m]."""
    normals, offsets = SupportPolygon.from_points(
        np.asarray(feet)[list(stance), :2]
    ).edge_halfplanes()
    rows = np.column_stack([normals, offsets])
    # A triangle's spare row repeats an edge moved 10 m outward: never the nearest edge, and never
    # an active constraint that duplicates another (which would make the NLP degenerate).
    spare = rows[-1:] - [0.0, 0.0, SPARE_EDGE_OFFSET]
    return np.vstack([rows, np.repeat(spare, EDGES - len(rows), axis=0)])


def stack_rows(*parts: Any) -> Any:
    """Row blocks one under the other: numpy arrays by ``np.vstack``, CasADi ones by
    ``vertcat``."""
    if all(isinstance(part, np.ndarray) for part in parts):
        return np.vstack(parts)
    return ca.vertcat(*parts)


# --- aggregations: how the NLP holds a family's rows ---------------------------------------------
@dataclass(frozen=True)
class ExchangeRows:
    """Every row exact: the NLP holds a few (sample, row) pairs, the exchange method's slots, and
    moves them until no sample falls below the epigraph margin s.  The ZMP's aggregation: its
    rows take the support polygons' half-planes, which the NLP's parameters carry."""


@dataclass(frozen=True)
class SoftMinimum:
    """One NLP row per phase: the Kreisselmeier-Steinhauser soft minimum of the family's rows at
    the phase's kinematic slots, at most ln(rows) / sharpness below their smallest entry and
    never above it; sharpness [1 / the family's unit]."""

    sharpness: float

    def symbolic(self, column: Any) -> Any:
        """The soft minimum of a CasADi column."""
        low = ca.mmin(column)
        return low - ca.log(ca.sum1(ca.exp(-self.sharpness * (column - low)))) / self.sharpness

    def numeric(self, slack: np.ndarray) -> np.ndarray:
        """The soft minimum of every row of a numpy array (the numeric twin of ``symbolic``)."""
        low = slack.min(axis=1)
        return (
            low
            - np.log(np.exp(-self.sharpness * (slack - low[:, None])).sum(axis=1)) / self.sharpness
        )


@dataclass(frozen=True)
class RecheckOnly:
    """No NLP rows: checked by the planner's dense re-check alone.  For rows that the gait's
    variables (per, yh) do not move, so that no solve could mend them; a violation fails the plan.
    """


@dataclass(frozen=True)
class AtZmpSlots:
    """One NLP row per ZMP slot, at the slot's sample: for rows that need the whole-body
    dynamics the ZMP's function computes anyway (the contact force), where a kinematic slot would
    cost a dynamics evaluation of its own.  The slots are chosen by the ZMP's margin and by these
    rows (``length`` [m] per unit of the family: how they weigh against the ZMP's distances)."""

    length: float


Aggregation = Union[ExchangeRows, SoftMinimum, RecheckOnly, AtZmpSlots]


@dataclass(frozen=True)
class RowContext:
    """What a family's rows are measured against: robot (its joint limits), options (the
    ``NlpOptions``: margins, clearances) and, for the ZMP's rows, halfplanes: (n_x, n_y, offset)
    of each row's support-polygon edge, each broadcastable against one row of the ZMP's columns."""

    robot: "RobotModel"
    options: "NlpOptions"
    halfplanes: Optional[tuple[Any, Any, Any]] = None


@dataclass(frozen=True)
class ConstraintFamily:
    """One constraint family of the gait NLP and of the planner's re-check.

    name: its key everywhere (the key-point function's output, ``NlpResult.constraints``, extra
        margins, failure reasons); rows_per_sample: slack rows per sample; unit: theirs ("m",
        "rad", "-"); violation_unit [unit]: a comparable amount of violation, for naming the worst
        family of a solve and for how closely a kinematic row's slots must hold;
    aggregation: ``ExchangeRows`` (the ZMP's), ``SoftMinimum(sharpness)``, ``AtZmpSlots`` or
        ``RecheckOnly``;
    quantity(s) -> SX column: what the family bounds at one sample, from the symbolic model's
        ``SampleQuantities``; compiled into the key-point function;
    rows(value, context) -> rows_per_sample x samples: the slack rows, >= 0 where the constraint
        holds, from the quantity at samples (its rows x samples: numpy in the checks, CasADi MX in
        the NLP) and a ``RowContext``;
    reason: how a failure reason names a violated row, a format string of {row} (its label),
        {amount} (the violation [unit]), {unit} and, for the ZMP, {margin} [m];
    row_labels(robot): a label per row for {row} (default: the row's index).
    """

    name: str
    rows_per_sample: int
    unit: str
    violation_unit: float
    aggregation: Aggregation
    quantity: Callable[["SampleQuantities"], Any]
    rows: Callable[[Any, RowContext], Any]
    reason: str
    row_labels: Optional[Callable[["RobotModel"], Sequence[str]]] = None

    def describe(self, robot: "RobotModel", row: int, amount: float, **fields: Any) -> str:
        """``name: reason`` for a violation of ``amount`` [unit] at slack row ``row``."""
        label = self.row_labels(robot)[row] if self.row_labels is not None else str(row)
        return f"{self.name}: " + self.reason.format(
            row=label, amount=amount, unit=self.unit, **fields
        )


# --- the shipped families ----------------------------------------------------------------------
def _zmp(s: "SampleQuantities") -> Any:
    return s.zmp


def _zmp_rows(zmp: Any, context: RowContext) -> Any:
    """The ZMP's signed distance [m] inside each row's edge: n_x zmp_x + n_y zmp_y - offset."""
    n_x, n_y, offset = context.halfplanes
    return n_x * zmp[0, :] + n_y * zmp[1, :] - offset


def _joints(s: "SampleQuantities") -> Any:
    return s.joints


def _joint_limit_rows(joints: Any, context: RowContext) -> Any:
    """Every joint's distance [rad] above its lower limit, then below its upper limit."""
    robot = context.robot
    return stack_rows(joints - robot.lower_limit[:, None], robot.upper_limit[:, None] - joints)


def _reach(s: "SampleQuantities") -> Any:
    return s.reach


def _reach_rows(reach: Any, context: RowContext) -> Any:
    """The reach residuals past their margins: the knee's two per leg by reach_margin."""
    margin = context.options.reach_margin
    return reach - np.tile([0.0, margin, margin], 4)[:, None]


def _knee_heights(s: "SampleQuantities") -> Any:
    """World z [m] of every knee joint (the kfe joint's placement)."""
    return ca.vertcat(*[s.placements[ids[2]][1][2] for ids in s.robot.leg_joint_ids])


def _knee_rows(knee: Any, context: RowContext) -> Any:
    return knee - context.options.knee_clearance


def _foot_heights(s: "SampleQuantities") -> Any:
    """World z [m] of every foot key point."""
    return s.feet_p[2::3]


def _foot_rows(feet: Any, context: RowContext) -> Any:
    return feet


def _contact_force(s: "SampleQuantities") -> Any:
    """The ground's force on the robot in units of its weight (world axes)."""
    weight = s.robot.total_mass * float(-s.robot.model.gravity.linear[2])
    return s.contact_force / weight


FRICTION_LENGTH = 0.1
"""[m] per weight of friction slack: the friction rows' scale, so that the NLP weighs them like
the ZMP's distances (a tangential force 1 % of the weight beyond the cone is 1 mm); unscaled, a
speed search from a step too short for the friction cone diverged."""


def _friction_rows(force: Any, context: RowContext) -> Any:
    """FRICTION_LENGTH ((mu F_z)^2 - |F_xy|^2) / (2 mu) [m], the force in weights, mu = mu_plan:
    >= 0 exactly inside the friction cone of mu_plan, which every foot meets when loaded in
    proportion (``gait.foot_loads``); near the cone (F_z about one weight) it is FRICTION_LENGTH
    (mu F_z - |F_xy|).  Squared rather than a norm: smooth where the tangential force vanishes
    (a norm's curvature there misled IPOPT's quasi-Newton steps)."""
    mu = context.options.mu_plan
    cone = (mu * force[2:3, :]) ** 2 - force[0:1, :] ** 2 - force[1:2, :] ** 2
    return FRICTION_LENGTH * cone / (2.0 * mu)


def _leg_of_each(per_leg: int) -> Callable[["RobotModel"], Sequence[str]]:
    return lambda robot: [leg for leg in robot.leg_names for _ in range(per_leg)]


ZMP = ConstraintFamily(
    "zmp",
    EDGES,
    "m",
    0.01,
    ExchangeRows(),
    _zmp,
    _zmp_rows,
    "the ZMP is {amount:.4f} {unit} short of the {margin:.3f} {unit} margin",
)
JOINT_LIMITS = ConstraintFamily(
    "joint_limits",
    24,
    "rad",
    0.05,
    SoftMinimum(300.0),
    _joints,
    _joint_limit_rows,
    "joint {row} exceeds its limit by {amount:.4f} {unit}",
    lambda robot: list(robot.joint_names) * 2,
)
REACH = ConstraintFamily(
    "reach",
    12,
    "-",
    0.05,
    SoftMinimum(1000.0),
    _reach,
    _reach_rows,
    "the foot of leg {row} is out of reach (residual {amount:.4g})",
    _leg_of_each(3),
)
KNEE_CLEARANCE = ConstraintFamily(
    "knee_clearance",
    4,
    "m",
    0.01,
    SoftMinimum(4000.0),
    _knee_heights,
    _knee_rows,
    "the knee of leg {row} is {amount:.4f} {unit} below the clearance",
    _leg_of_each(1),
)
SWING_CLEARANCE = ConstraintFamily(
    "swing_clearance",
    4,
    "m",
    0.01,
    RecheckOnly(),
    _foot_heights,
    _foot_rows,
    "the foot of leg {row} is {amount:.4f} {unit} below the ground",
    _leg_of_each(1),
)

FRICTION = ConstraintFamily(
    "friction",
    1,
    "m",
    0.01,
    AtZmpSlots(10.0),
    _contact_force,
    _friction_rows,
    "the contact force is {amount:.4f} {unit} outside the friction cone of mu_plan (0.1 m per "
    "weight of tangential force)",
)
FOOT_LOAD = ConstraintFamily(
    "foot_load",
    EDGES,
    "m",
    0.01,
    ExchangeRows(),
    _zmp,
    _zmp_rows,
    "the ZMP is {amount:.4f} {unit} short of where every stance foot carries {share:.1%} of the "
    "weight",
)
"""Every stance foot's share of the vertical force at least ``NlpOptions.min_foot_load``: the
ZMP kept inside the support polygon shrunk about its feet's centroid (``gait.foot_loads``).  Not
a family of the registry: the NLP holds its rows at the ZMP's slots (a second row per slot) when
min_foot_load > 0, and this record names them."""

FAMILIES: tuple[ConstraintFamily, ...] = (
    ZMP,
    JOINT_LIMITS,
    REACH,
    KNEE_CLEARANCE,
    SWING_CLEARANCE,
    FRICTION,
)
"""The shipped families, in the order the re-check tries them (the ZMP first: it is the NLP's
objective and its exchange)."""
REGISTRY: Mapping[str, ConstraintFamily] = MappingProxyType(
    {family.name: family for family in FAMILIES}
)
"""The shipped families by name."""


def families_named(
    *names: str, registry: Mapping[str, ConstraintFamily] = REGISTRY
) -> tuple[ConstraintFamily, ...]:
    """The families of ``registry`` with these names, in this order (a switch by name: leave a
    name out to plan without that family)."""
    unknown = [name for name in names if name not in registry]
    if unknown:
        raise ValueError(
            f"families: unknown constraint families {unknown}; expected some of {list(registry)}"
        )
    return tuple(registry[name] for name in names)


def check_families(families: Sequence[ConstraintFamily]) -> None:
    """Raise ValueError, naming the family and the field, unless the NLP can hold these families:
    the ZMP's ``ExchangeRows`` family first and only there, at least one ``SoftMinimum`` family
    (the kinematic exchange's working set is chosen by them), distinct names."""
    families = tuple(families)
    if not families or not all(isinstance(family, ConstraintFamily) for family in families):
        raise ValueError("families: expected a non-empty sequence of ConstraintFamily records")
    names = [family.name for family in families]
    if len(set(names)) != len(names):
        raise ValueError(f"families: names must be distinct, got {names}")
    if not isinstance(families[0].aggregation, ExchangeRows):
        raise ValueError(
            f"families: the first family must be the ZMP's (ExchangeRows), got {names[0]!r}"
        )
    for family in families:
        where = f"families: {family.name!r}"
        if not family.name.isidentifier():
            raise ValueError(f"{where}: the name must be an identifier")
        if family is not families[0] and isinstance(family.aggregation, ExchangeRows):
            raise ValueError(f"{where}: only the first family (the ZMP's) has ExchangeRows")
        if not isinstance(
            family.aggregation, (ExchangeRows, SoftMinimum, RecheckOnly, AtZmpSlots)
        ):
            raise ValueError(
                f"{where}: aggregation must be ExchangeRows, SoftMinimum, RecheckOnly or "
                "AtZmpSlots"
            )
        if isinstance(family.aggregation, AtZmpSlots) and family.rows_per_sample != 1:
            raise ValueError(f"{where}: an AtZmpSlots family has one row per sample")
        if (
            isinstance(family.rows_per_sample, bool)
            or not isinstance(family.rows_per_sample, int)
            or family.rows_per_sample < 1
        ):
            raise ValueError(
                f"{where}: rows_per_sample must be a positive integer, "
                f"got {family.rows_per_sample!r}"
            )
        if not family.violation_unit > 0.0:
            raise ValueError(
                f"{where}: violation_unit must be positive, got {family.violation_unit!r}"
            )
        if isinstance(family.aggregation, SoftMinimum) and not family.aggregation.sharpness > 0.0:
            raise ValueError(f"{where}: the soft minimum's sharpness must be positive")
    if not any(isinstance(family.aggregation, SoftMinimum) for family in families):
        raise ValueError(
            "families: at least one SoftMinimum family is needed (the kinematic rows)"
        )
