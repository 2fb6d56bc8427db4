"""The design file (``grac design --out DESIGN.json``): a strict pydantic schema.

One JSON object, schema ``grac-design`` version 1:

- ``case``, ``fingerprint`` (of the case data, :mod:`toolkit.cases.fingerprint`), ``objective``,
  ``cct_weight`` (the trade-off weight, or null), ``toolkit_version``;
- ``scenarios`` (the design scenarios), ``held_out`` (the study's other contingencies) and
  ``study`` (what the study is);
- ``options``: every setting of the design;
- ``machines``: per controlled machine ``bus``, ``k1`` (pu/rad), ``k2`` (pu s/rad), ``epsilon``
  (rad), ``beta`` (1/s), ``C_max`` (pu), with its ``group`` and the certificate's bound ``C_i``;
- ``optimisation``: the solver, every start's outcome and the final run's (status, message,
  iterations, constraint violation, feasibility, convergence), evaluation counts and time;
- ``checks``: the a posteriori checks of the final, rounded values (a tighter integration);
- ``evaluation``: per controller (default, paper's rule, designed) every run on the design and
  held-out scenarios in the applied loop and (design scenarios) the design model, with the
  objective's aggregates, and the clearing times where computed (with the stabiliser);
- ``modes``: per loop the least damped mode's damping ratio, its frequency and the slowest decay;
- ``stabiliser``: the tuned anchor;
- ``certificate``: the certificate file, what it claims, what the trusted base says, its
  failures and members;
- the summary ``objective_default``, ``objective_designed``, ``held_out_default``,
  ``held_out_designed``, ``certificate_holds`` (as ``grac design --json`` prints them).

Numbers are JSON floats (rad, s, pu); a quantity that could not be computed is null.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from toolkit.errors import InputError

__all__ = ["SCHEMA_NAME", "SCHEMA_VERSION", "DesignFile", "read_design"]

SCHEMA_NAME = "grac-design"
SCHEMA_VERSION = 1


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MachineDesign(_Strict):
    """One machine's designed values (system base)."""

    bus: int
    group: str
    k1: float
    k2: float
    epsilon: float
    beta: float
    C_max: float
    C_bound: float


class StartReport(_Strict):
    """One local SLSQP run."""

    start: str
    objective: float | None
    status: int
    message: str
    iterations: int
    violation: float
    feasible: bool
    converged: bool


class CandidateReport(_Strict):
    """A local optimum considered for the design, scored in both loops."""

    stage: str
    variables: int
    objective_model: float | None
    objective_applied: float | None
    run: StartReport


class OptimisationReport(_Strict):
    """The stages, the multi-start and the outcome."""

    method: str
    variables: list[str]
    problem: str
    screens: list[StartReport]
    candidates: list[CandidateReport]
    chosen: str
    final: StartReport
    evaluations: int
    gradients: int
    failures: int
    seconds: float


class Checks(_Strict):
    """The a posteriori checks of the final values."""

    rtol: float
    rtol_tight: float
    objective: float | None
    objective_tight: float | None
    relative_difference: float | None
    objective_agrees: bool
    admissible_margin_min: float
    within_bounds: bool
    passed: bool


class Run(_Strict):
    """One simulated run."""

    scenario: str
    effort: float | None
    swing: float | None
    excess: float | None
    synchronous: bool
    failed: str | None


class ControllerEvaluation(_Strict):
    """One controller on the design and the held-out scenarios."""

    name: str
    note: str
    design: list[Run]
    held_out: list[Run]
    design_model: list[Run]
    objective_design: float | None
    objective_held_out: float | None
    cct_design: list[float] | None = None
    cct_held_out: list[float] | None = None


class LoopModesReport(_Strict):
    """A loop's modes, summarised."""

    loop: str
    zeta_min: float
    freq_hz: float
    dominant: list[int]
    slowest_real: float
    oscillatory: int


class StabiliserReport(_Strict):
    """The tuned speed-feedback stabiliser."""

    k_stab: float
    droop: float
    target: float
    reached: bool


class CertificateReport(_Strict):
    """The design's certificate."""

    path: str | None
    claimed: bool
    holds: bool
    failures: list[str]
    members: list[str]
    compared_with_case: bool


class DesignFile(_Strict):
    """A design file (module docstring)."""

    schema_name: Literal["grac-design"]
    version: Literal[1]
    toolkit_version: str
    case: str
    fingerprint: str
    objective: str
    cct_weight: float | None
    scenarios: list[str]
    held_out: list[str]
    study: str
    options: dict
    machines: list[MachineDesign]
    optimisation: OptimisationReport
    checks: Checks
    evaluation: list[ControllerEvaluation]
    cct_max_duration: float | None
    modes: list[LoopModesReport]
    stabiliser: StabiliserReport | None
    certificate: CertificateReport
    objective_default: float | None
    objective_designed: float | None
    held_out_default: float | None
    held_out_designed: float | None
    certificate_holds: bool

    def summary(self) -> dict:
        """What ``grac design --json`` prints (the names are a contract)."""
        return {
            "case": self.case, "objective": self.objective,
            "machines": [{"bus": m.bus, "k1": m.k1, "k2": m.k2, "epsilon": m.epsilon,
                          "beta": m.beta, "C_max": m.C_max} for m in self.machines],
            "objective_default": self.objective_default,
            "objective_designed": self.objective_designed,
            "held_out_default": self.held_out_default,
            "held_out_designed": self.held_out_designed,
            "certificate": self.certificate.path,
            "certificate_holds": self.certificate_holds,
        }


def read_design(path: str | Path) -> DesignFile:
    """Read and validate a design file.

    Raises
    ------
    InputError
        For a missing or unreadable file, or one the schema refuses (one sentence).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"the design file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"cannot read the design file {path} ({error})") from None
    try:
        return DesignFile.model_validate_json(text)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "the top level"
        raise InputError(f"{path} is not a grac design file: {where}: {first['msg']}") from None
