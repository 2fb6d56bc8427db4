"""Certified critical clearing times: fault-on enclosures, certified regions, energy baseline.

Modules: :mod:`~toolkit.certified_clearing.enclosure` (the validated fault-on tube),
:mod:`~toolkit.certified_clearing.adaptive` (the adaptive loop's region),
:mod:`~toolkit.certified_clearing.energy` (the closest-UEP transient energy function) and
:mod:`~toolkit.certified_clearing.cct` (both, side by side with the simulated CCT).
"""
