"""SQLite run store: WAL + FULL sync, round trips, index bookkeeping."""

from __future__ import annotations

import math
import sqlite3

import pytest

from optimizer_node.ask_tell import Status
from optimizer_node.optimizers import make_optimizer
from optimizer_node.protocols import make_protocol
from optimizer_node.store import EvaluationRecord, RunStore


def valid(index, attempt=0, speed=0.2, x=(0.5, 0.75, 0.5)):
    return EvaluationRecord(
        index=index,
        attempt=attempt,
        x=x,
        voided=False,
        reason="",
        distance_m=speed * 10.0,
        duration_s=10.0,
        speed_mps=speed,
        speed_blps=speed / 0.77,
        start_xy_m=(0.1, -0.2),
        end_xy_m=(2.1, -0.2),
        sim_time_sent_s=100.0 * index,
        sim_time_start_s=100.0 * index + 3.0,
        sim_time_end_s=100.0 * index + 13.0,
        wall_time_s=1.7e9 + index,
    )


def voided(index, attempt=0):
    return EvaluationRecord(
        index=index,
        attempt=attempt,
        x=(0.5, 0.75, 0.5),
        voided=True,
        reason="visibility lost at t = 4.000 s",
        distance_m=None,
        duration_s=None,
        speed_mps=None,
        speed_blps=None,
        start_xy_m=None,
        end_xy_m=(0.3, 0.0),
        sim_time_sent_s=0.0,
        sim_time_start_s=None,
        sim_time_end_s=4.0,
        wall_time_s=1.7e9,
    )


@pytest.fixture
def store(tmp_path):
    with RunStore(tmp_path / "runs.sqlite") as s:
        yield s


def new_run(store, run_id="r1", world="flat", created=1.0):
    optimizer = make_optimizer("powell")
    protocol = make_protocol("online")
    return store.create_run(
        world=world,
        frequency_hz=1.0,
        optimizer=optimizer.name,
        optimizer_settings=optimizer.settings(),
        protocol=protocol.name,
        protocol_settings=protocol.settings(),
        run_id=run_id,
        created_wall_s=created,
    )


def test_wal_journal_and_full_synchronous(store, tmp_path):
    assert store.pragma("journal_mode") == "wal"
    assert store.pragma("synchronous") == 2  # FULL
    new_run(store)
    assert (tmp_path / "runs.sqlite-wal").exists()


def test_run_round_trip_keeps_settings_exactly(store):
    run_id = new_run(store)
    run = store.run(run_id)
    assert run.world == "flat" and run.frequency_hz == 1.0 and run.optimizer == "powell"
    assert run.status is Status.RUNNING and not run.finished
    rebuilt = make_optimizer(run.optimizer, **run.optimizer_settings)
    assert rebuilt.settings() == make_optimizer("powell").settings()  # floats bit-exact
    assert run.protocol_settings == make_protocol("online").settings()
    with pytest.raises(KeyError):
        store.run("nope")


def test_evaluations_round_trip_with_voided_ones(store):
    run_id = new_run(store)
    records = [valid(0, x=(math.radians(30.0), 0.75, 0.5)), voided(1), voided(1, 1), valid(1, 2, speed=0.31)]
    for record in records:
        store.append(run_id, record)
    assert store.evaluations(run_id) == records
    assert store.evaluations(run_id, include_voided=False) == [records[0], records[3]]


def test_store_survives_reopen_and_is_readable_while_open(store, tmp_path):
    run_id = new_run(store)
    store.append(run_id, valid(0))
    with RunStore(tmp_path / "runs.sqlite") as reader:
        assert reader.evaluations(run_id) == [valid(0)]
    store.close()
    with RunStore(tmp_path / "runs.sqlite") as again:
        assert again.evaluations(run_id) == [valid(0)]


@pytest.mark.parametrize(
    ("before", "record", "match"),
    [
        ([], valid(1), "expects index 0.*skip"),
        ([valid(0)], valid(0, 1), "expects index 1.*duplicate"),
        ([valid(0)], valid(2), "expects index 1.*skip"),
        ([voided(0)], valid(0), "expects attempt 1"),
        ([voided(0)], voided(0, 2), "expects attempt 1"),
    ],
)
def test_append_rejects_lost_or_duplicated_evaluations(store, before, record, match):
    run_id = new_run(store)
    for r in before:
        store.append(run_id, r)
    with pytest.raises(ValueError, match=match):
        store.append(run_id, record)
    assert store.evaluations(run_id) == before


