"""Terminal rendering (rich) of command summaries; the data comes from the CLI as plain dicts."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from .ir import SECTION_TITLES


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def render_map(console: Console, s: dict) -> None:
    console.print(f"[bold]map[/bold] {s['map']}: {s['dimension']}D, {_count(len(s['regions']), 'region')}, "
                  f"{_count(len(s['obstacles']), 'static obstacle')}")
    table = Table("region", "adjacent to", title="Adjacency", title_justify="left")
    for region in s["regions"]:
        table.add_row(region, ", ".join(s["adjacency"][region]) or "(none)")
    console.print(table)


def render_check(console: Console, s: dict) -> None:
    console.print(f"[bold]mission[/bold] {s['mission']}  ({s['file']})")
    robots = Table("robot", "model", "start", "radius (m)", "max speed (m/s)", title="Robots",
                   title_justify="left")
    for r in s["robots"]:
        robots.add_row(r["name"], r["model"], r["start"] or "(anywhere)", f"{r['radius']:g}",
                       f"{r['max_speed']:g}")
    console.print(robots)
    render_map(console, s)
    extras = []
    if s["sensors"]:
        extras.append("sensors: " + ", ".join(s["sensors"]))
    if s["actions"]:
        extras.append("actions: " + ", ".join(s["actions"]))
    extras.append("dynamic obstacles: " + ("yes" if s["dynamic_obstacles"] else "no"))
    console.print("; ".join(extras))
    variables = Table("side", "variables", "Boolean bits", "names", title="Variables", title_justify="left")
    for side, title in (("env", "environment (inputs)"), ("sys", "system (outputs)")):
        v = s["variables"][side]
        variables.add_row(title, str(len(v["variables"])), str(v["bits"]), ", ".join(v["variables"]))
    console.print(variables)
    console.print("GR(1) formulas after the passes: " + (", ".join(s["passes"]) or "none"))
    formulas = Table("section", "formulas")
    for section, count in s["formulas"].items():
        formulas.add_row(SECTION_TITLES[section], str(count))
    console.print(formulas)
    if s.get("memory_propositions"):
        console.print(f"deadlock memories: {s['memory_propositions']} propositions "
                      f"(of {s['propositions']['total']} Boolean variables)")
    if "realizable" in s:
        console.print(_verdict(s) + f" (GR(1) synthesis in {s['seconds']:.2f} s, "
                      f"{s['bdd_nodes_peak']:,} BDD nodes at peak)")
    sentences = s.get("revision_sentences") or []
    if sentences:
        console.print(f"mined {_count(len(sentences), 'deadlock assumption')} "
                      f"(run `rmc explain {s['file']}` for the table and the map):")
        for text in sentences:
            console.print(f"  - {text}")
        _forbidden(console, s)
    if s.get("problem"):
        console.print(s["problem"])


def _forbidden(console: Console, s: dict) -> None:
    """The measure of how much the mined assumptions forbid (`revise.Forbidden`)."""
    if s.get("forbidden_fraction") is None or not s.get("forbidden_pairs", {}).get("pairs"):
        return
    pairs = s["forbidden_pairs"]
    console.print(f"forbidden fraction {s['forbidden_fraction']:.2f}: a first deadlock is forbidden on "
                  f"{100 * s['forbidden_fraction']:.0f}% of the robots' transitions as they run when nothing "
                  f"blocks them (mean over {pairs['pairs']} (deadlock input, robot, transition) cases, "
                  f"{pairs['touched']} of them forbidden at least in part; docs/deadlock.md)")


def _verdict(s: dict) -> str:
    after = "[bold green]realizable[/]" if s["realizable"] else "[bold red]unrealizable[/]"
    before = s.get("realizable_before_revision", s["realizable"])
    if before == s["realizable"]:
        return after
    n = s["revisions"] if isinstance(s["revisions"], int) else len(s["revisions"])
    return (f"[bold red]unrealizable[/] as written, {after} with {_count(n, 'mined assumption')} "
            f"after {_count(s['iterations'], 'iteration')}")


COLOURS = {"never": ("red", "not allowed"), "again": ("yellow", "not repeatedly"), "in part": ("yellow", "not allowed, in part")}


def render_explain(console: Console, s: dict) -> None:
    console.print(f"[bold]mission[/bold] {s['mission']}  ({s['file']})")
    console.print(_verdict(s) + f"; {s['memory_propositions']} deadlock memory propositions; "
                  f"revision took {s['revision_seconds']:.1f} s")
    if not s["revisions"]:
        if s["realizable"]:
            console.print("no assumption about deadlock is needed: the robots can get out of every deadlock")
        return
    table = Table("#", "deadlock", "the environment must promise", "protects", title="Mined assumptions",
                  title_justify="left")
    for i, r in enumerate(s["revisions"], 1):
        colour, what = COLOURS["in part" if r.get("context") else r["kind"]]
        table.add_row(str(i), f"[{colour}]{what}[/]", r["text"], "\n".join(r["protects"]))
    console.print(table)
    _forbidden(console, s)
    if s.get("figure"):
        console.print(f"map with the transitions coloured: {s['figure']}")


def render_compile(console: Console, s: dict) -> None:
    render_explain(console, s)
    recovery = s.get("recovery_edges", 0)
    console.print(f"strategy: {s['strategy_states']:,} states, {s['strategy_transitions']:,} transitions"
                  + (f" ({recovery:,} of them recovery)" if recovery else "")
                  + (", checked" if s.get("strategy_checked") else ""))
    console.print(f"[bold]wrote[/bold] {s['package']} to {s['output']}  "
                  f"(import {s['package']}; python -m {s['package']} simulate)")
