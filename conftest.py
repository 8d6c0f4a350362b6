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
_domain = os.environ.get("AMPHIBOT_TEST_DOMAIN_ID") or str(1 + os.getpid() % 101)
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
