"""A campaign of bad inputs and injected faults against every command (not part of the suite).

Run it as ``python tests/robustness/campaign.py --json OUT`` (add ``--only WORD`` to run the
cases whose name contains WORD, ``--list`` to list them, ``--keep`` to keep the workspace and
``--workspace DIR --start N`` to go on in a kept one from case N). It builds a workspace (measurement
files, a real quickstart sweep database, a checkpoint trained on it, earlier outputs of every
command), then runs each case of :mod:`campaign_cases` and tabulates its outcome:

- ``one-line exit 2``: refused as it should be, one line on stderr, no traceback;
- ``traceback``; ``multi-line error`` (exit 2 with more than one line); ``other exit code``;
- ``silent acceptance``: exit 0 where the input should have been refused, or a fault that a
  command should have caught and did not (the case's check says which);
- ``changed output``: a file that existed before the case (earlier outputs, inputs) differs
  or is gone; ``left new files``: a refused command left files behind;
- ``hang``: no result within the case's time limit; ``leaked processes``: a process the
  command started outlived it (the campaign is a child subreaper, so orphans come back to it);
- ``fault handled``: an injected fault the command must absorb, absorbed (a damaged shard
  that ``--resume`` recomputed to the intact database's content, a killed sweep whose pool
  workers ended with it);
- ``control ok`` / ``control failed`` for the valid controls.

Each case runs in a forked child of this process (the heavy imports are done once, before
forking), in its own process group, with stdout and stderr in files: the same ``main`` the
``trunklab`` script runs, and a traceback is what Python would print. Cases that need the
real script (a pipe into ``head``, a kill) run it as a subprocess.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import json
import os
import shutil
import signal
import stat
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent
sys.path[:0] = [str(HERE), str(TESTS / "surrogates"), str(TESTS / "measurements"), str(TESTS / "sweeps")]

import psutil  # noqa: E402

import campaign_cases as cases_module  # noqa: E402

ORDER = ["one-line exit 2", "fault handled", "control ok", "traceback", "silent acceptance", "changed output",
         "left new files", "multi-line error", "other exit code", "hang", "leaked processes",
         "control failed", "campaign error"]


def snapshot(root: Path) -> dict[str, str]:
    out = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if rel.split("/")[0] in ("_logs", "scratch"):
            continue
        if path.is_symlink():
            out[rel] = "link"
        elif path.is_dir():
            out[rel] = "dir"
        else:
            try:
                out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
            except OSError:
                out[rel] = "unreadable"
    return out


def _child_run(case, ws: Path, out_path: Path, err_path: Path) -> None:
    """In the forked child: redirect, run the case, exit with its code (never returns)."""
    code = 1
    try:
        os.setpgid(0, 0)
        out_fd = os.open(out_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        err_fd = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(out_fd, 1)
        os.dup2(err_fd, 2)
        sys.stdout = os.fdopen(1, "w", buffering=1, closefd=False)
        sys.stderr = os.fdopen(2, "w", buffering=1, closefd=False)
        os.chdir(ws / case.cwd)
        from trunklab.datagen.cli import main

        try:
            code = main(list(case.argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException:  # what the interpreter would print for an uncaught exception
            traceback.print_exc()
            code = 1
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:
        traceback.print_exc()
    finally:
        os._exit(code if isinstance(code, int) else 1)


def run_forked(case, ws: Path, logs: Path) -> tuple[int | None, str, float]:
    out_path, err_path = logs / f"{case.name}.out", logs / f"{case.name}.err"
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        _child_run(case, ws, out_path, err_path)
    code = None
    while time.monotonic() - start < case.timeout:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            break
        time.sleep(0.05)
    if code is None:
        _kill_group(pid)
        os.waitpid(pid, 0)
    return code, err_path.read_text(errors="replace"), time.monotonic() - start


def run_prepare(case, ws: Path) -> str | None:
    """The case's own setup (damaging a copy, say), in a child so no thread pool starts here."""
    if case.prepare is None:
        return None
    def prepare() -> None:
        os.chdir(ws / case.cwd)
        case.prepare(ws)
    return None if _in_child(prepare) else "prepare failed"


