"""grac: control design and verification for the robust adaptive controller of Jiang et al. (1994).

The import package is ``toolkit``; the distribution and the command line are ``grac``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("grac")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
