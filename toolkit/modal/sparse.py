"""The least damped electromechanical modes of a large system, from its structured state matrix.

For N in the hundreds to thousands the dense eigen-analysis of :func:`toolkit.modal.modes.
modal_analysis` (all n = L N modes with left and right eigenvectors, O(n^3) with the large constant
of the eigenvector back-transformations and 2 n dense vectors) is replaced by one of two methods,
both working on :class:`toolkit.linear.structured.StructuredStateMatrix` (``A = S + P C Q^T``).

``method="spectrum"`` (the default). Every eigenvalue of A by the dense Hessenberg QR algorithm
without eigenvectors (LAPACK ``geev`` with no vectors, about ``10 n^3`` flops; no coverage
argument is needed since the whole spectrum is known), the band's modes sorted by damping ratio,
then the right and left eigenvectors of only the wanted modes by inverse iteration at a shift next
to each eigenvalue, through the network-coupled structure (:class:`~toolkit.linear.structured.
ShiftFactor`: one LU of an N x N complex matrix serves both ``A - sigma I`` and its transpose, so
``O(N^3 / 3)`` per mode and ``O(N^2)`` per iteration). Complexity ``O(10 (L N)^3 + m (8/3) N^3)``
with m the modes tried (``count`` plus any non-electromechanical band modes less damped than the
last returned one). Measured on ne39x100 (N = 1000, n = 2000, ``OPENBLAS_NUM_THREADS=1``), open
loop, 20 modes: 5.8 s (3.7 s for the eigenvalues, about 2 s for the inverse iterations), against
73 to 103 s for the sweep (``benchmarks/scale.py``, step ``modes``; ``docs/modes.md``).

The eigenvalues are not taken from a second-order (``M s^2 + D s + K``) reduction: the replicated
and imported cases have machine damping not proportional to inertia (M/D = 4.9 to 100 s on ne39
alone) and a non-symmetric synchronising-power matrix K (transfer conductances), so neither the
symmetric-definite reduction nor an N x N eigenproblem applies, and the 2N (3N with the
``linear``/``adaptive`` controller's ``dP_hat`` state) first-order form is what is reduced.

``method="sweep"``: the method of production small-signal tools (multiple shifts along the
imaginary axis, Martins' DPSE / PacDyn): ARPACK (``scipy.sparse.linalg.eigs``) in shift-invert
mode at shifts ``sigma_k = j omega_k`` sweeping the electromechanical band (0.1 to 3 Hz), each
returning the ``per_shift`` eigenvalues nearest to its shift. The operator ``(A - sigma I)^{-1}``
is applied through the network-coupled structure (one O(N^3 / 3) LU of an N x N matrix per shift,
O(N^2) per product), never forming A. It pays when the band holds few modes; in the replicated
cases nearly every mode is a lightly damped swing mode in a thin strip along the imaginary axis,
the sweep then computes almost all of them, and the spectrum method is several times faster.

Completeness of the sweep. The ``per_shift`` eigenvalues nearest to ``sigma_k`` are all the
eigenvalues in the disk of radius ``r_k`` (the distance of the farthest of them) about
``sigma_k``. With ``zeta*`` the damping ratio of the ``count``-th least damped mode found, the
sweep adds shifts until the union of the disks covers, at every frequency of the band, the segment
of the s-plane from ``Re s = -zeta* |s|`` to ``Re s = reach`` (``reach`` > 0 is reported): every
mode of the band that is less damped than ``zeta*`` and whose real part is below ``reach`` is then
found. Sweep complexity: with ``S`` shifts (about 2 N / per_shift for N machines in the band),
O(S N^3 / 3) for the factorisations plus O(S m N^2) for the ``m`` Arnoldi products per shift, and
O(count N^3) for the left eigenvectors (inverse iteration, one factorisation each).

Both methods check each returned mode's right and left eigenvectors:
``||A v - lambda v|| <= tol (||A||_1 + |lambda|) ||v||`` and the same for ``A^T w``; a failed
check raises.

Examples
--------
>>> from toolkit.cases import load_case
>>> from toolkit.linear.structured import structured_state_matrix
>>> from toolkit.network import operating_point
>>> system = structured_state_matrix(operating_point(load_case("ne39")))
>>> result = least_damped_modes(system, count=3)
>>> len(result.modes), result.complete, result.method
(3, True, 'spectrum')
>>> sweep = least_damped_modes(system, count=3, method="sweep", per_shift=8)
>>> len(sweep.modes), sweep.complete
(3, True)
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from toolkit.linear.structured import StructuredStateMatrix
from toolkit.modal.modes import (
    ELECTROMECHANICAL_HZ,
    ModalAnalysis,
    Mode,
    mode_from_eigenpair,
    zero_mode_tolerance,
)

__all__ = ["SparseModes", "least_damped_modes"]

#: relative residual every returned eigenpair must meet (scaled by ||A||_1 + |lambda|)
RESIDUAL_TOL = 1e-9
#: frequency grid points per rad/s on which the coverage of the band is checked
GRID_PER_RAD_S = 400
#: first-pass step between shifts, in disk radii
STEP = 1.6
#: METHODS of :func:`least_damped_modes`
METHODS = ("spectrum", "sweep")
#: relative offsets of the inverse-iteration shift from the eigenvalue, tried in turn
INVERSE_OFFSETS = (1e-12, 1e-9, 1e-6)
#: inverse iterations per shift (each one LU solve with A - sigma I and one with its transpose)
INVERSE_STEPS = 3
#: spectrum method: band modes (beyond ``count``) that may be found not electromechanical before
#: the search gives up (``complete`` False), so that a band full of controller modes costs at
#: most this many factorisations
MAX_SKIPPED = 100


@dataclass(frozen=True)
class SparseModes:
    """The least damped electromechanical modes of a large system.

    Attributes
    ----------
    modes : tuple of Mode
        The ``count`` least damped electromechanical modes, least damped first (with left and
        right eigenvectors and participation factors as in :class:`~toolkit.modal.modes.Mode`).
    eigenvalues : numpy.ndarray of complex
        Every eigenvalue the sweep found (imag >= 0 members of pairs, and real ones), 1/s.
    zeta_max : float
        Damping ratio of the last returned mode (``zeta*``).
    reach : float
        Every band mode with damping ratio <= ``zeta_max`` and real part <= ``reach`` (1/s) was
        found (module docstring; ``inf`` for the spectrum method, which finds every mode).
    complete : bool
        Whether the coverage check held (False when ``max_shifts`` ran out first; always True
        for the spectrum method).
    shifts : numpy.ndarray of complex
        The shifts used, 1/s (the sweep's shifts, or the spectrum method's inverse-iteration
        shifts).
    residual : float
        Largest relative residual of the returned right and left eigenvectors.
    seconds : float
        Wall time, s.
    state_names : tuple of str
        Names of the states indexing the eigenvectors.
    method : str
        ``spectrum`` or ``sweep``.
    """

    modes: tuple[Mode, ...]
    eigenvalues: np.ndarray
    zeta_max: float
    reach: float
    complete: bool
    shifts: np.ndarray
    residual: float
    seconds: float
    state_names: tuple[str, ...]
    method: str = "sweep"

    def analysis(self) -> ModalAnalysis:
        """The modes as a :class:`~toolkit.modal.modes.ModalAnalysis` (ascending frequency;
        ``eigenvalues`` holds the found eigenvalues and their conjugates: every eigenvalue of A
        for the spectrum method)."""
        modes = tuple(sorted(self.modes, key=lambda m: m.freq_hz))
        values = np.concatenate([self.eigenvalues,
                                 np.conj(self.eigenvalues[self.eigenvalues.imag > 0])])
        return ModalAnalysis(modes=modes, state_names=self.state_names, eigenvalues=values)


def _sweep_shift(system: StructuredStateMatrix, sigma: complex, k: int, norm: float,
                 tol: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """(eigenvalues, right eigenvectors, radius) of the k eigenvalues nearest ``sigma``."""
    from scipy.sparse.linalg import LinearOperator, eigs

    n = system.n_states
    solver = system.shift_invert(sigma)
    A = LinearOperator((n, n), matvec=system.matvec, dtype=complex)
    inverse = LinearOperator((n, n), matvec=solver.solve, dtype=complex)
    k = min(k, n - 2)
    start = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    values, vectors = eigs(A, k=k, sigma=sigma, OPinv=inverse, which="LM", v0=start,
                           ncv=min(n, k + max(20, k // 2)), tol=1e-13)
    residual = np.linalg.norm(system.matvec(vectors) - vectors * values, axis=0) / (
        (norm + np.abs(values)) * np.linalg.norm(vectors, axis=0))
    good = residual <= tol
    radius = float(np.max(np.abs(values - sigma)))
    return values[good], vectors[:, good], radius


def _left_vector(system: StructuredStateMatrix, transposed: StructuredStateMatrix,
                 value: complex, right: np.ndarray, norm: float) -> tuple[np.ndarray, float]:
    """w with ``A^T w = lambda w`` by inverse iteration at a shift next to lambda."""
    shift = value + 1e-9 * max(1.0, abs(value)) * (1 + 1j)
    solver = transposed.shift_invert(shift)
    w = np.conj(right)
    for _ in range(3):
        w = solver.solve(w)
        w /= np.linalg.norm(w)
    residual = float(np.linalg.norm(transposed.matvec(w) - value * w) / (norm + abs(value)))
    return w, residual


def _coverage_depth(grid: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Half-width (1/s) of the union of disks about j*centres along Re s at each grid frequency."""
    gap = grid[:, None] - centres[None, :]
    chord = np.sqrt(np.clip(radii[None, :] ** 2 - gap**2, 0.0, None))
    return chord.max(axis=1) if centres.size else np.zeros(grid.size)


