"""``trunklab bench [--quick] --json OUT``: the headline speed-ups, measured side by side.

Each module of :mod:`trunklab.bench` has ``run(quick: bool) -> dict`` that times a fast path
against its reference in the same process (medians over repeats) and checks that both give
the same answer. This command runs them one after the other, picks out the four headline
ratios (``modal_vs_full_newmark``, ``batched_rod_vs_solve_ivp``, ``dpp_vs_rebuilt_cvxpy``,
``surrogate_vs_physics``; speed-up factors, > 1 means the fast path is faster) and the sweep
throughput, each with the accuracy check recorded beside it, adds the machine it ran on,
prints a table and writes OUT. A package whose bench is missing or fails is recorded as
such, never filled in; the exit code is then 1. So is it when a headline ratio whose bench
ran (``--only`` chooses which run) has no figure: such ratios are listed in ``unmeasured``,
and ratios whose bench was not run in ``not_run`` (both keep ``"speedup": null``).
"""

from __future__ import annotations

import importlib
import json
import math
import os
import time
from pathlib import Path

from trunklab.datagen.errors import InputError

BENCHES = (
    "trunklab.bench.human",
    "trunklab.bench.elephant",
    "trunklab.bench.diagnosis",
    "trunklab.bench.sweeps",
    "trunklab.bench.surrogates",
)
RATIO_KEYS = ("modal_vs_full_newmark", "batched_rod_vs_solve_ivp", "dpp_vs_rebuilt_cvxpy", "surrogate_vs_physics",
              "rod_vs_pyelastica")
# The bench module that measures each headline ratio.
RATIO_SOURCES = {
    "modal_vs_full_newmark": "trunklab.bench.human",
    "batched_rod_vs_solve_ivp": "trunklab.bench.elephant",
    "dpp_vs_rebuilt_cvxpy": "trunklab.bench.elephant",
    "surrogate_vs_physics": "trunklab.bench.surrogates",
    "rod_vs_pyelastica": "trunklab.bench.elephant",  # skipped without the peers extra
}
THROUGHPUT_KEYS = ("sweep_throughput", "throughput")
SPEEDUP_FIELDS = ("speedup", "ratio", "value", "factor")

# Where a package bench that does not use the headline key reports the same measurement:
# ratio key -> (module, section of its result or None for the top level, speed-up field,
# accuracy fields, detail fields).
ALIASES = {
    "modal_vs_full_newmark": ("trunklab.bench.human", None, "speedup_modal_vs_full",
                              ("modal_vs_full_rel_rms_error", "modal_vs_full_rel_max_error"),
                              ("speedup_modal_cold_vs_full", "modal_response_2s_ms", "modal_response_2s_cold_ms",
                               "full_space_2s_ms", "n_dof", "repeats")),
    "batched_rod_vs_solve_ivp": ("trunklab.bench.elephant", "forward", "speedup_batch_large_vs_solve_ivp",
                                 ("tip_max_gap_vs_solve_ivp_m",),
                                 ("speedup_batch1_vs_solve_ivp", "batch_size_large", "duration_s", "dt_s",
                                  "seconds_per_trajectory_batch1", "seconds_per_trajectory_batch_large",
                                  "seconds_per_trajectory_solve_ivp")),
    "dpp_vs_rebuilt_cvxpy": ("trunklab.bench.elephant", "force_estimation_step", "speedup_dpp_vs_rebuilt",
                             ("dpp_vs_rebuilt_rel_gap", "least_squares_rel_gap_to_dpp", "dpp_vs_cvxpy_solve_rel_gap"),
                             ("ms_per_step_dpp_warm", "cpu_ms_per_step_dpp_warm", "ms_per_step_cvxpy_solve",
                              "speedup_dpp_vs_cvxpy_solve", "ms_per_step_rebuilt", "ms_per_step_scipy_least_squares",
                              "solver", "n_steps")),
}


