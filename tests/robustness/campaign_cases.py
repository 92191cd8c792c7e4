"""The cases of the robustness campaign (``campaign.py``): bad inputs, injected faults and a few
valid controls, for every command.

The measurement corpus, the bad definitions, the malformed checkpoints and the seal cases
of the suite are reused (their tables are imported, not copied); the classes the suite has
no table for are added here. A case is refused as it should be when it exits 2 with one line
on stderr, no traceback, and every file that existed before it byte for byte as it was.

Workspace layout (built once by :func:`build_workspace`, in a child process):
``corpus/`` the measurement corpus's inputs and earlier outputs (the cwd of its cases);
``in/`` definitions, maps, lab files; ``sweepdb/`` a real quickstart sweep; ``ckpt/`` a
checkpoint trained on it, ``eval.json`` an earlier evaluation; ``handmade/`` a database
without ledger; ``cases/NAME/`` copies a case damages in its ``prepare``.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parents[2]


@dataclass
class Case:
    name: str
    command: str
    argv: tuple
    expect: str = "refuse"  # "refuse", "ok" (a valid control) or "handled" (a fault absorbed)
    cwd: str = "."
    fragment: str | None = None
    prepare: Callable | None = None
    check: Callable | None = None  # ws -> None, or why the result is wrong
    special: Callable | None = None  # (ws, logs) -> (code, stderr, seconds, leaked pids)
    timeout: float = 90.0
    writes: tuple = field(default_factory=tuple)  # workspace paths the case may change

    def may_change(self, rel: str) -> bool:
        return any(rel == w or rel.startswith(w.rstrip("/") + "/") for w in self.writes)


# --- the workspace --------------------------------------------------------------------------

from test_sweep_bounds import BASE as DEF_BASE  # noqa: E402  (the suite's definition, on the path campaign.py sets)

# Definition faults the suite's table (test_sweep_bounds.BAD) does not hold: (old, new) edits.
MORE_DEFINITIONS = {
    "toml_syntax_error": ("[sweep]", "[sweep"),
    "unknown_top_key": ("[sweep]", "colour = 3\n[sweep]"),
    "unknown_sweep_key": ("shard_size = 2", "shard_size = 2\nsamples = 4"),
    "unknown_model": ('model = "human"', 'model = "horse"'),
    "unknown_sampler": ("shard_size = 2", 'shard_size = 2\nsampler = "halton"'),
    "unknown_distribution": ('dist = "uniform"', 'dist = "cauchy"'),
    "unknown_parameter": ("[parameters.damping_ratio]", "[parameters.wing_span_m]"),
    "string_for_number": ("lo = 0.15", 'lo = "0.15"'),
    "command_substitution_subject": ('subject = "P1"', 'subject = "$(rm -rf ~)"'),
    "env_expansion_subject": ('subject = "P1"', 'subject = "${HOME}"'),
    "python_in_string": ('subject = "P1"', "subject = \"__import__('os').system('id')\""),
    "n_samples_zero": ("n_samples = 4", "n_samples = 0"),
    "n_samples_float": ("n_samples = 4", "n_samples = 4.5"),
    "n_samples_bool": ("n_samples = 4", "n_samples = true"),
    "shard_size_zero": ("shard_size = 2", "shard_size = 0"),
    "uniform_lo_above_hi": ("lo = 0.15\nhi = 0.3", "lo = 0.3\nhi = 0.15"),
    "uniform_nan": ("lo = 0.15", "lo = nan"),
    "uniform_inf": ("hi = 0.3", "hi = inf"),
    "outside_physical_range": ("lo = 0.15\nhi = 0.3", "lo = 0.5\nhi = 1.5"),
    "lognormal_median_negative": ("median = 1.8", "median = -1.8"),
    "lognormal_sigma_zero": ("sigma = 0.2", "sigma = 0.0"),
    "lognormal_sigma_negative": ("sigma = 0.2", "sigma = -0.2"),
    "correlation_rho_2": ("[task]", '[[correlations]]\nparameters = ["damping_ratio", "stiffness_scale"]\n'
                                    "rho = 2.0\n[task]"),
    "correlation_unknown": ("[task]", '[[correlations]]\nparameters = ["damping_ratio", "nope"]\n'
                                      "rho = 0.5\n[task]"),
    "effect_unknown": ("[task]", "[effects]\nno_such_effect = 0.3\n[task]"),
    "effect_strength_nan": ("[task]", "[effects]\nstiffness_softening = nan\n[task]"),
    "force_level_negative": ("force_levels_N = [90.0, 120.0]", "force_levels_N = [-90.0]"),
    "force_level_inf": ("force_levels_N = [90.0, 120.0]", "force_levels_N = [inf]"),
    "force_levels_empty": ("force_levels_N = [90.0, 120.0]", "force_levels_N = []"),
    "duration_zero": ("duration_s = 1.0", "duration_s = 0.0"),
    "duration_a_year": ("duration_s = 1.0", "duration_s = 31536000.0"),
    "unknown_subject": ('subject = "P1"', 'subject = "P9"'),
    "n_modes_negative": ("calibrated = false", "calibrated = false\nn_modes = -3"),
    "n_modes_float": ("calibrated = false", "calibrated = false\nn_modes = 2.5"),
    "saltelli_not_power_of_2": ("shard_size = 2", 'shard_size = 2\nsampler = "saltelli"\n'),
}


def _definition(edits) -> str:
    text = DEF_BASE
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def build_workspace(ws: Path) -> None:
    from test_measurement_corpus import _write_earlier_outputs, _write_inputs
    from test_sweep_bounds import BAD as DEF_BAD

    corpus = ws / "corpus"
    corpus.mkdir()
    _write_inputs(corpus)
    _write_earlier_outputs(corpus)
    inputs = ws / "in"
    inputs.mkdir()
    (inputs / "good.toml").write_text(DEF_BASE)
    for name, (edit, _) in DEF_BAD.items():
        edits = [edit]
        if name == "too_many_rows":
            edits.append(("n_samples = 4\nshard_size = 2", "n_samples = 600000\nshard_size = 1000"))
        (inputs / f"def_{name}.toml").write_text(_definition(edits))
    for name, edit in MORE_DEFINITIONS.items():
        (inputs / f"def_{name}.toml").write_text(_definition([edit]))
    (inputs / "def_saltelli_not_power_of_2.toml").write_text(
        _definition([("shard_size = 2", 'shard_size = 2\nsampler = "saltelli"')]).replace(
            "n_samples = 4", "n_samples = 6"))
    (inputs / "def_empty.toml").write_text("")
    (inputs / "def_latin1.toml").write_bytes(DEF_BASE.replace("P1", "P\xe9").encode("latin-1"))
    (inputs / "def_binary.toml").write_bytes(os.urandom(512))
    (inputs / "def_a_folder.toml").mkdir()
    (inputs / "show_long.toml").write_text(_definition([("n_samples = 4\nshard_size = 2",
                                                        "n_samples = 4096\nshard_size = 64")]))
    quick = inputs / "quick.toml"
    shutil.copyfile(REPO / "sweeps" / "quickstart.toml", quick)
    text = quick.read_text()
    (inputs / "quick_long.toml").write_text(text.replace("n_samples = 16", "n_samples = 96"))
    (inputs / "quick_other_seed.toml").write_text(text.replace("seed = 7", "seed = 8"))
    from trunklab.datagen.cli import main

    _quiet(main, ["sweep", "run", str(quick), "--out", str(ws / "sweepdb"), "--quiet", "--workers", "1"])
    _quiet(main, ["sweep", "run", str(inputs / "quick_other_seed.toml"), "--out", str(ws / "otherdb"),
                  "--quiet", "--workers", "1"])
    _quiet(main, ["surrogate", "train", "--db", str(ws / "sweepdb"), "--model", "human-forward",
                  "--out", str(ws / "ckpt"), "--epochs", "3", "--quiet"])
    _quiet(main, ["surrogate", "eval", "--ckpt", str(ws / "ckpt"), "--db", str(ws / "sweepdb"),
                  "--json", str(ws / "eval.json")])
    from tiny_databases import write_human_db

    handmade = write_human_db(ws / "handmade", n_subjects=12)
    (handmade / "ledger.jsonl").unlink()
    (handmade / "stats.json").unlink()
    _quiet(main, ["synth", "human", "--hidden", "none", "--seed", "1", "--out", str(ws / "synth.csv")])
    _quiet(main, ["diagnose", "human", "--measurements", str(corpus / "good.csv"), "--out",
                  str(ws / "diag_good"), "--no-progress"])
    _write_lab_inputs(inputs)
    (ws / "readonly").mkdir()
    (ws / "readonly" / "keep.txt").write_text("kept")
    (ws / "readonly").chmod(0o555)
    (ws / "a_file").write_text("a user's file\n")


def _quiet(main, argv) -> None:
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(argv)
    if code != 0:
        raise RuntimeError(f"workspace step {argv[:2]} failed ({code}): {err.getvalue()[-400:]}")


def _write_lab_inputs(inputs: Path) -> None:
    from test_lab_bad_input import HUMAN_MAP, _good_c3d

    _good_c3d(inputs)  # the suite's helper writes p.c3d into any folder
    (inputs / "lab.toml").write_text(HUMAN_MAP.format(force="Load", force_unit="N", disp_unit="mm"))
    (inputs / "lab_kg.toml").write_text(HUMAN_MAP.format(force="Load", force_unit="kg", disp_unit="mm"))
    (inputs / "lab_no_channel.toml").write_text(HUMAN_MAP.format(force="Nope", force_unit="N", disp_unit="mm"))
    (inputs / "lab_metres_as_mm.toml").write_text(HUMAN_MAP.format(force="Load", force_unit="N", disp_unit="m"))
    (inputs / "lab_syntax.toml").write_text("model = \n[subject")
    (inputs / "lab_unknown_key.toml").write_text(HUMAN_MAP.format(force="Load", force_unit="N",
                                                                  disp_unit="mm") + "colour = 1\n")
    (inputs / "lab_elephant.toml").write_text('model = "elephant"\n')
    (inputs / "garbage.c3d").write_bytes(b"\x00\x17" + bytes(range(256)) * 3)
    (inputs / "empty.c3d").write_bytes(b"")
    (inputs / "garbage.mat").write_bytes(b"MATLAB 5.0 MAT-file" + bytes(200))
    (inputs / "p.xyz").write_bytes(b"whatever")


# --- helpers for cases ------------------------------------------------------------------------

def _copy(src: str, dst: str):
    def prepare(ws: Path) -> None:
        target = ws / dst
        if target.exists():
            shutil.rmtree(target)
        shutil.copytree(ws / src, target)
    return prepare


def _then(*steps):
    def prepare(ws: Path) -> None:
        for step in steps:
            step(ws)
    return prepare


def _flip(rel: str, n: int = 200):
    def damage(ws: Path) -> None:
        path = ws / rel
        data = bytearray(path.read_bytes())
        start = len(data) // 3
        for i in range(start, min(len(data), start + n)):
            data[i] ^= 0xFF
        path.write_bytes(bytes(data))
    return damage


def _truncate(rel: str):
    def damage(ws: Path) -> None:
        path = ws / rel
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    return damage


def _write(rel: str, data: bytes | str):
    def damage(ws: Path) -> None:
        path = ws / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return damage


def _replace_file(rel: str, src: str):
    def damage(ws: Path) -> None:
        shutil.copyfile(ws / src, ws / rel)
    return damage


def _remove(rel: str):
    def damage(ws: Path) -> None:
        path = ws / rel
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    return damage


def _same_content_as(db: str, reference: str):
    """After a ``--resume``: the repaired database must hold what the intact one holds."""
    def check(ws: Path) -> str | None:
        try:
            got = json.loads((ws / db / "stats.json").read_text())["content_sha256"]
        except (OSError, ValueError, KeyError) as exc:
            return f"no card after --resume ({exc})"
        want = json.loads((ws / reference / "stats.json").read_text())["content_sha256"]
        return None if got == want else f"--resume certified other data ({got[:12]} != {want[:12]})"
    return check


# --- cases needing the real script ------------------------------------------------------------

def _script() -> str:
    return shutil.which("trunklab") or f"{sys.executable} -m trunklab.datagen.cli"


def _piped(argv: str):
    def special(ws: Path, logs: Path):
        start = time.monotonic()
        cmd = f"{_script()} {argv} | head -5 > /dev/null; exit ${{PIPESTATUS[0]}}"
        try:
            proc = subprocess.run(["bash", "-c", cmd], cwd=ws, capture_output=True, text=True, timeout=90)
        except subprocess.TimeoutExpired:
            return None, "", time.monotonic() - start, []
        return proc.returncode, proc.stderr, time.monotonic() - start, []
    return special


def _killed_sweep(sig: int, out: str):
    """Start ``sweep run --workers 2`` of a long sweep, signal its main process alone once a
    shard is written, and report the pool workers still alive five seconds later."""
    def special(ws: Path, logs: Path):
        import psutil

        start = time.monotonic()
        err = open(logs / f"kill_{out.replace('/', '_')}.err", "w")
        proc = subprocess.Popen([*_script().split(), "sweep", "run", str(ws / "in" / "quick_long.toml"),
                                 "--out", str(ws / out), "--workers", "2", "--quiet"],
                                cwd=ws, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True)
        workers: list[int] = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                workers = [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
            except psutil.NoSuchProcess:
                break
            if workers and list((ws / out / "data").glob("part-*.parquet")):
                break
            time.sleep(0.1)
        if proc.poll() is not None:
            err.close()
            return proc.returncode, "sweep ended before it could be killed", time.monotonic() - start, []
        os.kill(proc.pid, sig)
        proc.wait(timeout=30)
        time.sleep(5)
        leaked = []
        for pid in workers:
            try:
                if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                    leaked.append(pid)
            except psutil.NoSuchProcess:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # what is left of the group we started
        except (ProcessLookupError, PermissionError):
            pass
        err.close()
        # the kill is the user's; what counts is that nothing outlives it (leaked pids)
        return 0, "", time.monotonic() - start, leaked
    return special


# --- the table --------------------------------------------------------------------------------

def corpus_cases() -> list[Case]:
    from test_measurement_corpus import CASES

    return [Case(f"corpus_{name}", argv[0] + (" " + argv[1] if argv[0] in ("diagnose", "calibrate", "synth",
                                                                              "elephant", "model") else ""),
                 tuple(argv), cwd="corpus", fragment=fragment) for name, argv, fragment in CASES]


def sweep_cases() -> list[Case]:
    from test_sweep_bounds import BAD as DEF_BAD

    out = []
    names = sorted(DEF_BAD) + sorted(MORE_DEFINITIONS) + ["empty", "latin1", "binary", "a_folder"]
    for name in names:
        d = f"in/def_{name}.toml"
        out.append(Case(f"show_{name}", "sweep show", ("sweep", "show", d)))
        out.append(Case(f"run_{name}", "sweep run", ("sweep", "run", d, "--out", "scratch/db_" + name, "--quiet")))
    for name in ("thirty_million_samples", "lognormal_sigma_1000", "n_modes_100000", "unknown_model"):
        out.append(Case(f"resume_bad_def_over_db_{name}", "sweep run",
                        ("sweep", "run", f"in/def_{name}.toml", "--out", "sweepdb", "--resume", "--quiet")))
    q = "in/quick.toml"
    out += [
        Case("show_missing_file", "sweep show", ("sweep", "show", "in/absent.toml")),
        Case("show_first_negative", "sweep show", ("sweep", "show", q, "--first", "-1")),
        Case("show_first_not_int", "sweep show", ("sweep", "show", q, "--first", "x")),
        Case("run_out_is_a_file", "sweep run", ("sweep", "run", q, "--out", "a_file", "--quiet")),
        Case("run_out_under_a_file", "sweep run", ("sweep", "run", q, "--out", "a_file/db", "--quiet")),
        Case("run_out_read_only", "sweep run", ("sweep", "run", q, "--out", "readonly/db", "--quiet")),
        Case("run_out_read_only_itself", "sweep run", ("sweep", "run", q, "--out", "readonly", "--quiet")),
        Case("run_out_foreign_folder", "sweep run", ("sweep", "run", q, "--out", "corpus", "--quiet")),
        Case("run_over_db_without_resume", "sweep run", ("sweep", "run", q, "--out", "sweepdb", "--quiet")),
        Case("run_other_definition_resume", "sweep run",
             ("sweep", "run", "in/quick_other_seed.toml", "--out", "sweepdb", "--resume", "--quiet")),
        Case("run_workers_zero", "sweep run", ("sweep", "run", q, "--out", "scratch/w0", "--workers", "0")),
        Case("run_workers_negative", "sweep run", ("sweep", "run", q, "--out", "scratch/w1", "--workers", "-1")),
        Case("run_workers_huge", "sweep run",
             ("sweep", "run", q, "--out", "scratch/w2", "--workers", "100000")),
        Case("run_scheduler_bad_address", "sweep run",
             ("sweep", "run", q, "--out", "scratch/w3", "--scheduler", "not-an-address")),
        Case("run_effects_missing_module", "sweep run",
             ("sweep", "run", q, "--out", "scratch/w4", "--effects", "no_such_module_xyz")),
        Case("sensitivity_not_a_db", "sweep sensitivity", ("sweep", "sensitivity", "corpus", "--output", "d0_mm")),
        Case("sensitivity_unknown_output", "sweep sensitivity",
             ("sweep", "sensitivity", "sweepdb", "--output", "nope", "--out-dir", "scratch/sens")),
        Case("show_pipe_head", "sweep show", (), special=_piped("sweep show in/show_long.toml --first 4000"),
             expect="ok"),
        Case("show_json_pipe_head", "sweep show", (),
             special=_piped("sweep show in/show_long.toml --json --first 4000"), expect="ok"),
        Case("control_show_quickstart", "sweep show", ("sweep", "show", q), expect="ok"),
    ]
    # faults a --resume must absorb: each damaged shard is recomputed, the result is the intact one's
    for kind, damage in (("flipped_shard", _flip("cases/r_flip/data/part-00001.parquet")),
                         ("truncated_shard", _truncate("cases/r_trunc/data/part-00001.parquet")),
                         ("text_as_shard", _write("cases/r_text/data/part-00001.parquet", "not parquet\n")),
                         ("foreign_shard", _replace_file("cases/r_foreign/data/part-00001.parquet",
                                                         "otherdb/data/part-00001.parquet"))):
        folder = "cases/r_" + {"flipped_shard": "flip", "truncated_shard": "trunc", "text_as_shard": "text",
                               "foreign_shard": "foreign"}[kind]
        out.append(Case(f"resume_{kind}", "sweep run", ("sweep", "run", q, "--out", folder, "--resume", "--quiet",
                                                        "--workers", "1"),
                        expect="handled", prepare=_then(_copy("sweepdb", folder), damage,
                                                        _remove(folder + "/stats.json")),
                        check=_same_content_as(folder, "sweepdb"), writes=(folder,), timeout=180))
    out += [
        Case("kill9_sweep_workers", "sweep run", (), special=_killed_sweep(signal.SIGKILL, "scratch/killed9"),
             expect="handled", timeout=200),
        Case("sigterm_sweep_workers", "sweep run", (), special=_killed_sweep(signal.SIGTERM, "scratch/killed15"),
             expect="handled", timeout=200),
        Case("rerun_after_kill_without_resume", "sweep run",
             ("sweep", "run", "in/quick_long.toml", "--out", "scratch/killed9", "--quiet")),
    ]
    return out


def seal_cases() -> list[Case]:
    from test_seal_command import BAD as SEAL_BAD

    out = []
    for name in sorted(SEAL_BAD):
        edits, fragment = SEAL_BAD[name]
        folder = f"cases/seal_{name}"

        def prepare(ws, edits=edits, folder=folder):
            _copy("handmade", folder)(ws)
            for edit in edits:
                edit(ws / folder)
        out.append(Case(f"seal_{name}", "sweep seal", ("sweep", "seal", folder), prepare=prepare,
                        fragment=fragment))
    out += [
        Case("seal_missing_folder", "sweep seal", ("sweep", "seal", "cases/none")),
        Case("seal_a_file", "sweep seal", ("sweep", "seal", "a_file")),
        Case("seal_an_empty_folder", "sweep seal", ("sweep", "seal", "readonly")),
        Case("seal_read_only_db", "sweep seal", ("sweep", "seal", "cases/seal_ro"),
             prepare=_then(_copy("handmade", "cases/seal_ro"), lambda ws: (ws / "cases/seal_ro").chmod(0o555))),
        Case("control_seal_handmade", "sweep seal", ("sweep", "seal", "cases/seal_ok"), expect="ok",
             prepare=_copy("handmade", "cases/seal_ok"), writes=("cases/seal_ok",)),
        Case("control_seal_sweep_db_is_already_sealed", "sweep seal", ("sweep", "seal", "sweepdb"), expect="ok"),
    ]
    return out


def surrogate_cases() -> list[Case]:
    from test_checkpoint_input import MALFORMED

    out = []
    for name in sorted(MALFORMED):
        damage, fragment = MALFORMED[name]
        folder = f"cases/ckpt_{name}"

        def prepare(ws, damage=damage, folder=folder):
            _copy("ckpt", folder)(ws)
            damage(ws / folder)
        out.append(Case(f"eval_{name}", "surrogate eval",
                        ("surrogate", "eval", "--ckpt", folder, "--db", "sweepdb", "--json", "eval.json"),
                        prepare=prepare, fragment=fragment))
    train = ("surrogate", "train", "--model", "human-forward", "--quiet", "--epochs", "1")
    damaged = {
        "flipped_shard": _flip("cases/db_flip/data/part-00001.parquet"),
        "truncated_shard": _truncate("cases/db_trunc/data/part-00001.parquet"),
        "text_as_shard": _write("cases/db_text/data/part-00002.parquet", "not parquet\n"),
        "foreign_shard": _replace_file("cases/db_foreign/data/part-00001.parquet", "otherdb/data/part-00001.parquet"),
        "missing_shard": _remove("cases/db_missing/data/part-00001.parquet"),
        "no_ledger": _remove("cases/db_noledger/ledger.jsonl"),
        "stray_parquet": _write("cases/db_stray/data/part-00099.parquet", b"PAR1\x00\x00PAR1"),
    }
    folders = {"flipped_shard": "db_flip", "truncated_shard": "db_trunc", "text_as_shard": "db_text",
               "foreign_shard": "db_foreign", "missing_shard": "db_missing", "no_ledger": "db_noledger",
               "stray_parquet": "db_stray"}
    for kind, damage in damaged.items():
        folder = "cases/" + folders[kind]
        out.append(Case(f"train_{kind}", "surrogate train", (*train, "--db", folder, "--out", "scratch/t_" + kind),
                        prepare=_then(_copy("sweepdb", folder), damage)))
        out.append(Case(f"eval_db_{kind}", "surrogate eval",
                        ("surrogate", "eval", "--ckpt", "ckpt", "--db", folder, "--json", "eval.json"),
                        prepare=_then(_copy("sweepdb", folder), damage)))
    out += [
        Case("train_db_missing", "surrogate train", (*train, "--db", "absent", "--out", "scratch/t1")),
        Case("train_db_a_file", "surrogate train", (*train, "--db", "a_file", "--out", "scratch/t2")),
        Case("train_db_handmade_unsealed", "surrogate train", (*train, "--db", "handmade", "--out", "scratch/t3")),
        Case("train_unknown_model", "surrogate train",
             ("surrogate", "train", "--model", "horse-forward", "--db", "sweepdb", "--out", "scratch/t4")),
        Case("train_elephant_model_on_human_db", "surrogate train",
             ("surrogate", "train", "--model", "elephant-forward", "--db", "sweepdb", "--out", "scratch/t5",
              "--quiet")),
        Case("train_epochs_zero", "surrogate train", (*train[:-2], "--epochs", "0", "--db", "sweepdb",
                                                      "--out", "scratch/t6")),
        Case("train_epochs_negative", "surrogate train", (*train[:-2], "--epochs", "-3", "--db", "sweepdb",
                                                          "--out", "scratch/t7")),
        Case("train_epochs_absurd", "surrogate train", (*train[:-2], "--epochs", "1000000000000", "--db",
                                                        "sweepdb", "--out", "scratch/t8")),
        Case("train_seed_negative", "surrogate train", (*train, "--db", "sweepdb", "--out", "scratch/t9",
                                                        "--seed", "-1")),
        Case("train_seed_2_pow_70", "surrogate train", (*train, "--db", "sweepdb", "--out", "scratch/t10",
                                                        "--seed", str(2**70))),
        Case("train_out_a_file", "surrogate train", (*train, "--db", "sweepdb", "--out", "a_file")),
        Case("train_out_read_only", "surrogate train", (*train, "--db", "sweepdb", "--out", "readonly/ck")),
        Case("train_out_foreign_folder", "surrogate train", (*train, "--db", "sweepdb", "--out", "corpus")),
        Case("train_json_a_folder", "surrogate train", (*train, "--db", "sweepdb", "--out", "scratch/t11",
                                                        "--json", "corpus")),
        Case("eval_ckpt_missing", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "absent", "--db", "sweepdb", "--json", "eval.json")),
        Case("eval_ckpt_a_file", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "a_file", "--db", "sweepdb", "--json", "eval.json")),
        Case("eval_ckpt_is_a_database", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "sweepdb", "--db", "sweepdb", "--json", "eval.json")),
        # another database of the same model is a held-out test, not an error: it must say so
        Case("control_eval_on_a_database_of_another_seed", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "otherdb", "--json", "scratch/e_other.json"),
             expect="ok", check=lambda ws: None if json.loads((ws / "scratch/e_other.json").read_text())
             ["database"]["matches_checkpoint"] is False else "claims the checkpoint's own database"),
        Case("eval_db_handmade_unsealed", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "handmade", "--json", "eval.json")),
        Case("eval_json_a_folder", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "sweepdb", "--json", "corpus")),
        Case("eval_json_read_only", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "sweepdb", "--json", "readonly/e.json")),
        Case("eval_plot_a_folder", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "sweepdb", "--json", "scratch/e.json",
              "--plot", "corpus")),
        Case("control_eval", "surrogate eval",
             ("surrogate", "eval", "--ckpt", "ckpt", "--db", "sweepdb", "--json", "scratch/e_ok.json"),
             expect="ok"),
    ]
    return out


def measurement_cases() -> list[Case]:
    """Classes the corpus has no file for, and options of diagnose, calibrate and synth."""
    out = []
    frames = {
        "empty_file": b"",
        "header_only": b"subject,trial,age_y,mass_kg,height_cm,force_max_N,t_s,force_N,displacement_mm\n",
        "string_in_force": None,
        "inf_displacement": None,
        "duplicate_timestamps": None,
        "uneven_sampling": None,
        "missing_column": None,
        "disp_in_metres": None,
        "disp_in_um": None,
        "force_in_kN": None,
        "height_in_metres": None,
        "one_trial_only": None,
    }

    def frame_case(name):
        def prepare(ws):
            import numpy as np
            import pandas as pd

            good = pd.read_csv(ws / "corpus" / "good.csv")
            edits = {
                "string_in_force": lambda f: f.assign(force_N=f["force_N"].astype(object).where(f.index != 9, "abc")),
                "inf_displacement": lambda f: f.assign(displacement_mm=np.where(f.index == 9, np.inf,
                                                                                f["displacement_mm"])),
                "duplicate_timestamps": lambda f: pd.concat([f, f.iloc[[10]]]).sort_index(kind="stable"),
                "uneven_sampling": lambda f: f.assign(t_s=f["t_s"] * (1 + 0.1 * np.sin(f.index.to_numpy()))),
                "missing_column": lambda f: f.drop(columns=["force_N"]),
                "disp_in_metres": lambda f: f.assign(displacement_mm=f["displacement_mm"] / 1e3),
                "disp_in_um": lambda f: f.assign(displacement_mm=f["displacement_mm"] * 1e3),
                "force_in_kN": lambda f: f.assign(force_N=f["force_N"] / 1e3, force_max_N=f["force_max_N"] / 1e3),
                "height_in_metres": lambda f: f.assign(height_cm=1.73),
                "one_trial_only": lambda f: f[f["trial"] == f["trial"].iloc[0]],
            }
            path = ws / "cases" / f"m_{name}.csv"
            path.parent.mkdir(exist_ok=True)
            if frames[name] is not None:
                path.write_bytes(frames[name])
            else:
                edits[name](good).to_csv(path, index=False)
        return prepare

    for name in frames:
        out.append(Case(f"diag_{name}", "diagnose human",
                        ("diagnose", "human", "--no-progress", "--out", "diag_good", "--measurements",
                         f"cases/m_{name}.csv"), prepare=frame_case(name),
                        timeout=180))
    h = ("diagnose", "human", "--no-progress", "--out", "diag_good", "--measurements")
    out += [
        Case("diag_text_named_parquet", "diagnose human", (*h, "cases/m_text.parquet"),
             prepare=_write("cases/m_text.parquet", "subject,trial\nP1,1\n")),
        Case("diag_suffix_xlsx", "diagnose human", (*h, "cases/m.xlsx"), prepare=_write("cases/m.xlsx", "x")),
        Case("diag_measurements_a_folder", "diagnose human", (*h, "corpus")),
        Case("diag_baseline_for_human", "diagnose human", (*h, "corpus/good.csv", "--baseline", "eval.json")),
        Case("diag_effects_missing", "diagnose human", (*h, "corpus/good.csv", "--effects", "no_such_mod_xyz")),
        Case("diag_effects_syntax_error", "diagnose human", (*h, "corpus/good.csv", "--effects", "cases/bad_fx.py"),
             prepare=_write("cases/bad_fx.py", "def broken(:\n")),
        Case("diag_effects_raises", "diagnose human", (*h, "corpus/good.csv", "--effects", "cases/raise_fx.py"),
             prepare=_write("cases/raise_fx.py", "raise RuntimeError('plugin failed on import')\n")),
        Case("diag_map_missing", "diagnose human", (*h, "in/p.c3d", "--map", "in/absent.toml")),
        Case("diag_map_syntax", "diagnose human", (*h, "in/p.c3d", "--map", "in/lab_syntax.toml")),
        Case("diag_elephant_baseline_garbage", "diagnose elephant",
             ("diagnose", "elephant", "--no-progress", "--out", "diag_good", "--measurements",
              "corpus/tip_first.csv", "--baseline", "corpus/garbage.rrd")),
        Case("diag_elephant_baseline_missing", "diagnose elephant",
             ("diagnose", "elephant", "--no-progress", "--out", "diag_good", "--measurements",
              "corpus/tip_first.csv", "--baseline", "absent.json")),
        Case("diag_out_is_the_input", "diagnose human", ("diagnose", "human", "--no-progress", "--out",
                                                         "corpus/good.csv", "--measurements", "corpus/good.csv")),
        Case("control_diagnose_human", "diagnose human",
             ("diagnose", "human", "--no-progress", "--out", "scratch/diag", "--measurements", "corpus/good.csv"),
             expect="ok", writes=("scratch",), timeout=240),
    ]
    cal = ("calibrate", "human", "--json", "scratch/cal.json", "--table")
    out += [
        Case("cal_table_missing", "calibrate human", (*cal, "absent.csv")),
        Case("cal_table_empty", "calibrate human", (*cal, "cases/t_empty.csv"), prepare=_write("cases/t_empty.csv", "")),
        Case("cal_table_is_a_series", "calibrate human", (*cal, "corpus/good.csv")),
        Case("cal_table_nan", "calibrate human", (*cal, "cases/t_nan.csv"),
             prepare=_write("cases/t_nan.csv", "subject,force_max_N,overshoot_d0_mm,K_N_per_m,M_kg,wn_Hz,wd_Hz,"
                            "damping_ratio\nP1,100,nan,4849,9.5,3.77,3.6,0.3\n")),
        Case("cal_table_negative_stiffness", "calibrate human", (*cal, "cases/t_neg.csv"),
             prepare=_write("cases/t_neg.csv", "subject,force_max_N,overshoot_d0_mm,K_N_per_m,M_kg,wn_Hz,wd_Hz,"
                            "damping_ratio\nP1,100,20.6,-4849,9.5,3.77,3.6,0.3\n")),
        Case("cal_rise_negative", "calibrate human", (*cal, "corpus/table_rad_s.csv", "--rise-time-s", "-1")),
        Case("cal_json_in_read_only", "calibrate human",
             ("calibrate", "human", "--json", "readonly/c.json", "--table", "corpus/table_rad_s.csv")),
        Case("cal_elephant_on_human_file", "calibrate elephant",
             ("calibrate", "elephant", "--json", "scratch/ce.json", "--measurements", "corpus/good.csv")),
        Case("cal_elephant_10_frames", "calibrate elephant",
             ("calibrate", "elephant", "--json", "scratch/ce.json", "--measurements", "cases/e_short.csv"),
             prepare=lambda ws: _short_backbone(ws)),
    ]
    syn = ("synth", "human", "--hidden", "none", "--seed", "1", "--out", "scratch/s.csv")
    syne = ("synth", "elephant", "--hidden", "none", "--seed", "1", "--out", "scratch/se.csv")
    for name, extra in {
        "trials_zero": ("--trials", "0"), "trials_negative": ("--trials", "-2"),
        "duration_zero": ("--duration-s", "0"), "duration_negative": ("--duration-s", "-1"),
        "duration_inf": ("--duration-s", "inf"), "duration_a_day": ("--duration-s", "86400"),
        "rate_zero": ("--sample-rate-hz", "0"), "rate_nan": ("--sample-rate-hz", "nan"),
        "rate_1e9": ("--sample-rate-hz", "1e9"), "rate_10hz": ("--sample-rate-hz", "10"),
        "force_levels_words": ("--force-levels", "a,b"), "force_levels_zero": ("--force-levels", "0"),
        "force_levels_negative": ("--force-levels", "-100"), "force_levels_1e9": ("--force-levels", "1e9"),
        "force_levels_empty": ("--force-levels", ""), "hidden_unknown": None,
        "hidden_inf": None, "hidden_nan": None, "hidden_1e308": None, "subject_unknown": ("--subject", "P9"),
        "seed_2_pow_70": None, "noise_words": ("--noise", "loud"), "noise_unknown_channel": ("--noise", "sonar=1"),
    }.items():
        if name.startswith("hidden_"):
            value = {"hidden_unknown": "no_such_effect=0.3", "hidden_inf": "stiffness_softening=inf",
                     "hidden_nan": "stiffness_softening=nan", "hidden_1e308": "stiffness_softening=1e308"}[name]
            argv = ("synth", "human", "--hidden", value, "--seed", "1", "--out", "scratch/s.csv")
        elif name == "seed_2_pow_70":
            argv = ("synth", "human", "--hidden", "none", "--seed", str(2**70), "--out", "scratch/s.csv")
        else:
            argv = (*syn, *extra)
        out.append(Case(f"synth_{name}", "synth human", argv))
    out += [
        Case("synth_elephant_reach_reversed", "synth elephant", (*syne, "--reach-s", "2,1")),
        Case("synth_elephant_reach_nan", "synth elephant", (*syne, "--reach-s", "nan,1")),
        Case("synth_elephant_trials_zero", "synth elephant", (*syne, "--trials", "0")),
        Case("synth_elephant_map", "synth elephant", (*syne[:-1], "scratch/se.c3d", "--map", "in/lab.toml")),
        Case("synth_over_existing_without_force", "synth human",
             ("synth", "human", "--hidden", "none", "--seed", "2", "--out", "synth.csv")),
        Case("control_synth_human", "synth human", (*syn[:-1], "scratch/s_ok.csv"), expect="ok",
             writes=("scratch",), timeout=120),
    ]
    return out


def _short_backbone(ws: Path) -> None:
    from test_measurement_corpus import bending_backbone

    (ws / "cases").mkdir(exist_ok=True)
    bending_backbone(n_trials=4, rate_hz=100.0, duration_s=0.09).to_csv(ws / "cases" / "e_short.csv", index=False)


def other_cases() -> list[Case]:
    out = []
    mc = ("measurements", "check")
    conv = ("measurements", "convert")
    for name, (file, map_) in {
        "map_missing": ("in/p.c3d", "in/absent.toml"), "map_syntax": ("in/p.c3d", "in/lab_syntax.toml"),
        "map_unknown_key": ("in/p.c3d", "in/lab_unknown_key.toml"), "map_other_model": ("in/p.c3d", "in/lab_elephant.toml"),
        "map_no_such_channel": ("in/p.c3d", "in/lab_no_channel.toml"), "force_in_kg": ("in/p.c3d", "in/lab_kg.toml"),
        "garbage_c3d": ("in/garbage.c3d", "in/lab.toml"), "empty_c3d": ("in/empty.c3d", "in/lab.toml"),
        "garbage_mat": ("in/garbage.mat", "in/lab.toml"), "unknown_suffix": ("in/p.xyz", "in/lab.toml"),
        "file_missing": ("in/absent.c3d", "in/lab.toml"), "map_is_a_folder": ("in/p.c3d", "corpus"),
    }.items():
        out.append(Case(f"check_{name}", "measurements check", (*mc, file, "--map", map_)))
        out.append(Case(f"convert_{name}", "measurements convert", (*conv, file, "--map", map_, "--out", "synth.csv")))
    out += [
        Case("convert_metres_as_mm", "measurements convert",
             (*conv, "in/p.c3d", "--map", "in/lab_metres_as_mm.toml", "--out", "scratch/c.csv")),
        Case("convert_out_a_folder", "measurements convert", (*conv, "in/p.c3d", "--map", "in/lab.toml", "--out", "corpus")),
        Case("convert_out_read_only", "measurements convert",
             (*conv, "in/p.c3d", "--map", "in/lab.toml", "--out", "readonly/c.csv")),
        Case("convert_out_bad_suffix", "measurements convert",
             (*conv, "in/p.c3d", "--map", "in/lab.toml", "--out", "scratch/c.txt")),
        Case("convert_rrd_a_folder", "measurements convert",
             (*conv, "in/p.c3d", "--map", "in/lab.toml", "--out", "scratch/c.csv", "--rrd", "corpus")),
        Case("control_measurements_check", "measurements check", (*mc, "in/p.c3d", "--map", "in/lab.toml"),
             expect="ok"),
        Case("control_measurements_convert", "measurements convert",
             (*conv, "in/p.c3d", "--map", "in/lab.toml", "--out", "scratch/ok.csv"), expect="ok", writes=("scratch",)),
    ]
    mi = ("model", "info", "human")
    for name, extra in {"mass_negative": ("--mass-kg", "-70"), "mass_zero": ("--mass-kg", "0"),
                        "mass_1e9": ("--mass-kg", "1e9"), "height_zero": ("--height-cm", "0"),
                        "height_in_metres": ("--height-cm", "1.75"), "age_negative": ("--age-y", "-5"),
                        "age_300": ("--age-y", "300"), "subject_unknown": ("--subject", "P9"),
                        "sex_unknown": ("--sex", "x"), "mass_words": ("--mass-kg", "heavy")}.items():
        out.append(Case(f"model_{name}", "model info", (*mi, *extra)))
    out += [Case("model_no_action", "model", ("model",)),
            Case("control_model_info", "model info", mi, expect="ok")]
    rep = ("elephant", "reproduce", "--quiet", "--json", "scratch/rep.json")
    for name, extra in {"trials_negative": ("--trials", "-1"), "trials_huge": ("--trials", "1000000000"),
                        "noise_negative": ("--noise-m", "-0.01"), "noise_nan": ("--noise-m", "nan"),
                        "noise_1e308": ("--noise-m", "1e308"), "hidden_unknown": ("--hidden", "nope=1"),
                        "seed_2_pow_70": ("--seed", str(2**70))}.items():
        out.append(Case(f"reproduce_{name}", "elephant reproduce", (*rep, *extra)))
    out += [
        Case("view_truncated_rrd", "view", ("view", "--summary", "cases/trunc.rrd"),
             prepare=lambda ws: _truncated_rrd(ws)),
        Case("view_port_negative", "view", ("view", "diag_good/diagnosis.rrd", "--web", "--web-port", "-1")),
        Case("view_port_too_large", "view", ("view", "diag_good/diagnosis.rrd", "--web", "--web-port", "70000")),
        Case("view_connect_garbage", "view", ("view", "diag_good/diagnosis.rrd", "--connect", "::garbage::"),
             timeout=60),
        Case("view_a_file_named_rrd_folder", "view", ("view", "--summary", "cases/x.rrd"),
             prepare=lambda ws: (ws / "cases" / "x.rrd").mkdir(parents=True, exist_ok=True)),
        Case("control_view_summary", "view", ("view", "--summary", "diag_good/diagnosis.rrd"), expect="ok"),
        Case("demo_out_a_file", "demo", ("demo", "--quick", "--no-progress", "--out", "a_file")),
        Case("demo_out_read_only", "demo", ("demo", "--quick", "--no-progress", "--out", "readonly")),
        Case("demo_out_foreign_folder", "demo", ("demo", "--quick", "--no-progress", "--out", "cases/demo_foreign"),
             prepare=lambda ws: (ws / "cases" / "demo_foreign" / "db").mkdir(parents=True, exist_ok=True)),
        Case("demo_seed_negative", "demo", ("demo", "--quick", "--no-progress", "--seed", "-1",
                                            "--out", "scratch/demo")),
    ]
    return out


def _truncated_rrd(ws: Path) -> None:
    (ws / "cases").mkdir(exist_ok=True)
    data = (ws / "diag_good" / "diagnosis.rrd").read_bytes()
    (ws / "cases" / "trunc.rrd").write_bytes(data[: len(data) // 2])


def all_cases() -> list[Case]:
    cases = corpus_cases() + sweep_cases() + seal_cases() + surrogate_cases() + measurement_cases() + other_cases()
    names = [c.name for c in cases]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    return cases
