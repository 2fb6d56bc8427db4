"""Scenarios everywhere: fault options on every command, scenario files, ANDES events, F-T#C.

Each route to a disturbance is checked against an independent one: a scenario file against the
built-in scenario it spells out, the fault options against the contingency name, ANDES's own
events against the ANDES tables, a circuit against the reactance of the line it must pick, an
island against the connected components of the network graph.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from toolkit.cases import load_case
from toolkit.cases.contingency import canonical_name, parse_contingency
from toolkit.cases.scenario import ClearFault, CloseBranch, Fault, Scenario, TripBranch
from toolkit.cases.scenario_file import parse_scenario_text, read_scenario_file
from toolkit.cli.main import app, run
from toolkit.cli.options import resolve_disturbance
from toolkit.errors import InputError

runner = CliRunner()

F8_TOML = """
name = "f8-file"
[[event]]
kind = "fault"
bus = 8
at = 0.1
[[event]]
kind = "clear"
bus = 8
at = {clear}
[[event]]
kind = "trip"
branch = "8-9"
at = {clear}
"""


def _exit_2_one_sentence(args, monkeypatch, capsys) -> str:
    monkeypatch.setattr(sys, "argv", ["grac", *args])
    with pytest.raises(SystemExit) as exit_:
        run()
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0, err
    return err


# -- the event model: reclosing ------------------------------------------------------------------
def test_reclosing_puts_the_branch_back_in_service():
    s = Scenario("r", "trip and reclose", (TripBranch(1, 2, 1.0, circuit=2),
                                          CloseBranch(2, 1, 1.5, circuit=2)))
    assert s.state_at(1.2).trips == (TripBranch(1, 2, 1.0, circuit=2),)
    assert s.state_at(1.5).trips == ()
    assert s.post_fault.description == "intact"
    with pytest.raises(InputError, match="which is not open"):
        Scenario("r", "", (CloseBranch(1, 2, 1.0),))
    with pytest.raises(InputError, match="which is not open"):  # another circuit is not open
        Scenario("r", "", (TripBranch(1, 2, 1.0, circuit=1), CloseBranch(1, 2, 2.0, circuit=2)))


def test_canonical_name_rebuilds_the_same_events():
    s = Scenario("x", "", (Fault(16, 1.0, 0.01j), ClearFault(16, 1.1),
                           TripBranch(16, 17, 1.1, circuit=1)))
    name = canonical_name(s)
    assert name == "fault 16 through 0.01j pu at 1.0 s cleared at 1.1 s by tripping 16-17#1"
    assert set(parse_contingency(name).scenario.events) == set(s.events)
    two_trips = Scenario("x", "", (*s.events, TripBranch(15, 16, 1.1)))
    assert canonical_name(two_trips) is None
    assert canonical_name(Scenario("x", "", (TripBranch(1, 2, 0.5),))) == "trip 1-2 at 0.5 s"


# -- scenario files ------------------------------------------------------------------------------
def test_scenario_file_simulates_as_the_built_in_scenario(tmp_path):
    from toolkit.model.closed_loop import closed_loop
    from toolkit.network import operating_point
    from toolkit.simulation.integrate import Simulator

    case = load_case("wscc9")
    builtin = case.scenario("f8")
    clear = next(e.at for e in builtin.events if isinstance(e, ClearFault))
    path = tmp_path / "f8.toml"
    path.write_text(F8_TOML.format(clear=repr(clear)), encoding="utf-8")
    with_file, scenario = resolve_disturbance(case, str(path), None)
    assert scenario.name == "f8-file" and with_file.scenario("f8-file") == scenario
    assert set(scenario.events) == set(builtin.events)
    op = operating_point(case)
    loop = closed_loop(op, control="adaptive")
    a = Simulator(loop, builtin, t_end=1.5, dt=0.01).run()
    b = Simulator(loop, scenario, t_end=1.5, dt=0.01).run()
    assert np.array_equal(a.t, b.t)
    assert np.array_equal(a.delta, b.delta) and np.array_equal(a.pm, b.pm)
    # and a file that clears later is another disturbance: the comparison can fail
    late = tmp_path / "late.toml"
    late.write_text(F8_TOML.format(clear=repr(clear + 0.05)), encoding="utf-8")
    c = Simulator(loop, read_scenario_file(late), t_end=1.5, dt=0.01).run()
    assert np.max(np.abs(c.delta - a.delta)) > 1e-3


def test_scenario_file_through_the_cli_equals_the_built_in(tmp_path):
    clear = next(e.at for e in load_case("wscc9").scenario("f8").events
                 if isinstance(e, ClearFault))
    path = tmp_path / "f8.toml"
    path.write_text(F8_TOML.format(clear=repr(clear)), encoding="utf-8")
    docs = []
    for scenario in ("f8", str(path)):
        result = runner.invoke(app, ["simulate", "wscc9", "--scenario", scenario, "--control",
                                     "none", "--t-end", "2", "--json"])
        assert result.exit_code == 0, result.output
        docs.append(json.loads(result.stdout))
    assert docs[1]["scenario"] == "f8-file"
    assert docs[0]["peak_swing_deg"] == docs[1]["peak_swing_deg"]
    assert docs[0]["quadratures"] == docs[1]["quadratures"]


def test_an_unnamed_file_of_one_contingency_is_verified_against_the_case(tmp_path):
    path = tmp_path / "f8.toml"
    path.write_text(F8_TOML.replace('name = "f8-file"', "").format(clear="0.2"),
                    encoding="utf-8")
    assert read_scenario_file(path).name == "fault 8 at 0.1 s cleared at 0.2 s by tripping 8-9"
    cert = tmp_path / "c.json"
    result = runner.invoke(app, ["certify", "wscc9", "--scenario", str(path), "--out",
                                 str(cert), "--json"])
    assert result.exit_code == 0, result.output
    verify = runner.invoke(app, ["verify", str(cert), "--case", "wscc9"])
    assert verify.exit_code == 0, verify.output
    # with a reclosing it is no contingency: the file's stem names it
    reclose = tmp_path / "reclose.toml"
    reclose.write_text(path.read_text() + "[[event]]\nkind = 'reclose'\nbranch = '8-9'\n"
                       "at = 0.5\n", encoding="utf-8")
    assert read_scenario_file(reclose).name == "reclose"


def test_a_named_file_is_verified_against_the_case_with_the_file(tmp_path, monkeypatch, capsys):
    """A certificate of a scenario the case does not know by name (a named file) is compared
    with the case when verify is given the file; without it the case cannot rebuild it, and a
    file with other events makes the comparison fail."""
    path = tmp_path / "f8.toml"
    path.write_text(F8_TOML.format(clear="0.2"), encoding="utf-8")
    cert = tmp_path / "c.json"
    result = runner.invoke(app, ["certify", "wscc9", "--scenario", str(path), "--out",
                                 str(cert), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(cert.read_text())["network"]["scenario"] == "f8-file"
    verify = runner.invoke(app, ["verify", str(cert), "--case", "wscc9", "--scenario",
                                 str(path)])
    assert verify.exit_code == 0, verify.output
    assert runner.invoke(app, ["verify", str(cert), "--case", "wscc9"]).exit_code != 0
    other = tmp_path / "other.toml"
    other.write_text(F8_TOML.format(clear="0.25"), encoding="utf-8")
    assert runner.invoke(app, ["verify", str(cert), "--case", "wscc9", "--scenario",
                               str(other)]).exit_code == 1
    err = _exit_2_one_sentence(["verify", str(cert), "--scenario", str(path)], monkeypatch,
                               capsys)
    assert "go with --case" in err


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[event]]\nkind = 'fault'\nat = 1.0\n", "event 1 (fault), bus: field required"),
        ("[[event]]\nkind = 'fault'\nbus = 8\nat = -1.0\n", "greater than or equal to 0"),
        ("[[event]]\nkind = 'blast'\nbus = 8\nat = 1.0\n", "'fault', 'clear', 'trip'"),
        ("[[event]]\nkind = 'clear'\nbus = 8\nat = 1.0\n", "that is not applied"),
        ("[[event]]\nkind = 'trip'\nbranch = '8_9'\nat = 1.0\n", "F-T or F-T#C"),
        ("[[event]]\nkind = 'reclose'\nbranch = '8-9'\nat = 1.0\n", "which is not open"),
        ("[[event]]\nkind = 'fault'\nbus = 8\nat = 1.0\ncolour = 'red'\n", "colour"),
        ("[[event]\n", "not valid TOML"),
        ("name = 'x'\n", "event: field required"),
    ],
)
def test_scenario_file_errors_are_one_sentence(text, message):
    with pytest.raises(InputError) as error:
        parse_scenario_text(text, source="s.toml")
    assert message in str(error.value)
    assert str(error.value).startswith("s.toml")
    assert "\n" not in str(error.value)


def test_scenario_file_errors_exit_2(tmp_path, monkeypatch, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[[event]]\nkind = 'fault'\nbus = 8\n", encoding="utf-8")
    err = _exit_2_one_sentence(["simulate", "wscc9", "--scenario", str(path), "--control",
                                "none"], monkeypatch, capsys)
    assert "event 1 (fault), at: field required" in err
    err = _exit_2_one_sentence(["bounds", "wscc9", "--scenario", str(tmp_path / "no.toml")],
                               monkeypatch, capsys)
    assert "does not exist" in err
    # a file that reuses a scenario name of the case for other events
    clash = tmp_path / "clash.toml"
    clash.write_text(F8_TOML.replace('"f8-file"', '"f8"').format(clear="0.3"), encoding="utf-8")
    err = _exit_2_one_sentence(["bounds", "wscc9", "--scenario", str(clash)], monkeypatch,
                               capsys)
    assert "give it another name" in err


def test_a_reclosing_is_refused_where_only_one_contingency_fits(tmp_path, monkeypatch, capsys):
    from toolkit.contingency.study_file import contingency_of_scenario
    from toolkit.simulation.clearing import disturbance_of

    reclose = Scenario("r", "", (Fault(8, 0.1), ClearFault(8, 0.2), TripBranch(8, 9, 0.2),
                                 CloseBranch(8, 9, 0.5)))
    for refuse in (contingency_of_scenario, disturbance_of):
        with pytest.raises(InputError, match="recloses a branch"):
            refuse(reclose)
    path = tmp_path / "r.toml"
    path.write_text(F8_TOML.format(clear="0.2") + "[[event]]\nkind = 'reclose'\n"
                    "branch = '8-9'\nat = 0.5\n", encoding="utf-8")
    err = _exit_2_one_sentence(["cct", "wscc9", "--scenario", str(path), "--control", "none"],
                               monkeypatch, capsys)
    assert "recloses a branch" in err


# -- the fault options on every command ----------------------------------------------------------
def test_bounds_fault_options_are_the_contingency_they_name():
    by_options = runner.invoke(app, ["bounds", "wscc9", "--fault-bus", "8", "--fault-at", "0.1",
                                     "--clear-at", "0.2", "--trip", "8-9", "--json"])
    by_name = runner.invoke(app, ["bounds", "wscc9", "--scenario",
                                  "fault 8 at 0.1 s cleared at 0.2 s by tripping 8-9", "--json"])
    intact = runner.invoke(app, ["bounds", "wscc9", "--json"])
    for result in (by_options, by_name, intact):
        assert result.exit_code == 0, result.output
    a, b, c = (json.loads(r.stdout) for r in (by_options, by_name, intact))
    assert a["machines"] == b["machines"]
    assert "post-fault" in a["network"]
    assert [m["C_exact"] for m in a["machines"]] != [m["C_exact"] for m in c["machines"]]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["certify", "wscc9", "--fault-at", "0.1"], "go(es) with --fault-bus"),
        (["bounds", "wscc9", "--scenario", "f8", "--fault-bus", "8"], "not both"),
        (["cct", "wscc9"], "give a disturbance"),
        (["sensitivity", "wscc9", "--fault-bus", "8", "--fault-at", "0.1"], "--clear-at"),
        (["bounds", "wscc9", "--fault-bus", "8", "--fault-at", "0.1", "--clear-at", "0.2",
          "--fault-impedance", "lots"], "--fault-impedance"),
    ],
)
def test_fault_option_errors_exit_2(args, message, monkeypatch, capsys):
    assert message in _exit_2_one_sentence(args, monkeypatch, capsys)


# -- F-T#C and islands ---------------------------------------------------------------------------
def test_circuit_selection_picks_the_circuit_in_case_order():
    from pandapower.pypower.idx_brch import BR_X

    from toolkit.network import operating_point
    from toolkit.network.reduction import tripped_rows

    op = operating_point(load_case("smib"))
    pf = op.power_flow
    rows = [tripped_rows(pf, (TripBranch(1, 2, 0.0, circuit=c),)) for c in (1, 2)]
    every = tripped_rows(pf, (TripBranch(1, 2, 0.0),))
    assert len(rows[0]) == len(rows[1]) == 1 and rows[0] != rows[1]
    assert sorted(rows[0] + rows[1]) == every and rows[0][0] < rows[1][0]  # case order
    with pytest.raises(InputError) as error:
        tripped_rows(pf, (TripBranch(2, 1, 0.0, circuit=3),))
    assert "2-1#1, 2-1#2" in str(error.value)
    assert np.all(np.isfinite(pf.branch_table[every, BR_X].real))


def test_trip_option_takes_a_circuit(monkeypatch, capsys):
    result = runner.invoke(app, ["simulate", "smib", "--fault-bus", "1", "--fault-at", "0.1",
                                 "--clear-at", "0.2", "--trip", "1-2#2", "--control", "none",
                                 "--t-end", "2", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["scenario"] == "fault 1 at 0.1 s cleared at 0.2 s by tripping 1-2#2"
    builtin = runner.invoke(app, ["simulate", "smib", "--scenario", "f1", "--control", "none",
                                  "--t-end", "2", "--json"])
    assert json.loads(builtin.stdout)["peak_swing_deg"] == doc["peak_swing_deg"]
    err = _exit_2_one_sentence(["simulate", "smib", "--fault-bus", "1", "--fault-at", "0.1",
                                "--clear-at", "0.2", "--trip", "1-2#3", "--control", "none"],
                               monkeypatch, capsys)
    assert "1-2#1, 1-2#2" in err and "not a circuit 3" in err


def _cut_off(case, pair) -> list[int]:
    """Independently: machine buses outside the largest component without every ``pair`` branch."""
    import networkx as nx

    net = case.net
    number = {int(i): int(n) for i, n in zip(net.bus.index, net.bus.name, strict=True)}
    graph = nx.MultiGraph()
    graph.add_nodes_from(number.values())
    for table, f, t in (("line", "from_bus", "to_bus"), ("trafo", "hv_bus", "lv_bus")):
        for _, row in getattr(net, table).iterrows():
            a, b = number[int(row[f])], number[int(row[t])]
            if row["in_service"] and {a, b} != set(pair):
                graph.add_edge(a, b)
    main = max(nx.connected_components(graph), key=len)
    return sorted(b for b in case.buses if b not in main)


def test_islanding_names_the_machines_cut_off(monkeypatch, capsys):
    cut = _cut_off(load_case("ne39"), (2, 30))
    assert cut
    err = _exit_2_one_sentence(["simulate", "ne39", "--fault-bus", "2", "--fault-at", "0.1",
                                "--clear-at", "0.2", "--trip", "2-30", "--control", "none"],
                               monkeypatch, capsys)
    assert err.strip().endswith("cuts off the machine(s) at bus(es) "
                                + ", ".join(map(str, cut)))


# -- ANDES cases ---------------------------------------------------------------------------------
andes = pytest.importorskip("andes", reason="the andes extra is not installed")


def _andes_case(name):
    from toolkit.importers.resolve import resolve_case

    return resolve_case(andes.get_case(name))


def _andes_system(name):
    andes.config_logger(stream_level=50)
    return andes.load(andes.get_case(name), setup=True, no_output=True, default_config=True)


@pytest.mark.andes
def test_andes_toggle_is_a_trip_of_the_right_circuit():
    from pandapower.pypower.idx_brch import BR_X

    from toolkit.network import operating_point
    from toolkit.network.reduction import tripped_rows

    case = _andes_case("kundur/kundur_full.xlsx")
    system = _andes_system("kundur/kundur_full.xlsx")
    toggle = system.Toggle.as_df().iloc[0]
    line = system.Line.as_df().set_index("idx").loc[toggle["dev"]]
    scenario = case.scenario("andes")
    (trip,) = scenario.events
    assert isinstance(trip, TripBranch) and trip.at == float(toggle["t"])
    assert {trip.from_bus, trip.to_bus} == {int(line["bus1"]), int(line["bus2"])}
    # the row the circuit number picks has the toggled line's own reactance, not its twin's
    pf = operating_point(case).power_flow
    (row,) = tripped_rows(pf, (trip,))
    others = [r for r in tripped_rows(pf, (TripBranch(trip.from_bus, trip.to_bus, 0.0),))
              if r != row]
    assert pf.branch_table[row, BR_X].real == pytest.approx(float(line["x"]), rel=1e-9)
    assert all(abs(pf.branch_table[r, BR_X].real - float(line["x"])) > 1e-6 for r in others)


@pytest.mark.andes
def test_andes_fault_and_reclosing_events():
    system = _andes_system("smib/SMIB.xlsx")
    row = system.Fault.as_df().iloc[0]
    scenario = _andes_case("smib/SMIB.xlsx").scenario("andes")
    fault = next(e for e in scenario.events if isinstance(e, Fault))
    clear = next(e for e in scenario.events if isinstance(e, ClearFault))
    assert (fault.at, clear.at) == (float(row["tf"]), float(row["tc"]))
    assert fault.impedance == complex(float(row["rf"]), float(row["xf"]))
    line = _andes_case("ieee14/ieee14_linetrip.xlsx").scenario("andes")
    times = sorted(float(t) for t in _andes_system("ieee14/ieee14_linetrip.xlsx").Toggle.t.v)
    assert [type(e) for e in line.events] == [TripBranch, CloseBranch]
    assert [e.at for e in line.events] == times
    assert line.state_at((times[0] + times[1]) / 2).trips and not line.post_fault.trips


@pytest.mark.andes
def test_andes_scenario_simulates_as_the_fault_options():
    path = andes.get_case("smib/SMIB.xlsx")
    row = _andes_system("smib/SMIB.xlsx").Fault.as_df().iloc[0]
    z = complex(float(row["rf"]), float(row["xf"]))
    base = ["simulate", path, "--control", "none", "--t-end", "1.5", "--json"]
    a = runner.invoke(app, [*base, "--scenario", "andes"])
    b = runner.invoke(app, [*base, "--fault-bus", str(int(row["bus"])), "--fault-at",
                            repr(float(row["tf"])), "--clear-at", repr(float(row["tc"])),
                            "--fault-impedance", repr(z)])
    assert a.exit_code == 0 and b.exit_code == 0, a.output + b.output
    assert json.loads(a.stdout)["peak_swing_deg"] == json.loads(b.stdout)["peak_swing_deg"]


@pytest.mark.andes
def test_fault_on_an_andes_case_through_sensitivity_certify_and_verify(tmp_path):
    path = andes.get_case("kundur/kundur_full.xlsx")
    fault = ["--fault-bus", "8", "--fault-at", "1", "--clear-at", "1.1", "--trip", "8-9#2",
             "--damping", "2"]
    name = "fault 8 at 1.0 s cleared at 1.1 s by tripping 8-9#2"
    sens = runner.invoke(app, ["sensitivity", path, *fault, "--t-end", "2", "--wrt", "k1",
                               "--json"])
    assert sens.exit_code == 0, sens.output
    doc = json.loads(sens.stdout)
    assert doc["scenario"] == name
    same = runner.invoke(app, ["sensitivity", path, "--scenario", name, "--damping", "2",
                               "--t-end", "2", "--wrt", "k1", "--json"])
    assert json.loads(same.stdout)["metrics"] == doc["metrics"]
    cert = tmp_path / "k.json"
    result = runner.invoke(app, ["certify", path, *fault, "--out", str(cert), "--json"])
    assert result.exit_code == 0, result.output
    network = json.loads(cert.read_text())["network"]
    assert network["scenario"] == name and network["state"] == "8-9#2 out"
    verify = runner.invoke(app, ["verify", str(cert), "--case", path])
    assert verify.exit_code == 0, verify.output


@pytest.mark.andes
def test_kundur_8_9_islands_and_says_which_machines(monkeypatch, capsys):
    path = andes.get_case("kundur/kundur_full.xlsx")
    err = _exit_2_one_sentence(["bounds", path, "--fault-bus", "8", "--fault-at", "1",
                                "--clear-at", "1.1", "--trip", "8-9"], monkeypatch, capsys)
    cut = _cut_off(_andes_case("kundur/kundur_full.xlsx"), (8, 9))
    assert cut and len(cut) < 4  # some, not all, of the four machines
    assert "tripping 8-9 splits the network into 2 islands" in err
    assert err.strip().endswith("cuts off the machine(s) at bus(es) " + ", ".join(map(str, cut)))


@pytest.mark.andes
def test_the_andes_cross_check_toggles_a_reclosed_line_back():
    from toolkit.network import operating_point
    from toolkit.simulation.andes_bridge import andes_system

    op = operating_point(load_case("wscc9"))
    scenario = Scenario("r", "", (Fault(8, 0.1), ClearFault(8, 0.2), TripBranch(8, 9, 0.2),
                                  CloseBranch(9, 8, 0.5)))
    ss = andes_system(op, scenario)
    assert sorted(float(t) for t in ss.Toggle.t.v) == [0.2, 0.5]
    assert len(set(ss.Toggle.dev.v)) == 1
