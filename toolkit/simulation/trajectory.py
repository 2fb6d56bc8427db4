"""The :class:`Trajectory` of a simulation: time, states by name, mechanical powers, events.

Angles are in rad in the synchronous frame (the internal EMF angle for the classical model, the
q-axis angle for the two-axis model), speeds in rad/s as deviations from synchronous speed, powers
in pu of the system base, time in s.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from toolkit.atomic import atomic_writes
from toolkit.cases.scenario import Event

if TYPE_CHECKING:
    import pandas as pd

    from toolkit.simulation.integrate import Simulator

UNITS: Mapping[str, str] = {
    "t": "s", "delta": "rad", "omega": "rad/s", "Pm": "pu", "Pe": "pu", "c_hat": "pu",
    "dp_hat": "pu", "eqp": "pu", "edp": "pu", "efd": "pu", "vr": "pu", "rf": "pu",
    "id": "pu", "iq": "pu", "vi": "pu",
}
"""Units of the trajectory's quantities by name (angles in rad, speed deviations in rad/s,
powers, EMFs, voltages and currents in pu of the system base; ``c_hat`` is the adaptive
estimate of the interconnection bound C_i and ``dp_hat`` that of Delta P_mi, both pu)."""


@dataclass(frozen=True)
class Trajectory:
    """A sampled closed-loop trajectory.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times, s (N).
    buses : tuple of int
        Machine buses in case order (the columns of ``delta``, ``omega``, ``pm``).
    delta : numpy.ndarray
        Rotor angles, rad, synchronous frame (N x n).
    omega : numpy.ndarray
        Speed deviations, rad/s (N x n; 0 for an infinite bus).
    pm : numpy.ndarray
        Mechanical powers, pu (N x n; for an infinite bus its electrical output).
    states : dict of str to numpy.ndarray
        Every differential state by name (``delta_30``, ``omega_30``, ``c_hat_30``, ...);
        ``c_hat_<bus>`` is the paper's adaptive gain after the projection, ``min(c, C_max)``.
    algebraic : dict of str to numpy.ndarray
        Every algebraic variable by name (two-axis model).
    quadratures : dict of str to float
        Integrals over the run, those the loop integrates (``model.quad_names``; by default
        ``angle_error`` (rad^2 s) and ``pm_effort`` (pu s); also ``pm_effort_sq`` (pu^2 s) and
        ``pm_excess`` (pu^2 s) when asked: :data:`~toolkit.model.closed_loop.QUADRATURES`).
    events : tuple
        The scenario's events.
    model, control : str
        The machine model and the controller.
    reference_bus : int
        Bus of the reference machine for relative angles (the infinite bus, else the largest
        inertia).
    pm0 : numpy.ndarray
        Pre-fault mechanical powers, pu (n).
    dynamic : numpy.ndarray of bool
        Machines with dynamics.
    """

    t: np.ndarray
    buses: tuple[int, ...]
    delta: np.ndarray
    omega: np.ndarray
    pm: np.ndarray
    states: Mapping[str, np.ndarray]
    algebraic: Mapping[str, np.ndarray]
    quadratures: Mapping[str, float]
    events: tuple[Event, ...]
    model: str
    control: str
    reference_bus: int
    pm0: np.ndarray
    dynamic: np.ndarray = field(default_factory=lambda: np.array([], dtype=bool))

    def column(self, bus: int) -> int:
        """Column of a machine's bus."""
        return self.buses.index(bus)

    def relative_angles(self, reference_bus: int | None = None) -> np.ndarray:
        """Angles relative to the reference machine, rad (N x n)."""
        ref = self.column(self.reference_bus if reference_bus is None else reference_bus)
        return self.delta - self.delta[:, [ref]]

    def at(self, time: float) -> int:
        """Index of the sample nearest to ``time`` (s)."""
        return int(np.argmin(np.abs(self.t - time)))

    def columns(self) -> dict[str, np.ndarray]:
        """CSV columns: ``t``, then ``delta_<bus>``, ``omega_<bus>``, ``Pm_<bus>`` per machine."""
        out: dict[str, np.ndarray] = {"t": self.t}
        for k, bus in enumerate(self.buses):
            out[f"delta_{bus}"] = self.delta[:, k]
            out[f"omega_{bus}"] = self.omega[:, k]
            out[f"Pm_{bus}"] = self.pm[:, k]
        return out

    def export_columns(self, pe: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """:meth:`columns`, then ``c_hat_<bus>``, ``dp_hat_<bus>`` and ``Pe_<bus>`` per machine.

        The first columns are exactly :meth:`columns` (same names, same order), so a reader of
        the short file reads the long one. ``c_hat`` (the adaptive bound estimate, after the
        projection) and ``dp_hat`` (the estimate of Delta P_m), pu, are written for the machines
        whose controller has them (``primitive`` and ``adaptive``); ``Pe`` (electrical power,
        pu) when ``pe`` is given (see :func:`electrical_powers`).

        Parameters
        ----------
        pe : numpy.ndarray, optional
            Electrical powers, pu (N x n, case order).
        """
        out = self.columns()
        for name in ("c_hat", "dp_hat"):
            for bus in self.buses:
                if f"{name}_{bus}" in self.states:
                    out[f"{name}_{bus}"] = np.asarray(self.states[f"{name}_{bus}"], dtype=float)
        if pe is not None:
            pe = np.asarray(pe, dtype=float)
            if pe.shape != self.pm.shape:
                raise ValueError(f"pe must have shape {self.pm.shape} (got {pe.shape})")
            for k, bus in enumerate(self.buses):
                out[f"Pe_{bus}"] = pe[:, k]
        return out

    def units_document(self, names: list[str] | None = None) -> dict:
        """The units of a CSV's columns, as :meth:`to_csv` writes them beside it with ``units``.

        ``{"columns": {name: unit}, "base": ..., "model": ..., "control": ..., "frame": ...}``
        for every column among ``names`` (the CSV's; :meth:`columns` by default), the unit from
        :data:`UNITS` by the column's quantity (``?`` for an unknown one).
        """
        names = list(self.columns()) if names is None else names
        quantity = {n: n if n == "t" else n.rsplit("_", 1)[0] for n in names}
        return {
            "columns": {n: UNITS.get(quantity[n], "?") for n in names},
            "base": "pu on the system base",
            "model": self.model, "control": self.control,
            "frame": "angles in the synchronous frame, speeds as deviations from synchronous",
        }

    def to_pandas(self, pe: np.ndarray | None = None, algebraic: bool = False) -> pd.DataFrame:
        """The trajectory as a :class:`pandas.DataFrame` indexed by time ``t`` (s).

        Columns are a two-level index ``(quantity, bus)``: ``delta`` (rad), ``omega`` (rad/s)
        and ``Pm`` (pu) of every machine, then every other differential state by its block name
        (``c_hat``, ``dp_hat``, ``eqp``, ...), then ``Pe`` (pu) when ``pe`` is given and, with
        ``algebraic``, the algebraic variables as ``<name> (algebraic)``. The units are in
        ``frame.attrs["units"]`` (quantity -> unit, from :data:`UNITS`); the run's model,
        control, reference bus and events in ``frame.attrs`` too. ``frame.to_xarray()`` gives an
        xarray Dataset where xarray is installed.

        Parameters
        ----------
        pe : numpy.ndarray, optional
            Electrical powers, pu (N x n, case order; see :func:`electrical_powers`).
        algebraic : bool
            Include the algebraic variables (two-axis model).

        Examples
        --------
        >>> frame = trajectory.to_pandas()                 # doctest: +SKIP
        >>> frame["delta"][35].idxmax()                    # doctest: +SKIP
        """
        import pandas as pd

        data: dict[tuple[str, int], np.ndarray] = {}
        for name, values in (("delta", self.delta), ("omega", self.omega), ("Pm", self.pm)):
            for k, bus in enumerate(self.buses):
                data[(name, bus)] = values[:, k]
        blocks = {}
        for key, values in self.states.items():
            block, _, bus = key.rpartition("_")
            if block not in ("delta", "omega"):
                blocks[(block, int(bus))] = np.asarray(values, dtype=float)
        data.update(blocks)
        if pe is not None:
            pe = np.asarray(pe, dtype=float)
            if pe.shape != self.pm.shape:
                raise ValueError(f"pe must have shape {self.pm.shape} (got {pe.shape})")
            for k, bus in enumerate(self.buses):
                data[("Pe", bus)] = pe[:, k]
        if algebraic:
            for key, values in self.algebraic.items():
                block, _, bus = key.rpartition("_")
                data[(f"{block} (algebraic)", int(bus))] = np.asarray(values, dtype=float)
        frame = pd.DataFrame(data, index=pd.Index(np.asarray(self.t, dtype=float), name="t"))
        frame.columns = pd.MultiIndex.from_tuples(list(data), names=["quantity", "bus"])
        frame.attrs["units"] = {"t": "s", **{q: UNITS.get(q.removesuffix(" (algebraic)"), "?")
                                             for q in dict.fromkeys(q for q, _ in data)}}
        frame.attrs.update(model=self.model, control=self.control,
                           reference_bus=self.reference_bus,
                           events=[str(e) for e in self.events])
        return frame

    def to_csv(self, path: str | Path, columns: Mapping[str, np.ndarray] | None = None,
               units: bool = False) -> Path:
        """Write :meth:`columns` to a CSV file (full double precision); returns the path.

        The file is plain CSV: one header row of column names, then the samples (so that
        ``pandas.read_csv(path)`` reads it as it is). The write is atomic
        (:func:`toolkit.atomic.atomic_writes`): on any failure the files are their old selves
        (or absent) and no temporary file is left.

        Parameters
        ----------
        path : path
            The CSV file.
        columns : mapping, optional
            The columns to write (:meth:`columns` by default; :meth:`export_columns` for the
            long file ``grac simulate`` writes).
        units : bool
            Also write the units of every column beside it, as JSON
            (:meth:`units_document`) in :func:`units_path` of ``path``.
        """
        import json

        path = Path(path)
        cols = self.columns() if columns is None else dict(columns)
        names = list(cols)
        data = np.column_stack([cols[k] for k in names])
        paths = [path, units_path(path)] if units else [path]
        with atomic_writes(paths) as temporaries:
            with temporaries[0].open("w", newline="", encoding="utf-8") as handle:
                writer = csv.writer(handle)
                writer.writerow(names)
                for row in data:
                    writer.writerow([repr(float(v)) for v in row])
            if units:
                temporaries[1].write_text(json.dumps(self.units_document(names), indent=2) + "\n",
                                          encoding="utf-8")
        return path


def units_path(path: str | Path) -> Path:
    """Where :meth:`Trajectory.to_csv` writes the units of ``path``'s columns:
    ``run.csv`` -> ``run.units.json``."""
    path = Path(path)
    return path.with_name(path.stem + ".units.json")


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a trajectory CSV back as columns by name (``#`` comment lines skipped)."""
    with Path(path).open(encoding="utf-8") as handle:
        reader = csv.reader(line for line in handle if not line.startswith("#"))
        names = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader])
    return {name: rows[:, k] for k, name in enumerate(names)}


