"""The controller options of ``grac simulate``, ``grac sensitivity`` and ``grac eig``.

One option per declared controller parameter (:data:`toolkit.model.parameters
.CONTROLLER_PARAMETERS`), generated from the declaration: ``--k1``, ``--k2``, ``--epsilon``,
``--beta``, ``--c-max``, ``--c-hat0``, ``--dp-hat0``, ``--pm-min``, ``--pm-max-ratio`` and
``--k-stab``, each one value for every controlled machine or a comma-separated list of one value
per controlled machine (case order), with the declared unit and default in its help. A command
takes them by declaring a parameter ``controller`` and the decorator :func:`controller_options`,
which puts the options in its place and passes the values given (text, by parameter name).

``--certificate CERT.json`` (a certificate or a robust certificate) sets every constant the
certificate fixes (k1, k2, epsilon, beta, C_max, C_hat and dP_hat at the start, per machine);
an explicit option takes precedence over the certificate's value, and the run then says that it
is not the certified one. The library side is :mod:`toolkit.certificates.controller`.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from toolkit.errors import InputError
from toolkit.model.parameters import CONTROLLER_PARAMETERS, Param

if TYPE_CHECKING:
    from toolkit.cases.case import Case
    from toolkit.certificates.controller import CertifiedController

__all__ = ["CertificateOption", "ControllerChoice", "choose_controller", "controller_options",
           "option_name", "parse_values"]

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


def _help(param: Param) -> str:
    certified = "; with --certificate the certificate's" if param.name in _CERTIFIED else ""
    unit = "dimensionless" if param.unit == "1" else param.unit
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
        """JSON: the certificate file and the overridden parameters."""
        return {"certificate": None if self.certified is None else self.certified.source,
                "overridden": list(self.overridden)}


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
    if certificate is None:
        return ControllerChoice(explicit, None, ())
    from toolkit.certificates.controller import load_certified_controller

    certified = load_certified_controller(certificate)
    certified.check_case(case)
    merged, overridden = certified.with_overrides(explicit)
    return ControllerChoice(merged, certified, overridden)
