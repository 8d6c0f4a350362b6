"""Test isolation for the whole repository.

Every test session gets its own ROS_DOMAIN_ID (unless AMPHIBOT_TEST_DOMAIN_ID is
set) and localhost-only discovery, so parallel runs on one machine never see each
other and nothing leaves the machine; the studies' evaluation cache lives in a temporary
directory of the session. Fixtures for starting real node processes
live in tests/graph_util.py.
"""

import atexit
import os
import shutil
import tempfile

# Linux-safe DDS domain ids are 0-101 (higher ids collide with ephemeral ports);
# 0 is the user's default, so tests use 1-101.
# Under pytest-xdist (ros_ws/test.sh: two workers) each worker is a session of its own: the controller's pid
# decides, and the workers' domains are 50 apart. Tests that use more domains (graph_util.private_domain_env)
# are marked serial and never run on a worker.
_worker = os.environ.get("PYTEST_XDIST_WORKER")
_session_pid, _offset = (os.getppid(), 50 * int(_worker[2:])) if _worker else (os.getpid(), 0)
_given = os.environ.get("AMPHIBOT_TEST_DOMAIN_ID")
_domain = str(1 + (int(_given) - 1 + _offset) % 101) if _given else str(1 + (_session_pid + _offset) % 101)
os.environ["ROS_DOMAIN_ID"] = _domain
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.setdefault("MUJOCO_GL", "osmesa")
# The studies' evaluation cache defaults to runs/evaluation-cache of the working directory: the tests
# keep theirs in a temporary directory of the session (removed at its end), never in the checkout.
if not os.environ.get("AMPHIBOT_CACHE_DIR"):
    os.environ["AMPHIBOT_CACHE_DIR"] = tempfile.mkdtemp(prefix="amphibot-test-cache-")
    atexit.register(shutil.rmtree, os.environ["AMPHIBOT_CACHE_DIR"], ignore_errors=True)
os.environ.setdefault("MPLBACKEND", "Agg")
