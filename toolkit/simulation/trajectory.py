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

import numpy as np

from toolkit.atomic import atomic_writes
from toolkit.cases.scenario import Event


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

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`columns` to a CSV file (full double precision); returns the path.

        The write is atomic (:func:`toolkit.atomic.atomic_writes`): on any failure the file is
        its old self (or absent) and no temporary file is left.
        """
        path = Path(path)
        cols = self.columns()
        names = list(cols)
        data = np.column_stack([cols[k] for k in names])
        with atomic_writes([path]) as (temporary,), \
                temporary.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(names)
            for row in data:
                writer.writerow([repr(float(v)) for v in row])
        return path


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a trajectory CSV back as columns by name."""
    with Path(path).open(encoding="utf-8") as handle:
        reader = csv.reader(handle)
        names = next(reader)
        rows = np.array([[float(v) for v in row] for row in reader])
    return {name: rows[:, k] for k, name in enumerate(names)}
