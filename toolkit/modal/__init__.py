"""Modal analysis of linearised models: eigenvalues, damping, participation, export, plots."""

from toolkit.modal.export import export_state_space, load_state_space
from toolkit.modal.modes import ModalAnalysis, Mode, modal_analysis

__all__ = ["ModalAnalysis", "Mode", "export_state_space", "load_state_space", "modal_analysis"]
