"""Declarative parameters of the closed-loop model: each declared once with default, unit, meaning.

The controller parameters are per machine (one value per machine, in case order). The declaration
is the single source of the defaults, of the validation and of the parameter table in the docs
(:func:`parameter_table`). numpy is imported where the values are checked, not with the module,
so that the command line can build its options from the declaration without it.

Why these defaults
------------------
- ``k1 = 1 pu/rad``: a restoring gain well below the synchronising coefficients of a meshed network
  (tens of pu/rad on a 100 MVA base), so it adds a pull back to the desired angle without
  dominating the electrical coupling; the theorem only needs ``k1 > 0``.
- ``k2 = 1 pu s/rad``: with ``M`` about 0.13 to 0.22 pu s^2/rad (ne39 machines 1-9) the linear part
  alone decays at ``(k2 + D) / (2 M)`` of about 2 to 4 1/s, i.e. within the paper's few seconds;
  ``k2 > 0`` is the theorem's condition.
- ``epsilon = 0.1 rad`` and ``beta = 0.2 1/s``: the smoothing layer of eqn 23 is about 6 degrees
  wide at the clearing time and narrows with a 5 s time constant, to about 2e-3 rad 20 s after
  clearing. A faster decay turns g into sign(s) within the simulated horizon (with beta = 1 1/s the
  layer is 5e-10 rad after 19 s): the right-hand side is then discontinuous in all but name near
  s = 0 and CVODES needs about 30 times the work (0.6 s instead of 0.02 s for 20 s of ne39 d1).
  The price is the term ``epsilon C_max / beta`` (5 pu rad here) that the proof adds to the
  Lyapunov bound.
- ``c_max = 10 pu``: an upper bound on ``C_i``, the interconnection bound of eqn 12, of the order of
  the machines' own power (2.5 to 10 pu on ne39); it must exceed ``C_i`` for the theorem.
- ``c_hat0 = 0``, ``dp_hat0 = 0``: the adaptation starts from nothing ("no tuning").
- Mechanical power limits ``0 <= P_m <= 1.05 P_m0`` as in the paper's simulations. With the limits
  active the control is no longer the one the proof covers.

Examples
--------
>>> values = controller_values(3, k1=2.0)
>>> values["k1"].tolist(), values["k2"].tolist()
([2.0, 2.0, 2.0], [1.0, 1.0, 1.0])
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from toolkit.errors import InputError

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    Attributes
    ----------
    name : str
        Python and CLI name (``--wrt`` uses it).
    symbol : str
        Symbol in the paper's notation (LaTeX).
    default : float
        Default value (for every machine).
    unit : str
        Unit of the value.
    meaning : str
        One sentence.
    lower : float
        Smallest admissible value (inclusive unless ``strict``).
    strict : bool
        True when the value must be strictly above ``lower``.
    """

    name: str
    symbol: str
    default: float
    unit: str
    meaning: str
    lower: float = -math.inf
    strict: bool = False

    def check(self, values: np.ndarray) -> None:
        """Raise :class:`InputError` if a value is not finite or below the bound."""
        import numpy as np

        values = np.asarray(values, dtype=float)
        if not np.all(np.isfinite(values)):
            raise InputError(f"parameter {self.name} must be finite")
        bad = values <= self.lower if self.strict else values < self.lower
        if np.any(bad):
            op = ">" if self.strict else ">="
            raise InputError(f"parameter {self.name} must be {op} {self.lower:g} {self.unit}")


