"""Contingency studies: study building, the store, the engine (serial, local cluster, explicit
scheduler), resume after a kill, failed tasks, islanding outages and the CLI contract."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from toolkit.cases import load_case
from toolkit.cases.contingency import Contingency, parse_contingency
from toolkit.cases.scenario import TripBranch
from toolkit.certificates.build import CertifyOptions
from toolkit.contingency.rows import CONTRACT_FIELDS, FIELDS, IDENTITY_FIELDS
from toolkit.contingency.run import execute, prepare_setup
from toolkit.contingency.store import ResultStore
from toolkit.contingency.study import StudySettings, build_study
from toolkit.contingency.study_file import listed_contingencies, parse_study_text
from toolkit.errors import InputError
from toolkit.network import operating_point

SETTINGS = StudySettings(fault_at=1.0, clear_after=0.1, t_end=4.0, max_duration=0.5,
                         cct_tol=0.01)


@pytest.fixture(scope="module")
def ne39():
    case = load_case("ne39")
    return case, operating_point(case)


def _small_study(op, controls=("none", "adaptive")):
    explicit = [Contingency(16, TripBranch(16, 17, 1.1, 1), 1.0, 1.1),
                Contingency(4, None, 1.0, 1.1),
                Contingency(None, TripBranch(4, 14, 1.0, 1), 1.0)]
    return build_study(op, controls, explicit=explicit, settings=SETTINGS)


def _setup(case, op, settings=SETTINGS):
    return prepare_setup(case, op, "ne39", settings, CertifyOptions(), "exact")


def _identity(rows):
    return [{k: r[k] for k in IDENTITY_FIELDS} for r in rows]


# -- study building -------------------------------------------------------------------------

def test_n_minus_1_lists_every_branch_and_skips_islanding_outages(ne39):
    case, op = ne39
    study = build_study(op, ["adaptive"], outages="n-1", settings=SETTINGS)
    in_service = int((op.power_flow.branch_table[:, 10].real > 0).sum())
    assert len(study.tasks) == in_service
    skipped = [t for t in study.tasks if t.skip_reason]
    # every machine of ne39 but the 39 sits behind its own step-up transformer
    assert {t.trip.split("#")[0] for t in skipped} >= {"2-30", "10-32", "19-33", "20-34"}
    assert all("island" in t.skip_reason for t in skipped)
    one = next(t for t in skipped if t.trip.startswith("2-30"))
    assert "30" in one.skip_reason
    for task in study.tasks:
        if task.contingency is not None:
            assert parse_contingency(task.contingency.name) == task.contingency
            assert task.contingency.trip.circuit is not None
    assert len({t.key for t in study.tasks}) == len(study.tasks)


def test_faults_at_ends_give_two_faults_per_branch_cleared_by_the_trip(ne39):
    _, op = ne39
    study = build_study(op, ["none", "adaptive"], outages="n-1", faults="at-ends",
                        settings=SETTINGS)
    outages = build_study(op, ["none"], outages="n-1", settings=SETTINGS)
    assert len(study.tasks) == 2 * 2 * len(outages.tasks)
    task = next(t for t in study.tasks if t.contingency is not None)
    c = task.contingency
    assert c.fault_bus in (c.trip.from_bus, c.trip.to_bus)
    assert c.trip.at == c.clear_at == pytest.approx(1.1)


def test_bus_faults_and_bad_combinations(ne39):
    _, op = ne39
    study = build_study(op, ["none"], faults="buses", settings=SETTINGS)
    assert len(study.tasks) == 39
    assert all(t.contingency.trip is None for t in study.tasks)
    with pytest.raises(InputError, match="need branch outages"):
        build_study(op, ["none"], faults="at-ends")
    with pytest.raises(InputError, match="not combined"):
        build_study(op, ["none"], outages="n-1", faults="buses")
    with pytest.raises(InputError, match="unknown control"):
        build_study(op, ["none", "pid"], outages="n-1")
    with pytest.raises(InputError, match="empty"):
        build_study(op, ["none"])
    with pytest.raises(InputError, match="listed twice"):
        c = Contingency(4, None, 1.0, 1.1)
        build_study(op, ["none"], explicit=[c, c])


def test_study_file_lists_contingencies_and_refuses_unknown_keys(ne39):
    case, _ = ne39
    spec = parse_study_text("""
