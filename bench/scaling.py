"""Scaling of assumption revision (Algorithm 1): generated mission families, each a whole process.

    python bench/scaling.py [--markdown] [--robots 1,2,3] [--grids 2,3,4] [--rings 4,8,12]
                            [--obstacles both|yes|no] [--sensors both|yes|no] [--timeout S] [--against DIR]
                            [--json OUT] [--plot OUT.png] [--rows JSON] [--quick]

Families, all written by this script into a temporary folder:

- `grid n×n`: 2 m square cells `c{row}_{col}`, adjacent to their four neighbours;
- `ring n`: the border cells of a grid around a hole (4 = 2×2, 8 = 3×3, 10 = 3×4, 12 = 4×4), so every
  region has exactly two neighbours;

with k holonomic robots starting in distinct cells spread over the map, each patrolling its start
and the cell farthest from it; with `dynamic obstacles` or not; with one sensor per robot (`alarm`:
when it is on the robot must reach the first cell infinitely often) or not.

Each row runs `rmc check FILE --json` as a separate process with a timeout and reports what the
revision needs: propositions (bits of the spec), iterations, mined assumptions, revision seconds,
the seconds of one synthesis of the final revised spec from scratch (`rmc export --revised`, then
`rmc synth`; the ratio of the two is what the revision costs beyond solving once), the peak number of live BDD nodes, the process's peak memory and its wall
time. With `SLUGS=/path/to/slugs` set, slugs decides the exported revised spec right after
(`rmc export --revised`), and the row gets slugs's time and the ratio rmc/slugs of the synthesis.
`--against DIR` runs every row a second time, right after, with another rmc (DIR holds an `rmc`
package, e.g. a worktree of an earlier commit checked out as DIR/rmc), and adds its revision time and
the ratio of the two, measured side by side.

Each row is printed as one JSON object when it is measured; `--markdown` prints the table of
docs/deadlock.md instead (the columns of `--against`, and of slugs, only when they are measured).
Times, nodes and memory vary from run to run; `tests/docs/test_docs_bench_tables.py` recomputes the other
columns of the one-robot rows and compares them with the docs.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
RINGS = {4: (2, 2), 8: (3, 3), 10: (3, 4), 12: (4, 4)}
CELL = 2.0


@dataclass(frozen=True)
class Family:
    kind: str            # "grid" or "ring"
    size: int            # n of an n×n grid, or the number of regions of a ring
    robots: int
    obstacles: bool
    sensors: bool

    @property
    def name(self) -> str:
        shape = f"grid {self.size}x{self.size}" if self.kind == "grid" else f"ring {self.size}"
        return (f"{shape}, {self.robots} robot{'s' if self.robots > 1 else ''}"
                + (", obstacles" if self.obstacles else "") + (", sensors" if self.sensors else ""))

    def cells(self) -> list[tuple[int, int]]:
        """The cells of the map in reading order, and (for rings) only the border of the grid."""
        rows, cols = (self.size, self.size) if self.kind == "grid" else RINGS[self.size]
        return [(r, c) for r in range(rows) for c in range(cols)
                if self.kind == "grid" or r in (0, rows - 1) or c in (0, cols - 1)]

    def order(self) -> list[tuple[int, int]]:
        """The cells in an order that walks the map (a ring in ring order), for spreading robots."""
        cells = self.cells()
        if self.kind == "grid":
            return cells
        rows, cols = RINGS[self.size]
        top = [(0, c) for c in range(cols)]
        right = [(r, cols - 1) for r in range(1, rows)]
        bottom = [(rows - 1, c) for c in range(cols - 2, -1, -1)]
        left = [(r, 0) for r in range(rows - 2, 0, -1)]
        return top + right + bottom + left

    def map_text(self) -> str:
        lines = [f"map {self.kind}{self.size}"]
        for r, c in self.cells():
            lines.append(f"region c{r}_{c} box ({c * CELL:g}, {r * CELL:g}) ({(c + 1) * CELL:g}, {(r + 1) * CELL:g})")
        return "\n".join(lines) + "\n"

    def mission_text(self) -> str:
        walk = self.order()
        n = len(walk)
        if self.robots > n:
            raise ValueError(f"{self.name}: more robots than regions")
        lines = [f"mission scaling", f'use map "{self.kind}{self.size}.rmap"']
        names = [f"r{i + 1}" for i in range(self.robots)]
        if self.sensors:
            lines.append(f"sensor alarm for {', '.join(names)}")
        if self.obstacles:
            lines.append("dynamic obstacles")
        for i, name in enumerate(names):
            start = walk[(i * n) // self.robots]
            far = walk[((i * n) // self.robots + n // 2) % n] if self.kind == "ring" else \
                max(walk, key=lambda cell: abs(cell[0] - start[0]) + abs(cell[1] - start[1]))
            lines.append(f"robot {name} is a holonomic starting in c{start[0]}_{start[1]}")
            lines.append(f"{name} patrols c{start[0]}_{start[1]} and c{far[0]}_{far[1]}")
            if self.sensors:
                first = walk[0]
                lines.append(f"if {name} senses alarm then {name} goes to c{first[0]}_{first[1]}")
        return "\n".join(lines) + "\n"


def run_process(argv: list[str], cwd: Path, timeout: float, env: dict | None = None
                ) -> tuple[int | None, str, float, int]:
    """Exit code (None on timeout), output, wall seconds, peak memory of the process (bytes)."""
    with tempfile.TemporaryFile() as log:
        start = time.perf_counter()
        proc = subprocess.Popen(argv, cwd=cwd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                env=env)
        code: int | None = None
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.perf_counter() - start > timeout:
                os.killpg(proc.pid, signal.SIGKILL)
                _pid, _status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.05)
        seconds = time.perf_counter() - start
        proc.returncode = code if code is not None else -9
        log.seek(0)
        return code, log.read().decode("utf-8", "replace"), seconds, usage.ru_maxrss * 1024


def measure(family: Family, timeout: float, slugs: str | None, against: str | None = None) -> dict:
    row: dict = {"family": family.name, "kind": family.kind, "size": family.size, "robots": family.robots,
                 "obstacles": family.obstacles, "sensors": family.sensors, "regions": len(family.cells())}
    with tempfile.TemporaryDirectory(prefix="rmc-scaling-") as tmp:
        folder = Path(tmp)
        (folder / f"{family.kind}{family.size}.rmap").write_text(family.map_text(), encoding="utf-8")
        mission = folder / "scaling.rml"
        mission.write_text(family.mission_text(), encoding="utf-8")
        # a cache of the row's own: the check revises afresh, the export after it reuses the revision
        env = {**os.environ, "RMC_CACHE_DIR": str(folder / "cache")}
        code, out, wall, peak = run_process([sys.executable, "-m", "rmc", "check", str(mission), "--json"],
                                            folder, timeout, env)
        row.update(wall_seconds=round(wall, 2), peak_rss_mib=round(peak / 2**20))
        if code is None:
            row["status"] = f"timeout ({timeout:g} s)"
            return row
        try:
            summary = json.loads(out[out.index("{"):])
        except ValueError:
            row["status"] = f"exit {code}: " + out.strip().splitlines()[-1][:120] if out.strip() else f"exit {code}"
            return row
        row.update(status="realizable" if summary.get("realizable") else "unrealizable",
                   propositions=summary["propositions"]["total"], iterations=summary.get("iterations", 0),
                   revisions=summary.get("revisions", 0), revision_seconds=summary.get("revision_seconds"),
                   bdd_nodes_peak=summary.get("bdd_nodes_peak"))
        if summary.get("problem"):
            row["status"] = summary["problem"].splitlines()[0][:120]
        if summary.get("realizable"):
            row["synthesis_seconds"] = _one_synthesis(mission, folder, timeout, env)
        if row.get("revision_seconds") is not None and row.get("synthesis_seconds"):
            row["revision_ratio"] = round(row["revision_seconds"] / max(row["synthesis_seconds"], 1e-3), 1)
        if against:
            code, out, wall, _peak = run_process([sys.executable, "-m", "rmc", "check", str(mission), "--json"],
                                                 folder, timeout, {**env, "PYTHONPATH": against,
                                                                   "RMC_CACHE_DIR": str(folder / "cache-against")})
            try:
                before = json.loads(out[out.index("{"):]) if code is not None else None
            except ValueError:
                before = None
            row["before_revision_seconds"] = before.get("revision_seconds") if before else None
            row["before_revisions"] = before.get("revisions") if before else None
            if before and row.get("revision_seconds"):
                row["speedup"] = round(before["revision_seconds"] / max(row["revision_seconds"], 1e-3), 1)
            elif before is None:
                row["before_revision_seconds"] = f"> {timeout:g}" if code is None else f"exit {code}"
        if slugs and summary.get("realizable"):
            spec = folder / "revised.slugsin"
            export = run_process([sys.executable, "-m", "rmc", "export", str(mission), "--revised", "--format",
                                  "slugsin", "-o", str(spec)], folder, timeout, env)
            if export[0] == 0:
                code, out, seconds, _ = run_process([slugs, str(spec)], folder, timeout)
                row["slugs_seconds"] = round(seconds, 3) if code is not None else None
                if code is not None and row.get("synthesis_seconds"):
                    row["rmc_over_slugs"] = round(row["synthesis_seconds"] / max(seconds, 1e-3), 2)
    return row


def _one_synthesis(mission: Path, folder: Path, timeout: float, env: dict) -> float | None:
    """The in-process seconds of one synthesis of the revised spec, from scratch: the spec exported
    (`rmc export --revised`, the revision read from the row's cache) and solved by `rmc synth`."""
    spec = folder / "revised.json"
    export = run_process([sys.executable, "-m", "rmc", "export", str(mission), "--revised", "--format", "json",
                          "-o", str(spec)], folder, timeout, env)
    if export[0] != 0:
        return None
    code, out, _wall, _peak = run_process([sys.executable, "-m", "rmc", "synth", str(spec), "--json"],
                                          folder, timeout, env)
    try:
        return json.loads(out[out.index("{"):])["seconds"] if code == 0 else None
    except (ValueError, KeyError):
        return None


def families(args) -> list[Family]:
    robots = [int(k) for k in args.robots.split(",")]
    shapes = [("grid", int(n)) for n in args.grids.split(",") if n] + [("ring", int(n)) for n in args.rings.split(",") if n]
    flags = {"both": (False, True), "yes": (True,), "no": (False,)}
    out = []
    for kind, size in shapes:
        regions = size * size if kind == "grid" else size
        for k in robots:
            if k > regions:
                continue
            for obstacles in flags[args.obstacles]:
                for sensors in flags[args.sensors]:
                    out.append(Family(kind, size, k, obstacles, sensors))
    return out


COLUMNS = [("family", "family"), ("propositions", "props"), ("iterations", "iter"), ("revisions", "mined"),
           ("revision_seconds", "revision s"), ("synthesis_seconds", "synth s"), ("revision_ratio", "ratio"),
           ("bdd_nodes_peak", "peak nodes"), ("peak_rss_mib", "RSS MiB"), ("wall_seconds", "wall s"),
           ("status", "result")]
AGAINST = [("before_revisions", "mined before"), ("before_revision_seconds", "revision s before"),
           ("speedup", "speed-up")]
SLUGS = [("slugs_seconds", "slugs s"), ("rmc_over_slugs", "rmc/slugs")]


def columns(against: bool = False, slugs: bool = False) -> list[tuple[str, str]]:
    """The table's (key, heading) pairs: those of `--against` and of slugs, when measured, before the result."""
    return COLUMNS[:-1] + (AGAINST if against else []) + (SLUGS if slugs else []) + COLUMNS[-1:]


def header(against: bool = False, slugs: bool = False) -> str:
    """The heading line and the separator line of the table."""
    cols = columns(against, slugs)
    return "| " + " | ".join(h for _k, h in cols) + " |\n" + "|" + "---|" * len(cols)


HEADER = header()
HEADER_AGAINST = header(against=True)


DECIMALS = {"revision_ratio": 1, "speedup": 1, "rmc_over_slugs": 2}


def _cell(key: str, value) -> str:
    """Seconds with two decimals, ratios as `DECIMALS` says, counts as integers; a timeout or an exit
    as its text; nothing for what was not measured."""
    if value is None:
        return ""
    if isinstance(value, float) and (key.endswith("seconds") or key in DECIMALS):
        return f"{value:.{DECIMALS.get(key, 2)}f}"
    return str(value)


def row(r: dict, against: bool = False, slugs: bool = False) -> str:
    """One row of the table of docs/deadlock.md (with the columns of `--against` and slugs when asked)."""
    return "| " + " | ".join(_cell(key, r.get(key)) for key, _h in columns(against, slugs)) + " |"


def table(rows: list[dict]) -> str:
    """The table of the rows, with the columns of `--against` and of slugs when some row has them."""
    against = any("before_revision_seconds" in r for r in rows)
    slugs = any("slugs_seconds" in r for r in rows)
    return "\n".join([header(against, slugs), *(row(r, against, slugs) for r in rows)])


def plot(rows: list[dict], out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    colours = {1: "tab:blue", 2: "tab:red", 3: "tab:green", 4: "tab:purple", 5: "tab:brown"}
    for kind, marker in (("grid", "o"), ("ring", "s")):
        for k, colour in colours.items():
            group = [r for r in rows if r["kind"] == kind and r["robots"] == k and "revision_seconds" in r]
            if not group:
                continue
            ax.scatter([r["robots"] * r["regions"] for r in group], [max(r["revision_seconds"], 1e-2) for r in group],
                       marker=marker, color=colour, label=f"{kind}, {k} robot{'s' if k > 1 else ''}")
            before = [r for r in group if isinstance(r.get("before_revision_seconds"), (int, float))]
            if before:
                ax.scatter([r["robots"] * r["regions"] for r in before],
                           [max(r["before_revision_seconds"], 1e-2) for r in before],
                           marker=marker, facecolors="none", edgecolors=colour)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("robots × regions")
    ax.set_ylabel("revision (s); hollow: the rmc of --against")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", default="1,2,3")
    parser.add_argument("--grids", default="2,3,4")
    parser.add_argument("--rings", default="4,8,12")
    parser.add_argument("--obstacles", choices=("both", "yes", "no"), default="both")
    parser.add_argument("--sensors", choices=("both", "yes", "no"), default="both")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per row (default 300)")
    parser.add_argument("--quick", action="store_true", help="1-2 robots, 2x2 and 3x3 grids, rings of 4 and 8")
    parser.add_argument("--markdown", action="store_true", help="print the table of docs/deadlock.md")
    parser.add_argument("--json", metavar="OUT", help="write the rows as JSON")
    parser.add_argument("--plot", metavar="OUT", help="plot time against robots × regions")
    parser.add_argument("--against", metavar="DIR", help="also run each row with the rmc package in DIR")
    parser.add_argument("--rows", metavar="JSON", help="print and plot the rows of an earlier --json instead of measuring")
    args = parser.parse_args(argv)
    if args.quick:
        args.robots, args.grids, args.rings = "1,2", "2,3", "4,8"
    slugs = os.environ.get("SLUGS")
    rows = json.loads(Path(args.rows).read_text(encoding="utf-8")) if args.rows else []
    for family in [] if args.rows else families(args):
        rows.append(measure(family, args.timeout, slugs, args.against))
        print(f"{rows[-1]['family']}: {rows[-1].get('status')} in {rows[-1]['wall_seconds']} s", file=sys.stderr,
              flush=True)
        if not args.markdown:
            print(json.dumps(rows[-1]), flush=True)
    if args.markdown:
        print(table(rows))
    elif args.rows:
        for r in rows:
            print(json.dumps(r))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    if args.plot:
        plot(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