def test_unique_constraints_back_the_checks(store, tmp_path):
    run_id = new_run(store)
    store.append(run_id, valid(0))
    db = sqlite3.connect(tmp_path / "runs.sqlite")
    row = db.execute("SELECT * FROM evaluations").fetchone()
    with pytest.raises(sqlite3.IntegrityError):
        db.execute(f"INSERT INTO evaluations VALUES ({', '.join('?' * len(row))})", row)
    changed = list(row)
    changed[2] = 1  # another attempt, also valid, at the same index
    with pytest.raises(sqlite3.IntegrityError):
        db.execute(f"INSERT INTO evaluations VALUES ({', '.join('?' * len(row))})", changed)
    db.close()


def test_finished_runs_take_no_records_and_are_not_unfinished(store):
    first = new_run(store, "a", created=1.0)
    second = new_run(store, "b", world="water", created=2.0)
    assert [r.run_id for r in store.find_unfinished()] == ["b", "a"]
    assert [r.run_id for r in store.find_unfinished(world="flat", frequency_hz=1.0)] == ["a"]
    store.mark_finished(first, Status.CONVERGED, "converged: done")
    assert [r.run_id for r in store.find_unfinished()] == [second]
    run = store.run(first)
    assert run.finished and run.status is Status.CONVERGED and run.message == "converged: done"
    with pytest.raises(ValueError, match="finished"):
        store.append(first, valid(0))
    with pytest.raises(ValueError, match="RUNNING"):
        store.mark_finished(second, Status.RUNNING, "")
    with pytest.raises(ValueError, match="no run"):
        store.append("c", valid(0))


def test_records_with_nan_or_inconsistent_voiding_are_rejected():
    with pytest.raises(ValueError, match="finite"):
        EvaluationRecord(**{**valid(0).__dict__, "distance_m": math.nan})
    with pytest.raises(ValueError, match="voided"):
        EvaluationRecord(**{**valid(0).__dict__, "voided": True})


# --- store safety (issue 10) --------------------------------------------------------------
def test_a_resume_refuses_a_missing_or_empty_store_naming_the_file(tmp_path):
    from optimizer_node.store import StoreError

    path = tmp_path / "store.sqlite"
    with pytest.raises(StoreError, match=f"{path}: the run store file is missing"):
        RunStore(path, create=False)
    assert not path.exists(), "no fresh store in its place"
    path.write_bytes(b"")
    with pytest.raises(StoreError, match=f"{path}: the run store file is empty"):
        RunStore(path, create=False)


@pytest.mark.parametrize("content", [b"this is no database at all" * 100, None])
def test_a_corrupt_store_is_one_error_naming_the_file(tmp_path, content):
    from optimizer_node.store import StoreError

    path = tmp_path / "store.sqlite"
    if content is None:  # a real store with its pages overwritten in the middle
        with RunStore(path) as store:
            store.create_run(world="flat", frequency_hz=1.0, optimizer="powell", optimizer_settings={},
                             protocol="online", protocol_settings={}, run_id="r")
        data = bytearray(path.read_bytes())
        data[100:4096] = b"\xff" * (4096 - 100)
        content = bytes(data)
    path.write_bytes(content)
    for create in (True, False):
        with pytest.raises(StoreError, match=str(path)):
            RunStore(path, create=create)


def test_the_commit_delay_hook_holds_the_write_open(tmp_path, monkeypatch):
    import time as _time

    mark = tmp_path / "mark"
    monkeypatch.setenv("AMPHIBOT_STORE_COMMIT_DELAY_S", "0.3")
    monkeypatch.setenv("AMPHIBOT_STORE_COMMIT_MARK", str(mark))
    with RunStore(tmp_path / "s.sqlite") as store:
        store.create_run(world="flat", frequency_hz=1.0, optimizer="powell", optimizer_settings={},
                         protocol="online", protocol_settings={}, run_id="r")
        t0 = _time.monotonic()
        store.append("r", _valid_record_for_hook())
        assert _time.monotonic() - t0 >= 0.3
    assert mark.read_text() == "0.0\n"


def _valid_record_for_hook():
    from optimizer_node.store import EvaluationRecord

    return EvaluationRecord(index=0, attempt=0, x=(0.5, 0.75, 0.5), voided=False, reason="", distance_m=1.0,
                            duration_s=10.0, speed_mps=0.1, speed_blps=0.1 / 0.77, start_xy_m=(0.0, 0.0),
                            end_xy_m=(1.0, 0.0), sim_time_sent_s=0.0, sim_time_start_s=3.0, sim_time_end_s=13.0,
                            wall_time_s=1.7e9)
