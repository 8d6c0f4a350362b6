"""Child processes that die with the command, even when it is killed by SIGKILL.

Linux's ``PR_SET_PDEATHSIG`` (prctl) makes the kernel signal a process when the thread
that forked it exits; the graph's nodes, the bag recorder and the studies' pool workers
all ask for it, so that none outlives the command that started it.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1


def die_with_parent(signum: int = signal.SIGTERM, parent_pid: int | None = None) -> None:
    """Have the kernel send ``signum`` to this process when its parent thread exits.

    Call it in the child: as ``subprocess.Popen``'s ``preexec_fn`` (between fork and exec,
    so the executable inherits it) or as a process pool's initializer. The signal fires
    when the *thread* that forked the child exits, so fork from the main thread. A parent
    that died before the prctl took effect is caught by comparing ``os.getppid()`` with
    ``parent_pid`` (the parent's pid, taken before the fork): the child exits at once.
    Elsewhere than on Linux only that check runs.

    Raises:
        OSError: if the prctl call fails.
    """
    if sys.platform == "linux":
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)