def _in_child(work) -> bool:
    """Run ``work()`` in a forked child (its imports, chdir and state stay there); True on success."""
    pid = os.fork()
    if pid == 0:
        try:
            work()
        except BaseException:
            traceback.print_exc()
            os._exit(1)
        os._exit(0)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status) == 0


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def orphans() -> list[psutil.Process]:
    """Processes re-parented to this (subreaper) process: started by a case, outliving it."""
    me = psutil.Process()
    alive = []
    for child in me.children():
        try:
            if child.status() == psutil.STATUS_ZOMBIE:
                os.waitpid(child.pid, os.WNOHANG)
                continue
        except (psutil.NoSuchProcess, ChildProcessError):
            continue
        alive.append(child)
    return alive


def classify(case, code, stderr: str, changed: list[str], added: list[str], leaked: list[int],
             check_note: str | None) -> str:
    if code is None:
        return "hang"
    if leaked:
        return "leaked processes"
    if "Traceback (most recent call last)" in stderr:
        return "traceback"
    if changed:
        return "changed output"
    if case.expect == "ok":
        return "control ok" if code == 0 and not check_note else "control failed"
    if case.expect == "handled":  # a fault the command must absorb: exit 0, and a right result
        return "silent acceptance" if check_note else ("fault handled" if code == 0 else "other exit code")
    if code == 0:
        return "silent acceptance"
    if code != 2:
        return "other exit code"
    lines = [line for line in stderr.splitlines() if line.strip()]
    if len(lines) != 1:
        return "multi-line error"
    if added:
        return "left new files"
    return "one-line exit 2"


def run_case(case, ws: Path, logs: Path) -> dict:
    failed_prepare = run_prepare(case, ws)
    before = snapshot(ws)
    if case.special is not None:
        code, stderr, seconds, leaked = case.special(ws, logs)
    else:
        code, stderr, seconds = run_forked(case, ws, logs)
        time.sleep(0.1)
        leaked = []
    stragglers = orphans()
    if stragglers:
        deadline = time.monotonic() + 3  # a worker that watches its parent takes a moment
        while stragglers and time.monotonic() < deadline:
            time.sleep(0.2)
            stragglers = orphans()
    leaked = list(leaked) + [p.pid for p in stragglers]
    for proc in stragglers:
        try:
            proc.kill()
            proc.wait(5)
        except psutil.Error:
            pass
    after = snapshot(ws)
    changed = sorted(k for k in before if not case.may_change(k) and after.get(k) != before[k])
    added = sorted(k for k in after if k not in before and not case.may_change(k))
    check_note = case.check(ws) if case.check and code is not None else None
    outcome = classify(case, code, stderr, changed, added, leaked, check_note)
    if failed_prepare:
        outcome = "control failed"
    lines = [line for line in stderr.splitlines() if line.strip()]
    return {"name": case.name, "command": case.command, "expect": case.expect, "outcome": outcome,
            "exit_code": code, "seconds": round(seconds, 2), "stderr_last": lines[-1][:300] if lines else "",
            "fragment_ok": (case.fragment in stderr) if case.fragment else None,
            "changed": changed[:5], "added": added[:5], "leaked": leaked, "check": check_note,
            "prepare": failed_prepare, "argv": [str(a) for a in case.argv]}


def make_subreaper() -> None:
    PR_SET_CHILD_SUBREAPER = 36
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        print("campaign: warning: cannot become a child subreaper; leaked processes are "
              "only seen through process groups", file=sys.stderr)


def build_workspace(ws: Path) -> None:
    if not _in_child(lambda: cases_module.build_workspace(ws)):
        raise SystemExit("campaign: building the workspace failed (see above)")


def preload() -> None:
    """The imports every case needs, once, before forking (no work, so no thread pools)."""
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401
    import scipy.signal  # noqa: F401
    import torch  # noqa: F401

    import trunklab.datagen.cli  # noqa: F401
    import trunklab.datagen.diagnosis.run  # noqa: F401
    import trunklab.datagen.diagnosis.table_loop  # noqa: F401
    import trunklab.surrogates  # noqa: F401
    import trunklab.sweeps.runner  # noqa: F401


