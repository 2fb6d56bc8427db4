"""A readable Markdown report of a certificate (``grac certify --report CERT.md``).

Also the summary tables of a robust certificate (:func:`robust_summary_rows`,
:func:`robust_member_rows`) and its report (:func:`robust_markdown_report`).
"""

from __future__ import annotations

import math

from toolkit.verifier.schema import Certificate, RobustCertificate


def _f(value: object, digits: int = 4) -> str:
    return f"{float(value):.{digits}g}"


def summary_rows(certificate: Certificate) -> list[tuple]:
    """One row per machine: bus, gains, M/D, bound, C_max, V_1 dissipation rate, state bounds,
    holds."""
    rows = []
    for m in certificate.machines:
        method = "exact" if m.bound.evidence.method == "exact" else "SDP"
        rows.append((
            m.bus if m.unit == 1 else m.label, _f(m.k1), _f(m.k2), _f(m.M_over_D),
            f"{_f(m.bound.C)} ({method})",
            _f(m.C_max), _f(m.v1_dissipation_rate), _f(m.transient.x1_max),
            _f(m.transient.x2_max), _f(m.transient.pm_deviation_max), "yes" if m.holds else "NO",
        ))
    return rows


SUMMARY_COLUMNS = (
    "bus", "k1 pu/rad (system base)", "k2 pu s/rad (system base)", "M/D s", "C_i pu", "C_max pu",
    "V_1 dissipation rate α (1/s)", "|x1| ≤ rad", "|x2| ≤ rad/s", "|P_m − P_m^d| ≤ pu", "holds",
)


def markdown_report(certificate: Certificate) -> str:
    """The certificate as a Markdown document: verdict, summary table, conditions, assumptions."""
    c = certificate
    verdict = "**holds**" if c.holds else "**does not hold**"
    lines = [
        f"# Certificate: {c.case.name}",
        "",
        f"The certificate {verdict} for the network *{c.network.state}*"
        + (f" (scenario {c.network.scenario})" if c.network.scenario else "")
        + f". Schema {c.schema_name} v{c.version}, grac {c.toolkit_version}, case data "
        f"{c.case.fingerprint}.",
        "",
    ]
    if c.failures:
        lines += ["## Failed checks", ""] + [f"- {line}" for line in c.failures] + [""]
    lines += ["## Machines", "", "| " + " | ".join(SUMMARY_COLUMNS) + " |",
              "|" + "---|" * len(SUMMARY_COLUMNS)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in summary_rows(c)]
    lines.append("")
    if c.regional is not None:
        r = c.regional
        lines += [
            "## Regional self-consistency", "",
            f"The bounds assume |δ_ij − δ_ij^r| ≤ {_f(r.theta_deg)}°. The certified angle "
            f"bounds allow up to {_f(r.max_pair_excursion)} rad between two machines "
            f"(initially {_f(r.initial_pair_excursion)} rad): the certificate is "
            + ("self-consistent." if r.self_consistent else
               "**not** self-consistent, so the regional bounds are not guaranteed to hold "
               "along the trajectory."),
            "",
        ]
    first = c.machines[0].transient if c.machines else None
    if first is not None:
        lines += ["## Initial state", "", f"{first.source}.", ""]
    lines += ["## Conditions", ""]
    for m in c.machines:
        lines.append(f"### Bus {m.label} (machine {m.machine})")
        lines.append("")
        lines += [f"- {'pass' if k.passed else 'FAIL'}: {k.name} — {k.detail}"
                  for k in m.conditions]
        lines.append("")
    lines += ["## Assumptions", ""] + [f"- {a}" for a in c.assumptions] + [""]
    lines += ["## Proof obligations used", ""]
    lines += [f"- {o.id}: {o.status}" for o in c.obligations]
    return "\n".join(lines) + "\n"


ROBUST_SUMMARY_COLUMNS = (
    "bus", "k1 pu/rad", "k2 pu s/rad", "C_max pu", "C_robust pu", "worst contingency", "holds",
)


def robust_summary_rows(robust: RobustCertificate) -> list[tuple]:
    """One row per machine: bus, gains, C_max, C_robust (max C_i over the members), its member."""
    return [(m.bus if m.unit == 1 else m.label, _f(m.k1), _f(m.k2), _f(m.C_max),
             _f(m.C_robust), m.worst, "yes" if m.holds else "NO") for m in robust.machines]


ROBUST_MEMBER_COLUMNS = (
    "contingency", "t0 s", "max C_i/C_max", "max |x1| ≤ rad", "max |P_m − P_m^d| ≤ pu", "holds",
)


def robust_member_rows(robust: RobustCertificate) -> list[tuple]:
    """One row per member: contingency, clearing time, tightest C_i/C_max, largest state bounds."""
    rows = []
    for member in robust.members:
        ms = member.certificate.machines
        t0 = ms[0].transient.t0 if ms else 0
        ratio = max((m.bound.C / m.C_max for m in ms if m.C_max > 0), default=0)
        x1 = max((m.transient.x1_max for m in ms), default=0)
        pm = max((m.transient.pm_deviation_max for m in ms), default=0)
        rows.append((member.contingency, _f(t0), _f(ratio), _f(x1), _f(pm),
                     "yes" if member.certificate.holds else "NO"))
    return rows


