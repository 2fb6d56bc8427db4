"""Cross-checks: ANDES GENCLS on the same data, energy, scipy; the generated docs tables."""

from __future__ import annotations

from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs" / "generated"


@pytest.fixture(scope="module")
def validation():
    pytest.importorskip("andes")
    from reference_simulation import reference_run

    from toolkit.simulation.report import validation_rows

    return validation_rows(reference_run)


@pytest.mark.andes
def test_validation_results_and_their_docs_table(validation):
    """grac agrees with scipy (1e-4 deg), ANDES at 2 ms (0.02 deg), conserves the lossless
    energy; ANDES's default step is far off; docs/generated/simulation_validation.md is current."""
    from toolkit.simulation.report import validation_markdown

    for row in validation:
        if row["kind"] == "scipy":
            assert row["value"] < 1e-4
        elif row["kind"] == "energy":
            assert row["value"] < 1e-6 * row["scale"]
        elif row["step"] <= 0.002:
            assert row["value"] < 0.02
        elif row["step"] > 0.03:
            assert row["value"] > 0.5  # ANDES's default 1/30 s step is too coarse
    assert (DOCS / "simulation_validation.md").read_text() == validation_markdown(validation)


def test_reproduction_table_in_docs_is_current():
    from toolkit.simulation.paper import generate

    assert (DOCS / "simulation_reproduction.md").read_text() == generate()


def test_reproduction_outcomes_keep_not_settled_apart_from_lost_synchronism():
    from toolkit.simulation.metrics import Outcome
    from toolkit.simulation.paper import Row, reproduction_table

    def row(settle: float | None, lost: float | None) -> Row:
        outcome = Outcome({35: 1.0, 36: 1.0}, settle, {35: 0, 36: 0}, {35: 0.0, 36: 0.0},
                          90.0 if lost is None else 200.0, settle is not None and lost is None)
        return Row("d1", "none", "classical", "x", outcome, {35: 0.0, 36: 0.0}, lost, 20.0)

    assert row(3.0, None).verdict == "settled"
    assert row(None, None).verdict == "not settled in 20 s"
    assert row(None, 3.97).verdict == "lost synchronism"
    lines = reproduction_table([row(None, None), row(None, 3.97)]).splitlines()
    assert lines[2].split(" | ")[-2] == "not settled in 20 s"
    assert lines[3].split(" | ")[-2] == "lost synchronism"
    assert "lost synchronism at 3.97 s" in lines[3]
