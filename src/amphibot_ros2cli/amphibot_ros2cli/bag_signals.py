"""How record and play stop: SIGINT and SIGTERM are theirs, not rclpy's.

rclpy is initialised without its signal handlers, so that a signal sets a flag that
the verb's loop polls and nothing is interrupted halfway through a write.
"""

from __future__ import annotations

import signal
from typing import Any


class StopFlag:
    """SIGINT/SIGTERM set a flag that the loops poll: nothing is interrupted halfway through a write."""

    def __init__(self) -> None:
        self.count = 0
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, _signum: int, _frame: Any) -> None:
        self.count += 1

    def __bool__(self) -> bool:
        return self.count > 0


def init_rclpy() -> None:
    """rclpy.init for a bag verb: no signal handlers (the signals are StopFlag's), no log files."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    # --disable-external-lib-logs: no log file per call; the signals are StopFlag's.
    rclpy.init(args=["--ros-args", "--disable-external-lib-logs"], signal_handler_options=SignalHandlerOptions.NO)
