"""The forms of RML and the mistakes the parser explains: one table each, doubling as documentation.

`MISSION_FORMS` and `MAP_FORMS` list every statement form; upper-case words are placeholders. They
name the closest form when a line is not understood (E0001) and the intended form when a known one
goes wrong (E0002); the tests parse each of them with the placeholders filled in.

`MISTAKES` maps typical wrong lines to a message. A syntax error whose parser state matches the state
reached by one of the examples gets that entry's message instead of the generic "expected X after Y"
(the scheme of lark's `UnexpectedInput.match_examples`, with the example states computed once).
"""

from __future__ import annotations

from dataclasses import dataclass

MISSION_FORMS: tuple[str, ...] = (
    "mission NAME",
    'use map "FILE"',
    "robot R is a MODEL",
    "robot R is a MODEL starting in REGION",
    "robots R, R are MODEL",
    "R starts in REGION",
    "model NAME is a MODEL with KEY VALUE, KEY VALUE",
    "sensor SENSOR",
    "sensor SENSOR for R, R",
    "action ACTION",
    "action ACTION for R, R",
    "dynamic obstacles",
    "group GROUP is NAME, NAME",
    "R patrols REGION and REGION",
    "R visits REGION, REGION infinitely often",
    "R visits all GROUP infinitely often",
    "R visits any GROUP infinitely often",
    "R eventually visits REGION",
    "R goes to REGION and stays there",
    "R avoids REGION, REGION",
    "if COND then R does ACTION",
    "if COND then R does not ACTION",
    "if COND then R goes to REGION",
    "if COND then R stays there",
    "R does ACTION if and only if COND",
    "R does not ACTION unless COND",
    "always COND",
    "never COND",
    "infinitely often COND",
    "assume always COND",
    "assume infinitely often COND",
    "assume SENSOR starts false",
    "assume SENSOR starts true",
    "ltl env init: FORMULA",
    "ltl env safety: FORMULA",
    "ltl env liveness: FORMULA",
    "ltl sys init: FORMULA",
    "ltl sys safety: FORMULA",
    "ltl sys liveness: FORMULA",
)

# Conditions (COND above), strongest-binding last: `not` binds tightest, then `and`, then `or`.
CONDITION_FORMS: tuple[str, ...] = (
    "R is in REGION", "R was in REGION",
    "R is moving to REGION", "R was moving to REGION",
    "R senses SENSOR", "R sensed SENSOR",
    "SENSOR",
    "R is doing ACTION", "R was doing ACTION",
    "R has done ACTION", "R had done ACTION",
    "R is blocked", "R was blocked",
    "R and R are blocked", "R and R were blocked",
    "any GROUP", "all GROUP",
    "true", "false",
    "start of COND", "end of COND",
    "COND or COND", "COND and COND", "not COND", "(COND)",
)

# Raw LTL (FORMULA above): prefix operators bind tightest, then `&`, `|`, `->` (right-associative), `<->`.
FORMULA_FORMS: tuple[str, ...] = (
    "R in REGION", "R to REGION", "SENSOR", "R.SENSOR", "R.ACTION", "R.ACTION.done", "R.blocked",
    "R.R.blocked", "true", "false",
    "F <-> F", "F -> F", "F | F", "F & F", "!F", "next(F)", "[]F", "[]<>F", "(F)",
)

MAP_FORMS: tuple[str, ...] = (
    "map NAME",
    "dimension 2",
    "boundary SHAPE",
    "region NAME box P P",
    "region NAME polygon P P P",
    "region NAME polyhedron P P P P",
    'region NAME mesh "FILE"',
    "obstacle NAME box P P",
    "obstacle NAME polygon P P P",
    "obstacle NAME polyhedron P P P P",
    'obstacle NAME mesh "FILE"',
    "connect REGION REGION",
    "disconnect REGION REGION",
)

# What a name is, by the keyword before it (or before the list it is in).
NAME_ROLES: dict[str, str] = {
    "mission": "a mission name", "map": "a map name", "robot": "a robot name", "robots": "a robot name",
    "for": "a robot name", "then": "a robot name", "a": "a robot model name", "an": "a robot model name",
    "are": "a robot model name", "model": "a model name", "with": "a parameter name",
    "sensor": "a sensor name", "senses": "a sensor name", "sensed": "a sensor name",
    "assume": "a sensor name", "action": "an action name", "does": "an action name",
    "not": "an action name", "doing": "an action name", "done": "an action name",
    "group": "a group name", "any": "a group name", "all": "a group name",
    "is": "a region, sensor or action name", "in": "a region name", "to": "a region name",
    "patrols": "a region name", "visits": "a region name", "avoids": "a region name",
    "region": "a region name", "obstacle": "an obstacle name", "connect": "a region name",
    "disconnect": "a region name", ".": "a name",
}


@dataclass(frozen=True, slots=True)
class Mistake:
    kind: str                   # "mission" or "map"
    code: str
    message: str
    help: str | None
    examples: tuple[str, ...]


