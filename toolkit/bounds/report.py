"""All three bounds of every machine in one record: the data behind ``grac bounds``.

For each machine with a controller: ``C_paper`` (eqn 12), ``C_exact`` (global supremum, with
its maximiser checked through the network equations) and, with an angle bound ``Theta``, the
verified regional bound ``C_region`` with the feasible lower bound ``C_region_lower``, by the
window partition (default) or the SDP relaxation. A record is ``verified`` only when every number
it reports was verified: the exact maximiser attains ``C_exact``, ``C_paper >= C_exact`` (the
paper's formula is a bound here), and the regional bound passed the exact check (both window
sides, or both SDP certificates). Units: pu, rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction

from toolkit.bounds.exact import exact_bounds
from toolkit.bounds.paper import coupling_counts, paper_bounds
from toolkit.bounds.problem import BoundProblem
from toolkit.errors import InputError

__all__ = ["machine_bounds", "comparison_table", "method_table", "gains_table",
           "generated_pages",
           "write_generated"]


@dataclass(frozen=True)
class _WindowRecord:
    """A window result in the shape of a regional SDP result (the fields the records use)."""

    C_region: float | None
    C_region_lower: float
    gap: float | None
    eigenvalue_ratio: None
    upper: object
    lower: object
    maximiser: tuple
    verified: bool
    reason: str
    intervals: int


@dataclass(frozen=True)
class _Value:
    value: float | None


def _window_record(r, P_ref: float) -> _WindowRecord:  # noqa: ANN001 - WindowResult
    """The record fields of a window result (bounds rounded outward to floats)."""
    from toolkit.bounds.exact_arithmetic import round_down, round_up

    verified = r.upper is not None and r.lower is not None
    upper = round_up(r.upper) if verified else None
    lower = round_down(r.lower) if verified else None
    C = round_up(max(r.upper - Fraction(P_ref), Fraction(P_ref) - r.lower)) if verified \
        else None
    upper_side = r.upper_value - P_ref >= P_ref - r.lower_value
    C_lower = max(r.upper_value - P_ref, P_ref - r.lower_value)
    state = r.upper_state if upper_side else r.lower_state
    return _WindowRecord(
        C_region=C, C_region_lower=C_lower, gap=None if C is None else max(0.0, C - C_lower),
        eigenvalue_ratio=None, upper=_Value(upper), lower=_Value(lower), maximiser=state,
        verified=verified, reason=r.reason, intervals=r.intervals)


def machine_bounds(problem: BoundProblem, theta_deg: float | None = None,
                   progress: Callable[[Iterable[int]], Iterable[int]] | None = None,
                   method: str = "window") -> list[dict]:
    """One JSON-ready record per controlled machine (see the module docstring).

    A :class:`~toolkit.display.BoundRecords` list: a notebook shows it as a table and
    ``.to_pandas()`` gives a DataFrame indexed by bus.

    Fields: ``bus``, ``C_paper``, ``C_exact``, ``C_region``, ``C_region_lower``, ``verified``,
    ``reason``, ``P_ref``, ``s_i``, ``P_min``, ``P_max``, ``exact_maximiser`` (E in pu, delta in
    rad) and, with ``theta_deg``: ``theta_deg``, ``region_method``, ``gap``,
    ``eigenvalue_ratio`` (SDP only; None for the window method), ``intervals`` (window only),
    ``maximiser``, ``P_max_upper``, ``P_min_lower`` (verified bounds on ``max P_ei`` /
    ``min P_ei``).

    ``method`` is ``window`` (:mod:`toolkit.bounds.window`, exact in the limit, O(K N^2)) or
    ``sdp`` (:mod:`toolkit.bounds.regional`, the relaxation, O(N^6)).
    """
    paper = paper_bounds(problem)
    counts = coupling_counts(problem)
    exact = {r.index: r for r in exact_bounds(problem)}
    regional = {}
    if theta_deg is not None and method == "window":
        from toolkit.bounds.window import window_bounds

        windows = window_bounds(problem, theta_deg)
        regional = {r.index: _window_record(r, exact[r.index].P_ref) for r in windows}
    elif theta_deg is not None and method == "sdp":
        from toolkit.bounds.regional import regional_bounds

        regional = {r.index: r for r in regional_bounds(problem, theta_deg, progress)}
    elif theta_deg is not None:
        raise InputError(f"the regional bound method must be window or sdp (got {method!r})")
    out = []
    for i in problem.controlled:
        i = int(i)
        e = exact[i]
        reasons = []
        if not e.attained:
            reasons.append("the exact maximiser does not attain C_exact through the network "
                           "equations")
        if not paper[i] >= e.supremum - 1e-12 * max(1.0, e.supremum):  # round-off aside
            reasons.append("C_paper is below the exact supremum: the paper's formula is not a "
                           "bound here")
        record = {
            "bus": problem.buses[i],
            "C_paper": float(paper[i]),
            "C_exact": e.supremum,
            "C_region": None,
            "C_region_lower": None,
            "verified": True,
            "reason": "",
            "P_ref": e.P_ref,
            "s_i": int(counts[i]),
            "P_min": e.P_min,
            "P_max": e.P_max,
            "exact_maximiser": {"E": e.E.tolist(), "delta": e.delta.tolist()},
        }
        if i in regional:
            r = regional[i]
            E, delta = r.maximiser
            record.update({
                "theta_deg": float(theta_deg),
                "region_method": method,
                "intervals": getattr(r, "intervals", None),
                "C_region": r.C_region,
                "C_region_lower": r.C_region_lower,
                "gap": r.gap,
                "eigenvalue_ratio": r.eigenvalue_ratio,
                "P_max_upper": r.upper.value,
                "P_min_lower": r.lower.value,
                "maximiser": {"E": E.tolist(), "delta": delta.tolist()},
            })
            if not r.verified:
                reasons.append(f"regional bound unverified: {r.reason}")
        record["verified"] = not reasons
        record["reason"] = "; ".join(reasons)
        out.append(record)
    from toolkit.display import BoundRecords  # a list, shown as a table in notebooks

    return BoundRecords(out)


def _fmt(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


def comparison_table(op, thetas: Iterable[float] = (30.0, 60.0, 90.0),  # noqa: ANN001
                     emf_band: float | None = None) -> str:
    """Markdown table comparing C_paper, C_exact and C_region (for each Theta) with the ratings.

    Parameters
    ----------
    op : toolkit.network.OperatingPoint
        The operating point (intact network).
    thetas : iterable of float
        Angle bounds in degrees.
    emf_band : float, optional
        EMF band ``F`` (default: fixed EMFs).
    """
    from toolkit.bounds.problem import bound_problem

    problem = bound_problem(op, emf_band=emf_band)
    thetas = list(thetas)
    base = [machine_bounds(problem)] + [machine_bounds(problem, t) for t in thetas]
    case = op.case
    header = ["bus", "S_m (MVA)", "P_m0 (pu)", "C_paper", "C_exact"]
    header += [f"C_region {t:g}° [lower]" for t in thetas]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row, i in enumerate(problem.controlled):
        m = case.machines[int(i)]
        cells = [str(m.bus), f"{m.mva_base:g}", f"{op.Pm0[int(i)]:.4g}",
                 _fmt(base[0][row]["C_paper"]), _fmt(base[0][row]["C_exact"])]
        for k in range(len(thetas)):
            rec = base[k + 1][row]
            cells.append(f"{_fmt(rec['C_region'])} [{_fmt(rec['C_region_lower'])}]")
        lines.append("| " + " | ".join(cells) + " |")
    verified = all(rec["verified"] for table in base for rec in table)
    lines.append("")
    lines.append(f"All values in pu of the {case.base_mva:g} MVA system base; "
                 f"every number verified: {'yes' if verified else 'no'}.")
    return "\n".join(lines) + "\n"


def method_table(op, thetas: Iterable[float] = (30.0, 45.0, 90.0),  # noqa: ANN001
                 emf_band: float | None = 0.1) -> str:
    """Markdown table: the regional bound by the window partition beside the SDP relaxation.

    Both bounds are verified exactly; the feasible lower bound of each method is in brackets.
    """
    from toolkit.bounds.problem import bound_problem

    problem = bound_problem(op, emf_band=emf_band)
    thetas = list(thetas)
    window = [machine_bounds(problem, t, method="window") for t in thetas]
    sdp = [machine_bounds(problem, t, method="sdp") for t in thetas]
    header = ["bus"]
    for t in thetas:
        header += [f"window {t:g}° [lower]", f"SDP {t:g}° [lower]", f"SDP − window {t:g}°"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row, i in enumerate(problem.controlled):
        cells = [str(problem.buses[int(i)])]
        for k in range(len(thetas)):
            w, s_ = window[k][row], sdp[k][row]
            cells += [f"{_fmt(w['C_region'])} [{_fmt(w['C_region_lower'])}]",
                      f"{_fmt(s_['C_region'])} [{_fmt(s_['C_region_lower'])}]",
                      f"{s_['C_region'] - w['C_region']:.2g}"]
        lines.append("| " + " | ".join(cells) + " |")
    verified = all(r["verified"] for table in (*window, *sdp) for r in table)
    lines.append("")
    lines.append(f"EMF band ±{100 * (emf_band or 0):g} %; pu of the {op.case.base_mva:g} MVA "
                 f"system base; every number verified: {'yes' if verified else 'no'}.")
    return "\n".join(lines) + "\n"


def gains_table(case, d_range_pu: tuple[float, float] = (-0.5, 0.5)) -> str:  # noqa: ANN001
    """Markdown table of the gains maximising the certified V_1 dissipation rate, and the rates."""
    from toolkit.gains import gain_problem, gain_report

    problem = gain_problem(case, d_range_pu)
    rows = gain_report(problem)
    header = ["bus", "M/D (s)", "d (pu s/rad, system base)", "k1 (pu/rad, system base)",
              "k2 (pu s/rad, system base)",
              "V_1 dissipation rate α (1/s)",
              "2D/M (1/s)", "paper λ1 (1/s)", "α / λ1"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join([
            str(r["bus"]), _fmt(r["M_over_D"]), f"±{_fmt(abs(r['d_hi']))}", _fmt(r["k1"]),
            _fmt(r["k2"]), _fmt(r["alpha"]), _fmt(r["alpha_cap"]), _fmt(r["paper_lambda1"]),
            _fmt(r["alpha"] / r["paper_lambda1"] if r["alpha"] else None, 3)]) + " |")
    lines.append("")
    lines.append(f"d in [{d_range_pu[0]:g}, {d_range_pu[1]:g}] pu on each machine's base, "
                 f"|k1|, |k2| <= {problem.k_max_pu:g} pu on each machine's base; every rate "
                 f"certified: {'yes' if all(r['verified'] for r in rows) else 'no'}.")
    return "\n".join(lines) + "\n"


def generated_pages() -> dict[str, str]:
    """The generated documentation tables: file name -> markdown (docs/generated/)."""
    from toolkit.cases import load_case
    from toolkit.network import operating_point

    case = load_case("ne39")
    op = operating_point(case)
    return {
        "bounds_ne39.md": comparison_table(op),
        "bounds_ne39_band.md": comparison_table(op, thetas=(30.0, 90.0), emf_band=0.1),
        "bounds_ne39_gains.md": gains_table(case),
        "bounds_ne39_methods.md": method_table(op),
    }


def write_generated(directory: str = "docs/generated") -> list[str]:
    """Write :func:`generated_pages` into ``directory``; returns the paths written.

    Run ``python -m toolkit.bounds.report`` from the repository root to refresh them.
    """
    from pathlib import Path

    out = []
    for name, text in generated_pages().items():
        path = Path(directory) / name
        path.write_text(text, encoding="utf-8")
        out.append(str(path))
    return out


if __name__ == "__main__":
    for written in write_generated():
        print(written)
