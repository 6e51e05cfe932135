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
    if "realizable" in s:
        verdict = "[bold green]realizable[/]" if s["realizable"] else "[bold red]unrealizable[/]"
        console.print(f"{verdict} (GR(1) synthesis in {s['seconds']:.2f} s, "
                      f"{s['bdd_nodes_peak']:,} BDD nodes at peak)")
