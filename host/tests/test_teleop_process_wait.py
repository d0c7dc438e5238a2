"""The teleop process tells a UI of a device state change as it happens
(`TeleopProcess.wait_for_change`, issue 21): the child's waiting request wakes on the
device reader's state, and answers once the session's snapshot shows it."""

from __future__ import annotations

import threading
from types import SimpleNamespace

from cinegen.teleop.process import _Child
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
