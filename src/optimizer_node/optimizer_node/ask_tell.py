"""The ask/tell contract shared by the gait optimizers (after mujoco's ``minimize.py``).

Sense: every optimizer in this package **maximizes** the value it is told. The value
is the measured forward speed of a gait [m/s]; internally an optimizer may minimize
its negative, but nothing outside it ever sees the sign flip.

Protocol of use::

    while not opt.done:
        x = opt.ask()            # next point; asking again without a tell returns it again
        opt.tell(x, speed_mps)   # x must be exactly the pending point
    result = opt.result()

``ask`` and ``tell`` only do arithmetic (microseconds): a ROS callback may call them.
Every optimizer is deterministic: the same sequence of told values yields the same
asked points, so a fresh optimizer reaches the state of a crashed one by :func:`replay`
of the crashed one's log.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Any, ClassVar

import numpy as np


class Status(Enum):
    """Where an optimizer (or a run driving one) stands; ``.message`` explains it."""

    RUNNING = "running"
    CONVERGED = "converged"
    COMPLETED = "completed"
    BUDGET_EXHAUSTED = "budget_exhausted"
    FAILED = "failed"
    CANCELED = "canceled"

    @property
    def message(self) -> str:
        """Default one-line explanation of the status."""
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    Status.RUNNING: "optimization in progress",
    Status.CONVERGED: "converged: the stopping tolerances are met",
    Status.COMPLETED: "completed: every point of the design was evaluated",
    Status.BUDGET_EXHAUSTED: "stopped: the evaluation budget is used up",
    Status.FAILED: "failed",
    Status.CANCELED: "canceled: stopped at an evaluation boundary; the run is unfinished and resumable",
}


@dataclass(frozen=True)
class Evaluation:
    """One told evaluation: the point ``x`` (physical units) and its value (speed, m/s)."""

    x: tuple[float, ...]
    value: float


@dataclass(frozen=True)
class Result:
    """Snapshot of an optimizer.

    ``best_x``/``best_value`` are those of the best *told* evaluation (the highest
    value, first one on ties), ``None`` before the first tell: with a noisy objective
    the best measured gait is what an operator runs, as in the seed's figures.
    """

    status: Status
    message: str
    best_x: tuple[float, ...] | None
    best_value: float | None
    history: tuple[Evaluation, ...]

    @property
    def evaluations(self) -> int:
        """Number of evaluations told so far."""
        return len(self.history)


class AskTellOptimizer(ABC):
    """Base of the ask/tell optimizers: pending point, history, status and budget.

    A subclass supplies the first point and, for each told value, the next point
    (or ``None`` after calling :meth:`_finish`). The base class enforces the contract:
    exact pending point, finite values, the evaluation budget ``max_evaluations``.
    """

    name: ClassVar[str]
    """Registry name of the optimizer (``make_optimizer(name, ...)``)."""

    def __init__(self, max_evaluations: int | None) -> None:
        self._max_evaluations = max_evaluations
        self._history: list[Evaluation] = []
        self._status = Status.RUNNING
        self._message = Status.RUNNING.message
        self._pending: np.ndarray | None = None

    @abstractmethod
    def settings(self) -> dict[str, Any]:
        """The settings that rebuild this optimizer, as a JSON-able dict."""

    @abstractmethod
    def _first_point(self) -> np.ndarray | None:
        """The first point to evaluate (physical units), ``None`` if there is none."""

    @abstractmethod
    def _next_point(self, value: float) -> np.ndarray | None:
        """Take the value of the pending point; return the next point or ``None``.

        Before returning ``None`` an implementation calls :meth:`_finish`.
        """

    def _start(self) -> None:
        """Compute the first pending point; subclasses call it at the end of ``__init__``."""
        self._set_pending(self._first_point())

    def _finish(self, status: Status, message: str) -> None:
        self._status = status
        self._message = message

    def _set_pending(self, point: np.ndarray | None) -> None:
        if point is None:
            if self._status is Status.RUNNING:
                self._finish(Status.FAILED, "failed: the optimizer stopped without a reason")
            self._pending = None
            return
        if self._max_evaluations is not None and len(self._history) >= self._max_evaluations:
            self._finish(
                Status.BUDGET_EXHAUSTED,
                f"stopped: the evaluation budget of {self._max_evaluations} is used up",
            )
            self._pending = None
            return
        pending = np.array(point, dtype=float)
        pending.setflags(write=False)
        self._pending = pending

    @property
    def done(self) -> bool:
        """True once the optimizer has no more points to ask (see ``result().status``)."""
        return self._pending is None

    @property
    def status(self) -> Status:
        """Current status."""
        return self._status

    def ask(self) -> np.ndarray:
        """The pending point in physical units (a copy); the same until it is told.

        Raises ``RuntimeError`` when the optimizer is done.
        """
        if self._pending is None:
            raise RuntimeError(f"{self.name} optimizer is done: {self._message}")
        return self._pending.copy()

    def tell(self, x: Sequence[float] | np.ndarray, value: float) -> None:
        """Report the value (speed, m/s; higher is better) of the pending point ``x``.

        ``x`` must equal the pending point exactly (same float64 values), else
        ``ValueError``; ``value`` must be finite, else ``ValueError``.
        """
        if self._pending is None:
            raise RuntimeError(f"{self.name} optimizer is done: {self._message}")
        point = np.asarray(x, dtype=float)
        if point.shape != self._pending.shape or not np.array_equal(point, self._pending):
            raise ValueError(f"tell: x = {point.tolist()} is not the pending point {self._pending.tolist()}")
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"tell: value must be finite, got {value}")
        self._history.append(Evaluation(tuple(float(c) for c in point), value))
        self._set_pending(self._next_point(value))

    def result(self) -> Result:
        """Frozen snapshot: status, message, best evaluation so far and the history."""
        best = max(self._history, key=lambda e: e.value, default=None)
        return Result(
            status=self._status,
            message=self._message,
            best_x=None if best is None else best.x,
            best_value=None if best is None else best.value,
            history=tuple(self._history),
        )


def replay(
    optimizer: AskTellOptimizer,
    history: Iterable[Evaluation | tuple[Sequence[float], float]],
) -> AskTellOptimizer:
    """Feed a logged sequence of ``(x, value)`` into ``optimizer``; return it.

    Each logged ``x`` must be exactly the point the optimizer asks for at that step
    (SQLite REAL and JSON keep float64 exactly, so a log read back matches bit for
    bit); a mismatch or a log longer than the optimizer's run raises ``ValueError``:
    the log was made with other settings, and continuing would corrupt the run.
    """
    for index, item in enumerate(history):
        x, value = (item.x, item.value) if isinstance(item, Evaluation) else item
        if optimizer.done:
            raise ValueError(
                f"replay: the log has more evaluations than the optimizer asks for "
                f"(it finished after {index}: {optimizer.result().message})"
            )
        asked = optimizer.ask()
        logged = np.asarray(x, dtype=float)
        if logged.shape != asked.shape or not np.array_equal(logged, asked):
            raise ValueError(
                f"replay: the log diverges at evaluation {index}: the optimizer asks "
                f"{asked.tolist()}, the log has {logged.tolist()}"
            )
        optimizer.tell(asked, value)
    return optimizer
