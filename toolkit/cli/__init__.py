"""The ``grac`` command line: a thin typer layer over the Python API."""
