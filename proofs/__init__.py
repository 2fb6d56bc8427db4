"""The symbolic proofs of the paper's results, one readable script per result.

Import package: ``proofs``.

Each module states its claims in its docstring and exposes ``OBLIGATIONS``; the explicit list
in :mod:`proofs.all` is what ``grac proofs`` runs, in that order (kept out of this file so that
``python -m proofs.NAME`` does not import the scripts twice).
"""
