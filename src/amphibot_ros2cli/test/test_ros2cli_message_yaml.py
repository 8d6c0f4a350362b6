"""Message <-> dict/YAML conversion and type lookup (amphibot_ros2cli.message_yaml), without DDS."""

from __future__ import annotations

import subprocess
import sys
from collections import OrderedDict

import numpy
import pytest
import yaml
from amphibot_msgs.action import Optimize
from amphibot_msgs.msg import EvaluationRecord, GaitParameters
from builtin_interfaces.msg import Time
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import ByteMultiArray, String
from std_srvs.srv import Trigger

from amphibot_ros2cli.message_yaml import (
    get_action,
    get_interface,
    get_message,
    get_service,
    message_to_ordereddict,
    msg_to_yaml,
    set_message_fields,
)


def _gait() -> GaitParameters:
    gait = GaitParameters(
        frequency_hz=1.0, amplitude_left_rad=0.35, amplitude_right_rad=0.3, phase_lag_cycles=0.75, amplitude_gain=0.5
    )
    gait.header.stamp = Time(sec=12, nanosec=500_000_000)
    gait.header.frame_id = "radio"
    return gait


def _evaluation() -> EvaluationRecord:
    record = EvaluationRecord(run_id="r1", index=3, parameters=_gait(), distance_m=2.0, voided=True, reason="left")
    record.sim_time_end.sec = 40
    return record


def _samples() -> list:
    result = Optimize.Result(success=True, message="done", best=_gait(), evaluations=[_evaluation(), _evaluation()])
    joints = JointState(name=["j1", "j2", "j3"], position=[0.1, -0.2, 0.3], velocity=[], effort=[1.0, 2.0, 3.0])
    imu = Imu()
    imu.orientation_covariance = numpy.arange(9, dtype=float)
    return [_gait(), _evaluation(), result, joints, imu, String(data="héllo: 'quoted' # not a comment")]


def test_fields_in_msg_order_nested_and_time_as_sec_nanosec():
    d = message_to_ordereddict(_gait())
    assert list(d) == [
        "header",
        "frequency_hz",
        "amplitude_left_rad",
        "amplitude_right_rad",
        "phase_lag_cycles",
        "amplitude_gain",
        "restart",
    ]
    assert isinstance(d["header"], OrderedDict)
    assert d["header"] == {"stamp": {"sec": 12, "nanosec": 500_000_000}, "frame_id": "radio"}


def test_yaml_is_block_style_like_ros2_topic_echo():
    text = msg_to_yaml(_gait())
    assert text.splitlines()[:5] == [
        "header:",
        "  stamp:",
        "    sec: 12",
        "    nanosec: 500000000",
        "  frame_id: radio",
    ]
    assert "frequency_hz: 1.0\n" in text
    joints = msg_to_yaml(JointState(name=["a", "b"], position=[0.5, 1.5]))
    assert "name:\n- a\n- b\nposition:\n- 0.5\n- 1.5\nvelocity: []\n" in joints


@pytest.mark.parametrize("index", range(6), ids=["gait", "evaluation", "optimize_result", "joints", "imu", "string"])
def test_yaml_round_trip(index):
    msg = _samples()[index]
    parsed = yaml.safe_load(msg_to_yaml(msg))
    copy = type(msg)()
    assert set_message_fields(copy, parsed) == []
    assert copy == msg


def test_sequence_of_messages_becomes_list_of_mappings():
    d = message_to_ordereddict(Optimize.Result(evaluations=[_evaluation()]))
    assert isinstance(d["evaluations"], list)
    assert d["evaluations"][0]["parameters"]["header"]["frame_id"] == "radio"


def test_truncation_no_arr_no_str_and_flow_style():
    joints = JointState(name=["x" * 10], position=list(range(6)))
    d = message_to_ordereddict(joints, truncate_length=3)
    assert d["position"] == [0.0, 1.0, 2.0, "..."]
    assert d["name"] == ["xxx..."]
    assert message_to_ordereddict(joints, no_arr=True)["position"] == "<sequence type: double, length: 6>"
    assert message_to_ordereddict(Imu(), no_arr=True)["orientation_covariance"] == "<array type: double[9]>"
    assert message_to_ordereddict(String(data="abcd"), no_str=True) == {"data": "<string length: <4>>"}
    assert msg_to_yaml(String(data="a"), flow_style=True) == "{data: a}\n"


def test_bytes_become_strings():
    assert message_to_ordereddict(ByteMultiArray(data=[b"A", b"B"]))["data"] == ["A", "B"]


def test_set_message_fields_converts_and_reports_bad_values():
    gait = GaitParameters()
    set_message_fields(gait, {"frequency_hz": 2, "header": {"frame_id": "x", "stamp": {"sec": 3}}})
    assert gait.frequency_hz == 2.0 and isinstance(gait.frequency_hz, float)
    assert gait.header.stamp.sec == 3 and gait.header.frame_id == "x"
    with pytest.raises(AttributeError, match="no field 'nope'"):
        set_message_fields(GaitParameters(), {"nope": 1})
    with pytest.raises(TypeError, match="expected to be a dictionary"):
        set_message_fields(GaitParameters(), {"header": 5})
    with pytest.raises(ValueError):
        set_message_fields(GaitParameters(), {"frequency_hz": "fast"})


def test_header_auto_and_time_now_return_stampers():
    gait = GaitParameters()
    stampers = set_message_fields(gait, {"header": "auto"}, expand_header_auto=True)
    record = EvaluationRecord()
    stampers += set_message_fields(record, {"sim_time_end": "now"}, expand_time_now=True)
    assert len(stampers) == 2
    for stamper in stampers:
        stamper(Time(sec=7, nanosec=8))
    assert gait.header.stamp == Time(sec=7, nanosec=8)
    assert record.sim_time_end == Time(sec=7, nanosec=8)


def test_type_lookup_accepts_full_and_short_names():
    assert get_message("std_msgs/msg/String") is String
    assert get_message("amphibot_msgs/GaitParameters") is GaitParameters
    assert get_service("std_srvs/Trigger") is Trigger
    assert get_action("amphibot_msgs/action/Optimize") is Optimize
    assert get_interface("std_srvs/srv/Trigger_Request") is Trigger.Request
    assert get_interface("amphibot_msgs/action/Optimize_FeedbackMessage") is Optimize.Impl.FeedbackMessage


@pytest.mark.parametrize(
    "name",
    ["std_msgs", "std_msgs/msg/Nope", "nopkg/msg/X", "std_msgs/foo/String", "a/b/c/d", "std_srvs/srv/Trigger"],
)
def test_bad_message_types_raise_value_error(name):
    with pytest.raises(ValueError):
        get_message(name)


def test_conversion_module_is_free_of_rclpy():
    """Other packages reuse message_yaml in ROS-free code: it must not pull rclpy in."""
    code = "import sys, amphibot_ros2cli.message_yaml; sys.exit('rclpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
