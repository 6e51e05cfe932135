"""Syntax trees of RML map files (`.rmap`) and mission files (`.rml`), with source spans.

Produced by `rmc.compiler.frontend.parser`, consumed by `rmc.compiler.frontend.maps` (maps), `rmc.compiler.frontend.lower`
(missions) and `rmc.compiler.frontend.format` (canonical printing). Nodes are frozen values; `span` never takes
part in equality, so a file and its canonical reformatting have equal trees.

Tense (docs/language.md, "Conditions"): `tense` is "present" or "past". Inside safety sentences the present
tense is about the next state and the past tense about the current one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from ..diagnostics import Span

_span = field(default=None, compare=False, hash=False, repr=False)


@dataclass(frozen=True, slots=True)
class Name:
    text: str
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class GroupRef:
    """`any G` / `all G` where a region, sensor or action is expected (quant is "any" or "all")."""

    quant: str
    group: Name
    span: Span | None = _span


NameOrGroup = Union[Name, GroupRef]


@dataclass(frozen=True, slots=True)
class Comment:
    """A `#` comment; `line` is 1-based; `trailing` when code precedes it on the same line."""

    text: str
    line: int
    trailing: bool


# ------------------------------------------------------------------------------------------ maps

@dataclass(frozen=True, slots=True)
class Point:
    coords: tuple[float, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class BoxShape:
    lo: Point
    hi: Point
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class PolygonShape:
    points: tuple[Point, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class PolyhedronShape:
    points: tuple[Point, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class MeshShape:
    path: str
    span: Span | None = _span


Shape = Union[BoxShape, PolygonShape, PolyhedronShape, MeshShape]


@dataclass(frozen=True, slots=True)
class MapHeader:
    name: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class DimensionDecl:
    value: int
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class BoundaryDecl:
    shape: Shape
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class RegionDecl:
    name: Name
    shape: Shape
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class ObstacleDecl:
    name: Name
    shape: Shape
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LinkDecl:
    """`connect A B` (connect=True) or `disconnect A B`."""

    connect: bool
    a: Name
    b: Name
    span: Span | None = _span


MapItem = Union[MapHeader, DimensionDecl, BoundaryDecl, RegionDecl, ObstacleDecl, LinkDecl]


@dataclass(frozen=True, slots=True)
class MapFile:
    path: str
    items: tuple[MapItem, ...]
    comments: tuple[Comment, ...] = field(default=(), compare=False)


# ------------------------------------------------------------------------------------ conditions

@dataclass(frozen=True, slots=True)
class Subject:
    """A robot name, or `each robot` / `every robot` (name is None): the sentence repeats per robot."""

    name: Name | None
    span: Span | None = _span

    @property
    def is_each(self) -> bool:
        return self.name is None


@dataclass(frozen=True, slots=True)
class InRegion:
    """`R is in X` / `R was in X` (completion)."""

    subject: Subject
    region: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class MovingTo:
    """`R is moving to X` / `R was moving to X` (activation)."""

    subject: Subject
    region: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Senses:
    """`R senses S` / `R sensed S` (per-robot sensor)."""

    subject: Subject
    sensor: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class SensorIs:
    """A bare global sensor `S` (or `any G`/`all G` of global sensors)."""

    sensor: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Doing:
    """`R is doing A` / `R was doing A` (activation)."""

    subject: Subject
    action: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class HasDone:
    """`R has done A` / `R had done A` (completion)."""

    subject: Subject
    action: NameOrGroup
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Blocked:
    """`R is blocked` (singleton deadlock) or `R1 and R2 are blocked` (pairwise); `was`/`were` past."""

    subjects: tuple[Subject, ...]
    tense: str = "present"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class BoolConst:
    value: bool
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class NotC:
    arg: "Cond"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class AndC:
    args: tuple["Cond", ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class OrC:
    args: tuple["Cond", ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Edge:
    """`start of C` (rising=True) or `end of C` (falling edge)."""

    rising: bool
    arg: "Cond"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Paren:
    """Parentheses written by the user (kept for faithful formatting)."""

    arg: "Cond"
    span: Span | None = _span


Cond = Union[InRegion, MovingTo, Senses, SensorIs, Doing, HasDone, Blocked, BoolConst, NotC, AndC,
             OrC, Edge, Paren]


# -------------------------------------------------------------------------------------- raw LTL

@dataclass(frozen=True, slots=True)
class LName:
    """A raw-LTL proposition: dotted name parts (`nao1.garbage`, `nao1.pickup.done`, `alarm`)."""

    parts: tuple[Name, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LIn:
    """`R in REGION` (completion)."""

    robot: Name
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LTo:
    """`R to REGION` (activation)."""

    robot: Name
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LConst:
    value: bool
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LUnary:
    """op is one of "!", "next", "[]", "[]<>", "<>" (the last is rejected as outside GR(1))."""

    op: str
    arg: "LExpr"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LBinary:
    """op is one of "&", "|", "->", "<->"."""

    op: str
    lhs: "LExpr"
    rhs: "LExpr"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class LParen:
    arg: "LExpr"
    span: Span | None = _span


LExpr = Union[LName, LIn, LTo, LConst, LUnary, LBinary, LParen]


# ------------------------------------------------------------------------------ mission items

@dataclass(frozen=True, slots=True)
class MissionHeader:
    name: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class UseMap:
    path: str
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class RobotDecl:
    """`robot R is a M [starting in X]` (one name) or `robots R1, R2 are M` (several)."""

    names: tuple[Name, ...]
    model: Name
    start: Name | None = None
    plural: bool = False
    article: str = "a"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class StartDecl:
    """`R starts in X`."""

    robot: Name
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class ModelParam:
    key: Name
    value: float
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class ModelDecl:
    """`model M is a BASE with KEY VALUE, KEY VALUE` (an RML extension: a stdlib model, adjusted)."""

    name: Name
    base: Name
    params: tuple[ModelParam, ...] = ()
    article: str = "a"
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class SensorDecl:
    name: Name
    robots: tuple[Name, ...] = ()
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class ActionDecl:
    name: Name
    robots: tuple[Name, ...] = ()
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class DynamicObstacles:
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class GroupDecl:
    name: Name
    members: tuple[Name, ...]
    span: Span | None = _span


# Sentences. Region lists hold names (a group name in a list stands for its members).

@dataclass(frozen=True, slots=True)
class Patrols:
    """`R patrols A and B`."""

    subject: Subject
    regions: tuple[Name, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Visits:
    """`R visits A, B infinitely often` (regions) or `R visits all|any G infinitely often` (group)."""

    subject: Subject
    regions: tuple[Name, ...] = ()
    group: GroupRef | None = None
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class EventuallyVisits:
    subject: Subject
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class GoesAndStays:
    subject: Subject
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Avoids:
    subject: Subject
    regions: tuple[Name, ...]
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class DoesAction:
    """Consequence `R does A` / `R does not A`."""

    subject: Subject
    action: Name
    negated: bool = False
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class GoesTo:
    """Consequence `R goes to X` (makes the `if` sentence a liveness goal)."""

    subject: Subject
    region: Name
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class StaysThere:
    """Consequence `R stays there` (keep the current activation)."""

    subject: Subject
    span: Span | None = _span


Consequence = Union[DoesAction, GoesTo, StaysThere]


@dataclass(frozen=True, slots=True)
class IfThen:
    cond: Cond
    then: Consequence
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class DoesIff:
    """`R does A if and only if COND`."""

    subject: Subject
    action: Name
    cond: Cond
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class DoesNotUnless:
    """`R does not A unless COND`."""

    subject: Subject
    action: Name
    cond: Cond
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class Always:
    """`always COND` or `never COND` (negated=True); `assume always COND` when assumed=True."""

    cond: Cond
    negated: bool = False
    assumed: bool = False
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class InfinitelyOften:
    """`infinitely often COND`; `assume infinitely often COND` when assumed=True."""

    cond: Cond
    assumed: bool = False
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class AssumeStarts:
    """`assume S starts false|true` (S a global sensor or `R.S`, given as dotted parts)."""

    sensor: LName
    value: bool
    span: Span | None = _span


@dataclass(frozen=True, slots=True)
class RawLtl:
    """`ltl SECTION: FORMULA`; section is one of "env init", "env safety", ..., "sys liveness"."""

    section: str
    formula: LExpr
    span: Span | None = _span


Sentence = Union[Patrols, Visits, EventuallyVisits, GoesAndStays, Avoids, IfThen, DoesIff,
                 DoesNotUnless, Always, InfinitelyOften, AssumeStarts, RawLtl]

MissionItem = Union[MissionHeader, UseMap, RobotDecl, StartDecl, ModelDecl, SensorDecl, ActionDecl,
                    DynamicObstacles, GroupDecl, Sentence]


@dataclass(frozen=True, slots=True)
class MissionFile:
    path: str
    items: tuple[MissionItem, ...]
    comments: tuple[Comment, ...] = field(default=(), compare=False)
