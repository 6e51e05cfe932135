"""Benchmark of GR(1) synthesis: rmc on the slugs and deadlock corpora and the examples, beside slugs.

    python bench/synth.py [--filter REGEX] [--heavy] [--slugs-answered | --slugs-unanswered] [--strategy]
                          [--timeout S] [--json OUT] [--markdown]

Runs `rmc synth FILE --json` as a whole process per file (what a user waits for: start-up, reading,
solving) and reports its wall time ("rmc s") and the in-process synthesis time that rmc reports
("solve s"). With `SLUGS=/path/to/slugs` set, slugs runs on the same file right after rmc (alternating,
so both see the same machine load) with the options listed in the corpus's `expected.tsv`, and the table
gets the ratio rmc/slugs of whole-process times and their geometric mean.

`--strategy` extracts explicit strategies (rmc `--strategy`, slugs `--explicitStrategy`, both written
to /dev/null) for realizable files and counterstrategies (`--counterstrategy`) for unrealizable ones.
Every extracted machine is verified by rmc's independent checker; the checker's own time is reported by
rmc and subtracted from rmc's wall time, so both tools are timed on the same work.
Realizability is compared with `expected.tsv`; any disagreement makes the script exit with 1.

`--markdown` prints the two measurement tables of docs/synthesis.md on standard output (the per-file
lines go to standard error): the files on which slugs answers by `expected.tsv` (a listed time), with
the rmc/slugs ratios and their geometric mean, and the files on which it gives no answer (`>120`), rmc
alone. `--slugs-answered` and `--slugs-unanswered` select the files of one table.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
import os
import re
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("RMC_SHARED", REPO.parent / "shared"))
CORPORA = ("slugs", "deadlock")


@dataclass
class Case:
    corpus: str
    path: Path
    robotics: bool
    expected: str            # "yes", "no", "unknown" or "" (examples)
    slugs_listed: str        # slugs seconds as listed in expected.tsv
    ci: bool = True          # small enough for CI (column `ci` of the slugs corpus)
    results: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        suffix = " (robotics)" if self.robotics else ""
        return f"{self.corpus}/{self.path.relative_to(self.path.parents[1]) if self.corpus == 'slugs' else self.path.name}{suffix}"


def cases() -> list[Case]:
    out = []
    for corpus in CORPORA:
        root = SHARED / "benchmarks" / corpus
        table = root / "expected.tsv"
        if not table.is_file():
            continue
        with table.open() as f:
            for row in csv.DictReader(f, delimiter="\t"):
                out.append(Case(corpus, root / row["file"],
                                "sysInitRoboticsSemantics" in (row.get("slugs_options") or ""),
                                row["realizable"], row.get("slugs_seconds") or "",
                                (row.get("ci") or "yes") == "yes"))
    for mission in sorted((REPO / "examples").glob("*/*.rml")):
        out.append(Case("examples", mission, False, "", ""))
    return out


def heavy(case: Case) -> bool:
    """Files on which slugs needs at least a second (or did not finish) according to expected.tsv."""
    listed = case.slugs_listed.lstrip(">")
    try:
        return float(listed) >= 1.0
    except ValueError:
        return False


def slugs_unanswered(case: Case) -> bool:
    """Files on which slugs gives no answer in its time limit according to expected.tsv (`>120`)."""
    return case.slugs_listed.startswith(">")


def timed(argv: list[str], timeout: float):
    """(completed process or None on timeout, wall seconds) of one whole process."""
    start = time.perf_counter()
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, timeout
    return proc, time.perf_counter() - start


def run_rmc(case: Case, strategy: bool, timeout: float) -> dict:
    argv = [sys.executable, "-m", "rmc", "synth", str(case.path), "--json"]
    if case.robotics:
        argv.append("--robotics-init")
    if strategy:
        argv += ["--strategy", os.devnull, "--counterstrategy"]
    proc, wall = timed(argv, timeout)
    if proc is None:
        return {"status": "timeout", "wall": timeout}
    if proc.returncode != 0:
        return {"status": f"exit {proc.returncode}", "wall": wall, "error": proc.stderr.strip()[-300:]}
    data = json.loads(proc.stdout)
    data["wall"] = wall - data.get("check_seconds", 0.0)
    data["status"] = "ok"
    return data


def run_slugs(case: Case, slugs: str, strategy: bool, timeout: float) -> dict:
    if case.corpus == "examples":
        return {"status": "n/a"}
    argv = [slugs]
    if case.robotics:
        argv.append("--sysInitRoboticsSemantics")
    if strategy:
        argv.append("--explicitStrategy" if case.expected != "no" else "--counterStrategy")
    argv.append(str(case.path))
    if strategy:
        argv.append(os.devnull)
    proc, wall = timed(argv, timeout)
    if proc is None:
        return {"status": "timeout", "wall": timeout}
    if "RESULT: Specification is realizable." in proc.stderr:
        return {"status": "ok", "wall": wall, "realizable": True}
    if "RESULT: Specification is unrealizable." in proc.stderr:
        return {"status": "ok", "wall": wall, "realizable": False}
    return {"status": f"exit {proc.returncode}", "wall": wall}


def measure_in_process(case: Case) -> dict:
    """What `run_rmc` reports of a corpus file (realizability, no machine), solved in this process by
    the same reader and solver as `rmc synth`; `wall` is the time of reading and solving."""
    from rmc.compiler.frontend.parser.slugsin import read_slugsin_file
    from rmc.compiler.synth import synthesize

    start = time.perf_counter()
    result = synthesize(read_slugsin_file(case.path), robotics_init=case.robotics)
    return {"status": "ok", "wall": time.perf_counter() - start, "seconds": result.seconds,
            "realizable": result.realizable, "bdd_nodes_peak": result.bdd_nodes_peak}


def fmt_seconds(r: dict) -> str:
    if r.get("status") == "timeout":
        return f">{r['wall']:.0f}"
    if r.get("status") != "ok":
        return r.get("status", "-")
    return f"{r['wall']:.3f}"


# ---------------------------------------------------------------- the tables of docs/synthesis.md

ANSWERED_HEADER = ("| file | answer | rmc process s | rmc in-process s | peak BDD nodes | slugs process s "
                   "| rmc/slugs |\n|---|---|---|---|---|---|---|")
UNANSWERED_HEADER = "| file | rmc answer | rmc process s | peak BDD nodes |\n|---|---|---|---|"


def _answer(r: dict, yes: str, no: str) -> str:
    if r.get("status") == "timeout":
        return f"no answer in {r['wall']:.0f} s"
    if r.get("status") != "ok":
        return r.get("status", "-")
    return yes if r["realizable"] else no


def _seconds(r: dict, key: str, digits: int) -> str:
    """A time of a result with `digits` decimals, `>T` after a timeout of T s, "" when not run."""
    if r.get("status") == "timeout":
        return f">{r['wall']:.0f}"
    if r.get("status") != "ok":
        return ""
    return f"{r[key]:.{digits}f}"


def _line(cells: list[str]) -> str:
    """A Markdown table row; an empty cell is a single space, as in the docs."""
    return "|" + "|".join(f" {c} " if c else " " for c in cells) + "|"


def _nodes(r: dict) -> str:
    return f"{r['bdd_nodes_peak']:,}" if r.get("status") == "ok" else ""


def slugs_ratio(case: Case) -> float | None:
    """rmc/slugs of the whole-process times, when both tools answered."""
    r, s = case.results.get("rmc", {}), case.results.get("slugs", {})
    if r.get("status") == "ok" and s.get("status") == "ok":
        return r["wall"] / s["wall"]
    return None


def answered_row(case: Case) -> str:
    """The row of `case` (measured: `case.results`) in the table of files on which slugs answers."""
    r, s = case.results["rmc"], case.results.get("slugs", {})
    q = slugs_ratio(case)
    cells = [f"`{case.name}`", _answer(r, "yes", "no"), _seconds(r, "wall", 2), _seconds(r, "seconds", 2),
             _nodes(r), _seconds(s, "wall", 2), "" if q is None else f"{q:.2f}"]
    return _line(cells)


def unanswered_row(case: Case) -> str:
    """The row of `case` (measured: `case.results`) in the table of files on which slugs gives no answer."""
    r = case.results["rmc"]
    cells = [f"`{case.name}`", _answer(r, "realizable", "unrealizable"), _seconds(r, "wall", 1), _nodes(r)]
    return _line(cells)


def geometric_mean_line(answered: list[Case]) -> str | None:
    """The sentence under the first table: the geometric mean of the ratios and where rmc is slower."""
    ratios = [(c, q) for c in answered if (q := slugs_ratio(c)) is not None]
    if not ratios:
        return None
    geo = math.exp(statistics.fmean(math.log(q) for _, q in ratios))
    slower = [c.path.stem for c, q in ratios if q > 1.0]
    if slower:
        names = ", ".join(f"`{n}`" for n in slower)
        where = f"rmc is slower than slugs on {len(slower)} of them ({names})"
    else:
        where = "rmc is faster than slugs on every one of them"
    return f"Geometric mean rmc/slugs over these {len(ratios)} files: **{geo:.2f}**, and {where}."


def rmc_alone_line(unanswered: list[Case], timeout: float) -> str:
    """The sentence under the second table: how many of its files rmc answers."""
    done = sum(1 for c in unanswered if c.results["rmc"].get("status") == "ok")
    return f"rmc answers {done} of these {len(unanswered)} within {timeout:.0f} s."


def markdown(selected: list[Case], timeout: float) -> str:
    """Both tables of docs/synthesis.md for the measured `selected` files (a table without files is left
    out), each followed by its summary sentence."""
    answered = [c for c in selected if not slugs_unanswered(c)]
    unanswered = [c for c in selected if slugs_unanswered(c)]
    parts = []
    if answered:
        parts.append("\n".join([ANSWERED_HEADER, *map(answered_row, answered)]))
        line = geometric_mean_line(answered)
        if line:
            parts.append(line)
    if unanswered:
        parts.append("\n".join([UNANSWERED_HEADER, *map(unanswered_row, unanswered)]))
        parts.append(rmc_alone_line(unanswered, timeout))
    return "\n\n".join(parts) + "\n"


PAPER_GARBAGE = {"seconds": 84, "states": 5836, "memory_propositions": 4}


def run_end_to_end(timeout: float) -> dict:
    """The garbage-collection example as the paper reports it (Sect. 7.1): `rmc explain` encodes it,
    revises it and extracts the recovering strategy, as one process."""
    import tempfile

    mission = REPO / "examples" / "garbage_collection" / "garbage_collection.rml"
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([sys.executable, "-m", "rmc", "explain", str(mission), "--json",
                                   "--strategy", str(Path(tmp) / "strategy.json")],
                                  capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            print(f"\ngarbage collection end to end: timed out after {timeout:.0f} s")
            return {"status": "timeout"}
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        print(f"\ngarbage collection end to end failed:\n{proc.stderr}")
        return {"status": "error", "stderr": proc.stderr}
    data = json.loads(proc.stdout)
    row = {"status": "ok", "wall": wall, "states": data.get("strategy_states"),
           "memory_propositions": data["memory_propositions"], "revisions": len(data["revisions"]),
           "iterations": data["iterations"], "revision_seconds": data["revision_seconds"],
           "checked": data.get("strategy_checked")}
    print(f"\ngarbage collection end to end (encoding + revision + strategy, one process):")
    print(f"  {'':<22} {'seconds':>8} {'states':>7} {'memory props':>12} {'revisions':>9}")
    print(f"  {'rmc':<22} {wall:>8.1f} {row['states']!s:>7} {row['memory_propositions']:>12} {row['revisions']:>9}")
    print(f"  {'paper (slugs, 2015)':<22} {PAPER_GARBAGE['seconds']:>8} {PAPER_GARBAGE['states']:>7} "
          f"{PAPER_GARBAGE['memory_propositions']:>12} {'-':>9}")
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--filter", help="only files whose name matches this regular expression")
    parser.add_argument("--heavy", action="store_true", help="only files on which slugs needs >= 1 s")
    parser.add_argument("--ci", action="store_true", help="only files marked ci=yes (and the examples)")
    answers = parser.add_mutually_exclusive_group()
    answers.add_argument("--slugs-answered", action="store_true",
                         help="only files on which slugs answers according to expected.tsv (a listed time)")
    answers.add_argument("--slugs-unanswered", action="store_true",
                         help="only files on which slugs gives no answer according to expected.tsv (>120)")
    parser.add_argument("--strategy", action="store_true", help="also extract explicit (counter)strategies")
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per process (default 120)")
    parser.add_argument("--json", metavar="OUT", help="write all measurements as JSON")
    parser.add_argument("--no-end-to-end", action="store_true",
                        help="skip the garbage-collection example end to end (encoding, revision, strategy)")
    parser.add_argument("--markdown", action="store_true",
                        help="print the tables of docs/synthesis.md on standard output, "
                             "the per-file lines on standard error")
    args = parser.parse_args(argv)

    slugs = os.environ.get("SLUGS")
    selected = [c for c in cases()
                if (not args.filter or re.search(args.filter, c.name))
                and (not args.heavy or heavy(c)) and (not args.ci or c.ci)
                and (not args.slugs_answered or not slugs_unanswered(c))
                and (not args.slugs_unanswered or slugs_unanswered(c))]
    if not selected:
        print("no benchmark files (is ../shared there?)", file=sys.stderr)
        return 1

    with contextlib.redirect_stdout(sys.stderr) if args.markdown else contextlib.nullcontext():
        status = measure(selected, args, slugs)
    if args.markdown:
        sys.stdout.write(markdown(selected, args.timeout))
    return status


def measure(selected: list[Case], args, slugs: str | None) -> int:
    """Runs and prints every selected file (and the end-to-end example); 1 when an answer differs
    from expected.tsv."""
    header = f"{'file':<92} {'expected':>8} {'rmc':>5} {'rmc s':>8} {'solve s':>8} {'states':>7} {'peak':>9}"
    if slugs:
        header += f" {'slugs s':>8} {'ratio':>6}"
    print(header)
    mismatches, ratios, slower = [], [], []
    for case in selected:
        r = run_rmc(case, args.strategy, args.timeout)
        s = run_slugs(case, slugs, args.strategy, args.timeout) if slugs else {}
        case.results = {"rmc": r, "slugs": s}
        answer = {True: "yes", False: "no"}.get(r.get("realizable"), "-")
        if case.expected in ("yes", "no") and r.get("status") == "ok" and answer != case.expected:
            mismatches.append(case.name)
        states = r.get("strategy_states", r.get("counterstrategy_states", ""))
        line = (f"{case.name[:92]:<92} {case.expected or '-':>8} {answer:>5} {fmt_seconds(r):>8} "
                f"{r.get('seconds', float('nan')):>8.3f} {states!s:>7} {r.get('bdd_nodes_peak', ''):>9}")
        if slugs:
            ratio = ""
            if r.get("status") == "ok" and s.get("status") == "ok":
                q = r["wall"] / s["wall"]
                ratios.append((case, q))
                ratio = f"{q:.2f}"
                if q > 1.0:
                    slower.append(case.name)
            line += f" {fmt_seconds(s):>8} {ratio:>6}"
        print(line, flush=True)

    if ratios:
        geo = math.exp(statistics.fmean(math.log(q) for _, q in ratios))
        heavy_ratios = [q for c, q in ratios if heavy(c)]
        print(f"\ngeometric mean rmc/slugs (whole processes): {geo:.3f} over {len(ratios)} files")
        if heavy_ratios:
            geo_h = math.exp(statistics.fmean(math.log(q) for q in heavy_ratios))
            print(f"geometric mean on files where slugs needs >= 1 s: {geo_h:.3f} over {len(heavy_ratios)} files")
        if slower:
            print(f"rmc slower than slugs on {len(slower)} file(s): " + ", ".join(slower))
    end_to_end = None if args.no_end_to_end else run_end_to_end(args.timeout * 5)
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"files": [{"file": c.name, "expected": c.expected, **{k: v for k, v in c.results.items()}}
                       for c in selected], "end_to_end": end_to_end},
            indent=2, sort_keys=True))
    if mismatches:
        print("\nrealizability differs from expected.tsv: " + ", ".join(mismatches))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
