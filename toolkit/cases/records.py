"""File schemas of the machine and exciter data (pydantic), with one-sentence errors.

The machine CSV format is the one of ``ne39_machines.csv``: one row per machine, all per-unit values
on the machine's own base ``mva_base`` (MVA). The classical model needs ``H_s`` and ``xdp_pu``
(and ``ra_pu``); the two-axis columns may be left empty for a classical-only case.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_serializer,
    model_validator,
)

from toolkit.errors import InputError


class MachineRecord(BaseModel):
    """One synchronous machine, all per-unit values on its own base ``mva_base``.

    Attributes
    ----------
    machine : int
        Machine number (1-based, case order).
    bus : int
        Case bus number of the machine's terminal (>= 0).
    unit : int
        Unit number among the machines of one bus (1-based, default 1): several machines on one
        bus each have their own internal node behind their own x'_d. The unit is left out of
        :meth:`model_dump` when it is 1, so single-unit records serialise as before.
    mva_base : float
        Machine base S_m, MVA (> 0).
    H_s : float
        Inertia constant H, s on the machine base (> 0; ``inf`` only for an infinite bus).
    ra_pu, xdp_pu : float
        Armature resistance and d-axis transient reactance x'_d, pu (x'_d > 0 except for an
        infinite bus, where 0 puts the internal node at the bus).
    xl_pu, xd_pu, Tdop_s, xq_pu, xqp_pu, Tqop_s : float or None
        Leakage and synchronous reactances (pu), transient reactances (pu), open-circuit time
        constants (s) for the two-axis model; ``None`` for classical-only data.
    D_pu : float or None
        Damping, pu power per pu speed on the machine base (optional column; importers fall back
        to a stated default when absent).
    infinite_bus : bool
        A constant-voltage source of infinite inertia (no dynamics, no controller).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    machine: int = Field(ge=1)
    bus: int = Field(ge=0)
    unit: int = Field(default=1, ge=1)
    mva_base: float = Field(gt=0, allow_inf_nan=False)
    H_s: float = Field(gt=0)
    ra_pu: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    xdp_pu: float = Field(ge=0, allow_inf_nan=False)
    xl_pu: float | None = Field(default=None, ge=0, allow_inf_nan=False)
    xd_pu: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    Tdop_s: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    xq_pu: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    xqp_pu: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    Tqop_s: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    D_pu: float | None = Field(default=None, ge=0, allow_inf_nan=False)
    infinite_bus: bool = False

    @model_validator(mode="after")
    def _infinite_bus_only(self) -> MachineRecord:
        """Cross-field checks: only an infinite bus may have H = inf or x'_d = 0."""
        if self.infinite_bus:
            if not math.isinf(self.H_s):
                raise ValueError("an infinite bus must have H_s = inf")
        else:
            if math.isinf(self.H_s):
                raise ValueError("H_s must be finite (only an infinite bus has H_s = inf)")
            if self.xdp_pu <= 0:
                raise ValueError(f"xdp_pu must be > 0 (got {self.xdp_pu})")
        return self

    @model_serializer(mode="wrap")
    def _drop_first_unit(self, handler):  # noqa: ANN001, ANN202 - pydantic serializer protocol
        data = handler(self)
        if isinstance(data, dict) and data.get("unit") == 1:
            data.pop("unit")
        return data

    @property
    def label(self) -> str:
        """The machine's name in reports and model variables: ``"23"``, or ``"23#2"`` for unit 2."""
        return str(self.bus) if self.unit == 1 else f"{self.bus}#{self.unit}"

    @property
    def has_two_axis_data(self) -> bool:
        """True when every two-axis parameter is given."""
        return None not in (self.xd_pu, self.Tdop_s, self.xq_pu, self.xqp_pu, self.Tqop_s)


class ExciterRecord(BaseModel):
    """IEEE type DC1 excitation system of one machine (per unit on the machine base, times in s)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    machine: int = Field(ge=1)
    KA_pu: float = Field(gt=0, allow_inf_nan=False)
    TA_s: float = Field(gt=0, allow_inf_nan=False)
    VRmax_pu: float = Field(allow_inf_nan=False)
    VRmin_pu: float = Field(allow_inf_nan=False)
    KE_pu: float = Field(allow_inf_nan=False)
    TE_s: float = Field(gt=0, allow_inf_nan=False)
    KF_pu: float = Field(ge=0, allow_inf_nan=False)
    TF_s: float = Field(gt=0, allow_inf_nan=False)

    @model_validator(mode="after")
    def _ordered_limits(self) -> ExciterRecord:
        """The regulator limits must be ordered."""
        if self.VRmin_pu >= self.VRmax_pu:
            raise ValueError("VRmin_pu must be below VRmax_pu")
        return self


Record = TypeVar("Record", bound=BaseModel)


def _describe(error: ValidationError) -> str:
    first = error.errors()[0]
    where = ".".join(str(part) for part in first.get("loc", ()) if part != "__root__")
    message = first.get("msg", "invalid value").removeprefix("Value error, ")
    value = first.get("input")
    shown = "" if isinstance(value, dict) or value is None else f" (got {value!r})"
    return f"{where}: {message}{shown}" if where else f"{message}"


def read_records(path: Path, model: type[Record]) -> list[Record]:
    """Read a CSV file into validated records; any problem raises one :class:`InputError` sentence.

    Empty cells become ``None`` (absent optional values); a ``source`` column is ignored (a
    comment, such as the ``typical`` marks of ``grac machines-template``). The error names the
    file and the row (1-based data row, the header being row 0).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from error
    reader = csv.DictReader(text.splitlines())
    if not reader.fieldnames:
        raise InputError(f"{path} is empty: a header row is needed")
    records: list[Record] = []
    for number, row in enumerate(reader, start=1):
        if None in row:
            raise InputError(f"{path} row {number}: more cells than header columns")
        if any(cell is None for cell in row.values()):
            raise InputError(f"{path} row {number}: fewer cells than header columns")
        values = {key.strip(): (cell.strip() or None) for key, cell in row.items() if key}
        # a "source" column (grac machines-template marks typical values there) is a comment
        values = {key: cell for key, cell in values.items()
                  if cell is not None and key != "source"}
        try:
            records.append(model.model_validate(values))
        except ValidationError as error:
            raise InputError(f"{path} row {number}: {_describe(error)}") from error
        except ValueError as error:
            raise InputError(f"{path} row {number}: {error}") from error
    if not records:
        raise InputError(f"{path} has a header but no data rows")
    return records


def validate_record(model: type[Record], values: dict, where: str) -> Record:
    """Validate one record built in code; errors name ``where`` (e.g. the importer and row)."""
    try:
        return model.model_validate(values)
    except ValidationError as error:
        raise InputError(f"{where}: {_describe(error)}") from error
