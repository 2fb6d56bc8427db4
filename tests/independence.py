"""Shared by the independence tests: which modules a fresh process loads to verify a certificate.

The verifier (and ``grac verify``) must load none of the heavy numerical packages and nothing of
the solver side of the toolkit, whose results it checks.
"""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numpy", "scipy", "sympy", "cvxpy", "clarabel", "casadi", "pandapower", "matplotlib",
         "pandas")
SOLVER_SIDE = ("toolkit.certificates.build", "toolkit.certificates.robust", "toolkit.bounds",
               "toolkit.gains", "toolkit.model", "toolkit.symbolic", "toolkit.network",
               "toolkit.cases", "toolkit.simulation")
#: what the command line loads for every command: the constants module behind the default of
#: --k-max (shared with `grac gains`) and the controller parameters' declarations (names,
#: defaults, units; no model code) behind the controller options of simulate, sensitivity, eig
CLI_DECLARATIONS = frozenset({"toolkit.gains", "toolkit.gains.constants", "toolkit.model",
                              "toolkit.model.parameters"})


def run_and_list_modules(code: str) -> list[str]:
    """Run ``code`` in a fresh interpreter; its stdout words, then every module it loaded."""
    listing = "\nimport sys\nprint('\\n'.join(sorted(sys.modules)))\n"
    return subprocess.run([sys.executable, "-c", code + listing], capture_output=True, text=True,
                          check=True).stdout.split()


def solver_side(modules: list[str], allowed: frozenset[str] = frozenset()) -> list[str]:
    """The heavy or solver-side modules among ``modules``, apart from ``allowed``."""
    return [m for m in modules if (m.split(".")[0] in HEAVY or m.startswith(SOLVER_SIDE))
            and m not in allowed]
