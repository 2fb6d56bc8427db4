"""Export a named state-space model for control design: ``.npz`` and MATLAB ``.mat``.

Both files hold ``A``, ``B``, ``C``, ``D`` and the state, input and output names; the ``.mat``
file stores the names as cell arrays (``states``, ``inputs``, ``outputs``).
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import scipy.io

from toolkit.atomic import atomic_writes
from toolkit.errors import InputError


def export_state_space(system: control.StateSpace, path: str | Path) -> Path:
    """Write a python-control state-space system with its signal names to ``.npz`` or ``.mat``.

    Parameters
    ----------
    system : control.StateSpace
        The linear model (continuous time, SI units of its signals).
    path : path
        Target file; its suffix (``.npz`` or ``.mat``) picks the format.
    """
    path = Path(path)
    data = {
        "A": np.asarray(system.A),
        "B": np.asarray(system.B),
        "C": np.asarray(system.C),
        "D": np.asarray(system.D),
    }
    names = {
        "states": list(system.state_labels),
        "inputs": list(system.input_labels),
        "outputs": list(system.output_labels),
    }
    suffix = path.suffix.lower()
    if suffix not in (".npz", ".mat"):
        raise InputError(f"cannot export to {path.name}: use a .npz or .mat file")
    # atomically, through an open handle: the temporary file's name ends in .tmp, which
    # np.savez and savemat would otherwise extend with their own suffix
    with atomic_writes([path]) as (temporary,), temporary.open("wb") as handle:
        if suffix == ".npz":
            np.savez(handle, **data, **{k: np.array(v, dtype=str) for k, v in names.items()})
        else:
            cells = {k: np.array(v, dtype=object) for k, v in names.items()}
            scipy.io.savemat(handle, {**data, **cells})
    return path


def load_state_space(path: str | Path) -> control.StateSpace:
    """Read back a file written by :func:`export_state_space`."""
    path = Path(path)
    if path.suffix.lower() == ".npz":
        with np.load(path) as data:
            arrays = {k: data[k] for k in ("A", "B", "C", "D")}
            names = {k: [str(s) for s in data[k]] for k in ("states", "inputs", "outputs")}
    else:
        data = scipy.io.loadmat(path)
        arrays = {k: np.asarray(data[k], dtype=float) for k in ("A", "B", "C", "D")}
        names = {
            k: [str(np.squeeze(s)) for s in np.ravel(data[k])]
            for k in ("states", "inputs", "outputs")
        }
    return control.ss(
        arrays["A"], arrays["B"], arrays["C"], arrays["D"],
        states=names["states"], inputs=names["inputs"], outputs=names["outputs"],
    )
