"""The controller options of ``grac simulate``, ``grac sensitivity`` and ``grac eig``.

One option per declared controller parameter (:data:`toolkit.model.parameters
.CONTROLLER_PARAMETERS`), generated from the declaration: ``--k1``, ``--k2``, ``--epsilon``,
``--beta``, ``--c-max``, ``--c-hat0``, ``--dp-hat0``, ``--pm-min``, ``--pm-max-ratio`` and
``--k-stab``, each one value for every controlled machine or a comma-separated list of one value
per controlled machine (case order), with the declared unit and default in its help. A command
takes them by declaring a parameter ``controller`` and the decorator :func:`controller_options`,
which puts the options in its place and passes the values given (text, by parameter name).

Gains on the machine base. ``--k1`` and ``--k2`` (like ``--gains`` of ``grac certify``,
``--k-max``, ``--d-range`` and ``--damping``) are on each machine's own base: pu of the machine's
rating S_m per rad (k1) and per rad/s (k2). The control ``k1 x1 + k2 x2`` is a mechanical power
and the swing equation takes powers in pu of the system base S_b, so the library receives
``k S_m / S_b`` (:func:`toolkit.units.gain_on_system_base`; :func:`system_base_gains`). Without
the options the library's defaults apply (1 pu/rad and 1 pu s/rad on the system base).

Control names. Every command with ``--control`` (``simulate``, ``sensitivity``, ``eig``) knows
the same names with the same meaning (:data:`CONTROL_NAMES`); a command that cannot take one
says why in one sentence (:func:`control_name`).

``--certificate CERT.json`` (a certificate or a robust certificate) sets every constant the
certificate fixes (k1, k2, epsilon, beta, C_max, C_hat and dP_hat at the start, per machine);
an explicit option takes precedence over the certificate's value, and the run then says that it
is not the certified one. The library side is :mod:`toolkit.certificates.controller`.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from toolkit.errors import InputError
from toolkit.model.parameters import CONTROLLER_PARAMETERS, Param

if TYPE_CHECKING:
    from toolkit.cases.case import Case
    from toolkit.certificates.controller import CertifiedController

__all__ = ["CONTROL_NAMES", "MACHINE_BASE_GAINS", "CertificateOption", "ControllerChoice",
           "certify_gains", "choose_controller", "control_help", "control_name",
           "controller_options", "option_name", "parse_values", "system_base_gains"]

#: the controller gains the options take on each machine's own base (converted to the system base)
MACHINE_BASE_GAINS = ("k1", "k2")

#: every control name of the command line and its meaning (the same in every command)
CONTROL_NAMES = {
    "none": "constant mechanical power P_m = P_m^d",
    "linear": "the linear part k1 x1 + k2 x2 of the paper's control with its dP_hat "
              "integrator, the robust term off (C_hat held at 0)",
    "primitive": "the paper's control with sign(s) (eqn 8)",
    "adaptive": "the paper's adaptive control with the smoothed g (eqn 23)",
    "stabiliser": "a conventional speed-feedback stabiliser P_m = P_m^d - K omega (baseline)",
}
#: other spellings accepted for a control name
CONTROL_ALIASES = {"stabilizer": "stabiliser"}
#: the controls each command runs, and why it cannot run the others (command -> (runs, why not))
COMMAND_CONTROLS = {
    "simulate": (("none", "primitive", "adaptive", "stabiliser"),
                 {"linear": "the linear control is a linearised view of the adaptive one (its "
                            "robust term off) for grac eig: simulate --control adaptive"}),
    "eig": (("none", "linear", "adaptive", "stabiliser"),
            {"primitive": "the primitive control's sign(s) jumps at the equilibrium and has no "
                          "linearisation: take --control adaptive (its smoothed form) with --eta"}),
}
COMMAND_CONTROLS["sensitivity"] = COMMAND_CONTROLS["simulate"]

CertificateOption = Annotated[
    Path | None,
    typer.Option("--certificate", help="Take every controller constant (k1, k2, epsilon, beta, "
                 "C_max, C_hat and dP_hat at the start, per machine) from a certificate or a "
                 "robust certificate of this case; explicit controller options take precedence.",
                 metavar="CERT.json"),
]

#: the parameters a certificate fixes (kept here as names so that --help imports nothing more;
#: a test checks them against toolkit.certificates.controller.CERTIFIED_PARAMETERS)
_CERTIFIED = ("k1", "k2", "epsilon", "beta", "c_max", "c_hat0", "dp_hat0")


def option_name(param: Param | str) -> str:
    """The command-line option of a declared parameter: ``c_max`` -> ``--c-max``."""
    name = param if isinstance(param, str) else param.name
    return "--" + name.replace("_", "-")


def control_help(command: str) -> str:
    """The help of ``--control`` for ``command`` (``simulate``, ``sensitivity`` or ``eig``)."""
    runs, _ = COMMAND_CONTROLS[command]
    return ("Controller: " + "; ".join(f"{name}: {CONTROL_NAMES[name]}" for name in runs)
            + " (the same names in simulate, sensitivity and eig).")


def control_name(text: str, command: str) -> str:
    """The control ``text`` names, checked for ``command``.

    Raises
    ------
    InputError
        One sentence: an unknown name (listing the known ones), or a known one the command
        cannot run and why.
    """
    name = CONTROL_ALIASES.get(text, text)
    runs, why_not = COMMAND_CONTROLS[command]
    if name in runs:
        return name
    if name in why_not:
        raise InputError(f"grac {command} cannot take --control {name}: {why_not[name]}")
    raise InputError(f"unknown control {text!r} (known: {', '.join(runs)})")


def _help(param: Param) -> str:
    certified = "; with --certificate the certificate's" if param.name in _CERTIFIED else ""
    unit = "dimensionless" if param.unit == "1" else param.unit
    if param.name in MACHINE_BASE_GAINS:
        return (f"{param.meaning.rstrip('.')} ({unit} on each machine's own base, pu of its "
                f"rating S_m; the library gets k S_m/S_b on the system base): one value, or "
                f"one per controlled machine comma-separated (default {param.default:g} "
                f"{unit} on the system base, i.e. S_b/S_m on each machine's base{certified}).")
    return (f"{param.meaning.rstrip('.')} ({unit}): one value, or one per controlled machine "
            f"comma-separated (default {param.default:g}{certified}).")


def _keyword(param: Param) -> str:
    return f"controller_{param.name}"


def controller_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Replace the parameter ``controller`` of a typer command by one option per parameter.

    The command is called with ``controller`` a dict of the options given, parameter name to
    the text typed (``{"k1": "2", "c_max": "16,17,..."}``); :func:`choose_controller` turns it
    into values.
    """
    signature = inspect.signature(command, eval_str=True)
    if "controller" not in signature.parameters:
        raise TypeError(f"{command.__name__} has no parameter 'controller'")
    generated = [
        inspect.Parameter(
            _keyword(p), inspect.Parameter.KEYWORD_ONLY, default=None,
            annotation=Annotated[str | None, typer.Option(
                option_name(p), help=_help(p), metavar="V[,V...]")],
        )
        for p in CONTROLLER_PARAMETERS
    ]
    parameters = []
    keyword = False  # from the first option on, every parameter is keyword-only (typer passes
    for parameter in signature.parameters.values():  # them all by name)
        keyword = keyword or parameter.name == "controller" or \
            parameter.default is not inspect.Parameter.empty
        if parameter.name == "controller":
            parameters.extend(generated)
        else:
            parameters.append(parameter.replace(kind=inspect.Parameter.KEYWORD_ONLY)
                              if keyword else parameter)

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        given = {}
        for p in CONTROLLER_PARAMETERS:
            text = kwargs.pop(_keyword(p), None)
            if text is not None:
                given[p.name] = text
        return command(*args, controller=given, **kwargs)

    wrapper.__signature__ = signature.replace(parameters=parameters)  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in parameters}
    return wrapper