def _table(columns: tuple, rows: list[tuple]) -> list[str]:
    return (["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
            + ["| " + " | ".join(str(v) for v in row) + " |" for row in rows])


def robust_markdown_report(robust: RobustCertificate) -> str:
    """A robust certificate as Markdown: verdict, per-machine summary, per-member table."""
    r = robust
    verdict = "**holds**" if r.holds else "**does not hold**"
    lines = [
        f"# Robust certificate: {r.case.name}", "",
        f"The certificate {verdict} on the post-contingency network of each of the "
        f"{len(r.members)} contingencies it lists (and certifies nothing about any other). "
        f"Schema {r.schema_name} v{r.version}, grac {r.toolkit_version}, case data "
        f"{r.case.fingerprint}.", "",
    ]
    if r.failures:
        lines += ["## Failed checks", ""] + [f"- {line}" for line in r.failures] + [""]
    lines += ["## Machines", ""] + _table(ROBUST_SUMMARY_COLUMNS, robust_summary_rows(r)) + [""]
    lines += ["## Contingencies", ""] + _table(ROBUST_MEMBER_COLUMNS, robust_member_rows(r))
    return "\n".join(lines) + "\n"


#: the certificates the docs page shows: (title, CLI flags, options)
DOC_EXAMPLES = (
    ("Defaults: the controller's declared constants, global bound", "", {}),
    ("After disturbance d1: post-fault network, initial state simulated", "--scenario d1",
     {"scenario": "d1"}),
    ("Regional bound, defaults otherwise", "--theta 30", {"theta_deg": 30.0}),
    ("Regional bound, tuned to be self-consistent",
     "--theta 30 --auto --k-max 5 --epsilon 0.001 --c-hat0 bound",
     {"theta_deg": 30.0, "auto": True, "k_max_pu": 5.0, "epsilon": 0.001, "c_hat0": "bound"}),
)


def _markdown_table(certificate: Certificate) -> list[str]:
    lines = ["| " + " | ".join(SUMMARY_COLUMNS) + " |", "|" + "---|" * len(SUMMARY_COLUMNS)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in summary_rows(certificate)]
    return lines


def generated_page() -> str:
    """The ne39 examples of the certificates page (``python -m toolkit.certificates.report``)."""
    from toolkit.cases import load_case
    from toolkit.certificates.build import CertifyOptions, certify, proof_obligations

    case = load_case("ne39")
    obligations = proof_obligations()
    lines: list[str] = []
    for title, flags, options in DOC_EXAMPLES:
        certificate = certify(case, CertifyOptions(**options), obligations=obligations)
        verdict = "holds" if certificate.holds else "does not hold"
        lines += [f"**{title}** (`grac certify ne39 {flags}`): the certificate {verdict}.", ""]
        lines += _markdown_table(certificate)
        lines.append("")
        if certificate.regional is not None:
            r = certificate.regional
            lines.append(
                f"Largest certified angle excursion between two machines: "
                f"{float(r.max_pair_excursion):.4g} rad against Θ = {float(r.theta_deg):g}° "
                f"= {math.radians(float(r.theta_deg)):.4g} rad: "
                + ("self-consistent." if r.self_consistent else "not self-consistent.")
            )
            lines.append("")
        if certificate.failures and certificate.regional is None:
            lines += [f"- {line}" for line in certificate.failures[:3]] + [""]
    return "\n".join(lines)


GENERATED = "docs/generated/certificate_ne39.md"
TRUSTED_BASE = "docs/generated/trusted_base.md"


def code_lines(source: str) -> int:
    """Lines of code of a Python source: not blank, not a comment, not a docstring."""
    import ast

    docstrings: set[int] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) \
                and ast.get_docstring(node) is not None:
            first = node.body[0]
            docstrings.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    return sum(1 for number, line in enumerate(source.splitlines(), 1)
               if line.strip() and not line.strip().startswith("#") and number not in docstrings)


def trusted_base_table() -> str:
    """Rows of the docs' table of the trusted base: module, code lines, first docstring line."""
    import ast
    from pathlib import Path

    import toolkit.verifier

    root = Path(toolkit.verifier.__file__).parent
    rows, total = [], 0
    paths = sorted(root.glob("*.py")) + [root.parent / "errors.py"]
    for path in paths:
        source = path.read_text(encoding="utf-8")
        count = code_lines(source)
        total += count
        summary = (ast.get_docstring(ast.parse(source)) or "").splitlines()[0]
        summary = summary.replace("|", "\\|")  # a table cell
        name = "toolkit.errors" if path.name == "errors.py" else f"verifier/{path.name}"
        rows.append(f"| `{name}` | {count} | {summary} |")
    rows.append(f"| **total** | **{total}** | |")
    return "\n".join(rows) + "\n"


def main() -> None:
    """Write the docs' generated certificate examples and the trusted base's table."""
    from pathlib import Path

    Path(GENERATED).write_text(generated_page(), encoding="utf-8")
    Path(TRUSTED_BASE).write_text(trusted_base_table(), encoding="utf-8")


if __name__ == "__main__":
    main()
