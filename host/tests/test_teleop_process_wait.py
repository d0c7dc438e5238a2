"""The teleop process tells a UI of a device state change as it happens
(`TeleopProcess.wait_for_change`, issue 21): the child's waiting request wakes on the
device reader's state, and answers once the session's snapshot shows it."""

from __future__ import annotations

import threading
from types import SimpleNamespace

import pytest

from cinegen.errors import CinegenError
from cinegen.teleop.process import TeleopProcess, _Child
from cinegen.worker import Worker


class _Session:
    """A snapshot that shows the new state only from its `lag`-th call on (the session's
    tick runs after the child's listener)."""

    def __init__(self, old: str, new: str, lag: int):
        self.old, self.new, self.lag, self.calls = old, new, lag, 0

    def snapshot(self):
        self.calls += 1
        return SimpleNamespace(device_state=self.new if self.calls >= self.lag else self.old)


def _child(state: str, session) -> _Child:
    child = _Child()
    child.session = session
    child._on_state(SimpleNamespace(state=state))
    return child


def test_without_a_change_the_wait_ends_at_its_timeout_with_false():
    session = _Session("forces_enabled", "forces_enabled", 1)
    child = _child("forces_enabled", session)
    assert child.wait_change("forces_enabled", 0.02) is False
    assert session.calls == 0  # the snapshot is not polled while nothing changed


def test_a_fault_wakes_the_wait_which_answers_once_the_snapshot_shows_it():
    session = _Session("forces_enabled", "fault", lag=3)
    child = _child("forces_enabled", session)
    result = []
    waiter = threading.Thread(target=lambda: result.append(child.wait_change("forces_enabled", 30.0)))
    waiter.start()
    child._on_state(SimpleNamespace(state="forces_enabled"))  # the same name wakes nobody
    child._on_state(SimpleNamespace(state="fault"))
    waiter.join(30.0)
    assert result == [True]
    assert session.calls == 3  # polled until it showed the fault, not once more


def test_a_state_already_other_than_the_one_shown_answers_at_once():
    session = _Session("ready", "fault", lag=1)
    child = _child("fault", session)
    assert child.wait_change("ready", 30.0) is True and session.calls == 1


def test_the_request_goes_through_the_worker_and_a_child_without_a_device_times_out():
    w = Worker("cinegen.teleop.process", [], "teleop", timeout=60)
    try:
        assert w.request("wait_change", "forces_enabled", 0.01) is False
        assert w.request("stop") is None
    finally:
        w.close()


class _FailingWorker:
    """A child whose request fails: it exits while asked (`exits`), or it lives on."""

    def __init__(self, exits: bool):
        self.alive, self.exits, self.requests = True, exits, []

    def is_alive(self):
        return self.alive

    def request(self, *msg, timeout=None):
        self.requests.append(msg[0])
        self.alive = not self.exits
        raise CinegenError("the teleop process is gone ([Errno 32] Broken pipe)" if self.exits else "refused")


def _process(exits: bool) -> TeleopProcess:
    proc = object.__new__(TeleopProcess)  # (its __init__ opens a device in a child)
    proc._worker, proc._stopping, proc.final_status = _FailingWorker(exits), False, None
    return proc


def test_a_ui_asking_while_the_child_stops_gets_its_last_status_not_an_error():
    """The demo's Ctrl-C turns the forces off while the bridge's frame asks for status
    (seen once in the timing loop: a traceback in the demo's output)."""
    proc = _process(exits=True)
    assert proc.status() == {} and proc._worker.requests == ["status"]  # gone meanwhile
    proc.final_status = {"device_state": "ready"}
    assert proc.status() == {"device_state": "ready"} and proc.snapshot() is None
    assert proc.wait_for_change("ready", 1.0) is False
    assert proc._worker.requests == ["status"]  # nothing more was asked of a gone child


def test_a_live_child_that_fails_a_request_is_still_an_error():
    proc = _process(exits=False)
    with pytest.raises(CinegenError, match="refused"):
        proc.status()
    with pytest.raises(CinegenError, match="refused"):
        proc.wait_for_change("ready", 1.0)
