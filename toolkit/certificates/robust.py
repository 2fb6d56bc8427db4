"""``certify_robust``: one controller certified on every post-contingency network of a study.

A robust certificate (:class:`toolkit.verifier.schema.RobustCertificate`) holds one complete
certificate per contingency, all with the same gains, damping range, epsilon, beta, adaptive
states before the disturbance and the same ``C_max`` per machine, and a summary per machine:
``C_robust = max_k C_i,k`` over the contingencies ``k`` and the contingency attaining it. The
controller's adaptive law needs ``C_max > C_i`` on whichever network it ends up on, so one
``C_max`` above ``C_robust`` serves every listed contingency.

The work is shared across members: the options are checked and the gains computed once (the gains
maximising the V_1 dissipation rate depend on M, D and the damping range only, not on the network);
each network's data and bounds are computed once, first, to find ``C_robust`` and so the common
``C_max``; then each member's fault-on period is simulated with that ``C_max`` and its certificate
assembled and finalised by the trusted base, and the summary, ``holds`` and
``failures`` by :func:`toolkit.verifier.robust.finalise_robust`.

The file certifies exactly the contingencies it lists; ``grac verify --case`` recomputes each of
them from the case (:func:`toolkit.certificates.binding.compare_robust_with_case`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from toolkit import __version__
from toolkit.cases.case import Case
from toolkit.certificates.build import (
    C_MAX_FACTOR,
    CertifyOptions,
    Controller,
    NetworkBounds,
    assemble,
    c_hat_start_of,
    c_max_of,
    case_info,
    controller,
    network_bounds,
    proof_obligations,
)
from toolkit.errors import InputError
from toolkit.network.operating_point import OperatingPoint, operating_point
from toolkit.verifier.robust import finalise_robust
from toolkit.verifier.schema import (
    ROBUST_SCHEMA_NAME,
    ROBUST_SCHEMA_VERSION,
    CaseInfo,
    ObligationStatus,
    RobustCertificate,
    RobustMember,
    dump_certificate,
)

__all__ = ["Progress", "certify_robust", "dump_robust_certificate", "robust_bounds"]

#: ``progress(stage, done, total)``: stage ``"bounds"`` (each network's C_i) then
#: ``"certificates"`` (each member simulated and certified)
Progress = Callable[[str, int, int], None]


def _checked(case: Case, options: CertifyOptions, contingencies: Sequence[str]) -> list[str]:
    names = [str(name) for name in contingencies]
    if not names:
        raise InputError("a robust certificate needs at least one contingency")
    if options.scenario is not None:
        raise InputError("give the contingencies, not a scenario, for a robust certificate "
                         f"(got scenario {options.scenario!r})")
    seen: set[str] = set()
    for name in names:
        if not name:
            raise InputError("a contingency has an empty name")
        if name in seen:
            raise InputError(f"the contingency {name!r} is listed twice")
        seen.add(name)
        case.scenario(name)  # an unknown name: one sentence listing the known ones
    return names


def robust_bounds(case: Case, options: CertifyOptions, contingencies: Sequence[str]
                  ) -> np.ndarray:
    """The bounds C_i (pu) of every contingency's network: one row per contingency.

    The certificate's own bound computation (closed form, or the regional method of the
    options), without simulation or certificate; ``max`` over the rows is ``C_robust``.
    """
    names = _checked(case, options, contingencies)
    ctl = controller(case, options)
    op, info = operating_point(case), case_info(case)
    return np.array([_bounds(case, options, ctl, name, op, info).C for name in names])


def _bounds(case: Case, options: CertifyOptions, ctl: Controller, name: str,
            op: OperatingPoint, info: CaseInfo) -> NetworkBounds:
    try:
        return network_bounds(case, options, ctl, name, op=op, info=info)
    except InputError as error:
        raise InputError(f"contingency {name!r}: {error}") from None


def certify_robust(case: Case, options: CertifyOptions | None = None,
                   contingencies: Sequence[str] = (),
                   obligations: list[ObligationStatus] | None = None,
                   progress: Progress | None = None,
                   op: OperatingPoint | None = None) -> RobustCertificate:
    """Certify one controller on the post-contingency network of every listed contingency.

    Parameters
    ----------
    case : Case
        The case.
    options : CertifyOptions
        As for :func:`toolkit.certificates.build.certify`, with ``scenario`` None. ``c_max``
        (one number, or one per controlled machine in case order, pu) is every member's; by
        default ``1.05 C_robust`` rounded up to three significant digits, with ``C_robust`` the
        largest C_i of each machine over the contingencies. ``c_hat0 = "bound"`` starts each
        C_hat at ``C_robust`` (the same start on every network: one controller).
    contingencies : sequence of str
        Scenario names (a case's own, or canonical contingency names of
        :mod:`toolkit.cases.contingency`), distinct, at least one.
    obligations : list of ObligationStatus, optional
        Statuses of the proof obligations (from the proof cache when omitted).
    progress : callable, optional
        ``progress(stage, done, total)`` after each network (:data:`Progress`).
    op : OperatingPoint, optional
        ``operating_point(case)``, if already computed (it is computed once otherwise; one of
        another case object is ignored).

    Returns
    -------
    RobustCertificate
        Finalised by the trusted base: ``holds`` when every member holds.

    Raises
    ------
    InputError
        For bad options, no or repeated contingencies, an unknown name, or a contingency whose
        network cannot be built (e.g. an outage that islands the network; the message names it).
    """
    options = options or CertifyOptions()
    names = _checked(case, options, contingencies)
    ctl = controller(case, options)
    total = len(names)
    # one power flow and one fingerprint for the whole study
    if op is None or op.case is not case:  # another case's operating point is not used
        op = operating_point(case)
    info = case_info(case)
    networks = []
    for done, name in enumerate(names, 1):
        networks.append(_bounds(case, options, ctl, name, op, info))
        if progress is not None:
            progress("bounds", done, total)
    C_robust = np.max(np.array([nb.C for nb in networks]), axis=0)
    c_max = c_max_of(options, C_robust)
    c_hat_start = c_hat_start_of(options, C_robust)
    obligations = obligations if obligations is not None else proof_obligations()
    rule = "given" if options.c_max is not None else (
        f"{C_MAX_FACTOR:g} x the largest C_i over the {total} contingencies, 3 digits up")
    members = []
    for done, (name, nb) in enumerate(zip(names, networks, strict=True), 1):
        member_options = replace(options, scenario=name)
        certificate = assemble(case, member_options, ctl, nb, c_max, c_hat_start, obligations)
        # the options are words for a reader (not checked): say where C_max came from
        certificate = certificate.model_copy(update={
            "options": certificate.options.model_copy(update={"c_max": rule})})
        members.append(RobustMember(contingency=name, certificate=certificate))
        if progress is not None:
            progress("certificates", done, total)
    draft = RobustCertificate(
        schema_name=ROBUST_SCHEMA_NAME, version=ROBUST_SCHEMA_VERSION,
        toolkit_version=__version__, case=members[0].certificate.case, machines=[],
        members=members, holds=False, failures=[],
    )
    return finalise_robust(draft)


def dump_robust_certificate(certificate: RobustCertificate) -> str:
    """The robust certificate as JSON text (:func:`toolkit.verifier.schema.dump_certificate`)."""
    return dump_certificate(certificate)
