"""Hostile input, end to end: every case of the hardening probe as a whole process, with its exit code,
wall time and peak memory.

    python bench/hostile.py [--only SUBSTRING] [--json]

Each case writes its files into a fresh temporary folder, runs one command (`python -m rmc ...` or a
short Python program that uses a compiled package) with a 10 s limit, and is judged: the expected exit
code, the expected words in its output, no traceback, no internal error (E9999), under 1 GB of peak
memory. The table it prints is the evidence that each case is handled; the tests/*/test_hostile*.py keep the
same cases as regression tests.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parent.parent
PYTHON = sys.executable
LIMIT_SECONDS = 10.0
LIMIT_BYTES = 1 << 30

TINY_MAP = "map tiny\nregion a box (0, 0) (2, 2)\nregion b box (2, 0) (4, 2)\n"
TINY_MISSION = "use map \"tiny.rmap\"\nrobot r is a holonomic starting in a\nr patrols a and b\n"


@dataclass
class Case:
    name: str
    item: str                       # the probe's item it belongs to
    setup: Callable[[Path], list[str]]   # writes files into the folder; returns the command
    code: int = 1                   # expected exit code
    expect: str = ""                # words the output must hold
    forbid: str = ""                # words it must not hold (besides tracebacks and E9999)


def rmc(*args: str) -> list[str]:
    return [PYTHON, "-m", "rmc", *args]


def tiny(folder: Path, mission: str = TINY_MISSION, name: str = "tiny.rml") -> Path:
    (folder / "tiny.rmap").write_text(TINY_MAP, encoding="utf-8")
    path = folder / name
    path.write_text(mission, encoding="utf-8")
    return path


def compiled(folder: Path, mission: str = TINY_MISSION) -> Path:
    """A package of the tiny mission under folder/out (compiled in-process before the timed command)."""
    path = tiny(folder, "mission tiny\n" + mission)
    subprocess.run(rmc("compile", str(path), "-o", str(folder / "out")), check=True, capture_output=True)
    return folder / "out" / "tiny_controller"


def program(folder: Path, code: str) -> list[str]:
    (folder / "prog.py").write_text(textwrap.dedent(code), encoding="utf-8")
    return [PYTHON, str(folder / "prog.py")]


# ----------------------------------------------------------------------------- the cases

IMPORT = """
    import importlib, os, subprocess, sys
    project, package, marker = sys.argv[1:4]
    code = "import importlib, sys; p = importlib.import_module(sys.argv[1]); p.Controller()"
    r = subprocess.run([sys.executable, "-c", code, package], cwd=os.path.dirname(project),
                       env={**os.environ, "PYTHONPATH": project + os.pathsep + os.environ["PYTHONPATH"]})
    sys.exit(3 if os.path.exists(marker) else r.returncode)
