"""Figures in notebooks: every notebook shows one, and the library never picks a backend.

The test suite executes the notebooks with nbmake (``testpaths`` include ``notebooks``); the
stored outputs are what the documentation and a reader see, so each notebook's stored outputs
must hold at least one image. The library's plotting functions return Figure objects drawn with
whichever backend is active (a notebook's inline one); only the command line chooses Agg.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _outputs(notebook: Path) -> list[dict]:
    data = json.loads(notebook.read_text(encoding="utf-8"))
    return [o for cell in data["cells"] if cell["cell_type"] == "code"
            for o in cell.get("outputs", [])]


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 9


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[n.stem for n in NOTEBOOKS])
def test_every_notebook_shows_a_figure(notebook):
    images = [o for o in _outputs(notebook) if "image/png" in o.get("data", {})]
    assert images, f"{notebook.name} has no image output: execute it with its figures"
    assert all(len(o["data"]["image/png"]) > 1000 for o in images)


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=[n.stem for n in NOTEBOOKS])
def test_no_notebook_chooses_a_file_backend(notebook):
    """``matplotlib.use('Agg')`` in a notebook would hide its figures."""
    data = json.loads(notebook.read_text(encoding="utf-8"))
    sources = "".join("".join(c["source"]) for c in data["cells"] if c["cell_type"] == "code")
    assert "matplotlib.use(" not in sources and "switch_backend" not in sources


def _backend_calls(path: Path) -> list[str]:
    """``matplotlib.use(...)``, ``mpl.use(...)``, ``use(...)`` imported from matplotlib and
    ``pyplot.switch_backend(...)`` calls in a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    imported_use = any(isinstance(n, ast.ImportFrom) and n.module == "matplotlib"
                       and any(a.name == "use" for a in n.names) for n in ast.walk(tree))
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Attribute) and f.attr in ("use", "switch_backend") and isinstance(
                f.value, ast.Name) and f.value.id in ("matplotlib", "mpl", "plt", "pyplot"):
            found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
        elif isinstance(f, ast.Name) and f.id == "use" and imported_use:
            found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    return found


def test_only_the_command_line_chooses_a_backend():
    library = [p for p in (ROOT / "toolkit").rglob("*.py") if "cli" not in p.parts]
    assert len(library) > 50
    calls = [c for p in library for c in _backend_calls(p)]
    assert calls == []
    cli = [c for p in (ROOT / "toolkit" / "cli").rglob("*.py") for c in _backend_calls(p)]
    assert cli, "the command line must choose the file backend somewhere"


DRAW = r"""
import json, sys
import matplotlib
import numpy as np
from matplotlib.figure import Figure

from toolkit.contingency.figures import cct_figure
from toolkit.gains.plot import plot_regions
from toolkit.modal.compare import splane_figure
from toolkit.simulation.figures import paper_figure, plot_trajectory

out = {"pyplot_on_import": "matplotlib.pyplot" in sys.modules}

from toolkit.cases import load_case
from toolkit.gains.region import admissible, gain_problem
from toolkit.gains.report import gain_report
from toolkit.linear import linearise  # python-control imports pyplot
from toolkit.network import operating_point
from toolkit.simulation.integrate import simulate
case = load_case("wscc9")
op = operating_point(case)
scenario = case.scenario("f8")
traj = simulate(op, scenario, control="adaptive", t_end=1.5)
figures = {}
figures["trajectory"] = plot_trajectory(traj, case_name=case.name)
figures["paper"] = paper_figure([("a", traj, "angle"), ("b", traj, "pm")], [2, 3], "wscc9 f8")
problem = gain_problem(case, (-0.5, 0.5))
figures["gains"] = plot_regions(problem, title=case.name)
figures["splane"] = splane_figure({"none": linearise(op, "none").modes()}, title="wscc9")
rows = [{"status": "ok", "cct_s": 0.2 + 0.01 * k, "contingency": f"c{k}", "trip": f"{k}-9#1",
         "fault_bus": 9, "control": "adaptive", "stable_at_longest": False} for k in range(4)]
figures["cct"] = cct_figure(rows, title="wscc9")
out["figures"] = {name: isinstance(f, Figure) for name, f in figures.items()}
out["backend"] = matplotlib.get_backend()

ax1, ax2 = figures["trajectory"].axes
out["title"] = ax1.get_title()
out["spans"] = [[float(p.get_x()), float(p.get_x() + p.get_width())] for p in ax1.patches]
out["vlines"] = sorted(float(l.get_xdata()[0]) for l in ax1.get_lines()
                       if l.get_linestyle() == ":")
ref = traj.column(traj.reference_bus)
out["reference_pm_drawn"] = any(np.array_equal(l.get_ydata(), traj.pm[:, ref])
                                for l in ax2.get_lines())
stars = [l for ax in figures["gains"].axes for l in ax.get_lines() if l.get_marker() == "*"]
report = gain_report(problem)
out["stars"] = [[float(s.get_xdata()[0]), float(s.get_ydata()[0])] for s in stars]
out["reported"] = [[r["k1"], r["k2"]] for r in report]
out["star_admissible"] = [bool(admissible(k1, k2, problem.M[k], problem.D[k], problem.d_lo[k],
                                          problem.d_hi[k]))
                          for k, (k1, k2) in enumerate(out["stars"])]
out["events"] = [[type(e).__name__, e.at] for e in scenario.events]
print(json.dumps(out))
"""


def test_library_figures_use_the_active_backend_and_mark_what_they_should(tmp_path):
    env = {**os.environ, "MPLBACKEND": "svg"}
    run = subprocess.run([sys.executable, "-c", DRAW], capture_output=True, text=True,
                         timeout=600, env=env, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["backend"] == "svg" and not out["pyplot_on_import"]
    assert all(out["figures"].values()), out["figures"]
    assert out["title"].startswith("wscc9: classical model, adaptive control")
    fault = [at for name, at in out["events"] if name == "Fault"]
    clear = [at for name, at in out["events"] if name == "ClearFault"]
    trips = [at for name, at in out["events"] if name == "TripBranch"]
    assert out["spans"] == [[fault[0], clear[0]]]
    assert out["vlines"] == sorted(trips)
    assert out["reference_pm_drawn"]
    # one star per machine, at the gains grac gains reports (which are admissible)
    assert len(out["stars"]) == len(out["reported"])
    for star, reported in zip(out["stars"], out["reported"], strict=True):
        assert star == pytest.approx(reported, rel=1e-9)
    assert all(out["star_admissible"])
