"""``grac bounds``: placeholder until the bounds issue lands."""


def bounds() -> None:
    """Interconnection bounds C_i."""
