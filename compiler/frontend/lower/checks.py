"""Checks of the result: regions too small for a robot (`check_room`) and goals unreachable from a
robot's start region (`check_goals`)."""

from __future__ import annotations

from ...diagnostics import Diagnostic, Label, Span
from ..room import Room


class _ChecksMixin:
    """The room and reachability checks (a mixin of `_Lowerer`)."""

    # ---------------------------------------------------------------- result

    def check_room(self) -> None:
        """Regions too small for a robot (2D robots on 2D maps): E0406 when the robot must be there
        (its start region, a goal, or every way from its start to a goal crosses such regions);
        W0407 for the others it does not avoid (the strategy may still send it there)."""
        ws = self.sym.workspace
        robots = [r for r in self.sym.robots.values() if r.model.dimension == ws.dimension == 2]
        if not robots:
            return
        room = Room(ws)
        graph = dict(ws.adjacency)
        goals: dict[str, dict[str, Span | None]] = {r.name: {} for r in robots}
        for robot, region, span in self.goals:
            if robot in goals:
                goals[robot].setdefault(region, span)
        for r in robots:
            radius = r.model.radius + self.options.planner_margin
            found = {name: room.fits(name, radius) for name in self.sym.regions}
            small = {name for name, (fits, _) in found.items() if not fits}
            if not small:
                continue
            why = (f"`{r.name}` (model `{r.model.name}`, radius {r.model.radius:g} m) needs a disc of radius "
                   f"{radius:g} m clear of walls and obstacles: its radius plus the planner's tracking "
                   f"margin {self.options.planner_margin:g} m")

            def too_small(names: list[str], where: Span | None, label: str) -> None:
                labels = [Label(where, label)] if where is not None else []
                if r.span is not None and (where is None or where.line != r.span.line):
                    labels.append(Label(r.span, f"`{r.name}` declared here"))
                shown = ", ".join(f"`{n}`" for n in names)
                many = len(names) > 1
                room_notes = tuple(f"in `{n}` the robot's centre is at most about {found[n][1]:.3g} m from "
                                   "the nearest wall or obstacle" for n in names[:4])
                self.reporter.report(Diagnostic.error(
                    "E0406", f"region{'s' * many} {shown} {'are' if many else 'is'} too small for robot "
                             f"`{r.name}`", *labels,
                    help=f"widen {shown} in the map, or use a smaller robot model",
                    notes=(why,) + room_notes))

            reported = set()
            if r.start in small:
                too_small([r.start], self.start_spans.get(r.name), f"`{r.name}` starts here")
                reported.add(r.start)
            for name, span in goals[r.name].items():
                if name in small and name not in reported:
                    too_small([name], span, f"`{r.name}` must go to `{name}`")
                    reported.add(name)
            if r.start is not None and r.start not in small:
                seen = _reachable(graph, [r.start], small)
                for name, span in goals[r.name].items():
                    if name in seen or name in small:
                        continue
                    # the too-small regions next to where the robot can go, from which the goal is
                    # reachable (in the map, not counting sizes)
                    ways = [n for n in self.sym.regions if n in small
                            and any(m in seen for m in graph[n]) and name in _reachable(graph, [n], seen)]
                    if ways:
                        too_small(ways, span, f"every way from `{r.start}` to `{name}` crosses "
                                              f"{'them' if len(ways) > 1 else 'it'}")
                        reported.update(ways)
            rest = [n for n in self.sym.regions
                    if n in small and n not in reported and n not in self.avoided.get(r.name, ())]
            if rest:
                shown = ", ".join(f"`{n}`" for n in rest[:8]) + (", ..." if len(rest) > 8 else "")
                many = len(rest) > 1
                self.warning("W0407", f"region{'s' * many} {shown} {'are' if many else 'is'} too small for "
                             f"robot `{r.name}`", r.span, "it cannot enter " + ("them" if many else "it"),
                             help=f"the strategy may still send `{r.name}` there: add `{r.name} avoids "
                                  f"{', '.join(rest[:8])}`, or widen {'them' if many else 'it'} in the map",
                             notes=(why,))

    def check_goals(self) -> None:
        graph = dict(self.sym.workspace.adjacency)
        reachable: dict[str, set[str]] = {}
        for robot, region, span in self.goals:
            start = self.sym.robots[robot].start
            if start is None:
                continue
            if start not in reachable:
                seen, todo = {start}, [start]
                while todo:
                    for n in graph.get(todo.pop(), ()):
                        if n not in seen:
                            seen.add(n)
                            todo.append(n)
                reachable[start] = seen
            if region not in reachable[start]:
                self.warning("W0405", f"`{robot}` cannot reach `{region}` from its start region `{start}`",
                             span, "this goal is unreachable",
                             help="connect the regions in the map (`connect A B`) or change the goal")


def _reachable(graph: dict[str, tuple[str, ...]], start: list[str], avoid: set[str]) -> set[str]:
    """The regions reachable from `start` without entering `avoid`."""
    seen, todo = set(start), list(start)
    while todo:
        for n in graph.get(todo.pop(), ()):
            if n not in seen and n not in avoid:
                seen.add(n)
                todo.append(n)
    return seen
