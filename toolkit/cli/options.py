"""Typer options shared by the commands that take a case."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

CaseArgument = Annotated[
    str,
    typer.Argument(
        help="A built-in case (see `grac cases`), pandapower:NAME (a pandapower.networks case "
        "with generic machine data), andes:PATH (a case ANDES ships, e.g. "
        "andes:kundur/kundur_full.xlsx), a MATPOWER .m/.mat file or a pandapower .json net (with "
        "--machines or --machine-defaults) or a case ANDES reads (.xlsx, .json, .raw with --dyr).",
        metavar="CASE",
    ),
]
DampingOption = Annotated[
    float | None,
    typer.Option("--damping", help="D in pu on each machine's own base, for every machine."),
]
MachinesOption = Annotated[
    Path | None,
    typer.Option("--machines", help="Machine-data CSV for a MATPOWER case file."),
]
DyrOption = Annotated[
    Path | None, typer.Option("--dyr", help="PSS/E dyr file that goes with a .raw case.")
]
IbrAsOption = Annotated[str | None, typer.Option(
    "--ibr-as", help="Generators without synchronous-machine data (inverter-based PVD1, REGCA1, "
    "... units, or MATPOWER units the --machines file leaves out): 'load' for a constant-power "
    "injection at their power-flow output, 'skip' to drop them (default: refuse).",
    metavar="load|skip")]
MachineDefaultsOption = Annotated[str | None, typer.Option(
    "--machine-defaults", help="'typical': classical H, x'd, ra by unit rating (Kundur's "
    "typical ranges) for every generator without machine data, with a warning listing them; "
    "see `grac machines-template`.", metavar="typical")]
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON on stdout.")]

# -- the certificate options, shared by `grac certify` and `grac sweep` ----------------------
GainsOption = Annotated[str | None, typer.Option(
    "--gains", help="k1,k2 for every machine (pu/rad, pu s/rad on each machine's own base, pu "
    "of its rating S_m; the certificate records k S_m/S_b on the system base).",
    metavar="K1,K2")]
AutoOption = Annotated[bool, typer.Option(
    "--auto", help="Gains maximising the certified V_1 dissipation rate, from the admissible "
    "region under --k-max.")]
DRangeOption = Annotated[tuple[float, float] | None, typer.Option(
    "--d-range", help="Unknown damping deviation in [LO, HI], pu on each machine's own base.",
    metavar="LO HI")]
ThetaOption = Annotated[float | None, typer.Option(
    "--theta", help="Regional bounds for |delta_ij - delta_ij^r| <= THETA degrees.",
    metavar="DEG")]
EmfBandOption = Annotated[float | None, typer.Option(
    "--emf-band", help="EMFs anywhere in [(1-F) E, (1+F) E].", metavar="F")]
RegionMethodOption = Annotated[str, typer.Option(
    "--region-method", help="How --theta bounds are computed: window (partition of the window "
    "position, exact in the limit, scales to thousands of machines) or sdp (relaxation, small "
    "cases).", metavar="window|sdp")]
EpsilonOption = Annotated[float | None, typer.Option("--epsilon", help="epsilon, rad.")]
BetaOption = Annotated[float | None, typer.Option("--beta", help="beta, 1/s.")]
NoCacheOption = Annotated[bool, typer.Option(
    "--no-cache", help="Re-run the proof obligations instead of using the proof cache.")]


def parse_gains(text: str | None) -> tuple[float, float] | None:
    """``--gains K1,K2`` as two floats (None when not given); one sentence when malformed."""
    from toolkit.errors import InputError

    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise InputError(f"--gains must be two numbers k1,k2 (got {text!r})") from None
    if len(values) != 2:
        raise InputError(f"--gains must be two numbers k1,k2 (got {text!r})")
    return values  # type: ignore[return-value]


def parse_c_max(text: str | None) -> float | str | None:
    """``--c-max`` as a number, ``"rating"`` or None; one sentence when it is neither."""
    import math

    from toolkit.errors import InputError

    if text is None or text == "rating":
        return text
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--c-max must be a number or 'rating' (got {text!r})") from None
    if not math.isfinite(value):
        raise InputError(f"--c-max must be a finite number or 'rating' (got {text})")
    return value


def parse_c_hat0(text: str | None) -> float | str | None:
    """``--c-hat0`` as a number, ``"bound"`` or None; one sentence when it is neither."""
    import math

    from toolkit.errors import InputError

    if text is None or text == "bound":
        return text
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--c-hat0 must be a number or 'bound' (got {text!r})") from None
    if not math.isfinite(value):
        raise InputError(f"--c-hat0 must be a finite number or 'bound' (got {text})")
    return value


# -- the disturbance options, shared by every command that takes --scenario ------------------
MODEL_HELP = ("classical, two-axis, genrou (GENROU with the case's DC1 exciters, P_m on the "
              "shaft) or detailed (the file's own GENROU, exciters and governors; the controller "
              "commands the governor).")
"""The machine models of ``--model`` (:data:`toolkit.model.machines.MODELS`)."""

ScenarioHelp = ("A named scenario of the case (e.g. d1; an ANDES case's own events: andes), a "
                "contingency name such as 'fault 16 at 1.0 s cleared at 1.1 s by tripping "
                "16-17#1', or a scenario file FILE.toml (docs/scenarios.md).")

#: (keyword, option, help) of the fault options that :func:`disturbance_options` adds
_FAULT_OPTIONS = (
    ("fault_bus", "--fault-bus", int, "Faulted bus (a disturbance instead of --scenario).",
     "BUS"),
    ("fault_at", "--fault-at", float, "Fault time, s (with --fault-bus).", "T"),
    ("clear_at", "--clear-at", float, "Clearing time, s (with --fault-bus).", "T"),
    ("trip", "--trip", list[str], "Branch F-T (every circuit) or F-T#C (circuit C, from 1 in "
     "case order) tripped at the clearing time (with --fault-bus; repeatable, or "
     "comma-separated).", "F-T[#C]"),
    ("fault_impedance", "--fault-impedance", str, "Fault impedance, pu of the system base "
     "(e.g. 0.01j; with --fault-bus; bolted by default).", "Z"),
)


def disturbance_options(command):  # noqa: ANN001, ANN201 - a typer command
    """Replace the parameter ``disturbance`` of a command by the fault options.

    ``--fault-bus``, ``--fault-at``, ``--clear-at``, ``--trip`` and ``--fault-impedance`` take
    its place; the command is called with ``disturbance`` a dict of the values given (keyword
    to value, None when absent), for :func:`resolve_disturbance`.
    """
    import functools
    import inspect

    signature = inspect.signature(command, eval_str=True)
    if "disturbance" not in signature.parameters:
        raise TypeError(f"{command.__name__} has no parameter 'disturbance'")
    generated = [
        inspect.Parameter(
            keyword, inspect.Parameter.KEYWORD_ONLY, default=None,
            annotation=Annotated[kind | None, typer.Option(flag, help=text, metavar=metavar)])
        for keyword, flag, kind, text, metavar in _FAULT_OPTIONS
    ]
    parameters = []
    keyword_only = False
    for parameter in signature.parameters.values():
        keyword_only = keyword_only or parameter.name == "disturbance" or \
            parameter.default is not inspect.Parameter.empty
        if parameter.name == "disturbance":
            parameters.extend(generated)
        else:
            parameters.append(parameter.replace(kind=inspect.Parameter.KEYWORD_ONLY)
                              if keyword_only else parameter)

    @functools.wraps(command)
    def wrapper(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        given = {keyword: kwargs.pop(keyword, None) for keyword, *_ in _FAULT_OPTIONS}
        return command(*args, disturbance=given, **kwargs)

    wrapper.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in parameters}
    return wrapper


def parse_trips(values: list[str] | None, at: float = 0.0) -> tuple:
    """``--trip`` values (repeated, or comma-separated) as trips at ``at`` s."""
    from toolkit.cases.contingency import parse_trip
    from toolkit.errors import InputError

    trips = []
    for text in [t.strip() for value in values or [] for t in value.split(",") if t.strip()]:
        try:
            trips.append(parse_trip(text, at=at))
        except InputError:
            raise InputError(f"--trip takes a branch as F-T or F-T#C with bus numbers and a "
                             f"circuit from 1 (got {text!r})") from None
    return tuple(trips)


def _fault_impedance(text: str | None) -> complex:
    import math

    from toolkit.errors import InputError

    if text is None:
        return 0j
    try:
        z = complex(text.replace(" ", ""))
    except ValueError:
        raise InputError(f"--fault-impedance must be a complex number such as 0.01j "
                         f"(got {text!r})") from None
    if not (math.isfinite(z.real) and math.isfinite(z.imag)):
        raise InputError("--fault-impedance must be finite")
    return z


def resolve_disturbance(case, scenario: str | None, disturbance: dict | None,  # noqa: ANN001, ANN201
                        required: bool = False):
    """The case with the disturbance the options give, and that disturbance (or None).

    Parameters
    ----------
    case : Case
        The resolved case.
    scenario : str or None
        ``--scenario``: a name the case knows (its own scenarios, a contingency name) or a
        scenario file ``FILE.toml``.
    disturbance : dict or None
        The fault options of :func:`disturbance_options`.
    required : bool
        Whether a disturbance must be given.

    Returns
    -------
    (Case, Scenario or None)
        The case knows the scenario by its name (a fault from the options is named by its
        contingency name when it has at most one trip, else ``custom``), so that the library,
        which takes scenario names, finds it; None without a disturbance.

    Raises
    ------
    InputError
        One sentence for conflicting or incomplete options, a bad value or scenario file, or a
        name the case does not know.
    """
    from dataclasses import replace

    from toolkit.cases.contingency import canonical_name
    from toolkit.cases.scenario import Scenario
    from toolkit.cases.scenario_file import is_scenario_file, read_scenario_file
    from toolkit.errors import InputError
    from toolkit.simulation.events import fault_scenario

    given = disturbance or {}
    fault_bus = given.get("fault_bus")
    details = [flag for keyword, flag, *_ in _FAULT_OPTIONS[1:] if given.get(keyword)
               not in (None, [])]
    if scenario is not None and fault_bus is not None:
        raise InputError("give either --scenario or --fault-bus, not both")
    if scenario is None and fault_bus is None:
        if details:
            raise InputError(f"{', '.join(details)} go(es) with --fault-bus B")
        if required:
            raise InputError("give a disturbance: --scenario NAME (or FILE.toml) or --fault-bus "
                             "B with --fault-at T and --clear-at T")
        return case, None
    if scenario is not None:
        if details:
            raise InputError("--fault-at, --clear-at, --trip and --fault-impedance go with "
                             "--fault-bus, not with --scenario")
        if not is_scenario_file(scenario):
            return case, case.scenario(scenario)
        found = read_scenario_file(scenario)
        known = case.scenarios.get(found.name)
        if known is not None and known.events != found.events:
            raise InputError(f"the scenario file {scenario} names its scenario {found.name!r}, "
                             f"a different scenario of case {case.name!r}: give it another "
                             "name")
    else:
        fault_at, clear_at = given.get("fault_at"), given.get("clear_at")
        if fault_at is None or clear_at is None:
            raise InputError("--fault-bus needs --fault-at and --clear-at")
        built = fault_scenario(int(fault_bus), float(fault_at), float(clear_at),
                               parse_trips(given.get("trip")),
                               _fault_impedance(given.get("fault_impedance")))
        found = Scenario(canonical_name(built) or "custom", built.description, built.events)
    scenarios = {**case.scenarios, found.name: found}
    # the raw net, so that a lazily built case stays unbuilt (as Case.with_damping does)
    return replace(case, net=case.__dict__["_net"], scenarios=scenarios), found
