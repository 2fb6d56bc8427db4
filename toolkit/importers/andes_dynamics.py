"""Detailed dynamic models of an ANDES system: GENROU, exciter and governor records.

:func:`read_dynamics` reads the input values (each device on its machine's own base, as in the
file) of an ANDES system loaded from any file it reads (xlsx, json, PSS/E raw + dyr) into a
:class:`~toolkit.model.dynamics.CaseDynamics`; :func:`attach_andes_dynamics` attaches them to
the case the ANDES importer (:mod:`toolkit.importers.andes_case`) builds, for the ``genrou`` and
``detailed`` machine models. Machines are numbered as that importer numbers them (the in-service
GENCLS rows, then the GENROU rows). Represented: EXDC2, EXST1 and ESST3A exciters, TGOV1 and
single-shaft IEEEG1 governors on GENROU machines; other devices (other exciters and governors,
stabilisers, a two-shaft IEEEG1) are listed in
:attr:`~toolkit.model.dynamics.CaseDynamics.left_out`.
"""

from __future__ import annotations

from toolkit.cases.case import Case
from toolkit.model.dynamics import (
    CaseDynamics,
    Esst3aRecord,
    Exdc2Record,
    Exst1Record,
    GenrouRecord,
    Ieeeg1Record,
    Tgov1Record,
    attach_dynamics,
)

_GROUPS = ("Exciter", "TurbineGov", "PSS")
"""ANDES groups whose devices act on the machines."""


_ESST3A = {"TR": "TR", "VImax": "VIMAX", "VImin": "VIMIN", "KM": "KM", "TC": "TC", "TB": "TB",
           "KA": "KA", "TA": "TA", "VRmax": "VRMAX", "VRmin": "VRMIN", "KG": "KG", "KP": "KP",
           "KI": "KI", "VBmax": "VBMAX", "KC": "KC", "XL": "XL", "VGmax": "VGMAX",
           "THETAP": "THETAP", "TM": "TM", "VMmax": "VMMAX", "VMmin": "VMMIN"}
_IEEEG1 = ("K", "T1", "T2", "T3", "UO", "UC", "PMAX", "PMIN", "T4", "T5", "T6", "T7", "K1", "K3",
           "K5", "K7", "Tn")


def _machine_numbers(system) -> dict[str, int]:  # noqa: ANN001 - andes.System
    """The case's machine number of every in-service SynGen idx (GENCLS rows, then GENROU)."""
    numbers: dict[str, int] = {}
    for model_name in ("GENCLS", "GENROU"):
        model = getattr(system, model_name, None)
        if model is None or model.n == 0:
            continue
        for idx, u in zip(model.idx.v, model.u.v, strict=True):
            if u:
                numbers[idx] = len(numbers) + 1
    return numbers


def read_dynamics(system) -> CaseDynamics:  # noqa: ANN001 - andes.System
    """The GENROU, exciter and governor records of an ANDES system (input values, machine bases).

    Parameters
    ----------
    system : andes.System
        A system set up by ANDES.

    Returns
    -------
    CaseDynamics
        The records, and the dynamic devices left out (``"<model> <idx>"``).
    """
    numbers = _machine_numbers(system)
    genrou: list[GenrouRecord] = []
    if getattr(system, "GENROU", None) is not None and system.GENROU.n:
        for _, row in system.GENROU.as_df(vin=True).iterrows():
            if row["u"] and row["idx"] in numbers:
                genrou.append(GenrouRecord(
                    machine=numbers[row["idx"]], ra=float(row["ra"]), xl=float(row["xl"]),
                    xd=float(row["xd"]), xq=float(row["xq"]), xd1=float(row["xd1"]),
                    xq1=float(row["xq1"]), xd2=float(row["xd2"]), xq2=float(row["xq2"]),
                    Td10=float(row["Td10"]), Tq10=float(row["Tq10"]), Td20=float(row["Td20"]),
                    Tq20=float(row["Tq20"]), S10=float(row["S10"]), S12=float(row["S12"])))
    has_genrou = {r.machine for r in genrou}
    exciters: list[Exdc2Record] = []
    governors: list[Tgov1Record] = []
    left_out: list[str] = []
    for group_name in _GROUPS:
        group = getattr(system, group_name, None)
        if group is None:
            continue
        for model in group.models.values():
            if model.n == 0:
                continue
            frame = model.as_df(vin=True)
            for _, row in frame.iterrows():
                if not row["u"]:
                    continue
                machine = numbers.get(row.get("syn"))
                kind = model.class_name
                if kind == "EXDC2" and machine in has_genrou:
                    exciters.append(Exdc2Record(
                        machine=machine, TR=float(row["TR"]), KA=float(row["KA"]),
                        TA=float(row["TA"]), TB=float(row["TB"]), TC=float(row["TC"]),
                        VRmax=float(row["VRMAX"]), VRmin=float(row["VRMIN"]),
                        KE=float(row["KE"]), TE=float(row["TE"]), KF1=float(row["KF1"]),
                        TF1=float(row["TF1"]), E1=float(row["E1"]), SE1=float(row["SE1"]),
                        E2=float(row["E2"]), SE2=float(row["SE2"])))
                elif kind == "TGOV1" and machine in has_genrou:
                    governors.append(Tgov1Record(
                        machine=machine, R=float(row["R"]), T1=float(row["T1"]),
                        VMAX=float(row["VMAX"]), VMIN=float(row["VMIN"]), T2=float(row["T2"]),
                        T3=float(row["T3"]), Dt=float(row["Dt"]), Tn=float(row["Tn"])))
                elif kind == "EXST1" and machine in has_genrou:
                    exciters.append(Exst1Record(
                        machine=machine, TR=float(row["TR"]), VImax=float(row["VIMAX"]),
                        VImin=float(row["VIMIN"]), TC=float(row["TC"]), TB=float(row["TB"]),
                        KA=float(row["KA"]), TA=float(row["TA"]), VRmax=float(row["VRMAX"]),
                        VRmin=float(row["VRMIN"]), KC=float(row["KC"]), KF=float(row["KF"]),
                        TF=float(row["TF"])))
                elif kind == "ESST3A" and machine in has_genrou:
                    exciters.append(Esst3aRecord(machine=machine, **{
                        name: float(row[column]) for name, column in _ESST3A.items()}))
                elif (kind == "IEEEG1" and machine in has_genrou and row.get("syn2") is None
                      and not any(float(row[k]) for k in ("K2", "K4", "K6", "K8"))):
                    governors.append(Ieeeg1Record(machine=machine, **{
                        name: float(row[name]) for name in _IEEEG1}))
                else:
                    left_out.append(f"{kind} {row['idx']}")
    return CaseDynamics(tuple(genrou), tuple(exciters), tuple(governors), tuple(left_out))


def attach_andes_dynamics(case: Case, system) -> Case:  # noqa: ANN001 - andes.System
    """Attach the system's GENROU, EXDC2 and TGOV1 records to the case and return it."""
    return attach_dynamics(case, read_dynamics(system))
