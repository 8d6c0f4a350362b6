"""`amphibot optimize`'s action client: a goal whose acceptance is lost while it runs is still followed to its end."""

from __future__ import annotations

import itertools

import pytest

from amphibot.graph.launch import GraphFailure
from amphibot.optimize import ACCEPTANCE_GRACE_S, SERVER_TIMEOUT_S, accepted_handle


class _Pending:
    """A send-goal future that never completes (its response was lost), or one that has."""

    def __init__(self, result=None) -> None:
        self._result = result

    def done(self) -> bool:
        return self._result is not None

    def result(self):
        return self._result


def _wait(send, fed_back, spins):
    from amphibot_msgs.action import Optimize
    from unique_identifier_msgs.msg import UUID

    ticks = itertools.count()
    goal_id = UUID(uuid=list(range(16)))
    handle = accepted_handle(send, goal_id, fed_back, client=object(), response_type=Optimize.Impl.SendGoalService.Response,
                             spin=lambda: spins.append(1), check=lambda: None, clock=lambda: float(next(ticks)))
    return handle, goal_id


def test_a_running_goal_whose_acceptance_was_lost_is_taken_as_accepted_after_the_grace(capsys):
    spins: list[int] = []
    handle, goal_id = _wait(_Pending(), lambda: True, spins)
    assert handle.accepted and handle.goal_id == goal_id
    assert ACCEPTANCE_GRACE_S < len(spins) <= ACCEPTANCE_GRACE_S + 2  # one spin per (fake) second
    assert "its acceptance did not come" in capsys.readouterr().err


def test_a_goal_without_feedback_or_answer_fails_after_the_server_timeout():
    spins: list[int] = []
    with pytest.raises(GraphFailure, match=r"did not answer the goal within 60 s"):
        _wait(_Pending(), lambda: False, spins)
    assert len(spins) > SERVER_TIMEOUT_S


def test_an_answered_goal_is_the_server_s_own_handle():
    answer = object()
    spins: list[int] = []
    handle, _ = _wait(_Pending(answer), lambda: True, spins)
    assert handle is answer and spins == []
