"""Typer options shared by the commands that take a case."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

CaseArgument = Annotated[
    str,
    typer.Argument(
        help="A built-in case (see `grac cases`), pandapower:NAME (a pandapower.networks case "
        "with generic machine data), a MATPOWER .m/.mat file (with --machines) or a case ANDES "
        "reads (.xlsx, .json, .raw with --dyr).",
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
JsonOption = Annotated[bool, typer.Option("--json", help="Print JSON on stdout.")]

# -- the certificate options, shared by `grac certify` and `grac sweep` ----------------------
GainsOption = Annotated[str | None, typer.Option(
    "--gains", help="k1,k2 for every machine (pu/rad, pu s/rad, system base).",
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
