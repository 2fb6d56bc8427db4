"""``grac cases``: the built-in cases and their scenarios."""

from __future__ import annotations

from toolkit.cli.options import JsonOption


def cases(json_output: JsonOption = False) -> None:
    """List the built-in cases and their scenarios."""
    from toolkit.cases.builtin import BUILTIN_CASES, load_case
    from toolkit.cli.output import emit_json, print_table

    listing = []
    for name in BUILTIN_CASES:
        case = load_case(name)
        listing.append(
            {
                "name": name,
                "description": case.description,
                "machines": len(case.machines),
                "buses": [int(b) for b in case.buses],
                "scenarios": [
                    {"name": s.name, "description": s.description}
                    for s in case.scenarios.values()
                ],
            }
        )
    if json_output:
        emit_json({"cases": listing})
        return
    rows = []
    for entry in listing:
        rows.append((entry["name"], entry["machines"], entry["description"]))
        rows.extend(
            ("", "", f"scenario {s['name']}: {s['description']}") for s in entry["scenarios"]
        )
    print_table("grac cases", ("case", "machines", "description / scenarios"), rows)