def electrical_powers(simulator: Simulator, trajectory: Trajectory,
                      p_base: np.ndarray | None = None) -> np.ndarray:
    """Electrical power ``P_e`` of every machine along a trajectory, pu (N x n, case order).

    Evaluates the closed-loop model's ``Pe`` output (the same expression the simulation
    integrates) at every sample with the parameters of the segment the sample lies in: a sample
    at an event time belongs to the segment that starts there (the post-event network). An
    infinite bus's column is its electrical output (the trajectory's ``pm``).

    Parameters
    ----------
    simulator : Simulator
        The simulator that produced ``trajectory``.
    trajectory : Trajectory
        Its run.
    p_base : numpy.ndarray, optional
        The parameter vector the run used (the loop's by default).
    """
    import casadi as ca

    model = simulator.loop.model
    X = np.vstack([np.asarray(trajectory.states[name], dtype=float) for name in model.x_names]) \
        if model.x_names else np.zeros((0, trajectory.t.size))
    Z = np.vstack([np.asarray(trajectory.algebraic[name], dtype=float)
                   for name in model.z_names]) if model.z_names else \
        np.zeros((0, trajectory.t.size))
    function = ca.Function("pe", [model.t, model.x, model.z, model.p], [model.outputs["Pe"]])
    params = simulator.segment_parameters(p_base)
    cuts = simulator.segments
    t = np.asarray(trajectory.t, dtype=float)
    pe = np.array(trajectory.pm, dtype=float, copy=True)
    dynamic = np.flatnonzero(np.asarray(trajectory.dynamic, dtype=bool)) \
        if np.asarray(trajectory.dynamic).size else np.arange(len(trajectory.buses))
    for number, (segment, p) in enumerate(zip(cuts, params, strict=True)):
        last = number == len(cuts) - 1
        mask = (t >= segment.t0 - 1e-12) & ((t <= segment.t1 + 1e-12) if last
                                             else (t < segment.t1 - 1e-12))
        count = int(mask.sum())
        if not count:
            continue
        mapped = function.map(count)
        values = mapped(ca.DM(t[mask][None, :]), ca.DM(X[:, mask]), ca.DM(Z[:, mask]),
                        ca.repmat(ca.DM(p), 1, count))
        pe[np.ix_(mask, dynamic)] = np.asarray(values.full(), dtype=float).T
    return pe
