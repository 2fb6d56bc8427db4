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
