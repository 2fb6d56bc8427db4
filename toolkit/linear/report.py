"""The docs' mode tables for ne39, written by ``python -m toolkit.linear.report``."""

from __future__ import annotations

from pathlib import Path

from toolkit.linear.linearise import CONTROLS, linearise
from toolkit.modal.compare import comparison_markdown

GENERATED = Path("docs/generated/modes_ne39.md")


def generated_page() -> str:
    """Side-by-side electromechanical modes of ne39 for every control, classical and two-axis."""
    from toolkit.cases import load_case
    from toolkit.network import operating_point

    op = operating_point(load_case("ne39"))
    parts = []
    for model in ("classical", "two-axis"):
        analyses = {c: linearise(op, c, model=model).modes() for c in CONTROLS}
        none = analyses["none"]
        least = {c: a.least_damped for c, a in analyses.items()}
        summary = ", ".join(
            f"{c}: " + ("no oscillatory mode" if m is None else
                        f"{m.freq_hz:.3f} Hz, ζ = {m.damping_ratio:.3f}")
            for c, m in least.items()
        )
        parts += [
            f"**{model} model** ({none.eigenvalues.size} states without control). Least damped "
            f"oscillatory mode per control: {summary}.",
            "",
            comparison_markdown(analyses),
        ]
    return "\n".join(parts)


def main() -> None:
    """Write the generated mode tables."""
    GENERATED.write_text(generated_page(), encoding="utf-8")


if __name__ == "__main__":
    main()
