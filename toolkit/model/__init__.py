"""The closed-loop model: machines, network, the paper's controllers and their parameters.

The equations are written once (:func:`build_model`, casadi SX) and every view derives from them:
simulation and sensitivities (:mod:`toolkit.simulation`), linearisation
(:meth:`ClosedLoopModel.linearisation_view`).
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "CONTROLLER_PARAMETERS",
    "CONTROLS",
    "MODELS",
    "PLANT_PARAMETERS",
    "QUADRATURES",
    "ClosedLoop",
    "ClosedLoopModel",
    "Param",
    "build_model",
    "closed_loop",
    "controller_values",
    "parameter_table",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "QUADRATURES": "toolkit.model.closed_loop",
    "ClosedLoop": "toolkit.model.closed_loop",
    "ClosedLoopModel": "toolkit.model.closed_loop",
    "build_model": "toolkit.model.closed_loop",
    "closed_loop": "toolkit.model.closed_loop",
    "CONTROLS": "toolkit.model.controllers",
    "MODELS": "toolkit.model.machines",
    "CONTROLLER_PARAMETERS": "toolkit.model.parameters",
    "PLANT_PARAMETERS": "toolkit.model.parameters",
    "Param": "toolkit.model.parameters",
    "controller_values": "toolkit.model.parameters",
    "parameter_table": "toolkit.model.parameters",
})
