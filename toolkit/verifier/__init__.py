"""The trusted base: everything ``grac verify`` needs to re-check a certificate, and nothing more.

A certificate is worth what its checker is independent of. This package re-derives every claim
of a certificate from the numbers in the file with its own exact-rational formulas; it imports
the Python standard library and pydantic (for the schema) and nothing of the code that produced
the certificate: no numpy, scipy, sympy, cvxpy, clarabel, casadi, pandapower, matplotlib or
pandas, and no ``toolkit.certificates``, ``toolkit.bounds``, ``toolkit.gains``, ``toolkit.model``
or ``toolkit.symbolic``. Dependencies run one way: ``certify`` uses this package to check its own
output (:func:`toolkit.verifier.core.finalise`), never the reverse. A test enforces both.

Modules (read in this order; each is small enough to review in one sitting):

- :mod:`~toolkit.verifier.numbers` -- exact numbers in files, parsed without evaluation;
- :mod:`~toolkit.verifier.schema` -- the file format (strict pydantic model);
- :mod:`~toolkit.verifier.reading` -- bounded, strict reading of a file;
- :mod:`~toolkit.verifier.exact` -- exact definiteness, square roots, pi, cosine and sine;
- :mod:`~toolkit.verifier.formulas` -- P_i, Q'_i, the closed-form bound, reference powers,
  the transient bounds;
- :mod:`~toolkit.verifier.window` -- the regional bound by the window partition;
- :mod:`~toolkit.verifier.sprocedure` -- the regional bound's S-procedure matrix (SDP evidence);
- :mod:`~toolkit.verifier.claims` -- the assumptions and proof obligations a certificate states;
- :mod:`~toolkit.verifier.conditions` -- every condition of a certificate;
- :mod:`~toolkit.verifier.core` -- ``verify`` and ``finalise``;
- :mod:`~toolkit.verifier.robust` -- a robust certificate: every member verified, the members
  one study of one controller, the summary over them.
"""

__all__: list[str] = []