CONTROLLER_PARAMETERS: tuple[Param, ...] = (
    Param("k1", r"k_{1i}", 1.0, "pu/rad", "Proportional gain on the angle error x1.", 0.0, True),
    Param("k2", r"k_{2i}", 1.0, "pu s/rad", "Proportional gain on the speed error x2.", 0.0, True),
    Param(
        "epsilon", r"\varepsilon_i", 0.1, "rad",
        "Width of the smoothing layer of the adaptive g (eqn 23) at the reset time.", 0.0, True,
    ),
    Param(
        "beta", r"\beta", 0.2, "1/s",
        "Decay rate of the smoothing layer after the reset (fault clearing).", 0.0, False,
    ),
    Param(
        "c_max", r"C_{i\max}", 10.0, "pu",
        "Projection bound of the adaptive gain C_hat (eqn 13).", 0.0, True,
    ),
    Param("c_hat0", r"\hat C_i(t_0)", 0.0, "pu", "Initial adaptive gain C_hat.", 0.0, False),
    Param("dp_hat0", r"\Delta\hat P_{mi}(t_0)", 0.0, "pu", "Initial mismatch estimate."),
    Param(
        "pm_min", r"P_{mi}^{\min}", 0.0, "pu",
        "Lower mechanical power limit (used when the limits are on).",
    ),
    Param(
        "pm_max_ratio", r"P_{mi}^{\max}/P_{mi}^0", 1.05, "1",
        "Upper mechanical power limit as a multiple of the pre-fault P_m0 (limits on).", 0.0, True,
    ),
    Param(
        "k_stab", r"K_i", 20.0, "pu (machine base)",
        "Speed-feedback gain of the baseline stabiliser P_m = P_m^d - K omega, pu power per pu "
        "speed on the machine's own base (20 = a 5 % droop).", 0.0, False,
    ),
)
"""The controller's per-machine parameters, in declaration order."""

PARAMETERS_BY_NAME: Mapping[str, Param] = {p.name: p for p in CONTROLLER_PARAMETERS}

PLANT_PARAMETERS: tuple[Param, ...] = (
    Param("M", r"M_i", math.nan, "pu s^2/rad", "Inertia coefficient 2 H_i / omega_s."),
    Param("D", r"D_i", math.nan, "pu s/rad", "Damping coefficient (system base)."),
    Param(
        "tau", r"M_i/D_i", math.nan, "s",
        "The ratio M_i/D_i the controller uses in s_i (the case's M/D unless given).", 0.0, True,
    ),
    Param("delta_d", r"\delta_i^d", math.nan, "rad", "Desired angle (pre-fault delta0)."),
    Param("pm_d", r"P_{mi}^d", math.nan, "pu", "Desired mechanical power (pre-fault P_m0)."),
)
"""Per-machine plant and set-point quantities taken from the case (no fixed default)."""


def controller_values(n: int, **overrides: float | np.ndarray) -> dict[str, np.ndarray]:
    """Per-machine controller parameter values: the declared defaults with overrides.

    Parameters
    ----------
    n : int
        Number of machines.
    **overrides : float or array of n floats
        Values by parameter name (units as declared).

    Returns
    -------
    dict of str to numpy.ndarray
        One array of ``n`` values per declared controller parameter.

    Raises
    ------
    InputError
        For an unknown name, a wrong length or a value outside the declared range.
    """
    import numpy as np

    unknown = set(overrides) - set(PARAMETERS_BY_NAME)
    if unknown:
        known = ", ".join(PARAMETERS_BY_NAME)
        raise InputError(f"unknown controller parameter {sorted(unknown)[0]!r} (known: {known})")
    values: dict[str, np.ndarray] = {}
    for param in CONTROLLER_PARAMETERS:
        raw = overrides.get(param.name, param.default)
        array = np.broadcast_to(np.asarray(raw, dtype=float), (n,)).copy() if np.ndim(raw) == 0 \
            else np.asarray(raw, dtype=float)
        if array.shape != (n,):
            raise InputError(f"parameter {param.name} needs one value or {n} values")
        param.check(array)
        values[param.name] = array
    if np.any(values["c_hat0"] >= values["c_max"]):
        raise InputError("the initial adaptive gain c_hat0 must be below c_max (theorem 1)")
    return values


def parameter_table() -> str:
    """The parameter declaration as a Markdown table (used by the docs; a test keeps it current).

    Returns
    -------
    str
        Markdown: one row per parameter with name, symbol, default, unit and meaning.
    """
    lines = [
        "| name | symbol | default | unit | meaning |",
        "|---|---|---|---|---|",
    ]
    for param in CONTROLLER_PARAMETERS + PLANT_PARAMETERS:
        default = "from the case" if math.isnan(param.default) else f"{param.default:g}"
        lines.append(
            f"| `{param.name}` | ${param.symbol}$ | {default} | {param.unit} | {param.meaning} |"
        )
    return "\n".join(lines) + "\n"