MISTAKES: tuple[Mistake, ...] = (
    # -------------------------------------------------------------------------------- missions
    Mistake("mission", "E0002", "expected `infinitely often` after the regions",
            'the form is "R visits REGION, REGION infinitely often"; for one visit, write '
            '"R eventually visits REGION"',
            ("nao1 visits kitchen", "nao1 visits kitchen, hall")),
    Mistake("mission", "E0002", "expected `infinitely often` after the group",
            'the form is "R visits all GROUP infinitely often"', ("nao1 visits all rooms",)),
    Mistake("mission", "E0002", "expected `and stays there` after the region",
            '"R goes to REGION" alone is the consequence of an `if`: write "if COND then R goes to '
            'REGION", or "R goes to REGION and stays there"', ("nao1 goes to kitchen",)),
    Mistake("mission", "E0002", "expected `then` after the condition",
            'the form is "if COND then R does ACTION" (or `goes to REGION`, `stays there`)',
            ("if alarm", "if alarm nao1 does pickup", "if nao1 is in hall", "if nao1 is in hall nao1")),
    Mistake("mission", "E0002", "expected what the robot does after the robot name",
            'after `then`, write "R does ACTION", "R does not ACTION", "R goes to REGION" or '
            '"R stays there"', ("if alarm then nao1", "if alarm then nao1 patrols")),
    Mistake("mission", "E0002", "expected `always`, `infinitely often` or `SENSOR starts false` after `assume`",
            'the forms are "assume always COND", "assume infinitely often COND" and '
            '"assume SENSOR starts false"', ("assume alarm", "assume nao1 is", "assume nao1.garbage is")),
    Mistake("mission", "E0002", "expected `if and only if COND` after the action",
            '"R does ACTION" alone is the consequence of an `if`: write "if COND then R does ACTION" or '
            '"R does ACTION if and only if COND"', ("nao1 does pickup",)),
    Mistake("mission", "E0002", "expected `unless COND` after the action",
            '"R does not ACTION" alone is the consequence of an `if`: write "R does not ACTION unless '
            'COND" or "if COND then R does not ACTION"', ("nao1 does not pickup",)),
    Mistake("mission", "E0002", "expected a section (`env` or `sys`, then `init`, `safety` or `liveness`)",
            'the form is "ltl sys safety: FORMULA"', ("ltl safety", "ltl sys: a", "ltl a")),
    Mistake("mission", "E0002", "expected `:` after the section", 'the form is "ltl sys safety: FORMULA"',
            ("ltl sys safety a",)),
    Mistake("mission", "E0002", "expected `(` after `next`",
            "write `next(F)`: the operand of `next` is always in parentheses", ("ltl sys safety: next a",)),
    Mistake("mission", "E0002", "expected `a` or `an` after `is`", 'the form is "robot R is a MODEL"',
            ("robot nao1 is humanoid",)),
    # ------------------------------------------------------------------------------------ maps
    Mistake("map", "E0005", "a point has 2 or 3 coordinates", "write `(x, y)` or `(x, y, z)`",
            ("region a box (0, 0, 0, 0", "region a box (0)")),
    Mistake("map", "E0005", "expected `,` between the coordinates", "write `(x, y)` or `(x, y, z)`",
            ("region a box (0 0", "region a box (0, 0 0")),
    Mistake("map", "E0005", "expected a number", "coordinates are decimals: `(0, 1.5)`, `(-2, 3)`",
            ("region a box (x", "region a box (0, x", "region a box (0, 0, x")),
    Mistake("map", "E0005", "expected a point `(x, y)` or `(x, y, z)`",
            'a box is given by two opposite corners: "box (x1, y1) (x2, y2)"',
            ("region a box", "region a box (0, 0)", "region a box x")),
    Mistake("map", "E0005", "a polygon needs at least 3 points", 'the form is "polygon P P P ..."',
            ("region a polygon", "region a polygon (0, 0)", "region a polygon (0, 0) (1, 0)")),
    Mistake("map", "E0005", "a polyhedron needs at least 4 points",
            'the form is "polyhedron P P P P ..." (the convex hull of the points)',
            ("region a polyhedron", "region a polyhedron (0, 0, 0)", "region a polyhedron (0, 0, 0) (1, 0, 0)",
             "region a polyhedron (0, 0, 0) (1, 0, 0) (0, 1, 0)")),
    Mistake("map", "E0002", "a box has exactly two corner points",
            'the form is "box (x1, y1) (x2, y2)"; for more points, use `polygon` or `polyhedron`',
            ("region a box (0, 0) (1, 1) (2, 2)",)),
    Mistake("map", "E0002", "expected a shape (`box`, `polygon`, `polyhedron` or `mesh`)",
            'for example "region hall box (0, 0) (2, 4)"', ("region a", "region a circle", "boundary", "obstacle a")),
    Mistake("map", "E0002", "expected a quoted file name after `mesh`", 'the form is `mesh "file.stl"`',
            ("region a mesh", "region a mesh a")),
)
