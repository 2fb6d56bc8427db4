"""Each ``grac`` command imports only what it uses (issue 10: a lean command line).

``grac --help`` and ``grac verify`` need typer, rich, pydantic and the standard library; a warm
``grac certify`` (proof results and the case cached) needs numpy too, but no pandapower, scipy,
sympy, cvxpy, casadi or matplotlib. The package ``__init__`` files re-export lazily.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "sympy", "cvxpy", "clarabel", "casadi", "pandapower", "pandas",
         "matplotlib", "control")

_PROBE = """
import json, sys
watched = set(json.loads(sys.argv[2]))
sys.argv = ["grac", *json.loads(sys.argv[1])]
import toolkit.cli.main as main
code = 0
try:
    main.run()
except SystemExit as exit_:
    code = exit_.code
heavy = sorted({m.split(".")[0] for m in sys.modules} & watched)
sys.stderr.write("\\nHEAVY " + json.dumps({"code": code, "heavy": heavy}) + "\\n")
"""


def imported(args: list[str], cwd=None) -> dict:
    """Run ``grac ARGS`` in a fresh interpreter: its exit code and the heavy packages it loaded."""
    run = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps(args), json.dumps(HEAVY)],
        capture_output=True, text=True, timeout=300, cwd=cwd,
    )
    line = [x for x in run.stderr.splitlines() if x.startswith("HEAVY ")]
    assert line, run.stderr
    return json.loads(line[-1][len("HEAVY "):])


def test_importing_the_cli_loads_nothing_heavy():
    code = ("import sys, toolkit.cli.main\n"
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert run.stdout.strip() == "[]"


def test_help_loads_nothing_heavy():
    assert imported(["--help"]) == {"code": 0, "heavy": []}


@pytest.mark.parametrize("package", ["toolkit.cases", "toolkit.network", "toolkit.bounds",
                                     "toolkit.gains", "toolkit.model", "toolkit.simulation",
                                     "toolkit.linear", "toolkit.modal", "toolkit.importers",
                                     "toolkit.design"])
def test_packages_reexport_lazily(package):
    code = (f"import sys, importlib; m = importlib.import_module({package!r})\n"
            f"heavy = sorted({{n.split('.')[0] for n in sys.modules}} & set({HEAVY!r}))\n"
            "missing = [n for n in m.__all__ if n not in dir(m)]\n"
            "print(heavy, missing)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert run.stdout.strip() == "[] []"


def test_lazy_names_resolve_to_their_modules():
    import toolkit.model
    import toolkit.network
    import toolkit.network.operating_point
    from toolkit.network import operating_point

    assert callable(operating_point) and operating_point.__module__.endswith("operating_point")
    assert toolkit.network.operating_point is operating_point  # the function, as before
    assert toolkit.model.closed_loop.__name__ == "closed_loop"
    for package in (toolkit.network, toolkit.model):
        for name in package.__all__:
            assert getattr(package, name) is not None
    with pytest.raises(AttributeError):
        toolkit.network.no_such_name  # noqa: B018


def test_warm_certify_and_verify_load_no_solver(tmp_path):
    from toolkit.cases import load_case
    from toolkit.cases.fingerprint import fingerprint
    from toolkit.network import operating_point
    from toolkit.symbolic.cache import cached_results

    cached_results()  # fill the session's caches in this process, where pandapower is loaded
    operating_point(load_case("ne39"))
    fingerprint(load_case("ne39"))
    certificate = tmp_path / "c.json"
    certify = imported(["certify", "ne39", "--out", str(certificate), "--json"], cwd=tmp_path)
    assert certify["code"] == 0
    assert set(certify["heavy"]) <= {"numpy"}
    assert imported(["verify", str(certificate)]) == {"code": 0, "heavy": []}


def test_verifying_a_robust_certificate_loads_nothing_heavy(tmp_path, obligations):
    from toolkit.cases import load_case
    from toolkit.certificates.build import CertifyOptions
    from toolkit.certificates.robust import certify_robust
    from toolkit.verifier.schema import dump_certificate

    names = ["fault 16 at 1.0 s cleared at 1.1 s by tripping 16-17#1", "trip 26-27#1 at 1.0 s"]
    robust = certify_robust(load_case("ne39"), CertifyOptions(), names, obligations=obligations)
    path = tmp_path / "robust.json"
    path.write_text(dump_certificate(robust), encoding="utf-8")
    assert imported(["verify", str(path)]) == {"code": 0, "heavy": []}
    assert imported(["verify", str(path), "--json"]) == {"code": 0, "heavy": []}


def test_the_library_leaves_the_matplotlib_backend_alone(tmp_path):
    """Only the CLI picks a backend: the library's figures use whichever is active."""
    code = ("import matplotlib, sys\n"
            "import toolkit.gains.plot, toolkit.simulation.figures, toolkit.modal.compare\n"
            "print('matplotlib.pyplot' in sys.modules)\n"
            "from toolkit.cases import load_case\n"
            "from toolkit.gains.region import gain_problem\n"
            "toolkit.gains.plot.plot_regions(gain_problem(load_case('smib'), (-0.5, 0.5), 1.0))\n"
            "print(matplotlib.get_backend())")
    env = {**os.environ, "MPLBACKEND": "svg"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120, env=env, cwd=tmp_path)
    assert run.stdout.split() == ["False", "svg"]
