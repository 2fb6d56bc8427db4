"""The regional bound's S-procedure certificate, rebuilt exactly from a certificate's numbers.

Standard library only. For the angle region ``|delta_ij - delta_ij^r| <= Theta`` and the EMF box,
the electrical power of node ``i`` is a real quadratic form ``x^T Q_i x`` of the coordinates
``x`` of the rotated phasors ``u_k = E_k e^{j(delta_k - delta_k^r)} = a_k + j b_k``, and the region
lies inside ``{x : x^T A_k x <= c_k for every k}``. Multipliers ``lambda_k >= 0`` with
``S = sum_k lambda_k A_k - Q_i`` positive definite prove ``max P_ei <= sum_k lambda_k c_k``
(``x^T Q_i x <= x^T Q_i x + x^T S x = sum_k lambda_k x^T A_k x <= sum_k lambda_k c_k``); with
``-Q_i`` they prove the lower side.

Coordinates (the order the multipliers refer to): with a fixed node (infinite bus) ``x[0] = t``,
``t^2 = 1``, and a fixed node's phasor is ``u_k = E_k t``; then ``(a_k, b_k)`` of every free node
in node order. Without a fixed node the first free node's phasor is taken real (its ``b``
dropped): every quantity depends on angle differences only.

Constraints, in this order (``w = u_i conj(u_j)``, pairs ``i < j`` not both fixed):

1. with a fixed node: ``t^2 <= 1`` and ``-t^2 <= -1``;
2. each free node ``k``: ``|u_k|^2 <= E_kmax^2`` and ``-|u_k|^2 <= -E_kmin^2``;
3. each pair: ``-Re w <= -c_lo m``, ``Re w <= E_imax E_jmax``, ``Im w <= s_hi E_imax E_jmax``,
   ``-Im w <= s_hi E_imax E_jmax``, where ``c_lo <= cos Theta`` is a rational lower bound,
   ``m = E_imin E_jmin`` if ``c_lo >= 0`` else ``E_imax E_jmax``, and ``s_hi >= sin Theta``
   for ``Theta <= 90`` degrees, ``s_hi = 1`` above;
4. for ``Theta <= 90`` degrees and a pair with a varying EMF, the angle cone
   ``+-c Im w - s Re w <= 2 e E_imax E_jmax`` (``c, s`` the rational cosine and sine of Theta
   within ``e``: the right-hand side covers their error).

Each rational constraint is implied by the true one, so the set it describes contains the region
(an outer approximation): the certified bound holds for the true region. The objective uses
rational cosines and sines of the reference angle differences; its error on the box,
``sum_j 2 (|G_ij| + |B_ij|) e_ij E_imax E_jmax``, is added to the bound.

Evidence limits (checked before anything is built): at most :data:`MAX_SDP_NODES` nodes, the
multiplier count equal to the constraint count, and every multiplier a dyadic rational with a
denominator of at most 2^:data:`MAX_MULTIPLIER_BITS` and a numerator of at most as many bits, so
that the exact test costs what the file's size says.

Cost: the matrix has ``N = 2 n - 1`` (or ``2 n + 1 - 2 f``) rows; building it is O(n^2) rational
operations, the Bareiss test O(N^3) integer operations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from toolkit.verifier.exact import PI_HIGH, PI_LOW, cos_sin, positive_definite
from toolkit.verifier.formulas import node_rotations, pair_rotation

__all__ = ["MAX_MULTIPLIER_BITS", "MAX_SDP_NODES", "RegionModel", "constraint_count",
           "multipliers_admissible", "region_model", "side_bound"]

#: most network nodes of a certificate with SDP evidence (the exact test is O(N^3) on big
#: integers; the window evidence scales further)
MAX_SDP_NODES = 100
#: bit length bound of a multiplier's denominator (a power of two) and numerator
MAX_MULTIPLIER_BITS = 128

Linear = dict[int, Fraction]


@dataclass(frozen=True)
class RegionModel:
    """The rational constraint set of one network and one angle bound.

    Attributes
    ----------
    size : int
        Dimension ``N`` of ``x``.
    constraints : list of (dict, Fraction)
        ``(A_k, c_k)``: ``A_k`` as a sparse symmetric map ``{(r, c): value}``, ``c_k`` rational.
    labels : list of str
        What each constraint says.
    """

    size: int
    constraints: list[tuple[dict[tuple[int, int], Fraction], Fraction]]
    labels: list[str]
    nodes: list[tuple[Linear, Linear]]
    objective_rows: list[dict[tuple[int, int], Fraction]]
    objective_error: list[Fraction]


def _product(p: Linear, q: Linear, scale: Fraction, out: dict[tuple[int, int], Fraction]) -> None:
    """Add ``scale * sym(p q^T)`` (the form ``scale * (p.x)(q.x)``) to ``out``."""
    for r, a in p.items():
        for c, b in q.items():
            v = scale * a * b / 2
            out[(r, c)] = out.get((r, c), Fraction(0)) + v
            out[(c, r)] = out.get((c, r), Fraction(0)) + v


def _re_w(nodes: list[tuple[Linear, Linear]], i: int, j: int,
          scale: Fraction = Fraction(1)) -> dict[tuple[int, int], Fraction]:
    """``scale * Re(u_i conj(u_j)) = scale * (a_i a_j + b_i b_j)`` as a symmetric map."""
    out: dict[tuple[int, int], Fraction] = {}
    _product(nodes[i][0], nodes[j][0], scale, out)
    _product(nodes[i][1], nodes[j][1], scale, out)
    return out


def _im_w(nodes: list[tuple[Linear, Linear]], i: int, j: int,
          scale: Fraction = Fraction(1)) -> dict[tuple[int, int], Fraction]:
    """``scale * Im(u_i conj(u_j)) = scale * (b_i a_j - a_i b_j)`` as a symmetric map."""
    out: dict[tuple[int, int], Fraction] = {}
    _product(nodes[i][1], nodes[j][0], scale, out)
    _product(nodes[i][0], nodes[j][1], -scale, out)
    return out


def _add(a: dict[tuple[int, int], Fraction], b: dict[tuple[int, int], Fraction],
         scale: Fraction = Fraction(1)) -> dict[tuple[int, int], Fraction]:
    out = dict(a)
    for key, v in b.items():
        out[key] = out.get(key, Fraction(0)) + scale * v
    return out


def _scaled(a: dict[tuple[int, int], Fraction], scale: Fraction
            ) -> dict[tuple[int, int], Fraction]:
    return {key: scale * v for key, v in a.items()}


def region_model(G: Sequence[Sequence[Fraction]], B: Sequence[Sequence[Fraction]],
                 E_ref: Sequence[Fraction], delta_ref: Sequence[Fraction],
                 E_min: Sequence[Fraction], E_max: Sequence[Fraction],
                 fixed: Sequence[bool], theta_deg: Fraction) -> RegionModel:
    """The rational constraints and objectives of the regional bound (module docstring)."""
    n = len(E_ref)
    homogenised = any(fixed)
    nodes: list[tuple[Linear, Linear]] = []
    index = 1 if homogenised else 0
    first_free = True
    for k in range(n):
        if fixed[k]:
            nodes.append(({0: E_ref[k]}, {}))
            continue
        a = {index: Fraction(1)}
        index += 1
        if homogenised or not first_free:
            b = {index: Fraction(1)}
            index += 1
        else:
            b = {}
        first_free = False
        nodes.append((a, b))
    size = index

    constraints: list[tuple[dict[tuple[int, int], Fraction], Fraction]] = []
    labels: list[str] = []
    if homogenised:
        constraints += [({(0, 0): Fraction(1)}, Fraction(1)), ({(0, 0): Fraction(-1)},
                                                                 Fraction(-1))]
        labels += ["t^2 <= 1", "-t^2 <= -1"]
    for k in range(n):
        if fixed[k]:
            continue
        mag = _re_w(nodes, k, k)
        constraints.append((mag, E_max[k] ** 2))
        constraints.append((_scaled(mag, Fraction(-1)), -E_min[k] ** 2))
        labels += [f"|u_{k}|^2 <= E_max^2", f"-|u_{k}|^2 <= -E_min^2"]
    # Theta in rad is theta_deg pi / 180; enclose cos and sin of both ends of the pi interval
    lo_rad, hi_rad = theta_deg * PI_LOW / 180, theta_deg * PI_HIGH / 180
    (c_a, s_a, e_a), (c_b, s_b, e_b) = cos_sin(lo_rad), cos_sin(hi_rad)
    # cos decreases and sin is Lipschitz on [0, pi]: widen by the interval's width
    width = hi_rad - lo_rad
    c_lo = min(c_a, c_b) - max(e_a, e_b) - width
    cone = theta_deg <= 90
    s_hi = max(s_a, s_b) + max(e_a, e_b) + width if cone else Fraction(1)
    c_mid, s_mid = c_a, s_a
    e_mid = e_a + width
    for i in range(n):
        for j in range(i + 1, n):
            if fixed[i] and fixed[j]:
                continue
            re, im = _re_w(nodes, i, j), _im_w(nodes, i, j)
            hi = E_max[i] * E_max[j]
            m = E_min[i] * E_min[j] if c_lo >= 0 else hi
            constraints += [
                (_scaled(re, Fraction(-1)), -c_lo * m),
                (re, hi),
                (im, s_hi * hi),
                (_scaled(im, Fraction(-1)), s_hi * hi),
            ]
            labels += [f"-Re w({i},{j}) <= -cos(Theta) m", f"Re w({i},{j}) <= E_max E_max",
                       f"Im w({i},{j}) <= sin(Theta) E_max E_max",
                       f"-Im w({i},{j}) <= sin(Theta) E_max E_max"]
            varies = E_max[i] > E_min[i] or E_max[j] > E_min[j]
            if cone and varies:
                slack = 2 * e_mid * hi
                constraints.append((_add(_scaled(im, c_mid), re, -s_mid), slack))
                constraints.append((_add(_scaled(im, -c_mid), re, -s_mid), slack))
                labels += [f"cos(Theta) Im w({i},{j}) <= sin(Theta) Re w",
                           f"-cos(Theta) Im w({i},{j}) <= sin(Theta) Re w"]

    rot = node_rotations(delta_ref)
    objective_rows: list[dict[tuple[int, int], Fraction]] = []
    objective_error: list[Fraction] = []
    for i in range(n):
        form = _re_w(nodes, i, i, G[i][i])
        error = Fraction(0)
        for j in range(n):
            if j == i or (G[i][j] == 0 and B[i][j] == 0):
                continue
            c, s, e = pair_rotation(rot, i, j)
            # P_i = sum_j (G c + B s) Re w_ij - (G s - B c) Im w_ij, w_ij = u_i conj(u_j)
            form = _add(form, _re_w(nodes, i, j, G[i][j] * c + B[i][j] * s))
            form = _add(form, _im_w(nodes, i, j, -(G[i][j] * s - B[i][j] * c)))
            # the rotated coefficients are off by |dc (G cos + B sin) + ds (B cos - G sin)|
            # <= sqrt(2) (|G| + |B|) e: charged as 2 (|G| + |B|) e
            error += 2 * (abs(G[i][j]) + abs(B[i][j])) * e * E_max[i] * E_max[j]
        objective_rows.append(form)
        objective_error.append(error)
    return RegionModel(size, constraints, labels, nodes, objective_rows, objective_error)


def constraint_count(E_min: Sequence[Fraction], E_max: Sequence[Fraction],
                     fixed: Sequence[bool], theta_deg: Fraction) -> int:
    """The number of constraints :func:`region_model` builds (O(n^2), no matrices)."""
    n = len(fixed)
    count = (2 if any(fixed) else 0) + 2 * sum(1 for f in fixed if not f)
    cone = theta_deg <= 90
    for i in range(n):
        for j in range(i + 1, n):
            if fixed[i] and fixed[j]:
                continue
            count += 4
            if cone and (E_max[i] > E_min[i] or E_max[j] > E_min[j]):
                count += 2
    return count


def multipliers_admissible(multipliers: Sequence[Fraction]) -> bool:
    """Every multiplier dyadic with bounded denominator and numerator (module docstring)."""
    for value in multipliers:
        d = value.denominator
        if d & (d - 1) or d.bit_length() > MAX_MULTIPLIER_BITS + 1 \
                or abs(value.numerator).bit_length() > MAX_MULTIPLIER_BITS:
            return False
    return True


def side_bound(model: RegionModel, i: int, multipliers: Sequence[Fraction],
               upper: bool) -> tuple[bool, Fraction, str]:
    """Check one side's multipliers exactly; return ``(ok, bound, reason)``.

    ``bound`` (pu) is ``sum_k lambda_k c_k + objective error`` for the upper side (``max P_ei <=
    bound``) and its negative for the lower side (``min P_ei >= bound``).
    """
    lam = list(multipliers)
    if len(lam) != len(model.constraints):
        return False, Fraction(0), (f"{len(lam)} multipliers for {len(model.constraints)} "
                                    "constraints")
    total = sum((w * c for w, (_, c) in zip(lam, model.constraints, strict=True)), Fraction(0))
    total += model.objective_error[i]
    bound = total if upper else -total
    if any(w < 0 for w in lam):
        return False, bound, "a multiplier is negative"
    S = [[Fraction(0)] * model.size for _ in range(model.size)]
    for w, (A, _) in zip(lam, model.constraints, strict=True):
        if w:
            for (r, c), v in A.items():
                S[r][c] += w * v
    sign = -1 if upper else 1
    for (r, c), v in model.objective_rows[i].items():
        S[r][c] += sign * v
    if not positive_definite(S):
        return False, bound, "sum_k lambda_k A_k - Q_i is not positive definite"
    return True, bound, ""