def register(subparsers) -> None:
    bench = subparsers.add_parser("bench", help="measure the headline speed-ups and their accuracy")
    bench.add_argument("--quick", action="store_true", help="fewer repeats and smaller problems")
    bench.add_argument("--json", type=Path, metavar="OUT", help="write the figures to OUT (JSON)")
    bench.add_argument("--only", action="append", metavar="MODULE", help="run only this bench module (repeatable)")
    bench.set_defaults(func=_bench)


def _find(tree, key: str):
    """The value of ``key`` anywhere in a nested dict (breadth first), or None."""
    queue = [tree]
    while queue:
        node = queue.pop(0)
        if isinstance(node, dict):
            if key in node:
                return node[key]
            queue.extend(v for v in node.values() if isinstance(v, dict))
    return None


def normalise_ratio(value) -> dict:
    """A ratio entry as ``{"speedup": float, "accuracy": ..., **details}``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return {"speedup": float(value), "accuracy": None}
    if not isinstance(value, dict):
        return {"speedup": None, "accuracy": None, "note": f"unrecognised entry {value!r}"}
    speedup = next((value[f] for f in SPEEDUP_FIELDS if isinstance(value.get(f), (int, float))), None)
    details = {k: v for k, v in value.items() if k not in SPEEDUP_FIELDS}
    accuracy = details.pop("accuracy", None)
    if accuracy is None:
        accuracy = {k: v for k, v in details.items() if any(w in k for w in ("error", "err", "accur", "match", "tol"))} or None
    return {"speedup": None if speedup is None else float(speedup), "accuracy": accuracy, **details}


def machine_info() -> dict:
    import platform
    from importlib import metadata

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    versions = {}
    for package in ("numpy", "scipy", "torch", "cvxpy", "rerun-sdk", "pyarrow", "dask", "pyelastica"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    return {"cpu_model": cpu, "logical_cpus": os.cpu_count(), "usable_cores": usable,
            "platform": platform.platform(), "python": platform.python_version(), "versions": versions}


def run_benches(quick: bool, modules=BENCHES) -> dict:
    """Run every bench module; returns the OUT document (see the module docstring)."""
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    packages: dict[str, dict] = {}
    for module_name in modules:
        print(f"bench: {module_name} ...", flush=True)
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and module_name.startswith(exc.name):
                packages[module_name] = {"status": "missing", "reason": f"no module {exc.name}"}
                continue
            packages[module_name] = {"status": "failed", "error": f"ModuleNotFoundError: {exc}"}
            continue
        start = time.perf_counter()
        try:
            result = module.run(quick=quick)
        except Exception as exc:  # one broken bench must not hide the others' figures
            packages[module_name] = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"[:500],
                                     "seconds": time.perf_counter() - start}
            continue
        packages[module_name] = {"status": "ok", "seconds": time.perf_counter() - start, "result": result}

    ratios = {key: _ratio(key, packages) for key in RATIO_KEYS}
    sweep = packages.get("trunklab.bench.sweeps", {})
    throughput = None
    if sweep.get("status") == "ok":
        throughput = next((v for k in THROUGHPUT_KEYS if (v := _find(sweep["result"], k)) is not None),
                          sweep["result"])
    machine = machine_info()
    # Other work on a shared machine slows every figure: say how busy it was.
    machine["load_average_1min"] = {"before": load_before,
                                    "after": os.getloadavg()[0] if hasattr(os, "getloadavg") else None}
    # A ratio whose own bench ran must have a figure; one whose bench was not run is not
    # asked for (``--only``). Both stay null in ``ratios``.
    ran = set(modules)
    # A peer that is not installed (status "skipped") is not a missing figure.
    unmeasured = [k for k, v in ratios.items() if v.get("speedup") is None and RATIO_SOURCES.get(k) in ran
                  and v.get("status") != "skipped"]
    not_run = [k for k, v in ratios.items() if v.get("speedup") is None and RATIO_SOURCES.get(k) not in ran]
    return {"quick": quick, "machine": machine, "ratios": ratios,
            "sweep_throughput": throughput if throughput is not None else {"status": "missing"},
            "packages": packages, "unmeasured": unmeasured, "not_run": not_run}


def _ratio(key: str, packages: dict) -> dict:
    """One headline ratio from the package results: its own key first, then its alias."""
    for name, package in packages.items():
        if package["status"] == "ok" and (value := _find(package["result"], key)) is not None:
            return {**normalise_ratio(value), "source": name}
    if key in ALIASES:
        module, section, speed_field, accuracy_fields, detail_fields = ALIASES[key]
        package = packages.get(module, {})
        result = package.get("result", {}) if package.get("status") == "ok" else {}
        part = result if section is None else result.get(section)
        if isinstance(part, dict) and isinstance(part.get(speed_field), (int, float)):
            accuracy = {f: part[f] for f in accuracy_fields if f in part} or None
            return {"speedup": float(part[speed_field]), "accuracy": accuracy,
                    **{f: part[f] for f in detail_fields if f in part},
                    "source": f"{module}: {section + '.' if section else ''}{speed_field}"}
    return {"speedup": None, "accuracy": None, "status": "missing"}


def _cell(value, spec=".3g") -> str:
    if isinstance(value, float):
        return format(value, spec) if math.isfinite(value) else str(value)
    if isinstance(value, dict):
        return ", ".join(f"{k}={_cell(v)}" for k, v in list(value.items())[:4])
    return "-" if value is None else str(value)


def print_table(document: dict) -> None:
    not_run = set(document.get("not_run", ()))
    rows = [(key, _cell(entry.get("speedup")), _cell(entry.get("accuracy")),
             entry.get("source", "not run" if key in not_run else "missing"))
            for key, entry in document["ratios"].items()]
    widths = [max(len(r[i]) for r in rows + [("ratio", "speed-up", "accuracy", "source")]) for i in range(4)]
    header = ("ratio", "speed-up", "accuracy", "source")
    for row in (header, *rows):
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)))
    print(f"sweep throughput: {_cell(document['sweep_throughput'])}")
    m = document["machine"]
    print(f"machine: {m['cpu_model']}, {m['usable_cores']} usable cores, Python {m['python']}, "
          f"numpy {m['versions']['numpy']}, torch {m['versions']['torch']}; "
          f"load average {_cell(m['load_average_1min'].get('before'))} -> {_cell(m['load_average_1min'].get('after'))}")
    for name, package in document["packages"].items():
        if package["status"] != "ok":
            print(f"{name}: {package['status']} ({package.get('reason') or package.get('error')})")
    if document.get("unmeasured"):
        print(f"unmeasured (their bench ran but gave no figure): {', '.join(document['unmeasured'])}")
    if document.get("not_run"):
        print(f"not run (bench not selected): {', '.join(document['not_run'])}")


def _json_safe(value):
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and callable(value.item) and getattr(value, "ndim", 0) == 0:
        value = value.item()
    if hasattr(value, "tolist"):
        return _json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def _bench(args) -> int:
    if args.json is not None:
        try:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            probe = args.json.parent / f".{args.json.name}.probe"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            raise InputError(f"--json {args.json}: cannot write there ({exc.strerror or exc})") from None
    modules = tuple(args.only) if args.only else BENCHES
    unknown = [m for m in modules if m not in BENCHES]
    if unknown:
        raise InputError(f"--only {unknown[0]}: expected one of {', '.join(BENCHES)}")
    document = run_benches(args.quick, modules)
    print_table(document)
    if args.json is not None:
        args.json.write_text(json.dumps(_json_safe(document), indent=2))
        print(f"wrote {args.json}")
    complete = all(p["status"] == "ok" for p in document["packages"].values()) and not document["unmeasured"]
    return 0 if complete else 1
