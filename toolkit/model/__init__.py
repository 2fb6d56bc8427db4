"""The closed-loop model: machines, exciter, network, the paper's controllers and parameters.

The model is assembled from component blocks (:mod:`toolkit.model.blocks`): the rotor, a machine
model (:mod:`toolkit.model.machines`), the DC1 exciter (:mod:`toolkit.model.exciters`), the
controller (:mod:`toolkit.model.controllers`) and the network (:mod:`toolkit.model.network_blocks`),
each declaring its variables with units, its equations and its initialisation. The equations are
written once (:func:`build_model`, casadi SX) and every view derives from them: simulation and
sensitivities (:mod:`toolkit.simulation`), linearisation
(:meth:`ClosedLoopModel.linearisation_view`).
"""

from toolkit.lazy import lazy_exports

__all__ = [
    "CONTROLLER_PARAMETERS",
    "CONTROLS",
    "MACHINE_MODELS",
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
    "MACHINE_MODELS": "toolkit.model.machines",
    "MODELS": "toolkit.model.machines",
    "CONTROLLER_PARAMETERS": "toolkit.model.parameters",
    "PLANT_PARAMETERS": "toolkit.model.parameters",
    "Param": "toolkit.model.parameters",
    "controller_values": "toolkit.model.parameters",
    "parameter_table": "toolkit.model.parameters",
})
