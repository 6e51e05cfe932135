"""From lark parse trees of one statement to `rmc.compiler.frontend.ast` nodes, with spans.

The builders only rebuild the tree; they check nothing about names. The few purely syntactic
problems the grammar cannot express (a `pair_tail` not preceded by a robot name, a non-integer
dimension, a number beyond `limits.MAX_NUMBER` in magnitude) are collected in `problems`, never
raised.
"""

from __future__ import annotations

from lark import Token, Transformer_NonRecursive, v_args

from .. import ast
from ...diagnostics import Diagnostic, Label, Source, Span
from .limits import MAX_NUMBER


class _PairTail:
    """`R2 are blocked`: valid only right after `R1 and` (joined in `cond_and`)."""

    __slots__ = ("name", "tense", "span")

    def __init__(self, name: ast.Name, tense: str, span: Span):
        self.name, self.tense, self.span = name, tense, span


@v_args(meta=True)
class _Builder(Transformer_NonRecursive):
    def __init__(self, source: Source, base: int):
        super().__init__()
        self.source = source
        self.base = base
        self.problems: list[Diagnostic] = []

    def _span(self, meta) -> Span:
        return self.source.span(self.base + meta.start_pos, self.base + meta.end_pos)

    def _tok_span(self, tok: Token) -> Span:
        return self.source.span(self.base + tok.start_pos, self.base + tok.end_pos)

    def _name(self, tok: Token | None) -> ast.Name | None:
        return None if tok is None else ast.Name(str(tok), self._tok_span(tok))

    def _number(self, tok: Token) -> float:
        """The value of a NUMBER token; 0 (with a problem) beyond `MAX_NUMBER` in magnitude."""
        value = float(tok)      # digits beyond a float's range give inf, never an exception
        if abs(value) <= MAX_NUMBER:
            return value
        shown = str(tok) if len(tok) <= 24 else f"{str(tok)[:12]}... ({len(tok):,} characters)"
        self.problems.append(Diagnostic.error(
            "E0005", f"number out of range: `{shown}`",
            Label(self._tok_span(tok), f"more than {MAX_NUMBER:,.0f} in magnitude"),
            help=f"numbers (metres, metres per second, ...) lie between -{MAX_NUMBER:,.0f} and "
                 f"{MAX_NUMBER:,.0f}"))
        return 0.0

    def start(self, meta, children):
        return children[0]

    def name_list(self, meta, children):
        return tuple(self._name(t) for t in children)

    def article(self, meta, children):
        return str(children[0])


@v_args(meta=True)
class MapBuilder(_Builder):
    def map_header(self, meta, c):
        return ast.MapHeader(self._name(c[0]), span=self._span(meta))

    def dimension(self, meta, c):
        tok = c[0]
        text = str(tok)
        value = 0
        if text.lstrip("+-").isdigit():
            value = int(self._number(tok))
        else:
            self.problems.append(Diagnostic.error(
                "E0005", "the dimension must be a whole number",
                Label(self._tok_span(tok), "not a whole number"), help="write `dimension 2` or `dimension 3`"))
        return ast.DimensionDecl(value, span=self._span(meta))

    def boundary(self, meta, c):
        return ast.BoundaryDecl(c[0], span=self._span(meta))

    def region(self, meta, c):
        return ast.RegionDecl(self._name(c[0]), c[1], span=self._span(meta))

    def obstacle(self, meta, c):
        return ast.ObstacleDecl(self._name(c[0]), c[1], span=self._span(meta))

    def connect(self, meta, c):
        return ast.LinkDecl(True, self._name(c[0]), self._name(c[1]), span=self._span(meta))

    def disconnect(self, meta, c):
        return ast.LinkDecl(False, self._name(c[0]), self._name(c[1]), span=self._span(meta))

    def box(self, meta, c):
        return ast.BoxShape(c[0], c[1], span=self._span(meta))

    def polygon(self, meta, c):
        return ast.PolygonShape(tuple(c), span=self._span(meta))

    def polyhedron(self, meta, c):
        return ast.PolyhedronShape(tuple(c), span=self._span(meta))

    def mesh(self, meta, c):
        return ast.MeshShape(str(c[0])[1:-1], span=self._span(meta))

    def point(self, meta, c):
        return ast.Point(tuple(self._number(t) for t in c if t is not None), span=self._span(meta))


