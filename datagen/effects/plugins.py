"""User plug-in effects: the modules a user names, imported so that their effects register.

Contract:

- :func:`load_plugins` takes module names (``mypkg.effects``) or paths of Python files
  (``./my_effect.py``), imports each once in this process, and returns what it loaded. Only
  modules the user named are imported; a definition file's text is never evaluated.
- :func:`load_object` resolves ``"package.module:Class"`` (the module imported by name).
- :func:`load_entry_points` imports, once, every entry point of the ``trunklab.effects`` group
  of the installed distributions (``[project.entry-points."trunklab.effects"]``).
- :func:`loaded_plugins` lists what this process loaded, so that a sweep can hand the same
  list to its pool and Dask workers, which call :func:`load_plugins` before their first task.

A module or file that cannot be imported is an :class:`~trunklab.datagen.errors.InputError`
naming it and the reason, in one line.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path

from trunklab.datagen.errors import InputError

ENTRY_POINT_GROUP = "trunklab.effects"

_LOADED: dict[str, str] = {}  # the spec as given (made absolute for files) -> module name
_ENTRY_POINTS_LOADED = False


def is_file_spec(spec: str) -> bool:
    return spec.endswith(".py") or "/" in spec or "\\" in spec


def _module_name_for_file(path: Path) -> str:
    # One stable name per file, so that the same file loaded twice (here, or in a worker
    # given the same list) is one module and its effect classes register once.
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:12]
    return f"trunklab_plugin_{path.stem}_{digest}"


def _import_file(path: Path) -> str:
    if not path.is_file():
        raise InputError(f"--effects {path}: no such Python file")
    name = _module_name_for_file(path)
    if name in sys.modules:
        return name
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"--effects {path}: not an importable Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except InputError:
        del sys.modules[name]
        raise
    except Exception as exc:  # a user's module: any failure is reported, in one line
        del sys.modules[name]
        raise InputError(f"--effects {path}: importing it failed: {type(exc).__name__}: {exc}") from None
    return name


def _import_module(name: str) -> str:
    try:
        importlib.import_module(name)
    except InputError:
        raise
    except ModuleNotFoundError as exc:
        raise InputError(f"--effects {name}: no module named {exc.name!r}") from None
    except Exception as exc:  # a user's module: any failure is reported, in one line
        raise InputError(f"--effects {name}: importing it failed: {type(exc).__name__}: {exc}") from None
    return name


def load_plugins(specs) -> list[str]:
    """Import each module name or Python file in ``specs`` (once); returns the module names."""
    names = []
    for raw in specs or ():
        spec = str(raw).strip()
        if not spec:
            continue
        key = str(Path(spec).expanduser().resolve()) if is_file_spec(spec) else spec
        if key not in _LOADED:
            _LOADED[key] = _import_file(Path(key)) if is_file_spec(spec) else _import_module(spec)
        names.append(_LOADED[key])
    return names


def loaded_plugins() -> list[str]:
    """The plug-ins this process loaded, as specs a worker can load again (files absolute)."""
    return list(_LOADED)


def load_object(spec: str):
    """``"package.module:Attribute"`` -> that attribute (the module imported by name)."""
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise InputError(f"{spec!r}: expected package.module:Class")
    module = sys.modules.get(_LOADED.get(module_name, module_name))
    if module is None:
        module = sys.modules[load_plugins([module_name])[0]]
    try:
        value = module
        for part in attribute.split("."):
            value = getattr(value, part)
    except AttributeError:
        raise InputError(f"{spec!r}: module {module_name!r} has no {attribute!r}") from None
    return value


def load_entry_points() -> None:
    """Import the ``trunklab.effects`` entry points of the installed distributions, once."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for entry in entry_points(group=ENTRY_POINT_GROUP):
        try:
            entry.load()
        except Exception as exc:  # an installed distribution's plug-in: say which, in one line
            raise InputError(f"entry point {entry.name!r} ({entry.value}) of group "
                             f"{ENTRY_POINT_GROUP!r} failed to load: {type(exc).__name__}: {exc}") from None
