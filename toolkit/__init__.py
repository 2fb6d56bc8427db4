"""grac: control design and verification for the robust adaptive controller of Jiang et al. (1994).

The import package is ``toolkit``; the distribution and the command line are ``grac``.
"""

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    # ``__version__`` is read from the installed metadata on first use (importlib.metadata costs
    # more than ``grac --help`` may)
    if name != "__version__":
        raise AttributeError(f"module 'toolkit' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("grac")
    except PackageNotFoundError:  # running from a source tree that was not installed
        value = "0.0.0+unknown"
    globals()["__version__"] = value
    return value
