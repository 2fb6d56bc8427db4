"""Gain design: the controller optimised over scenarios, with the certificate as a constraint.

- :mod:`toolkit.design.variables`: the decision variables, their grouping and bounds;
- :mod:`toolkit.design.scenarios`: the design scenarios and the held-out contingencies;
- :mod:`toolkit.design.constraints`: the certificate's conditions as smooth constraints;
- :mod:`toolkit.design.objectives`, :mod:`toolkit.design.gradients`: the functionals of the
  simulated runs and their adjoint gradients;
- :mod:`toolkit.design.problem`: objective and constraints over the scenarios;
- :mod:`toolkit.design.optimise`: SLSQP multi-start, results checked;
- :mod:`toolkit.design.certificate`: the design's certificate, verified by the trusted base;
- :mod:`toolkit.design.baselines`, :mod:`toolkit.design.evaluate`: the controllers compared and
  the honest evaluation in the applied loop;
- :mod:`toolkit.design.stabiliser`: the tuned speed-feedback stabiliser and the loops' modes;
- :mod:`toolkit.design.pareto`: effort against clearing time;
- :mod:`toolkit.design.schema`: the design file;
- :mod:`toolkit.design.design`: all of it in order (``grac design``).
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "DesignOptions",
    "DesignProblem",
    "DesignResult",
    "DesignFile",
    "certify_design",
    "design",
    "pareto_sweep",
    "pareto_figure",
    "read_design",
    "tune_stabiliser",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "DesignOptions": "toolkit.design.problem",
    "DesignProblem": "toolkit.design.problem",
    "DesignResult": "toolkit.design.design",
    "DesignFile": "toolkit.design.schema",
    "certify_design": "toolkit.design.certificate",
    "design": "toolkit.design.design",
    "pareto_sweep": "toolkit.design.pareto",
    "pareto_figure": "toolkit.design.pareto",
    "read_design": "toolkit.design.schema",
    "tune_stabiliser": "toolkit.design.stabiliser",
})