controls = ["adaptive"]
clear_after = 0.08
[[scenario]]
fault_bus = 16
trip = "16-17#1"
[[scenario]]
trip = "4-14"
[[scenario]]
fault_bus = 4
impedance = [0.0, 0.05]
[[scenario]]
case_scenario = "d1"
""")
    listed = listed_contingencies(spec, case, 1.0, spec.clear_after)
    assert listed[0] == Contingency(16, TripBranch(16, 17, 1.08, 1), 1.0, 1.08)
    assert listed[1].fault_bus is None and listed[1].trip.circuit is None
    assert listed[2].impedance == 0.05j
    assert listed[3].fault_bus == 2 and listed[3].trip.label == "1-2"
    with pytest.raises(InputError, match="fault_bsu|Extra inputs"):
        parse_study_text("[[scenario]]\nfault_bsu = 3\n")
    with pytest.raises(InputError, match="not valid TOML"):
        parse_study_text("controls = [")
    with pytest.raises(InputError, match="scenario 1 of the study file"):
        listed_contingencies(parse_study_text("[[scenario]]\nfault_at = 1.0\n"), case, 1.0, 0.1)


# -- the store -------------------------------------------------------------------------------

def _row(key, status="ok", cct=0.2):
    return {k: None for k in FIELDS} | {"key": key, "control": "none", "status": status,
                                        "cct_s": cct}


def test_store_keeps_the_latest_row_per_key_and_refuses_other_studies(tmp_path):
    store = ResultStore(tmp_path / "s", "f1", {"study": "a"})
    store.write([_row("a"), _row("b", "failed", None)])
    assert store.done_keys() == {"a"}
    with pytest.raises(InputError, match="already holds rows"):
        ResultStore(tmp_path / "s", "f1", {"study": "a"})
    with pytest.raises(InputError, match="another study"):
        ResultStore(tmp_path / "s", "f2", {"study": "b"}, resume=True)
    again = ResultStore(tmp_path / "s", "f1", {"study": "a"}, resume=True)
    assert again.run == 2
    again.write([_row("b", "ok", 0.3)])
    rows = again.rows(["b", "a"])
    assert [(r["key"], r["status"], r["cct_s"]) for r in rows] == [("b", "ok", 0.3),
                                                                   ("a", "ok", 0.2)]
    (tmp_path / "s" / "part-0003-000001.parquet.tmp").write_bytes(b"half a file")
    assert len(ResultStore(tmp_path / "s", "f1", {}, resume=True).rows()) == 2
    assert not list((tmp_path / "s").glob("*.tmp"))


# -- the engine ------------------------------------------------------------------------------

def test_serial_rows_have_the_contract_fields_and_a_certificate_on_adaptive_rows(ne39, tmp_path):
    case, op = ne39
    study = _small_study(op)
    outcome = execute(study, _setup(case, op), tmp_path / "store", serial=True)
    rows = outcome.rows
    assert [r["key"] for r in rows] == [t.key for t in study.tasks]
    assert all(set(CONTRACT_FIELDS) <= set(r) for r in rows)
    assert all(r["status"] == "ok" for r in rows), [r["reason"] for r in rows]
    fault_rows = [r for r in rows if r["fault_bus"] is not None]
    assert all(0 < r["cct_s"] <= SETTINGS.max_duration for r in fault_rows)
    assert all(r["limiting_machine"] in case.buses for r in fault_rows
               if not r["stable_at_longest"])
    for r in rows:
        if r["control"] == "adaptive":
            assert r["certificate_holds"] is not None and r["certificate_method"] == "exact"
        else:
            assert r["certificate_holds"] is None
    trip_only = [r for r in rows if r["fault_bus"] is None]
    assert all(r["cct_s"] is None and "no clearing time" in r["reason"] for r in trip_only)
    # the certificate column is what certify says for that scenario
    from toolkit.certificates.build import certify

    name = rows[1]["contingency"]
    assert certify(case, CertifyOptions(scenario=name)).holds == rows[1]["certificate_holds"]


def test_a_task_that_raises_is_a_failed_row_and_the_others_complete(ne39, tmp_path):
    case, op = ne39
    explicit = [Contingency(999, None, 1.0, 1.1), Contingency(4, None, 1.0, 1.1)]
    study = build_study(op, ["none"], explicit=explicit, settings=SETTINGS)
    rows = execute(study, _setup(case, op), tmp_path / "store", serial=True,
                   chunk_size=2).rows
    assert rows[0]["status"] == "failed" and "999" in rows[0]["reason"]
    assert rows[0]["cct_s"] is None
    assert rows[1]["status"] == "ok" and rows[1]["cct_s"] > 0


def test_an_unexpected_exception_is_recorded_with_its_type(ne39, tmp_path, monkeypatch):
    case, op = ne39
    from toolkit.contingency import tasks

    def broken(self, control):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(tasks._Built, "search", broken)
    study = build_study(op, ["none"], explicit=[Contingency(4, None, 1.0, 1.1)],
                        settings=SETTINGS)
    rows = execute(study, _setup(case, op), tmp_path / "store", serial=True).rows
    assert rows[0]["status"] == "failed"
    assert rows[0]["reason"].startswith("ZeroDivisionError: planted")


def test_local_cluster_and_serial_give_the_same_rows(ne39, tmp_path):
    case, op = ne39
    study = _small_study(op)
    setup = _setup(case, op)
    serial = execute(study, setup, tmp_path / "serial", serial=True).rows
    local = execute(study, setup, tmp_path / "local", workers=2, chunk_size=1).rows
    assert _identity(local) == _identity(serial)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_explicit_scheduler_gives_the_same_rows(ne39, tmp_path):
    case, op = ne39
    study = _small_study(op, controls=("none",))
    setup = _setup(case, op)
    serial = execute(study, setup, tmp_path / "serial", serial=True).rows
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = os.environ | {"PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    bindir = Path(sys.executable).parent
    scheduler = subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1",
                                  "--port", str(port), "--no-dashboard"], env=env,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([str(bindir / "dask"), "worker", address, "--nthreads", "1",
                               "--nworkers", "2", "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        with Client(address, timeout="60s") as client:
            while len(client.scheduler_info()["workers"]) < 2:
                assert time.monotonic() < deadline, "the Dask workers did not start"
                time.sleep(0.2)
        remote = execute(study, setup, tmp_path / "remote", scheduler=address).rows
    finally:
        worker.terminate()
        scheduler.terminate()
        worker.wait(20)
        scheduler.wait(20)
    assert _identity(remote) == _identity(serial)


def test_unreachable_scheduler_is_one_sentence(ne39, tmp_path, monkeypatch):
    case, op = ne39
    from toolkit.contingency import engine

    monkeypatch.setattr(engine, "SCHEDULER_TIMEOUT_S", 2.0)
    study = _small_study(op, controls=("none",))
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        execute(study, _setup(case, op), tmp_path / "x",
                scheduler=f"tcp://127.0.0.1:{_free_port()}")


# -- the command line ------------------------------------------------------------------------

STUDY = """
controls = ["none", "adaptive"]
t_end = 4.0
max_duration = 0.5
cct_tol = 0.01
[[scenario]]
fault_bus = 16
trip = "16-17#1"
[[scenario]]
fault_bus = 4
[[scenario]]
fault_bus = 21
trip = "21-22#1"
[[scenario]]
trip = "4-14#1"
"""


def _grac(*args, cwd, timeout=600):
    return subprocess.run([sys.executable, "-m", "toolkit.cli.main", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


def test_resume_after_a_killed_sweep_loses_and_duplicates_nothing(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY)
    args = ["sweep", "ne39", "--file", "study.toml", "--serial", "--chunk-size", "1"]
    full = _grac(*args, "--store", "full", "--json", cwd=tmp_path)
    assert full.returncode == 0, full.stderr
    expected = json.loads(full.stdout)["rows"]
    process = subprocess.Popen([sys.executable, "-m", "toolkit.cli.main", *args, "--store",
                                "killed"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    while len(list((tmp_path / "killed").glob("part-*.parquet"))) < 3:
        assert process.poll() is None, "the sweep ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    parts = len(list((tmp_path / "killed").glob("part-*.parquet")))
    assert parts < 8  # killed before the end
    again = _grac(*args, "--store", "killed", "--json", cwd=tmp_path)
    assert again.returncode == 2 and "resume" in again.stderr
    resumed = _grac(*args, "--store", "killed", "--resume", "--json", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    rows = json.loads(resumed.stdout)["rows"]
    assert len(rows) == len(expected) == 8
    assert _identity(rows) == _identity(expected)
    from toolkit.contingency.store import read_rows

    stored = read_rows(tmp_path / "killed")
    assert sorted(r["key"] for r in stored) == sorted(r["key"] for r in expected)


def test_cli_json_contract_failed_rows_and_exit_code(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY + "[[scenario]]\nfault_bus = 999\n")
    result = _grac("sweep", "ne39", "--file", "study.toml", "--serial", "--controls", "none",
                   "--json", cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    data = json.loads(result.stdout)
    assert data["case"] == "ne39"
    assert [list(r)[:8] for r in data["rows"]] == [list(CONTRACT_FIELDS)] * 5
    bad = data["rows"][-1]
    assert bad["status"] == "failed" and bad["fault_bus"] == 999 and bad["reason"]
    assert "1 of 5 rows failed" in result.stderr


def test_cli_bad_input_is_one_sentence(tmp_path):
    for args, text in ((["--faults", "at-ends"], "need branch outages"),
                       (["--contingencies", "n-2"], "unknown outage set"),
                       (["--contingencies", "n-1", "--cct-tol", "nan"], "finite"),
                       (["--contingencies", "n-1", "--serial", "--scheduler", "x"], "not both"),
                       (["--file", "missing.toml"], "does not exist")):
        result = _grac("sweep", "ne39", *args, cwd=tmp_path)
        assert result.returncode == 2, (args, result.stderr)
        assert text in result.stderr and "Traceback" not in result.stderr


def test_screen_agrees_with_the_exact_certificates_on_ne39_outages(ne39):
    case, op = ne39
    from toolkit.contingency.screening import Screen
    from toolkit.contingency.tasks import _Built, _certificate

    study = build_study(op, ["adaptive"], outages="n-1", settings=SETTINGS)
    setup = _setup(case, op)
    built = _Built(setup)
    screen = Screen(op, CertifyOptions())
    names = [c.name for c in study.contingencies][::6]
    assert len(names) >= 5
    for name in names:
        exact = _certificate(built, setup, name)
        screened = screen.status(case.scenario(name))
        assert screened["certificate_method"] == "screen"
        assert screened["certificate_holds"] == exact["certificate_holds"]
        assert screened["largest_c_bus"] == exact["largest_c_bus"]
        assert screened["largest_c_pu"] == pytest.approx(exact["largest_c_pu"], rel=1e-9)
        assert screened["c_i_pu"] == pytest.approx(exact["c_i_pu"], rel=1e-9)
        assert max(exact["c_i_pu"]) == exact["largest_c_pu"]
    # a C_max below the bound fails the screen on that condition
    tight = Screen(op, CertifyOptions(c_max=1.0)).status(case.scenario(names[0]))
    assert tight["certificate_holds"] is False and "C_max > C_i" in tight["certificate_failure"]
    with pytest.raises(InputError, match="global bounds only"):
        Screen(op, CertifyOptions(theta_deg=30.0))


def test_cli_robust_certificate_is_the_rows_controller_and_verifies(tmp_path):
    (tmp_path / "study.toml").write_text(STUDY)
    result = _grac("sweep", "ne39", "--file", "study.toml", "--serial", "--controls",
                   "adaptive", "--certify", "robust.json", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["certificate"]["holds"] is True
    robust = json.loads((tmp_path / "robust.json").read_text())
    members = [m["contingency"] for m in robust["members"]]
    assert members == [r["contingency"] for r in data["rows"]]
    # one controller: every member's C_max is the robust one, and above every member's C_i
    c_max = {m["bus"]: m["C_max"] for m in robust["machines"]}
    for member in robust["members"]:
        assert {m["bus"]: m["C_max"] for m in member["certificate"]["machines"]} == c_max
    for row, member in zip(data["rows"], robust["members"], strict=True):
        assert row["certificate_holds"] == member["certificate"]["holds"]
    checked = _grac("verify", "robust.json", "--case", "ne39", "--json", cwd=tmp_path)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert json.loads(checked.stdout)["members"] == members


def test_vectorised_global_bounds_equal_the_solver_side_exact_bounds(ne39):
    _, op = ne39
    from toolkit.bounds.exact import exact_bounds
    from toolkit.bounds.problem import bound_problem
    from toolkit.contingency.screening import global_bounds

    for band in (None, 0.1):
        for name in (None, "d1", "d2"):
            problem = bound_problem(op, scenario=name, emf_band=band)
            expected = [r.supremum for r in exact_bounds(problem)]
            assert global_bounds(problem) == pytest.approx(expected, rel=1e-12)
    smib = operating_point(load_case("smib"))
    problem = bound_problem(smib, emf_band=0.2)
    assert global_bounds(problem) == pytest.approx([r.supremum for r in exact_bounds(problem)],
                                                   rel=1e-12)


# -- regressions of the hostile review ------------------------------------------------------

def test_a_fault_at_an_infinite_bus_end_is_skipped_not_failed():
    op = operating_point(load_case("smib"))
    study = build_study(op, ["none"], outages="n-1", faults="at-ends", settings=SETTINGS)
    at_infinite = [t for t in study.tasks if t.fault_bus == 2]
    assert len(at_infinite) == 2  # both circuits of 1-2
    assert all(t.contingency is None and "infinite bus" in t.skip_reason for t in at_infinite)
    assert all(t.contingency is not None for t in study.tasks if t.fault_bus == 1)


def test_listed_contingencies_are_checked_like_generated_ones(ne39):
    _, op = ne39
    islanding = [Contingency(None, TripBranch(2, 30, 1.0, 1), 1.0),
                 Contingency(2, TripBranch(2, 30, 1.1), 1.0, 1.1),
                 Contingency(None, TripBranch(2, 30, 2.0, 1), 2.0)]
    study = build_study(op, ["none", "adaptive"], explicit=islanding, settings=SETTINGS)
    assert all(t.contingency is None and "splits the network" in t.skip_reason
               and "30" in t.skip_reason for t in study.tasks)
    assert not study.contingencies
    with pytest.raises(InputError, match="no in-service branch"):
        build_study(op, ["none"], explicit=[Contingency(None, TripBranch(16, 99, 1.0), 1.0)])
    late = Contingency(16, None, 3.8, 3.9)  # 3.8 + 0.5 s searched > the 4 s horizon
    with pytest.raises(InputError, match="horizon"):
        build_study(op, ["none"], explicit=[late], settings=SETTINGS)
    with pytest.raises(InputError, match="primitive"):
        build_study(op, ["none", "primitive"], explicit=[Contingency(4, None, 1.0, 1.1)])
    assert build_study(op, ["primitive"], outages="n-1").tasks  # trips only: nothing to search


def test_the_bisection_ends_below_the_spacing_of_floats():
    from toolkit.simulation.clearing import bisect_clearing

    calls = []

    def stable(clear_at):
        calls.append(clear_at)
        assert len(calls) < 500, "the bisection does not end"
        return clear_at < 1.3, 1

    result = bisect_clearing(stable, 1.0, 1.0, 1e-20)
    assert result.cct_s == pytest.approx(0.3, abs=1e-15)


def test_the_store_touches_no_foreign_file_and_pandas_reads_it(tmp_path):
    import pandas

    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "draft.tmp").write_text("precious")
    with pytest.raises(InputError, match="not a results store"):
        ResultStore(foreign, "f1", {})
    assert (foreign / "draft.tmp").read_text() == "precious"
    store = ResultStore(tmp_path / "s", "f1", {"study": "a"})
    store.write([_row("a"), _row("b")])
    (tmp_path / "s" / "notes.tmp").write_text("mine")
    (tmp_path / "s" / "_part-0002-000001.parquet.tmp").write_bytes(b"half")
    ResultStore(tmp_path / "s", "f1", {}, resume=True)
    assert (tmp_path / "s" / "notes.tmp").exists()
    assert not (tmp_path / "s" / "_part-0002-000001.parquet.tmp").exists()
    (tmp_path / "s" / "notes.tmp").unlink()
    assert sorted(pandas.read_parquet(tmp_path / "s")["key"]) == ["a", "b"]


def test_tasks_of_one_process_are_thread_safe(ne39):
    from concurrent.futures import ThreadPoolExecutor

    from toolkit.contingency.tasks import run_chunk

    case, op = ne39
    explicit = [Contingency(b, None, 1.0, 1.1) for b in (4, 16, 21, 26, 29, 8)]
    study = build_study(op, ["none"], explicit=explicit, settings=SETTINGS)
    setup = prepare_setup(case, op, "ne39", SETTINGS, CertifyOptions(), "exact",
                          need_obligations=False)
    serial = run_chunk(setup, study.tasks)
    with ThreadPoolExecutor(3) as pool:
        threaded = [row for rows in pool.map(lambda t: run_chunk(setup, [t]), study.tasks)
                    for row in rows]
    assert _identity(threaded) == _identity(serial)


def test_the_margin_is_measured_from_the_contingencys_own_clearing(ne39, tmp_path):
    case, op = ne39
    study = build_study(op, ["none"], explicit=[Contingency(16, None, 1.0, 1.3)],
                        settings=SETTINGS)
    row = execute(study, _setup(case, op), tmp_path / "store", serial=True).rows[0]
    assert row["status"] == "ok"
    assert row["margin_s"] == pytest.approx(row["cct_s"] - 0.3, abs=1e-12)


def test_what_would_fail_every_task_is_refused_before_the_study(ne39):
    case, op = ne39
    with pytest.raises(InputError, match="k1"):
        prepare_setup(case, op, "ne39", SETTINGS, CertifyOptions(gains=(-1.0, 2.0)), "exact",
                      need_obligations=False)
    with pytest.raises(InputError, match="global bounds only"):
        prepare_setup(case, op, "ne39", SETTINGS, CertifyOptions(theta_deg=30.0), "screen")
    from toolkit.contingency.engine import _client

    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        _client("no-port-here", 1)


def test_cli_refuses_outputs_it_cannot_draw_before_computing(tmp_path):
    for args, text in ((["--contingencies", "n-1", "--figure", "f.png"], "--figure"),
                       (["--faults", "buses", "--diagram", "d.png"], "no bus coordinates")):
        result = _grac("sweep", "smib", "--serial", *args, cwd=tmp_path)
        assert result.returncode == 2, (args, result.stderr)
        assert text in result.stderr and "Traceback" not in result.stderr
    assert not list(tmp_path.glob("smib-sweep/part-*"))


def test_ctrl_c_stops_a_serial_study_and_stores_no_row_of_a_cut_short_run(ne39, tmp_path):
    import threading

    from toolkit.contingency.engine import run_study
    from toolkit.contingency.store import read_rows

    case, op = ne39
    settings = StudySettings(fault_at=1.0, clear_after=0.1, t_end=10.0, max_duration=1.0,
                             cct_tol=0.002)
    explicit = [Contingency(b, TripBranch(b, t, 1.1, 1), 1.0, 1.1)
                for b, t in ((3, 18), (5, 6), (16, 17), (21, 22), (26, 27), (4, 14), (8, 9),
                             (13, 14), (2, 3), (17, 18))]
    study = build_study(op, ["none"], explicit=explicit, settings=settings)
    setup = prepare_setup(case, op, "ne39", settings, CertifyOptions(), "exact",
                          need_obligations=False)
    expected = {r["key"]: r for r in _identity(
        execute(study, setup, tmp_path / "full", serial=True, chunk_size=1).rows)}
    timers = []

    def interrupt_soon(_count):  # after the first row: a SIGINT in the middle of the next runs
        if not timers:
            timers.append(threading.Timer(0.02, os.kill, (os.getpid(), signal.SIGINT)))
            timers[0].start()

    store = ResultStore(tmp_path / "cut", "f", {})
    try:
        with pytest.raises(KeyboardInterrupt):
            run_study(setup, study.tasks, store, serial=True, chunk_size=1,
                      progress=interrupt_soon)
    finally:
        for timer in timers:
            timer.cancel()
    stored = _identity(read_rows(tmp_path / "cut"))
    assert 1 <= len(stored) < len(expected)
    assert all(row == expected[row["key"]] for row in stored)


def test_listed_trips_are_written_like_the_n_minus_1_outages(ne39):
    _, op = ne39
    reversed_ = Contingency(None, TripBranch(17, 16, 1.0), 1.0)  # one circuit, other orientation
    study = build_study(op, ["none"], explicit=[reversed_], settings=SETTINGS)
    assert study.tasks[0].trip == "16-17#1"
    assert study.tasks[0].contingency.name == "trip 16-17#1 at 1.0 s"
    with pytest.raises(InputError, match="listed twice"):
        build_study(op, ["none"], explicit=[reversed_, Contingency(
            None, TripBranch(16, 17, 1.0, 1), 1.0)], settings=SETTINGS)
    generated = build_study(op, ["none"], outages="n-1", settings=SETTINGS)
    with pytest.raises(InputError, match="listed twice"):
        build_study(op, ["none"], outages="n-1", explicit=[reversed_], settings=SETTINGS)
    assert any(t.trip == "16-17#1" for t in generated.tasks)
