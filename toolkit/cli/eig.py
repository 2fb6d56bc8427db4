"""``grac eig CASE``: modes of the linearised closed loop, with and without control."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from toolkit.cli.controller_options import (
    CertificateOption,
    choose_controller,
    control_help,
    control_name,
    controller_options,
)
from toolkit.cli.options import (
    MODEL_HELP,
    CaseArgument,
    DampingOption,
    DyrOption,
    IbrAsOption,
    JsonOption,
    MachineDefaultsOption,
    MachinesOption,
)
from toolkit.errors import InputError

#: how many dominant machines a row of the table names before "+N more"
DOMINANT_SHOWN = 4


@controller_options
def eig(
    case: CaseArgument,
    control: Annotated[str | None, typer.Option(
        "--control", help=control_help("eig")[:-1] + "; default none, with --certificate "
        "adaptive.")] = None,
    model: Annotated[str, typer.Option(
        "--model", help="Machine model: " + MODEL_HELP)] = "classical",
    damping: DampingOption = None,
    eta: Annotated[float | None, typer.Option(
        "--eta", help="adaptive: smoothing level (rad) at which g is linearised "
        "(default: epsilon).")] = None,
    c_hat: Annotated[float | None, typer.Option(
        "--c-hat", help="adaptive: frozen C_hat, pu (default: C_max).")] = None,
    controller: dict | None = None,
    certificate: CertificateOption = None,
    json_output: JsonOption = False,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="Save the s-plane plot.", metavar="FILE.png")] = None,
    export: Annotated[Path | None, typer.Option(
        "--export", help="Write A, B, C, D with names to a .npz or .mat file.",
        metavar="FILE")] = None,
    machines: MachinesOption = None,
    dyr: DyrOption = None,
    ibr_as: IbrAsOption = None,
    machine_defaults: MachineDefaultsOption = None,
    count: Annotated[int | None, typer.Option(
        "--count", min=1, help="Large systems (classical model, more than 100 machines): how "
        "many least damped electromechanical modes to report (default 20); smaller systems "
        "report every mode.")] = None,
) -> None:
    """Eigenvalues, frequencies, damping ratios and dominant machines of the linearised model.

    Up to 100 machines (and for the two-axis model) every mode; above, the classical model is
    linearised analytically and the least damped electromechanical modes are reported (every
    eigenvalue by dense QR, eigenvectors of those modes only; ``toolkit.modal.sparse``).
    The controller options (and --certificate) set the constants of the linearised control
    (--k1, --k2 on each machine's own base); the network is the intact one. Zero modes
    (|lambda| at most 1e-6 of the spectrum's largest, such as the common rotor angle) are shown
    as such, without a damping ratio. Implausible data are warned about on stderr.
    """
    from toolkit.cli.output import emit_json, print_table, print_warnings, stdout, use_file_backend
    from toolkit.importers.resolve import resolve_case
    from toolkit.linear.linearise import linearise
    from toolkit.modal.export import export_state_space
    from toolkit.network.operating_point import operating_point
    from toolkit.network.plausibility import plausibility_warnings

    if control is None:
        control = "adaptive" if certificate is not None else "none"
    control = control_name(control, "eig")
    if plot is not None and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must name a .png, .pdf or .svg file (got {plot})")
    if export is not None and export.suffix.lower() not in (".npz", ".mat"):
        raise InputError(f"--export must name a .npz or .mat file (got {export})")
    if c_hat is not None and not (math.isfinite(c_hat) and c_hat >= 0):
        raise InputError(f"--c-hat must be a finite number >= 0 pu (got {c_hat})")
    if eta is not None and not (math.isfinite(eta) and eta > 0):
        raise InputError(f"--eta must be a finite number > 0 rad (got {eta})")
    if control != "adaptive" and (c_hat is not None or eta is not None):
        raise InputError(f"--c-hat and --eta go with --control adaptive, not --control {control}")
    resolved = resolve_case(case, machines=machines, damping=damping, addfile=dyr,
                                     ibr_as=ibr_as, machine_defaults=machine_defaults)
    choice = choose_controller(controller or {}, resolved, certificate)
    from toolkit.model.parameters import controller_values

    values = controller_values(int(resolved.dynamic.sum()), **choice.parameters)
    op = operating_point(resolved)
    warnings = plausibility_warnings(op)
    print_warnings(warnings)
    linear = linearise(op, control=control, model=model, c_hat=c_hat, eta=eta,
                       **choice.parameters)
    analysis = linear.modes(count=count)
    method = "least-damped" if linear.large else "dense"
    if export is not None:
        export_state_space(linear.system, export)
    if plot is not None:
        use_file_backend()
        from toolkit.modal.compare import save_splane

        try:
            save_splane({control: analysis}, plot,
                        title=f"{resolved.name}, {model} model, {control} control")
        except OSError as error:
            raise InputError(f"cannot write {error.filename}: {error.strerror}") from None
    if json_output:
        emit_json({
            "case": resolved.name, "model": model, "control": control,
            "eta": linear.eta, "states": list(linear.system.state_labels),
            "controller": {"buses": [m.bus for m, d in zip(resolved.machines, resolved.dynamic,
                                                           strict=True) if d],
                           **{name: v.tolist() for name, v in values.items()}},
            **choice.summary(),
            "modes": [m.as_json() for m in analysis.modes], "method": method,
            "warnings": warnings,
        })
        return
    rows = [
        (f"{m.eigenvalue.real:.5g}", f"{m.eigenvalue.imag:.5g}", f"{m.freq_hz:.4g}",
         "- (zero mode)" if m.is_zero else
         "-" if m.damping_ratio != m.damping_ratio else f"{m.damping_ratio:.4f}",
         m.kind, _dominant(m.dominant))
        for m in analysis.modes
    ]
    shown = (f"; the {len(analysis.modes)} least damped electromechanical modes"
             if linear.large else "")
    print_table(
        f"{resolved.name}: {model} model, {control} control ({len(linear.system.state_labels)} "
        f"states{shown})",
        ("real 1/s", "imag rad/s", "f Hz", "ζ", "kind", "dominant buses"), rows,
    )
    zeros = sum(m.is_zero for m in analysis.modes)
    if zeros:
        from toolkit.modal.modes import ZERO_MODE_RELATIVE, zero_mode_tolerance

        stdout.print(f"{zeros} zero mode{'s' if zeros > 1 else ''}: |λ| <= "
                     f"{zero_mode_tolerance(analysis.eigenvalues):.2g} 1/s "
                     f"({ZERO_MODE_RELATIVE:g} of the largest |λ|), zero to working precision "
                     "(the common rotor angle; with D = 0 also the common speed): no damping ratio")
    if choice.certified is not None:
        overridden = (f" (options replace its {', '.join(choice.overridden)})"
                      if choice.overridden else "")
        stdout.print(f"controller from {choice.certified.source}{overridden}; intact network")
    for path in (plot, export):
        if path is not None:
            stdout.print(f"written: {path}")


def _dominant(buses: tuple[int, ...]) -> str:
    """The dominant buses of a mode, the first :data:`DOMINANT_SHOWN` and how many more."""
    shown = ",".join(str(b) for b in buses[:DOMINANT_SHOWN])
    more = len(buses) - DOMINANT_SHOWN
    return shown + (f" +{more} more" if more > 0 else "")
