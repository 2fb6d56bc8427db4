"""``grac gains``: placeholder until the gain-region issue lands."""


def gains() -> None:
    """Admissible gain regions."""
