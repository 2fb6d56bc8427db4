"""Generators without synchronous-machine data: inverter-based units as loads, or dropped.

A case's power flow may carry generators that are no synchronous machine: ANDES's inverter-based
models (PVD1, REGCA1, REGCP1, ...) sit on a ``PV`` static generator, and a MATPOWER case may have
units the machine data leave out. The classical model needs a machine behind every generator, so
the importers ask what to make of the others (``ibr_as``):

- ``"load"``: a constant-power injection at its power-flow output (P and Q of a power flow of the
  case as given), entered as a pandapower static generator, i.e. a negative load, which the
  reduction turns into a constant admittance like every load of grac;
- ``"skip"``: dropped (out of service), its power then coming from the other units.

Either way the bus voltages of ``"load"`` are the power flow's, and the case's
:attr:`~toolkit.cases.case.Case.notes` state the choice and the units concerned.
"""

from __future__ import annotations

import contextlib
import copy
import io
import warnings
from collections.abc import Collection

from toolkit.cases.case import GeneratorElement, generator_elements
from toolkit.errors import InputError

__all__ = ["IBR_CHOICES", "apply_ibr"]

IBR_CHOICES = ("load", "skip")
"""The values of ``ibr_as``: a constant-power injection, or left out."""


def _is_slack(net, element: GeneratorElement) -> bool:  # noqa: ANN001 - pandapowerNet
    if element.table == "ext_grid":
        return True
    return "slack" in net.gen and bool(net.gen.at[element.index, "slack"])


def _power_flow_output(net, elements: list[GeneratorElement], name: str) -> dict:  # noqa: ANN001
    """P, Q (MW, MVAr) of the given gen rows in a power flow of the net as given."""
    import pandapower as pp

    solved = copy.deepcopy(net)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore")
            pp.runpp(solved, algorithm="nr", numba=False, init="dc",
                     calculate_voltage_angles=True, tolerance_mva=1e-8, max_iteration=30)
    except Exception as error:  # pandapower raises many kinds for unusable data
        raise InputError(f"the power flow of case {name!r} that places its non-synchronous units "
                         f"as loads did not solve ({type(error).__name__})") from error
    return {e.index: (float(solved.res_gen.at[e.index, "p_mw"]),
                      float(solved.res_gen.at[e.index, "q_mvar"])) for e in elements}


def apply_ibr(
    net,  # noqa: ANN001 - pandapowerNet
    machine_elements: Collection[tuple[str, int]] | None,
    machine_buses: Collection[int],
    ibr_as: str | None,
    name: str,
    kinds: dict[tuple[str, int], str] | None = None,
) -> tuple[object, tuple[str, ...]]:
    """Turn the generators without machine data into loads or drop them.

    Parameters
    ----------
    net : pandapowerNet
        The network (not modified; a changed copy is returned).
    machine_elements : collection of (table, index), optional
        The generator rows that have a synchronous machine; None to decide by bus instead.
    machine_buses : collection of int
        Case bus numbers with machine data (used when ``machine_elements`` is None: every
        generator at such a bus belongs to its machine).
    ibr_as : {"load", "skip"} or None
        What to make of the others; None raises :class:`InputError` if there are any.
    name : str
        Case name, for messages.
    kinds : dict, optional
        A model name per generator row (``"PVD1"``), for the note.

    Returns
    -------
    net : pandapowerNet
        The network with those generators converted or dropped (the same object when none).
    notes : tuple of str
        One sentence stating the choice and the units, or empty.

    Raises
    ------
    InputError
        For an unknown ``ibr_as``, for units without machine data when ``ibr_as`` is None, or when
        the slack generator itself has none.
    """
    if ibr_as is not None and ibr_as not in IBR_CHOICES:
        raise InputError(f"ibr_as must be 'load' or 'skip' (got {ibr_as!r})")
    buses = set(machine_buses)
    others = [
        e for e in generator_elements(net)
        if (machine_elements is not None and (e.table, e.index) not in machine_elements)
        or (machine_elements is None and e.bus not in buses)
    ]
    if not others:
        return net, ()
    first = others[0]
    kind = (kinds or {}).get((first.table, first.index))
    what = f"the {kind} unit" if kind else "the generator"
    if ibr_as is None:
        raise InputError(
            f"case {name!r}: {what} at bus {first.bus} has no synchronous-machine data (give it "
            "machine data, or import with ibr_as='load' or ibr_as='skip')"
        )
    slack = next((e for e in others if _is_slack(net, e)), None)
    if slack is not None:
        raise InputError(
            f"case {name!r}: the slack generator at bus {slack.bus} has no synchronous-machine "
            "data, and only a synchronous machine can be the slack"
        )
    out = copy.deepcopy(net)
    if ibr_as == "load":
        import pandapower as pp

        output = _power_flow_output(net, others, name)
        for e in others:
            p, q = output[e.index]
            pp.create_sgen(out, int(net.gen.at[e.index, "bus"]), p_mw=p, q_mvar=q,
                           name=f"ibr {net.gen.at[e.index, 'name']}")
    for e in others:
        out.gen.at[e.index, "in_service"] = False
    described = []
    for e in others:
        kind = (kinds or {}).get((e.table, e.index))
        described.append(f"{kind} at bus {e.bus}" if kind else f"bus {e.bus}")
    shown = ", ".join(described[:20]) + (", ..." if len(described) > 20 else "")
    how = ("as constant-power injections at their power-flow output (negative loads, which the "
           "reduction makes constant admittances)" if ibr_as == "load" else
           "left out of the case (their power comes from the other units)")
    return out, (f"{len(others)} generators without synchronous-machine data (ibr_as="
                 f"{ibr_as!r}) are modelled {how}: {shown}",)

