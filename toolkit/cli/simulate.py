"""``grac simulate`` and ``grac sensitivity``: placeholder until the simulation issue lands."""


def simulate() -> None:
    """Simulate a case through a disturbance."""


def sensitivity() -> None:
    """Sensitivities of trajectory metrics."""
