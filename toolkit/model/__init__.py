"""The closed-loop model: machines, network, the paper's controllers and their parameters.

The equations are written once (:func:`build_model`, casadi SX) and every view derives from them:
simulation and sensitivities (:mod:`toolkit.simulation`), linearisation
(:meth:`ClosedLoopModel.linearisation_view`).
"""

from toolkit.model.closed_loop import (
    QUADRATURES,
    ClosedLoop,
    ClosedLoopModel,
    build_model,
    closed_loop,
)
from toolkit.model.controllers import CONTROLS
from toolkit.model.machines import MODELS
from toolkit.model.parameters import (
    CONTROLLER_PARAMETERS,
    PLANT_PARAMETERS,
    Param,
    controller_values,
    parameter_table,
)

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