def _relative_residual(system: StructuredStateMatrix, value: complex, vector: np.ndarray,
                       norm: float) -> float:
    return float(np.linalg.norm(system.matvec(vector) - value * vector)
                 / ((norm + abs(value)) * np.linalg.norm(vector)))


def _inverse_iteration(system: StructuredStateMatrix, transposed: StructuredStateMatrix,
                       value: complex, norm: float, tol: float, rng: np.random.Generator,
                       ) -> tuple[np.ndarray, np.ndarray, float, complex]:
    """(right, left, worst relative residual, shift) of the eigenvalue ``value`` of A.

    Inverse iteration at ``sigma = value (1 + offset)``: ``value`` is an eigenvalue of a matrix
    within rounding of A (backward-stable QR), so ``sigma`` is a far better shift than any other
    eigenvalue and each step multiplies the other components by ``|lambda - sigma| / |lambda' -
    sigma|``. Larger offsets are tried only if a factor is exactly singular or the residual fails.
    """
    n = system.n_states
    scale = max(1.0, abs(value))
    best: tuple[np.ndarray, np.ndarray, float, complex] | None = None
    for offset in INVERSE_OFFSETS:
        sigma = value + offset * scale * (1 + 1j) / np.sqrt(2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a (nearly) singular W is what inverse iteration wants
            factor = system.factor(sigma)
            right = rng.standard_normal(n) + 1j * rng.standard_normal(n)
            left = rng.standard_normal(n) + 1j * rng.standard_normal(n)
            for _ in range(INVERSE_STEPS):
                right = factor.solve(right)
                right /= np.linalg.norm(right)
                left = factor.solve(left, transpose=True)
                left /= np.linalg.norm(left)
        if not (np.all(np.isfinite(right)) and np.all(np.isfinite(left))):
            continue
        residual = max(_relative_residual(system, value, right, norm),
                       _relative_residual(transposed, value, left, norm))
        if best is None or residual < best[2]:
            best = (right, left, residual, sigma)
        if residual <= tol:
            break
    if best is None:
        raise RuntimeError(f"inverse iteration at {value:.6g} 1/s broke down (singular shifts)")
    return best


def _spectrum_least_damped(system: StructuredStateMatrix, count: int,
                           band_hz: tuple[float, float], tol: float, seed: int,
                           require_count: bool) -> SparseModes:
    """The spectrum method (module docstring)."""
    import scipy.linalg

    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    norm = system.norm_1()
    lo, hi = 2 * np.pi * band_hz[0], 2 * np.pi * band_hz[1]
    every = scipy.linalg.eigvals(system.dense(), overwrite_a=True, check_finite=False)
    if not np.all(np.isfinite(every)):
        raise RuntimeError("the eigenvalues of the state matrix are not finite")
    # A is real: pairs are exact conjugates and real eigenvalues have imag == 0
    values = every[every.imag >= 0]
    zeta = -values.real / np.maximum(np.abs(values), 1e-300)
    in_band = (values.imag >= lo) & (values.imag <= hi)
    candidates = np.flatnonzero(in_band)[np.argsort(zeta[in_band], kind="stable")]
    if candidates.size < count and require_count:
        raise RuntimeError(f"the state matrix has {candidates.size} modes in the band "
                           f"{band_hz[0]:g} to {band_hz[1]:g} Hz, fewer than {count}")
    transposed = system.transpose()
    mechanical = system.mechanical
    speed_index = {system.state_machine[k]: k for k, name in enumerate(system.state_names)
                   if name.startswith("omega_")}
    zero_tolerance = zero_mode_tolerance(every)
    modes: list[Mode] = []
    shifts: list[complex] = []
    worst = 0.0
    complete = True
    for tried, i in enumerate(candidates):
        if tried - len(modes) >= MAX_SKIPPED:
            complete = False
            break
        value = complex(values[i])
        right, left, residual, sigma = _inverse_iteration(system, transposed, value, norm, tol,
                                                          rng)
        shifts.append(sigma)
        if residual > tol:
            raise RuntimeError(f"the eigenpair at {value:.6g} 1/s fails its residual check "
                               f"({residual:.1e} > {tol:.0e})")
        worst = max(worst, residual)
        mode = mode_from_eigenpair(value, right, left, system.state_machine, mechanical,
                                   speed_index, zero_tolerance)
        if mode.kind in ("inter-area", "local"):
            modes.append(mode)
            if len(modes) == count:
                break
    if len(modes) < count and require_count:
        raise RuntimeError(f"fewer than {count} electromechanical modes in the band")
    return SparseModes(
        modes=tuple(modes), eigenvalues=values,
        zeta_max=float(modes[-1].damping_ratio) if modes else float("nan"),
        reach=float("inf"), complete=complete, shifts=np.array(shifts), residual=worst,
        seconds=time.perf_counter() - started, state_names=system.state_names,
        method="spectrum",
    )


def least_damped_modes(
    system: StructuredStateMatrix,
    count: int = 20,
    band_hz: tuple[float, float] = ELECTROMECHANICAL_HZ,
    per_shift: int = 60,
    max_shifts: int = 400,
    tol: float = RESIDUAL_TOL,
    seed: int = 0,
    method: str = "spectrum",
    require_count: bool = True,
) -> SparseModes:
    """The ``count`` least damped electromechanical modes (module docstring for the methods).

    Parameters
    ----------
    system : StructuredStateMatrix
        The state matrix (:func:`toolkit.linear.structured.structured_state_matrix`).
    count : int
        How many modes.
    band_hz : (float, float)
        The frequency band swept, Hz (the electromechanical band by default).
    per_shift : int
        Sweep: eigenvalues sought per shift (ARPACK's ``k``; ``ncv = 2 k + 1``).
    max_shifts : int
        Sweep: most shifts before giving up on the coverage (``complete`` is then False).
    tol : float
        Relative residual every returned eigenpair must meet.
    seed : int
        Seed of the start vectors (results do not depend on it beyond rounding).
    method : str
        ``spectrum`` (every eigenvalue, then inverse iteration; the default) or ``sweep``
        (ARPACK shift-invert along the imaginary axis).
    require_count : bool
        Spectrum method: raise when fewer than ``count`` electromechanical modes exist (else
        return those there are). The sweep always raises.

    Returns
    -------
    SparseModes
        ``complete`` is False for the spectrum method only if more than :data:`MAX_SKIPPED`
        band modes less damped than the last returned one were not electromechanical.

    Raises
    ------
    RuntimeError
        If a returned eigenvector fails its residual check, or fewer than ``count``
        electromechanical modes exist in the band.
    ValueError
        For an unknown method.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    if method == "spectrum":
        return _spectrum_least_damped(system, count, band_hz, tol, seed, require_count)
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    norm = system.norm_1()
    lo, hi = 2 * np.pi * band_hz[0], 2 * np.pi * band_hz[1]
    grid = np.linspace(lo, hi, max(64, int((hi - lo) * GRID_PER_RAD_S)))
    found_values: list[np.ndarray] = []
    found_vectors: list[np.ndarray] = []
    centres: list[float] = []
    radii: list[float] = []

    def run(omega: float) -> float:
        values, vectors, radius = _sweep_shift(system, 1j * omega, per_shift, norm, tol, rng)
        found_values.append(values)
        found_vectors.append(vectors)
        centres.append(omega)
        radii.append(radius)
        return radius

    # first pass: consecutive disks overlapping by a fifth of their diameter (chords at the
    # junctions 0.6 r deep); the coverage check below fills what is left
    omega = lo
    while omega <= hi and len(centres) < max_shifts:
        omega += STEP * run(omega)
    complete = False
    zeta_max = reach = float("nan")
    while True:
        values = np.concatenate(found_values)
        vectors = np.concatenate(found_vectors, axis=1)
        keep = values.imag >= -1e-9 * np.maximum(1.0, np.abs(values))
        values, vectors = values[keep], vectors[:, keep]
        order = np.argsort(-values.imag, kind="stable")
        unique: list[int] = []
        for i in order:  # the same eigenvalue from overlapping disks: keep it once
            if not any(abs(values[i] - values[j]) <= 1e-7 * max(1.0, abs(values[i]))
                       for j in unique[-64:]):
                unique.append(int(i))
        values, vectors = values[unique], vectors[:, unique]
        in_band = (values.imag >= lo) & (values.imag <= hi)
        zeta = -values.real / np.abs(values)
        candidates = np.flatnonzero(in_band)[np.argsort(zeta[in_band], kind="stable")]
        if candidates.size < count:
            raise RuntimeError(f"the sweep found {candidates.size} modes in the band "
                               f"{band_hz[0]:g} to {band_hz[1]:g} Hz, fewer than {count}")
        zeta_max = float(zeta[candidates[count - 1]])
        depth = _coverage_depth(grid, np.array(centres), np.array(radii))
        wedge = zeta_max * grid / np.sqrt(max(1e-300, 1 - zeta_max**2))
        short = depth <= wedge
        reach = float(depth.min())
        if not short.any():
            complete = True
            break
        if len(centres) >= max_shifts:
            break
        run(float(grid[np.flatnonzero(short)[0]]))
    # left eigenvectors and classification, least damped first, until count are electromechanical
    transposed = system.transpose()
    mechanical = system.mechanical
    speed_index = {system.state_machine[k]: k for k, name in enumerate(system.state_names)
                   if name.startswith("omega_")}
    zero_tolerance = zero_mode_tolerance(values)
    modes: list[Mode] = []
    worst = 0.0
    for i in candidates:
        right = vectors[:, i]
        left, left_residual = _left_vector(system, transposed, complex(values[i]), right, norm)
        right_residual = float(np.linalg.norm(system.matvec(right) - values[i] * right)
                               / ((norm + abs(values[i])) * np.linalg.norm(right)))
        if max(left_residual, right_residual) > tol:
            raise RuntimeError(f"the eigenpair at {values[i]:.6g} 1/s fails its residual check "
                               f"({max(left_residual, right_residual):.1e} > {tol:.0e})")
        worst = max(worst, left_residual, right_residual)
        mode = mode_from_eigenpair(complex(values[i]), right, left, system.state_machine,
                                   mechanical, speed_index, zero_tolerance)
        if mode.kind in ("inter-area", "local"):
            modes.append(mode)
            if len(modes) == count:
                break
    if len(modes) < count:
        raise RuntimeError(f"fewer than {count} electromechanical modes in the band")
    zeta_max = modes[-1].damping_ratio
    if zeta_max > float(zeta[candidates[count - 1]]):
        # modes skipped as not electromechanical: the coverage must reach the larger zeta*
        wedge = zeta_max * grid / np.sqrt(max(1e-300, 1 - zeta_max**2))
        complete = complete and bool(np.all(depth > wedge))
    return SparseModes(
        modes=tuple(modes), eigenvalues=values, zeta_max=float(zeta_max), reach=reach,
        complete=complete, shifts=1j * np.array(centres), residual=worst,
        seconds=time.perf_counter() - started, state_names=system.state_names, method="sweep",
    )
