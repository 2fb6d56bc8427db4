"""Importers: MATPOWER file + machine CSV, pandapower net, ANDES case (with the andes extra)."""

from __future__ import annotations

import warnings
from importlib.resources import files

import numpy as np
import pandapower.networks as pn
import pytest

from toolkit.cases import load_case
from toolkit.errors import InputError
from toolkit.importers import from_matpower, from_pandapower, resolve_case
from toolkit.network import operating_point

CASE9_M = """function mpc = case9
mpc.version = '2';
mpc.baseMVA = 100;
mpc.bus = [
\t1\t3\t0\t0\t0\t0\t1\t1.04\t0\t345\t1\t1.1\t0.9;
\t2\t2\t0\t0\t0\t0\t1\t1.025\t0\t345\t1\t1.1\t0.9;
\t3\t2\t0\t0\t0\t0\t1\t1.025\t0\t345\t1\t1.1\t0.9;
\t4\t1\t0\t0\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
\t5\t1\t90\t30\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
\t6\t1\t0\t0\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
\t7\t1\t100\t35\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
\t8\t1\t0\t0\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
\t9\t1\t125\t50\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;
];
mpc.gen = [
\t1\t72.3\t27.03\t300\t-300\t1.04\t100\t1\t250\t10;
\t2\t163\t6.54\t300\t-300\t1.025\t100\t1\t300\t10;
\t3\t85\t-10.95\t300\t-300\t1.025\t100\t1\t270\t10;
];
mpc.branch = [
\t1\t4\t0\t0.0576\t0\t250\t250\t250\t0\t0\t1\t-360\t360;
\t4\t5\t0.017\t0.092\t0.158\t250\t250\t250\t0\t0\t1\t-360\t360;
\t5\t6\t0.039\t0.17\t0.358\t150\t150\t150\t0\t0\t1\t-360\t360;
\t3\t6\t0\t0.0586\t0\t300\t300\t300\t0\t0\t1\t-360\t360;
\t6\t7\t0.0119\t0.1008\t0.209\t150\t150\t150\t0\t0\t1\t-360\t360;
\t7\t8\t0.0085\t0.072\t0.149\t250\t250\t250\t0\t0\t1\t-360\t360;
\t8\t2\t0\t0.0625\t0\t250\t250\t250\t0\t0\t1\t-360\t360;
\t8\t9\t0.032\t0.161\t0.306\t250\t250\t250\t0\t0\t1\t-360\t360;
\t9\t4\t0.01\t0.085\t0.176\t250\t250\t250\t0\t0\t1\t-360\t360;
];
"""

WSCC9_MACHINES = files("toolkit.cases") / "data" / "wscc9_machines.csv"


def test_matpower_file_with_machine_csv_matches_the_builtin_case(tmp_path, wscc9_op):
    path = tmp_path / "case9.m"
    path.write_text(CASE9_M)
    case = from_matpower(path, str(WSCC9_MACHINES), damping_pu=1.0)
    assert case.name == "case9" and case.buses == (1, 2, 3)
    op = operating_point(case)
    np.testing.assert_allclose(op.reduced.Y, wscc9_op.reduced.Y, atol=1e-9)
    np.testing.assert_allclose(op.E, wscc9_op.E, atol=1e-9)
    np.testing.assert_allclose(op.delta0, wscc9_op.delta0, atol=1e-9)
    np.testing.assert_allclose(case.D, wscc9_op.case.D)


def test_matpower_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        from_matpower(tmp_path / "nope.m", str(WSCC9_MACHINES))
    broken = tmp_path / "broken.m"
    broken.write_text("function mpc = broken\nmpc.baseMVA = 100;\n")
    with pytest.raises(InputError, match="cannot read MATPOWER file"):
        from_matpower(broken, str(WSCC9_MACHINES))
    good = tmp_path / "case9.m"
    good.write_text(CASE9_M)
    with pytest.raises(InputError, match="needs machine data"):
        resolve_case(str(good))
    with pytest.raises(InputError, match="unknown case 'nothing.txt'"):
        resolve_case("nothing.txt")


def test_pandapower_net_importer_and_machine_damping_column(tmp_path, wscc9_op):
    net = pn.case9()
    net.ext_grid["vm_pu"] = 1.04
    net.gen["vm_pu"] = 1.025
    text = WSCC9_MACHINES.read_text().splitlines()
    text[0] += ",D_pu"
    text = [text[0]] + [line + f",{k + 1}.5" for k, line in enumerate(text[1:])]
    csv = tmp_path / "m.csv"
    csv.write_text("\n".join(text) + "\n")
    case = from_pandapower(net, csv, name="nine")
    assert case.damping_pu == (1.5, 2.5, 3.5)
    op = operating_point(case)
    np.testing.assert_allclose(op.reduced.Y, wscc9_op.reduced.Y, atol=1e-9)


andes = pytest.importorskip("andes", reason="the andes extra is not installed")


def _andes_system(path, addfile=None):
    andes.config_logger(stream_level=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system = andes.load(path, addfile=addfile, setup=True, no_output=True, default_config=True)
    return system


@pytest.mark.andes
def test_andes_base_conversion_on_a_900_mva_case():
    """Kundur's two-area system: every machine on Sn = 900 MVA, system base 100 MVA."""
    from toolkit.importers import from_andes

    path = andes.get_case("kundur/kundur_full.xlsx")
    case = from_andes(path)
    system = _andes_system(path)
    inputs = system.GENROU.as_df(vin=True)
    converted = system.GENROU.as_df()  # ANDES's own conversion to the system base
    assert set(inputs["Sn"]) == {900.0} and case.base_mva == 100.0
    np.testing.assert_allclose(case.H_system, converted["M"].to_numpy() / 2)
    np.testing.assert_allclose(case.H_system, inputs["M"].to_numpy() / 2 * 9)
    op = operating_point(case)
    np.testing.assert_allclose(op.machine_impedance.imag, converted["xd1"].to_numpy())
    np.testing.assert_allclose(case.D, converted["D"].to_numpy() / (2 * np.pi * 60))
    pe = op.reduced.electrical_power(op.E, op.delta0)
    np.testing.assert_allclose(pe, op.Pm0, atol=1e-9)


@pytest.mark.andes
def test_andes_gencls_initialisation_agrees():
    """PSS/E raw + dyr through ANDES: EMFs, relative angles and P_m as ANDES initialises GENCLS."""
    from toolkit.importers import from_andes

    raw, dyr = andes.get_case("kundur/kundur.raw"), andes.get_case("kundur/kundur_gencls.dyr")
    op = operating_point(from_andes(raw, addfile=dyr))
    system = _andes_system(raw, dyr)
    system.PFlow.run()
    system.TDS.init()
    delta = system.GENCLS.delta.v
    # ANDES keeps the raw file's slack angle; grac puts the slack at 0 rad: compare differences
    np.testing.assert_allclose(op.delta0 - op.delta0[0], delta - delta[0], atol=1e-5)
    np.testing.assert_allclose(op.Pm0, system.GENCLS.tm.v, atol=1e-4)


@pytest.mark.andes
def test_andes_errors(tmp_path):
    from toolkit.importers import from_andes

    with pytest.raises(InputError, match="does not exist"):
        from_andes(tmp_path / "none.xlsx")


def test_builtin_names_resolve():
    assert resolve_case("smib").name == "smib"
    assert resolve_case("ne39", damping=3.0).damping_pu[0] == 3.0
    assert load_case("wscc9").buses == (1, 2, 3)