def tabulate(results: list[dict]) -> str:
    counts: dict[str, int] = {}
    for r in results:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    n_bad = sum(1 for r in results if r["expect"] != "ok")
    lines = [f"{len(results)} cases: {n_bad} bad inputs or injected faults, "
             f"{len(results) - n_bad} valid controls", "", "| outcome | cases |", "|---|---|"]
    lines += [f"| {k} | {counts[k]} |" for k in ORDER if k in counts]
    by_command: dict[str, dict[str, int]] = {}
    for r in results:
        by_command.setdefault(r["command"], {}).setdefault(r["outcome"], 0)
        by_command[r["command"]][r["outcome"]] += 1
    lines += ["", "| command | cases | outcomes |", "|---|---|---|"]
    for command in sorted(by_command):
        c = by_command[command]
        lines.append(f"| {command} | {sum(c.values())} | "
                     + ", ".join(f"{k} {c[k]}" for k in ORDER if k in c) + " |")
    problems = [r for r in results if r["outcome"] not in ("one-line exit 2", "fault handled", "control ok")]
    if problems:
        lines += ["", "Cases to look at:"]
        lines += [f"- {r['name']} ({r['command']}): {r['outcome']}, exit {r['exit_code']}: "
                  f"{r['check'] or r['stderr_last'] or r['changed'] or r['added']}" for r in problems]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", required=True, help="where the per-case results go")
    parser.add_argument("--only", default=None,
                        help="run only the cases whose name contains one of these (comma-separated)")
    parser.add_argument("--list", action="store_true", help="list the cases and exit")
    parser.add_argument("--keep", action="store_true", help="keep the workspace")
    parser.add_argument("--workspace", default=None,
                        help="reuse a workspace kept by an earlier run (--keep) instead of building one")
    parser.add_argument("--start", type=int, default=1, help="begin at this case number (1-based)")
    args = parser.parse_args(argv)
    cases = cases_module.all_cases()
    if args.only:
        words = args.only.split(",")
        cases = [c for c in cases if any(w in c.name for w in words)]
    if args.list:
        for case in cases:
            print(f"{case.name:48s} {case.command:22s} {case.expect}")
        return 0
    make_subreaper()
    started = time.monotonic()
    if args.workspace:
        ws = Path(args.workspace)
    else:
        ws = Path(tempfile.mkdtemp(prefix="trunklab-campaign-"))
        (ws / "_logs").mkdir()
        (ws / "scratch").mkdir()
        print(f"campaign: building the workspace in {ws}", flush=True)
        build_workspace(ws)
    logs = ws / "_logs"
    preload()
    print(f"campaign: workspace ready after {time.monotonic() - started:.0f} s; {len(cases)} cases",
          flush=True)
    results = []
    for i, case in enumerate(cases, 1):
        if i < args.start:
            continue
        try:
            result = run_case(case, ws, logs)
        except Exception as exc:  # the campaign's own fault: recorded, and the others still run
            result = {"name": case.name, "command": case.command, "expect": case.expect,
                      "outcome": "campaign error", "exit_code": None, "seconds": 0.0,
                      "stderr_last": f"{type(exc).__name__}: {exc}", "check": None, "changed": [],
                      "added": []}
        results.append(result)
        print(f"[{i}/{len(cases)}] {case.name}: {result['outcome']} ({result['seconds']:.1f} s)", flush=True)
        Path(args.json).write_text(json.dumps({"results": results, "partial": True}, indent=2))
    table = tabulate(results)
    Path(args.json).write_text(json.dumps({"results": results, "table": table,
                                           "seconds": round(time.monotonic() - started, 1)}, indent=2))
    print(table)
    if not args.keep and not args.workspace:
        for path in [ws, *ws.rglob("*")]:
            try:
                if path.is_dir() and not path.is_symlink():
                    path.chmod(path.stat().st_mode | stat.S_IRWXU)
            except OSError:
                pass
        shutil.rmtree(ws, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
