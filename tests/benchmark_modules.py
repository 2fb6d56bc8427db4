"""Load a script of ``benchmarks/`` as a module, without putting that folder on ``sys.path``.

``benchmarks/proofs.py`` (and any other script) would otherwise shadow the package of the same
name for every test that runs later in the same process.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load_benchmark(name: str) -> ModuleType:
    """The module of ``benchmarks/<name>.py`` (loaded once, registered as ``benchmarks_<name>``:
    its dataclasses need an entry in ``sys.modules``)."""
    key = f"benchmarks_{name}"
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[key] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[key]
        raise
    return module
