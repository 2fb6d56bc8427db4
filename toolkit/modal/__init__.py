"""Modal analysis of linearised models: eigenvalues, damping, participation, export, plots."""

from toolkit.lazy import lazy_exports

__all__ = ["ModalAnalysis", "Mode", "export_state_space", "load_state_space", "modal_analysis"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "export_state_space": "toolkit.modal.export",
    "load_state_space": "toolkit.modal.export",
    "ModalAnalysis": "toolkit.modal.modes",
    "Mode": "toolkit.modal.modes",
    "modal_analysis": "toolkit.modal.modes",
})
