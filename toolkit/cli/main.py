"""Entry point of the ``grac`` command: assembles the sub-commands and maps errors to exit codes.

Exit codes: 0 success, 1 a verification that ran and failed, 2 bad input (one sentence on stderr).

Every command module declares its options with typer and the standard library alone and imports
the library it drives (numpy, pandapower, scipy, cvxpy, casadi, sympy, matplotlib) inside the
command, so that ``grac --help`` costs little more than importing typer, and each command pays
only for what it uses (``benchmarks/cli.py`` measures it; ``tests/test_cli_imports.py`` keeps it).
"""

from __future__ import annotations

import sys

import typer

from toolkit.cli import bounds as bounds_command
from toolkit.cli import cases as cases_command
from toolkit.cli import cct as cct_command
from toolkit.cli import certify as certify_command
from toolkit.cli import design as design_command
from toolkit.cli import eig as eig_command
from toolkit.cli import gains as gains_command
from toolkit.cli import machines_template as machines_template_command
from toolkit.cli import network as network_command
from toolkit.cli import proofs as proofs_command
from toolkit.cli import simulate as simulate_command
from toolkit.cli import sweep as sweep_command
from toolkit.errors import InputError, VerificationFailed

app = typer.Typer(
    name="grac",
    help="Verify, design and simulate the robust adaptive power-system controller of Jiang et al.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain help: typer's rich help formatting alone imports more than the whole CLI does
    rich_markup_mode=None,
)
app.command("cases")(cases_command.cases)
app.command("network")(network_command.network)
app.command("machines-template")(machines_template_command.machines_template)
app.command("proofs")(proofs_command.proofs)
app.command("bounds")(bounds_command.bounds)
app.command("gains")(gains_command.gains)
app.command("simulate")(simulate_command.simulate)
app.command("sensitivity")(simulate_command.sensitivity)
app.command("eig")(eig_command.eig)
app.command("certify")(certify_command.certify)
app.command("verify")(certify_command.verify)
app.command("sweep")(sweep_command.sweep)
app.command("cct")(cct_command.cct)
app.command("design")(design_command.design)


def run() -> None:
    """Run the CLI; user mistakes exit with code 2 and one sentence on stderr, never a traceback."""
    try:
        # without standalone mode click returns the code of a typer.Exit instead of raising it
        code = app(standalone_mode=False)
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(2)
    except VerificationFailed as error:
        print(f"verification failed: {error}", file=sys.stderr)
        sys.exit(1)
    except typer.Exit as exit_:
        sys.exit(exit_.exit_code)
    except typer.Abort:
        sys.exit(1)
    except Exception as error:  # click usage errors carry their own exit code
        code = getattr(error, "exit_code", None)
        show = getattr(error, "show", None)
        if code is not None and show is not None:
            show()
            sys.exit(code)
        raise
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    run()
