"""Put this checkout's hr18 on the path, ahead of any installed copy (the package is ROS-free
and needs no colcon build to be tested)."""

import sys
from pathlib import Path

_PACKAGE_ROOT = str(Path(__file__).resolve().parents[1])
if _PACKAGE_ROOT not in sys.path:
    sys.path.insert(0, _PACKAGE_ROOT)