def parse_values(param: Param, text: str, n: int) -> float | list[float]:
    """One value or one per controlled machine (``n``), checked against the declaration.

    Raises
    ------
    InputError
        One sentence naming the option.
    """
    flag = option_name(param)
    parts = [part.strip() for part in text.split(",")]
    try:
        values = [float(part) for part in parts]
    except ValueError:
        raise InputError(f"{flag} takes a number or a comma-separated list of numbers, "
                         f"{param.unit} (got {text!r})") from None
    if len(values) not in (1, n):
        raise InputError(f"{flag} takes one value or {n} (one per controlled machine, case "
                         f"order), got {len(values)}")
    for value in values:
        if not math.isfinite(value):
            raise InputError(f"{flag} must be finite (got {value})")
        if value < param.lower or (param.strict and value == param.lower):
            op = ">" if param.strict else ">="
            raise InputError(f"{flag} must be {op} {param.lower:g} {param.unit} (got {value:g})")
    return values[0] if len(values) == 1 else values


@dataclass(frozen=True)
class ControllerChoice:
    """The controller parameters a command runs with, and where they came from.

    Attributes
    ----------
    parameters : dict
        Keyword arguments for the library (``closed_loop``, ``simulate``, ``linearise``).
    certified : CertifiedController or None
        The certificate given with ``--certificate``.
    overridden : tuple of str
        Parameters whose explicit option replaced the certificate's value.
    """

    parameters: Mapping[str, Any]
    certified: CertifiedController | None
    overridden: tuple[str, ...]

    def summary(self) -> dict:
        """JSON: the certificate file, the overridden parameters and the gains' base."""
        return {"certificate": None if self.certified is None else self.certified.source,
                "overridden": list(self.overridden),
                "gain_base": "k1 and k2 of the controller section are on the system base (pu/rad, "
                             "pu s/rad); --k1 and --k2 take them on each machine's own base"}


