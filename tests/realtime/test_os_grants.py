"""What the OS grants a run: each request tried, a refusal reported and the run goes on."""

from __future__ import annotations

import json
import os
from dataclasses import asdict

import pytest

from steadyarm.realtime import LogBackend, RealtimeConfig, RealtimeRunner, os_grants, pacing
from steadyarm.realtime.os_grants import Grants, get_affinity, resolve_cpus, usable_cpus
from steadyarm.realtime.pacing import get_sched, realtime_section
from tests.realtime.logs import log_arrays
from tests.realtime.test_runner import CONTACT_REQUEST, SPEC, check_report

linux_affinity = pytest.mark.skipif(
    not hasattr(os, "sched_setaffinity"), reason="CPU affinity is Linux-only"
)


def refuse_everything(monkeypatch: pytest.MonkeyPatch) -> None:
    """The OS says no to SCHED_FIFO, affinity and mlockall."""

    def no(*args: object) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", no)
    monkeypatch.setattr(os, "sched_setaffinity", no)
    monkeypatch.setattr(pacing, "lock_memory", lambda: "Operation not permitted")


def test_refusals_are_reported_and_nothing_is_changed(monkeypatch: pytest.MonkeyPatch) -> None:
    """Asked for everything and refused everything: the section runs, Grants names each refusal."""
    refuse_everything(monkeypatch)
    before = (get_affinity(), get_sched())
    with realtime_section(None, 50, (0,), (0,), lock=True, others_priority=49) as grants:
        assert grants.priority is False and grants.cpus is None
        assert grants.memory_locked is False and grants.base_priority is False
        text = " ".join(grants.refused)
        assert "priority 50" in text and "cpus [0]" in text and "lock_memory" in text
    assert (get_affinity(), get_sched()) == before


def test_nothing_asked_nothing_refused() -> None:
    """The defaults ask the OS for nothing."""
    with realtime_section(None, None) as grants:
        assert grants == Grants()
    assert "SCHED_FIFO off" in grants.summary() and "refused" not in grants.summary()


@linux_affinity
def test_affinity_is_granted_and_put_back() -> None:
    """The calling thread is on the CPUs asked for inside the section, as before after it."""
    cpus = usable_cpus()
    assert cpus is not None
    before = get_affinity()
    with realtime_section(None, None, cpus[-1:]) as grants:
        assert grants.cpus == cpus[-1:] == get_affinity()
    assert get_affinity() == before


def test_base_cpus_default_to_the_others() -> None:
    """With ``cpus`` and no ``base_cpus`` the base side gets the usable CPUs not in ``cpus``."""
    cpus = usable_cpus() or ()
    if len(cpus) < 2:
        assert resolve_cpus(cpus[:1] or (0,), None) is None
    else:
        assert resolve_cpus(cpus[-1:], None) == cpus[:-1]
    assert resolve_cpus(None, None) is None and resolve_cpus((0,), (2,)) == (2,)


def test_a_refused_run_still_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """A run asking for SCHED_FIFO, CPUs and locked memory, all refused, runs and says so."""
    refuse_everything(monkeypatch)
    cfg = RealtimeConfig(duration=0.2, base_mode="thread", priority=50, cpus=(0,), lock_memory=True)
    report = RealtimeRunner(SPEC, LogBackend(log_arrays()), CONTACT_REQUEST, cfg).run()
    check_report(report)
    g = report.grants
    assert not (g.priority or g.memory_locked or report.priority_granted)
    assert g.cpus is None and g.base_cpus is None and len(g.refused) >= 3
    assert "refused" in report.summary()
    json.dumps(report.as_dict())  # the JSON form holds the grants and the misses


def test_lock_memory_reports_what_the_os_said() -> None:
    """Mlockall either locks (then it is undone) or names the OS's reason."""
    why = os_grants.lock_memory()
    os_grants.unlock_memory()
    assert isinstance(why, str)
    with realtime_section(None, None, lock=True) as grants:
        assert grants.memory_locked == (not grants.refused)
    assert asdict(grants)["memory_locked"] == grants.memory_locked
