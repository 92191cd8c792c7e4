"""Keep ``import sweeps`` pointing at the package, not at this test folder.

pytest puts ``tests/`` on ``sys.path`` (a rootdir conftest without ``__init__.py``); there,
``tests/sweeps`` would be picked up as a namespace package called ``sweeps`` whenever the
repository root itself is not on the path (a bare ``pytest`` run rather than
``python -m pytest``). A regular package anywhere on the path wins over a namespace one,
so putting the root on the path is enough.
"""

import sys
from pathlib import Path

_ROOT = str(Path(__file__).resolve().parents[2])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)
if getattr(sys.modules.get("sweeps"), "__file__", "") is None:
    for name in [m for m in sys.modules if m == "sweeps" or m.startswith("sweeps.")]:
        del sys.modules[name]
