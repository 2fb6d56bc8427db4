"""Symbolic machinery for verifying the Lyapunov derivation of Jiang et al. (1994).

Modules, one purpose each:

- :mod:`toolkit.symbolic.obligation`: the data types of a proof obligation and its result.
- :mod:`toolkit.symbolic.certificates`: exact checkers (identities, sums of nonnegative terms,
  case splits, positive definiteness by leading minors).
- :mod:`toolkit.symbolic.error_system`: the per-machine closed-loop error system, derived from
  the swing equation and the control law.
- :mod:`toolkit.symbolic.bounds`: the exact supremum of the interconnection term ``|f_i|``.
- :mod:`toolkit.symbolic.damping`: the exact gain condition under unknown damping.
- :mod:`toolkit.symbolic.report`: rendering of results as Markdown, table rows and JSON.
- :mod:`toolkit.symbolic.runner`: running a list of obligations with timing.
"""
