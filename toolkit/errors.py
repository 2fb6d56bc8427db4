"""Exceptions that the command line turns into exit codes.

``InputError`` is a user mistake (bad case name, malformed file, impossible option): the CLI prints
its message as one sentence on stderr and exits with code 2. ``VerificationFailed`` means a check
ran and the claimed property does not hold: exit code 1.
"""


class InputError(ValueError):
    """Bad input from the user: an unknown name, a malformed file, an impossible parameter."""


class VerificationFailed(RuntimeError):
    """A verification ran to completion and the property it checks does not hold."""
