"""Cost of the front end on large or hostile inputs: time against input size, for each kind of input.

    python bench/frontend.py [--kinds unclosed,robots,regions,polygons] [--sizes 500,1000,2000] [--timeout S]

Each kind of input is generated at growing sizes and compiled by `rmc.compiler.cli.main` in a fresh
process (so one size does not warm another's caches); the time reported is measured inside that
process around `main` alone, after a warm-up run on a tiny input of the same kind, so start-up and
imports are not counted. `ratio` is time(n) / time(n/2) when the previous size was half this one:
about 2 for linear cost, 4 for quadratic. For `robots` the spec itself grows faster than n (the
deadlock encoding has a formula per pair of robots and regions, and more): `out KB` is the size of
the exported LTL and `out ratio` its growth, which the time should follow.

| kind       | input                                                               | command                   |
|------------|---------------------------------------------------------------------|---------------------------|
| `unclosed` | a mission of n lines, each with a `(` that is never closed          | `rmc check`               |
| `robots`   | a mission of n robots on a 4-region map, each patrolling two rooms  | `rmc export --format ltl` |
| `regions`  | a map of n square regions in a grid, as boxes                       | `rmc check`               |
| `polygons` | the same squares as polygons (the exact 2D tests, not the box ones) | `rmc check`               |
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

KINDS = ("unclosed", "robots", "regions", "polygons")
DEFAULT_SIZES = {"unclosed": (1000, 2000, 4000, 8000), "robots": (4, 8, 16, 32),
                 "regions": (250, 500, 1000, 2000), "polygons": (250, 500, 1000, 2000)}

STRIP = """map strip
region a box (0, 0) (4, 4)
region b box (4, 0) (8, 4)
region c box (8, 0) (12, 4)
region d box (12, 0) (16, 4)
"""


def unclosed(n: int, folder: Path) -> tuple[Path, list[str]]:
    (folder / "strip.rmap").write_text(STRIP)
    lines = ["mission unclosed", 'use map "strip.rmap"', "robot r1 is a holonomic starting in a"]
    lines += ["always (r1 is in a and not r1 is in b"] * n
    path = folder / "unclosed.rml"
    path.write_text("\n".join(lines) + "\n")
    return path, ["check", str(path)]


def robots(n: int, folder: Path) -> tuple[Path, list[str]]:
    (folder / "strip.rmap").write_text(STRIP)
    rooms = "abcd"
    lines = ["mission crowd", 'use map "strip.rmap"']
    lines += [f"robot r{i} is a holonomic starting in {rooms[i % 4]}" for i in range(n)]
    lines += [f"r{i} patrols {rooms[i % 4]} and {rooms[(i + 2) % 4]}" for i in range(n)]
    path = folder / "crowd.rml"
    path.write_text("\n".join(lines) + "\n")
    return path, ["export", str(path), "--format", "ltl", "-o", str(folder / "crowd.ltl")]


def regions(n: int, folder: Path, polygons: bool = False) -> tuple[Path, list[str]]:
    side = math.ceil(math.sqrt(n))
    lines = ["map grid"]
    for k in range(n):
        x, y = k % side, k // side
        if polygons:
            lines.append(f"region g{k} polygon ({x}, {y}) ({x + 1}, {y}) ({x + 1}, {y + 1}) ({x}, {y + 1})")
        else:
            lines.append(f"region g{k} box ({x}, {y}) ({x + 1}, {y + 1})")
    path = folder / "grid.rmap"
    path.write_text("\n".join(lines) + "\n")
    return path, ["check", str(path)]


def polygons(n: int, folder: Path) -> tuple[Path, list[str]]:
    return regions(n, folder, polygons=True)


GENERATORS = {"unclosed": unclosed, "robots": robots, "regions": regions, "polygons": polygons}

# Run in the child process: one warm-up run on a tiny input of the same kind (imports, grammar tables),
# then `main` on the real input, timed alone and reported with its exit code.
_CHILD = """
import contextlib, io, json, sys, time
from rmc.compiler.cli import main
warm, argv = json.loads(sys.argv[1]), json.loads(sys.argv[2])
out, err = io.StringIO(), io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
    main(warm)
    err.seek(0)
    err.truncate()
    start = time.perf_counter()
    code = main(argv)
    seconds = time.perf_counter() - start
print(json.dumps({"seconds": seconds, "exit": code, "stderr": err.getvalue()[-300:]}))
"""


def measure(warm: list[str], argv: list[str], timeout: float) -> dict:
    try:
        proc = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(warm), json.dumps(argv)],
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "seconds": timeout}
    if proc.returncode != 0:
        return {"status": f"crash {proc.returncode}", "seconds": math.nan, "stderr": proc.stderr[-300:]}
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["status"] = "ok"
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated kinds (default: all)")
    parser.add_argument("--sizes", help="comma-separated sizes, for every kind (default: per kind)")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per run (default 120)")
    args = parser.parse_args(argv)

    kinds = [k for k in args.kinds.split(",") if k]
    unknown = [k for k in kinds if k not in GENERATORS]
    if unknown:
        print(f"unknown kind(s): {', '.join(unknown)}; known: {', '.join(KINDS)}", file=sys.stderr)
        return 1
    print(f"{'kind':<10} {'n':>7} {'input KB':>9} {'out KB':>9} {'exit':>5} {'seconds':>9} {'ratio':>6} "
          f"{'out ratio':>9}")
    for kind in kinds:
        sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else DEFAULT_SIZES[kind]
        previous: dict[int, tuple[float, int]] = {}     # size -> (seconds, exit code)
        outputs: dict[int, float] = {}
        timed_out = False
        for n in sizes:
            if timed_out:
                print(f"{kind:<10} {n:>7} {'':>9} {'':>9} {'':>5} {'skipped':>9}", flush=True)
                continue
            with tempfile.TemporaryDirectory() as tmp:
                (Path(tmp) / "warm").mkdir()
                _, warm = GENERATORS[kind](2, Path(tmp) / "warm")
                path, command = GENERATORS[kind](n, Path(tmp))
                size_kb = path.stat().st_size / 1024
                r = measure(warm, command, args.timeout)
                out = Path(command[command.index("-o") + 1]) if "-o" in command else None
                out_kb = out.stat().st_size / 1024 if out is not None and out.exists() else None
            if r["status"] == "timeout":
                shown, timed_out = f">{args.timeout:.0f}", True
            elif r["status"] != "ok":
                shown = r["status"]
            else:
                shown = f"{r['seconds']:.3f}"
            ratio = out_ratio = ""
            half = previous.get(n // 2) if n % 2 == 0 else None
            if r["status"] == "ok" and half is not None and half[1] == r["exit"] and half[0] > 0:
                ratio = f"{r['seconds'] / half[0]:.2f}"
            if out_kb is not None and n % 2 == 0 and outputs.get(n // 2):
                out_ratio = f"{out_kb / outputs[n // 2]:.2f}"
            if r["status"] == "ok":
                previous[n] = (r["seconds"], r["exit"])
            if out_kb is not None:
                outputs[n] = out_kb
            shown_out = f"{out_kb:.1f}" if out_kb is not None else "-"
            print(f"{kind:<10} {n:>7} {size_kb:>9.1f} {shown_out:>9} {r.get('exit', '-')!s:>5} {shown:>9} "
                  f"{ratio:>6} {out_ratio:>9}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