"""


def imported(name: str) -> Callable[[Path], list[str]]:
    """Compile the tiny mission saved as `name`, then import its package in a fresh process (exit 3
    when the import ran the command that a file name tried to inject)."""
    def setup(folder: Path) -> list[str]:
        path = tiny(folder, TINY_MISSION, name)
        subprocess.run(rmc("compile", str(path), "-o", str(folder / "out")), capture_output=True)
        projects = sorted((folder / "out").iterdir()) if (folder / "out").is_dir() else []
        project = projects[0] if projects else folder / "out" / "missing"
        return program(folder, IMPORT) + [str(project), project.name, str(folder / "INJECTED")]
    return setup


def use_map(target: str) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        if target == "fifo.rmap":
            os.mkfifo(folder / "fifo.rmap")
        return rmc("check", str(tiny(folder, TINY_MISSION.replace("tiny.rmap", target))), "--no-revision")
    return setup


def custom_model(speed: bool) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        change = "radius 0.3, speed 0.5" if speed else "radius 0.3"
        pkg = compiled(folder, f"model wide is a holonomic with {change}\n"
                               "use map \"tiny.rmap\"\nrobot r is a wide starting in a\nr patrols a and b\n")
        return program(folder, f"""
            import sys
            sys.path.insert(0, {str(pkg)!r})
            import tiny_controller as c
            from rmc.runtime.controller import Observation, RobotObservation
            ctl = c.Controller()
            for k in range(20):
                cmd = ctl.step(Observation(0.1 * k, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}))
            print(cmd["r"].status, cmd["r"].target)
            print("collisions in 5 s:", c.simulate(duration=5.0).metrics["collisions"])
        """)
    return setup


def planted_symlink(folder: Path) -> list[str]:
    elsewhere = folder / "elsewhere"
    elsewhere.mkdir()
    pkg = compiled(folder)
    shutil.rmtree(pkg / "tiny_controller" / "data")
    (pkg / "tiny_controller" / "data").symlink_to(elsewhere)
    (pkg / "stale.txt").write_text("stale\n", encoding="utf-8")
    cmd = rmc("compile", str(folder / "tiny.rml"), "-o", str(folder / "out"))
    return program(folder, f"""
        import os, subprocess, sys
        r = subprocess.run({cmd!r})
        leaked = os.listdir({str(elsewhere)!r})
        stale = os.path.exists({str(pkg / "stale.txt")!r})
        print("through the link:", leaked, "stale:", stale)
        sys.exit(r.returncode if not leaked and not stale else 3)
    """)


def corrupt(how: str) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        pkg = compiled(folder)
        data = pkg / "tiny_controller" / "data"
        auto = data / "automaton.json"
        doc = json.loads(auto.read_text(encoding="utf-8"))
        if how == "byte":
            text = auto.read_text(encoding="utf-8")
            i = text.index('"values":"') + 20
            auto.write_text(text[:i] + ("A" if text[i] != "A" else "B") + text[i + 1:], encoding="utf-8")
        elif how == "bomb":    # 2.7 GB of zeros in about 2.7 MB
            import base64
            import zlib
            z = zlib.compressobj(9)
            block = bytes(1 << 20)
            packed = b"".join(z.compress(block) for _ in range(2700)) + z.flush()
            doc["values"] = base64.b64encode(packed).decode("ascii")
            auto.write_text(json.dumps(doc), encoding="utf-8")
        elif how == "initial":
            doc["initial"] = [10 ** 6]
            auto.write_text(json.dumps(doc), encoding="utf-8")
        if how != "byte":   # edited with care: the manifest's hash updated too, so the fields are checked
            import hashlib
            manifest = json.loads((data / "manifest.json").read_text(encoding="utf-8"))
            manifest["files"]["automaton.json"] = hashlib.sha256(auto.read_bytes()).hexdigest()
            (data / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
        return rmc("verify", str(pkg))
    return setup


def unclosed(lines: int) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        body = "".join(f"always not (r is in a and r is in b\n" for _ in range(lines))
        return rmc("check", str(tiny(folder, TINY_MISSION + body)), "--no-revision")
    return setup


def robots(n: int) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        body = "use map \"tiny.rmap\"\n" + "".join(f"robot r{i} is a holonomic starting in a\nr{i} patrols a and b\n"
                                                   for i in range(n))
        return rmc("export", str(tiny(folder, body)), "--format", "ltl", "--no-deadlock-resolution", "-o",
                   str(folder / "x.ltl"))
    return setup


def regions(n: int) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        text = "map many\n" + "".join(f"region q{i} box ({i}, 0) ({i + 1}, 1)\n" for i in range(n))
        (folder / "many.rmap").write_text(text, encoding="utf-8")
        return rmc("check", str(folder / "many.rmap"))
    return setup


def long_name(folder: Path) -> list[str]:
    return rmc("check", str(tiny(folder, TINY_MISSION.replace("robot r ", "robot " + "r" * 7_000_000 + " "))),
               "--no-revision")


def osc52(folder: Path) -> list[str]:
    return rmc("check", str(tiny(folder, TINY_MISSION + "r patrols \x1b]52;c;ZXZpbA==\x07 a\n")), "--no-revision")


def map_number(number: str) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        path = tiny(folder)
        (folder / "tiny.rmap").write_text(TINY_MAP.replace("(4, 2)", f"({number}, 2)"), encoding="utf-8")
        return rmc("check", str(path), "--no-revision")
    return setup


def slugsin(folder: Path) -> list[str]:
    (folder / "s.slugsin").write_text("[INPUT]\nx\n[OUTPUT]\ny\n[SYS_TRANS]\n$ \u00b2 x y\n", encoding="utf-8")
    return rmc("synth", str(folder / "s.slugsin"))


def surrogate(folder: Path) -> list[str]:
    (folder / "s.ltl").write_text('spec s\ninput "\\udc80"\nsys safety:\n  []("\\udc80")\n', encoding="utf-8")
    return rmc("synth", str(folder / "s.ltl"))


def simulate(*options: str) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        return rmc("simulate", str(compiled(folder)), *options)
    return setup


def output_file(folder: Path) -> list[str]:
    (folder / "afile").write_text("x\n", encoding="utf-8")
    return rmc("compile", str(tiny(folder)), "-o", str(folder / "afile"))


def too_small(folder: Path) -> list[str]:
    path = tiny(folder, "use map \"tiny.rmap\"\nrobot r is a holonomic starting in a\nr patrols a and b\n")
    (folder / "tiny.rmap").write_text("map tiny\nregion a box (0, 0) (2, 2)\nregion b box (2, 0) (2.2, 2)\n",
                                      encoding="utf-8")
    return rmc("check", str(path), "--no-revision")


def observation(field: str) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        pkg = compiled(folder, "sensor s\nuse map \"tiny.rmap\"\nrobot r is a holonomic starting in a\n"
                               "r patrols a and b\n")
        return program(folder, f"""
            import sys
            sys.path.insert(0, {str(pkg)!r})
            import tiny_controller as c
            from rmc.runtime.controller import ControllerError, Observation, RobotObservation
            ctl = c.Controller()
            ctl.step(Observation(0.0, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}))
            bad = {{"string sensor": Observation(0.1, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}, sensors={{"s": "false"}}),
                   "nan sensor": Observation(0.1, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}, sensors={{"s": float("nan")}}),
                   "unknown sensor": Observation(0.1, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}, sensors={{"ss": True}}),
                   "string position": Observation(0.1, {{"r": RobotObservation(("1", 1.0), (0.0, 0.0))}}),
                   "nan time": Observation(float("nan"), {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}}),
                   "time backwards": Observation(-1.0, {{"r": RobotObservation((1.0, 1.0), (0.0, 0.0))}})}}[{field!r}]
            try:
                ctl.step(bad)
            except ControllerError as exc:
                print("ControllerError:", exc)
                sys.exit(1)
            sys.exit(0)
        """)
    return setup


CASES = [
    Case("file name that injects code", "1", imported('m""";__import__("os").system("touch INJECTED");""".rml'), code=0),
    Case("file stem a-b.rml", "1", imported("a-b.rml"), code=0),
    Case("file stem 1abc.rml", "1", imported("1abc.rml"), code=0),
    Case('use map "/etc/passwd"', "2", use_map("/etc/passwd"), expect="E0505", forbid="root:"),
    Case('use map "/proc/self/environ"', "2", use_map("/proc/self/environ"), expect="E0505", forbid="PATH="),
    Case('use map "/dev/zero"', "2", use_map("/dev/zero"), expect="E0505"),
    Case('use map "../x.rmap"', "2", use_map("../x.rmap"), expect="E0505"),
    Case("use map of a FIFO", "2", use_map("fifo.rmap"), expect="not a regular file"),
    Case("custom model, radius changed", "3", custom_model(False), code=0),
    Case("custom model, speed changed", "3", custom_model(True), code=0),
    Case("-o with a planted symlink and a stale file", "4", planted_symlink, code=0),
    Case("package: a changed byte", "5", corrupt("byte"), expect="automaton.json"),
    Case("package: a zlib bomb", "5", corrupt("bomb"), expect="automaton.json"),
    Case("package: an edited initial state", "5", corrupt("initial"), expect="initial"),
    Case("4,000 lines with an unclosed (", "6", unclosed(4000), expect="E0004"),
    Case("8,000 lines with an unclosed (", "6", unclosed(8000), expect="E0004"),
    Case("export of 32 robots (the most a mission may have)", "6", robots(32), code=0),
    Case("export of 40 robots", "6", robots(40), expect="E0006"),
    Case("export of 100 robots", "6", robots(100), expect="E0006"),
    Case("1,000 regions", "6", regions(1000), code=0),
    Case("a 7 MB name", "6", long_name, expect="E0006"),
    Case("--obstacles 1000000", "6", simulate("--obstacles", "1000000", "--duration", "1")),
    Case("sensor value 'false'", "7", observation("string sensor"), expect="ControllerError"),
    Case("sensor value NaN", "7", observation("nan sensor"), expect="ControllerError"),
    Case("misspelled sensor", "7", observation("unknown sensor"), expect="ControllerError"),
    Case("string coordinate", "7", observation("string position"), expect="ControllerError"),
    Case("NaN time", "7", observation("nan time"), expect="ControllerError"),
    Case("time going backwards", "7", observation("time backwards"), expect="ControllerError"),
    Case("OSC 52 escape in the source", "8", osc52, forbid="\x1b"),
    Case("1e400 as a coordinate", "9", map_number("1e400"), expect="E0005"),
    Case("a 5,000-digit coordinate", "9", map_number("9" * 5000), expect="E0005"),
    Case("$ ² in slugsin", "9", slugsin, expect="E0711"),
    Case("a lone surrogate name in .ltl", "9", surrogate, expect="E0701"),
    Case("-o a file", "9", output_file, expect="E0508"),
    Case("--duration nan", "9", simulate("--duration", "nan")),
    Case("--seed -1", "9", simulate("--seed", "-1", "--duration", "1")),
    Case("a region too small for the robot", "9", too_small, expect="E0406"),
    Case("--max-states 0", "9", lambda f: rmc("synth", str(tiny(f)), "--max-states", "0"), expect="at least 1"),
    Case("--max-states -1", "9", lambda f: rmc("compile", str(tiny(f)), "--max-states", "-1"), expect="at least 1"),
]


def run(case: Case) -> dict:
    with tempfile.TemporaryDirectory(prefix="rmc-hostile-") as tmp:
        folder = Path(tmp)
        argv = case.setup(folder)
        env = {**os.environ, "PYTHONPATH": str(REPO.parent)}
        with open(folder / "output.txt", "w+b") as log:
            start = time.perf_counter()
            proc = subprocess.Popen(argv, cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            hung, status, usage = False, 0, None
            while True:
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    break
                if time.perf_counter() - start > LIMIT_SECONDS:
                    os.killpg(proc.pid, signal.SIGKILL)
                    _pid, status, usage = os.wait4(proc.pid, 0)
                    hung = True
                    break
                time.sleep(0.02)
            seconds = time.perf_counter() - start
            proc.returncode = os.waitstatus_to_exitcode(status)
            log.seek(0)
            text = log.read().decode("utf-8", "replace")
        peak = usage.ru_maxrss * 1024      # kB on Linux; the largest of the process and its children
    problems = []
    if hung:
        problems.append(f"no answer within {LIMIT_SECONDS:.0f} s")
    elif proc.returncode != case.code:
        problems.append(f"exit {proc.returncode}, expected {case.code}")
    if "Traceback" in text or "E9999" in text:
        problems.append("traceback or internal error")
    if case.expect and case.expect not in text:
        problems.append(f"no `{case.expect}` in the output")
    if case.forbid and case.forbid in text:
        problems.append(f"`{case.forbid!r}` in the output")
    if peak > LIMIT_BYTES:
        problems.append(f"peak memory {peak / 2**20:.0f} MiB")
    return {"case": case.name, "item": case.item, "exit": proc.returncode, "seconds": round(seconds, 2),
            "peak_mib": round(peak / 2**20), "ok": not problems,
            "problems": problems, "output": text[-600:]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", help="run the cases whose name holds this text")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("-v", "--verbose", action="store_true", help="print each case's output")
    args = parser.parse_args(argv)
    rows = [run(c) for c in CASES if not args.only or args.only in c.name]
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print(f"| item | case | exit | s | peak MiB | verdict |\n|---|---|---|---|---|---|")
        for r in rows:
            verdict = "ok" if r["ok"] else "; ".join(r["problems"])
            print(f"| {r['item']} | {r['case']} | {r['exit']} | {r['seconds']:.2f} | {r['peak_mib']} | {verdict} |")
            if args.verbose or not r["ok"]:
                print(textwrap.indent(r["output"].strip(), "    > "))
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