def choose_controller(given: Mapping[str, str], case: Case,
                      certificate: Path | None) -> ControllerChoice:
    """The parameters from the options typed and an optional certificate of ``case``.

    Raises
    ------
    InputError
        For a bad value (naming its option), an unreadable certificate or one of another case.
    """
    n = int(sum(bool(d) for d in case.dynamic))
    by_name = {p.name: p for p in CONTROLLER_PARAMETERS}
    explicit = {name: parse_values(by_name[name], text, n) for name, text in given.items()}
    for name in MACHINE_BASE_GAINS:  # machine base as typed -> system base for the library
        if name in explicit:
            explicit[name] = system_base_gains(case, explicit[name])
    if certificate is None:
        return ControllerChoice(explicit, None, ())
    from toolkit.certificates.controller import load_certified_controller

    certified = load_certified_controller(certificate)
    certified.check_case(case)
    merged, overridden = certified.with_overrides(explicit)
    return ControllerChoice(merged, certified, overridden)


def system_base_gains(case: Case, gains: float | Sequence[float]) -> list[float]:
    """Gains on each controlled machine's own base converted to the system base, case order.

    Parameters
    ----------
    case : Case
        The case (its machines' ratings S_m and its base S_b, MVA).
    gains : float or sequence of float
        One gain for every controlled machine or one per controlled machine (pu/rad or
        pu s/rad of the machine's rating).

    Returns
    -------
    list of float
        ``k S_m / S_b`` per controlled machine (pu/rad or pu s/rad of the system base).
    """
    from toolkit.units import gain_on_system_base

    ratings = [m.mva_base for m, d in zip(case.machines, case.dynamic, strict=True) if d]
    values = [float(gains)] * len(ratings) if isinstance(gains, int | float) else \
        [float(g) for g in gains]
    if len(values) != len(ratings):
        raise InputError(f"the gains must be one number or one per controlled machine "
                         f"({len(ratings)}), got {len(values)}")
    return [gain_on_system_base(k, s_m, case.base_mva) for k, s_m in
            zip(values, ratings, strict=True)]


def certify_gains(case: Case, gains: tuple[float, float] | None
                  ) -> tuple[float | list[float], float | list[float]] | None:
    """``--gains K1,K2`` (each machine's own base) as the library's system-base ``(k1, k2)``.

    Each of k1 and k2 is one number when every controlled machine has the same rating, else one
    per controlled machine (case order); None stays None.
    """
    if gains is None:
        return None
    converted = []
    for value in gains:
        per_machine = system_base_gains(case, value)
        same = len(set(per_machine)) == 1
        converted.append(per_machine[0] if same else per_machine)
    return converted[0], converted[1]