@v_args(meta=True)
class MissionBuilder(_Builder):
    # ---------------------------------------------------------------------------- declarations

    def mission_header(self, meta, c):
        return ast.MissionHeader(self._name(c[0]), span=self._span(meta))

    def use_map(self, meta, c):
        return ast.UseMap(str(c[0])[1:-1], span=self._span(meta))

    def robot_decl(self, meta, c):
        name, article, model, start = c
        return ast.RobotDecl((self._name(name),), self._name(model), self._name(start), plural=False,
                             article=article, span=self._span(meta))

    def robots_decl(self, meta, c):
        return ast.RobotDecl(c[0], self._name(c[1]), None, plural=True, span=self._span(meta))

    def start_decl(self, meta, c):
        return ast.StartDecl(self._name(c[0]), self._name(c[1]), span=self._span(meta))

    def model_decl(self, meta, c):
        name, article, base, params = c
        return ast.ModelDecl(self._name(name), self._name(base), params or (), article=article,
                             span=self._span(meta))

    def model_params(self, meta, c):
        return tuple(c)

    def model_param(self, meta, c):
        return ast.ModelParam(self._name(c[0]), self._number(c[1]), span=self._span(meta))

    def sensor_decl(self, meta, c):
        return ast.SensorDecl(self._name(c[0]), c[1] or (), span=self._span(meta))

    def action_decl(self, meta, c):
        return ast.ActionDecl(self._name(c[0]), c[1] or (), span=self._span(meta))

    def dynamic_obstacles(self, meta, c):
        return ast.DynamicObstacles(span=self._span(meta))

    def group_decl(self, meta, c):
        return ast.GroupDecl(self._name(c[0]), c[1], span=self._span(meta))

    # ------------------------------------------------------------------------------- sentences

    def robot_subject(self, meta, c):
        return ast.Subject(self._name(c[0]), span=self._span(meta))

    def each_subject(self, meta, c):
        return ast.Subject(None, span=self._span(meta))

    def patrols(self, meta, c):
        return ast.Patrols(c[0], c[1], span=self._span(meta))

    def visits(self, meta, c):
        return ast.Visits(c[0], regions=c[1], span=self._span(meta))

    def visits_group(self, meta, c):
        return ast.Visits(c[0], group=c[1], span=self._span(meta))

    def eventually_visits(self, meta, c):
        return ast.EventuallyVisits(c[0], self._name(c[1]), span=self._span(meta))

    def goes_and_stays(self, meta, c):
        return ast.GoesAndStays(c[0], self._name(c[1]), span=self._span(meta))

    def avoids(self, meta, c):
        return ast.Avoids(c[0], c[1], span=self._span(meta))

    def if_then(self, meta, c):
        return ast.IfThen(c[0], c[1], span=self._span(meta))

    def does_action(self, meta, c):
        return ast.DoesAction(c[0], self._name(c[1]), span=self._span(meta))

    def does_not_action(self, meta, c):
        return ast.DoesAction(c[0], self._name(c[1]), negated=True, span=self._span(meta))

    def goes_to(self, meta, c):
        return ast.GoesTo(c[0], self._name(c[1]), span=self._span(meta))

    def stays_there(self, meta, c):
        return ast.StaysThere(c[0], span=self._span(meta))

    def does_iff(self, meta, c):
        return ast.DoesIff(c[0], self._name(c[1]), c[2], span=self._span(meta))

    def does_not_unless(self, meta, c):
        return ast.DoesNotUnless(c[0], self._name(c[1]), c[2], span=self._span(meta))

    def always(self, meta, c):
        return ast.Always(c[0], span=self._span(meta))

    def never(self, meta, c):
        return ast.Always(c[0], negated=True, span=self._span(meta))

    def infinitely_often(self, meta, c):
        return ast.InfinitelyOften(c[0], span=self._span(meta))

    def assume_always(self, meta, c):
        return ast.Always(c[0], assumed=True, span=self._span(meta))

    def assume_infinitely_often(self, meta, c):
        return ast.InfinitelyOften(c[0], assumed=True, span=self._span(meta))

    def assume_starts(self, meta, c):
        return ast.AssumeStarts(c[0], c[1], span=self._span(meta))

    def bool_value(self, meta, c):
        return str(c[0]) == "true"

    # ------------------------------------------------------------------------------ conditions

    def cond(self, meta, c):
        return c[0] if len(c) == 1 else ast.OrC(tuple(c), span=self._span(meta))

    def cond_and(self, meta, c):
        args: list = []
        for item in c:
            if isinstance(item, _PairTail):
                prev = args[-1] if args else None
                if isinstance(prev, ast.SensorIs) and isinstance(prev.sensor, ast.Name):
                    first = ast.Subject(prev.sensor, span=prev.span)
                    second = ast.Subject(item.name, span=item.name.span)
                    args[-1] = ast.Blocked((first, second), item.tense, span=prev.span.to(item.span))
                    continue
                item = self._lone_pair(item)
            args.append(item)
        return args[0] if len(args) == 1 else ast.AndC(tuple(args), span=self._span(meta))

    def _lone_pair(self, item):
        if isinstance(item, _PairTail):
            verb = "are" if item.tense == "present" else "were"
            self.problems.append(Diagnostic.error(
                "E0002", f"`{verb} blocked` needs two robots",
                Label(item.span, f"expected `R1 and {item.name.text} {verb} blocked`"),
                help=f"write `R1 and R2 {verb} blocked` for a pairwise deadlock, "
                     f"or `{item.name.text} {'is' if verb == 'are' else 'was'} blocked` for one robot"))
            return ast.Blocked((ast.Subject(item.name, span=item.name.span),), item.tense, span=item.span)
        return item

    def not_c(self, meta, c):
        return ast.NotC(self._lone_pair(c[0]), span=self._span(meta))

    def rising(self, meta, c):
        return ast.Edge(True, self._lone_pair(c[0]), span=self._span(meta))

    def falling(self, meta, c):
        return ast.Edge(False, self._lone_pair(c[0]), span=self._span(meta))

    def paren(self, meta, c):
        return ast.Paren(c[0], span=self._span(meta))

    def true_c(self, meta, c):
        return ast.BoolConst(True, span=self._span(meta))

    def false_c(self, meta, c):
        return ast.BoolConst(False, span=self._span(meta))

    def _target(self, t):
        return self._name(t) if isinstance(t, Token) else t

    def sensor_is(self, meta, c):
        return ast.SensorIs(self._target(c[0]), span=self._span(meta))

    def pair_tail_present(self, meta, c):
        return _PairTail(self._name(c[0]), "present", self._span(meta))

    def pair_tail_past(self, meta, c):
        return _PairTail(self._name(c[0]), "past", self._span(meta))

    def _atom(kind, tense):
        def build(self, meta, c):
            return kind(c[0], self._target(c[1]), tense, span=self._span(meta))
        return build

    in_present = _atom(ast.InRegion, "present")
    in_past = _atom(ast.InRegion, "past")
    moving_present = _atom(ast.MovingTo, "present")
    moving_past = _atom(ast.MovingTo, "past")
    senses_present = _atom(ast.Senses, "present")
    senses_past = _atom(ast.Senses, "past")
    doing_present = _atom(ast.Doing, "present")
    doing_past = _atom(ast.Doing, "past")
    done_present = _atom(ast.HasDone, "present")
    done_past = _atom(ast.HasDone, "past")
    del _atom

    def blocked_present(self, meta, c):
        return ast.Blocked((c[0],), "present", span=self._span(meta))

    def blocked_past(self, meta, c):
        return ast.Blocked((c[0],), "past", span=self._span(meta))

    def any_group(self, meta, c):
        return ast.GroupRef("any", self._name(c[0]), span=self._span(meta))

    def all_group(self, meta, c):
        return ast.GroupRef("all", self._name(c[0]), span=self._span(meta))

    # --------------------------------------------------------------------------------- raw LTL

    def raw_ltl(self, meta, c):
        return ast.RawLtl(c[0], c[1], span=self._span(meta))

    def section(self, meta, c):
        return f"{c[0]} {c[1]}"

    def _binary(op):
        def build(self, meta, c):
            return ast.LBinary(op, c[0], c[1], span=self._span(meta))
        return build

    l_iff = _binary("<->")
    l_imp = _binary("->")
    l_or = _binary("|")
    l_and = _binary("&")
    del _binary

    def _unary(op):
        def build(self, meta, c):
            return ast.LUnary(op, c[-1], span=self._span(meta))
        return build

    l_not = _unary("!")
    l_always = _unary("[]")
    l_always_eventually = _unary("[]<>")
    l_eventually = _unary("<>")
    l_next = _unary("next")
    del _unary

    def l_paren(self, meta, c):
        return ast.LParen(c[0], span=self._span(meta))

    def l_true(self, meta, c):
        return ast.LConst(True, span=self._span(meta))

    def l_false(self, meta, c):
        return ast.LConst(False, span=self._span(meta))

    def l_in(self, meta, c):
        return ast.LIn(self._name(c[0]), self._name(c[1]), span=self._span(meta))

    def l_to(self, meta, c):
        return ast.LTo(self._name(c[0]), self._name(c[1]), span=self._span(meta))

    def lname(self, meta, c):
        return ast.LName(tuple(self._name(t) for t in c), span=self._span(meta))
