"""The decision variables of a design: what is chosen per machine, grouped, within which bounds.

Per controlled machine (decentralised, as the paper's controller is), five numbers are designed:
``k1`` (pu/rad), ``k2`` (pu s/rad), ``epsilon`` (rad), ``beta`` (1/s) and ``c_max`` (pu), all on the
system base. Machines may be *grouped* to share values (one group per machine by default, or
one group for all); a variable whose lower and upper bounds are equal is fixed, not designed.

The optimiser works on ``x = log(value)``, one entry per free (variable, group): every variable
is positive, spans decades, and a relative step means the same at 0.01 and at 10. The
certificate's requirement ``C_max > C_i`` is a lower bound of ``c_max`` (:mod:`toolkit.design
.constraints` puts it there) and the authority ``C_max <= F x rating`` an upper bound, so both
enter as bounds on ``x``.

Examples
--------
>>> box = parse_gain_box("k1=0.1:5,beta=0.2")
>>> box["k1"], box["beta"]
((0.1, 5.0), (0.2, 0.2))
>>> space = DesignSpace.build((30, 31), group_labels((30, 31), "all"), {
...     "k1": (np.array([0.1, 0.1]), np.array([5.0, 5.0])),
...     "k2": (np.array([1.0, 1.0]), np.array([1.0, 1.0]))})
>>> [f"{name}@{space.group_names[g]}" for name, g in space.free]
['k1@all']
>>> space.unpack(space.pack({"k1": np.array([2.0, 2.0]), "k2": np.ones(2)}))["k1"].tolist()
[2.0, 2.0]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.errors import InputError

__all__ = ["DEFAULT_BOX", "UNITS", "VARIABLES", "DesignSpace", "group_labels",
           "parse_gain_box"]

VARIABLES = ("k1", "k2", "epsilon", "beta", "c_max")
"""The designed controller parameters, per machine (names of :mod:`toolkit.model.parameters`)."""
UNITS = {"k1": "pu/rad", "k2": "pu s/rad", "epsilon": "rad", "beta": "1/s", "c_max": "pu"}
"""Their units (system base)."""
DEFAULT_BOX: Mapping[str, tuple[float, float]] = {
    "k1": (0.01, 10.0), "k2": (0.01, 10.0), "epsilon": (0.02, 10.0), "beta": (0.01, 0.5)}
"""Default bounds (system base). ``k1``, ``k2`` up to 10 pu: a 1 rad (or 1 rad/s) error then asks
for a full rating of ne39's 1000 MVA machines. ``epsilon`` at least 0.02 rad and ``beta`` at most
0.5 1/s keep the smoothing layer of g wide enough for the variable-step integration within a
10 s horizon (docs/simulation.md: with beta = 1 1/s g is sign(s) in all but name); ``epsilon`` up
to 10 rad, a layer wider than any angle error, where g is linear in s and the robust term a
linear gain ``C_hat / epsilon`` (Theorem 1 allows any epsilon > 0; the certificate's transient
bound grows with ``epsilon C_max / beta``). ``c_max`` has no default box: its lower bound is the
certificate's ``C_i`` and its upper bound the authority (``F x rating``) or ten times that
bound."""


def parse_gain_box(text: str | None) -> dict[str, tuple[float, float]]:
    """Bounds from ``NAME=LO:HI`` (or ``NAME=VALUE`` to fix it), comma-separated.

    Raises
    ------
    InputError
        For an unknown name, a malformed or non-finite value, ``LO > HI`` or a bound <= 0.
    """
    out: dict[str, tuple[float, float]] = {}
    if not text:
        return out
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, sep, value = part.partition("=")
        name = name.strip()
        if not sep or name not in VARIABLES:
            raise InputError(f"a gain box entry is NAME=LO:HI or NAME=VALUE with NAME one of "
                             f"{', '.join(VARIABLES)} (got {part!r})")
        if name in out:
            raise InputError(f"the gain box gives {name} twice")
        lo_text, colon, hi_text = value.partition(":")
        try:
            lo = float(lo_text)
            hi = float(hi_text) if colon else lo
        except ValueError:
            raise InputError(f"the gain box bounds of {name} must be numbers (got "
                             f"{value!r})") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0:
            raise InputError(f"the gain box bounds of {name} must be finite and > 0 {UNITS[name]} "
                             f"(got {value!r})")
        if lo > hi:
            raise InputError(f"the gain box of {name} is inverted ({lo:g} > {hi:g})")
        out[name] = (lo, hi)
    return out


def group_labels(buses: Sequence[int], text: str | None) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """Which group each machine is in, and the groups' names.

    ``text`` is ``each`` (one group per machine, the default), ``all`` (one group), or groups of
    buses separated by ``;`` with buses separated by ``,`` (``30,31;32,33``): each listed group
    shares its values, every machine not listed is a group of its own.

    Returns
    -------
    labels : tuple of int
        The group index of every machine (in the order of ``buses``).
    names : tuple of str
        Each group's name (``all``, the bus, or ``30+31``).

    Raises
    ------
    InputError
        For a bus that is not a controlled machine, a bus listed twice or an empty group.
    """
    buses = tuple(int(b) for b in buses)
    text = (text or "each").strip()
    if text == "each":
        return tuple(range(len(buses))), tuple(str(b) for b in buses)
    if text == "all":
        return (0,) * len(buses), ("all",)
    listed: list[list[int]] = []
    seen: set[int] = set()
    for chunk in text.split(";"):
        members = []
        for item in (i.strip() for i in chunk.split(",")):
            if not item:
                continue
            try:
                bus = int(item)
            except ValueError:
                raise InputError(f"groups are buses separated by ',' and groups by ';', or "
                                 f"'each' or 'all' (got {item!r})") from None
            if bus not in buses:
                raise InputError(f"bus {bus} of the groups is not a controlled machine (they are "
                                 f"{', '.join(map(str, buses))})")
            if bus in seen:
                raise InputError(f"bus {bus} is in two groups")
            seen.add(bus)
            members.append(bus)
        if not members:
            raise InputError(f"a group is empty (got {text!r})")
        listed.append(members)
    labels = [-1] * len(buses)
    names = []
    for g, members in enumerate(listed):
        names.append("+".join(map(str, members)))
        for bus in members:
            labels[buses.index(bus)] = g
    for k, bus in enumerate(buses):
        if labels[k] < 0:
            labels[k] = len(names)
            names.append(str(bus))
    return tuple(labels), tuple(names)


@dataclass(frozen=True)
class DesignSpace:
    """Bounds per machine, the grouping, and the map between values and the optimiser's ``x``.

    Attributes
    ----------
    buses : tuple of int
        The controlled machines (case order).
    labels : tuple of int
        Group index of every machine.
    group_names : tuple of str
        Name of every group.
    lower, upper : dict of str to numpy.ndarray
        Per variable, the bounds of every machine (units of :data:`UNITS`).
    free : tuple of (str, int)
        The designed (variable, group) pairs, in the order of ``x``.
    """

    buses: tuple[int, ...]
    labels: tuple[int, ...]
    group_names: tuple[str, ...]
    lower: Mapping[str, np.ndarray]
    upper: Mapping[str, np.ndarray]
    free: tuple[tuple[str, int], ...]

    @classmethod
    def build(cls, buses: Sequence[int], grouping: tuple[tuple[int, ...], tuple[str, ...]],
              bounds: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> DesignSpace:
        """The space of per-machine ``bounds`` (lower, upper arrays per variable) and a grouping.

        A group's bounds are the intersection of its machines' (every machine shares the value).

        Raises
        ------
        InputError
            When a group's bounds are empty (its machines' intervals do not overlap).
        """
        labels, names = grouping
        lower, upper, free = {}, {}, []
        for name, (lo, hi) in bounds.items():
            lo = np.asarray(lo, dtype=float).copy()
            hi = np.asarray(hi, dtype=float).copy()
            for g in range(len(names)):
                members = [k for k, label in enumerate(labels) if label == g]
                glo, ghi = float(np.max(lo[members])), float(np.min(hi[members]))
                if glo > ghi * (1 + 1e-12):
                    raise InputError(
                        f"{name} of group {names[g]} has no admissible value: its machines need "
                        f"at least {glo:.6g} {UNITS[name]} and allow at most {ghi:.6g}")
                lo[members], hi[members] = glo, max(glo, ghi)
                if glo < ghi:
                    free.append((name, g))
            lower[name], upper[name] = lo, hi
        return cls(tuple(int(b) for b in buses), tuple(labels), tuple(names), lower, upper,
                   tuple(free))

    @property
    def size(self) -> int:
        """Number of optimisation variables."""
        return len(self.free)

    def members(self, group: int) -> list[int]:
        """The machines (indices) of a group."""
        return [k for k, label in enumerate(self.labels) if label == group]

    def clip(self, values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Values moved into the bounds, and every group given one value (its first machine's,
        clipped); fixed variables at their bound."""
        out = {}
        for name in self.lower:
            v = np.array(values[name], dtype=float)
            for g in range(len(self.group_names)):
                members = self.members(g)
                v[members] = v[members[0]]
            out[name] = np.clip(v, self.lower[name], self.upper[name])
        return out

    def pack(self, values: Mapping[str, np.ndarray]) -> np.ndarray:
        """``x``: the logarithm of each free (variable, group)'s value (its first machine's)."""
        clipped = self.clip(values)
        return np.array([math.log(float(clipped[name][self.members(g)[0]]))
                         for name, g in self.free])

    def unpack(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Per-machine values of every variable for ``x`` (fixed ones at their bound)."""
        out = {name: self.lower[name].copy() for name in self.lower}
        for (name, g), xi in zip(self.free, np.asarray(x, dtype=float), strict=True):
            out[name][self.members(g)] = math.exp(float(xi))
        return out

    def bounds(self) -> list[tuple[float, float]]:
        """Bounds of ``x`` (logarithms of the bounds)."""
        return [(math.log(float(self.lower[name][self.members(g)[0]])),
                 math.log(float(self.upper[name][self.members(g)[0]])))
                for name, g in self.free]

    def chain(self, gradient: Mapping[str, np.ndarray], values: Mapping[str, np.ndarray]
              ) -> np.ndarray:
        """``dJ/dx`` from ``dJ/dvalue`` per machine: ``sum over the group of value * dJ/dvalue``."""
        return np.array([float(np.sum(values[name][self.members(g)]
                                      * gradient[name][self.members(g)]))
                         for name, g in self.free])

    def names(self) -> list[str]:
        """``NAME@GROUP`` of every optimisation variable."""
        return [f"{name}@{self.group_names[g]}" for name, g in self.free]
