"""The evaluation driver on a fake lab: store-before-send, voiding and repetition,
failure after repeated voids, and resume after a crash with nothing lost or doubled."""

from __future__ import annotations

import math

import pytest

from optimizer_node.ask_tell import Status, replay
from optimizer_node.driver import EvaluationDriver, Finished, Report, Reposition, SendGait, resume_optimizer
from optimizer_node.optimizers import make_optimizer
from optimizer_node.store import RunStore

# 16 fps: frame times k / 16 s are exact binary fractions, so a crashed-and-resumed
# run measures bit-identical speeds and can be compared with an uninterrupted one.
FPS = 16
FAST_RESET = {"settle_s": 0.5, "measure_s": 1.0}


def seed_like_speed(x) -> float:
    """A peaked speed landscape [m/s] around the seed's 1 Hz crawling optimum."""
    da = (math.degrees(x[0]) - 52.8) / 15.0
    dp = (x[1] - 1.24) / 0.35
    dg = (x[2] - 0.81) / 0.4
    return 0.296 * math.exp(-0.5 * (da * da + dp * dp + dg * dg + 0.6 * da * dp))


class Crash(Exception):
    """The optimizer process dies here."""


class FakeLab:
    """A robot crawling along +x at ``speed(x)`` from wherever it is, tracked at 16 fps.

    ``lost(index, attempt, seconds since the gait was sent)`` makes the LED invisible.
    ``crash_after(commands_seen)`` raises :class:`Crash` to simulate a dead process.
    """

    def __init__(self, store, speed=seed_like_speed, lost=None, crash=None):
        self.store = store
        self.speed = speed
        self.lost = lost or (lambda index, attempt, age: False)
        self.crash = crash or (lambda event: False)
        self.frame = 0
        self.frames_since_placed = 0
        self.velocity = 0.0
        self.gait = None
        self.log = []

    def position(self):
        return self.velocity * self.frames_since_placed / FPS

    def run(self, driver):
        pending = list(driver.start(self.frame / FPS))
        while True:
            while pending:
                command = pending.pop(0)
                self.log.append(command)
                if self.crash(command):
                    raise Crash
                if isinstance(command, Finished):
                    return command.result
                if isinstance(command, Reposition):
                    self.frames_since_placed = 0
                    pending += driver.on_repositioned(self.frame / FPS)
                elif isinstance(command, SendGait):
                    # Write-before-send: everything up to this point is on disk already.
                    stored = self.store.evaluations(driver.run_id)
                    assert sum(not r.voided for r in stored) == command.index
                    assert sum(r.index == command.index for r in stored) == command.attempt
                    self.velocity = self.speed(command.x)
                    self.gait = (command.index, command.attempt, self.frame)
                    # the CPG reports the gait running from its apply tick (the next 10 ms tick)
                    applied = command.apply_at_s if command.apply_at_s is not None else self.frame / FPS + 0.01
                    pending += driver.on_cpg_gait(applied, command.x, command.restart)
            self.frame += 1
            self.frames_since_placed += 1
            index, attempt, sent = self.gait
            visible = not self.lost(index, attempt, (self.frame - sent) / FPS)
            event = ("observation", self.frame)
            if self.crash(event):
                raise Crash
            pending += driver.on_observation(self.frame / FPS, self.position(), 0.0, visible, True)


def new_driver(store, **overrides):
    settings = {
        "world": "flat",
        "frequency_hz": 1.0,
        "optimizer": "powell",
        "protocol": "reset",
        "protocol_settings": FAST_RESET,
        "run_id": "run",
        "wall_clock": lambda: 1.7e9,
    }
    return EvaluationDriver.create(store, **{**settings, **overrides})


def test_a_whole_powell_run_is_stored_told_and_finished(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        lab = FakeLab(store)
        driver = new_driver(store)
        result = lab.run(driver)
        assert result.status is Status.CONVERGED
        records = store.evaluations("run")
        assert [r.index for r in records] == list(range(result.evaluations))
        assert [(r.x, r.speed_mps) for r in records] == [(e.x, e.value) for e in result.history]
        assert result.best_value == pytest.approx(0.296, rel=0.05)
        assert store.run("run").finished and store.run("run").status is Status.CONVERGED
        assert driver.finished and driver.result() == result
        reports = [c for c in lab.log if isinstance(c, Report)]
        assert [r.record for r in reports] == records
        last = reports[-1].progress
        assert last.evaluations == result.evaluations and last.best_speed_mps == result.best_value
        assert last.best_speed_blps == pytest.approx(result.best_value / 0.77)
        # reset protocol: a reposition before every gait.
        kinds = [type(c).__name__ for c in lab.log if not isinstance(c, Report)]
        assert kinds[: 2 * result.evaluations] == ["Reposition", "SendGait"] * result.evaluations


def test_voided_evaluation_is_recorded_not_told_and_repeated_after_a_reposition(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        lab = FakeLab(store, lost=lambda index, attempt, age: index == 2 and attempt == 0 and age > 5.0)
        driver = new_driver(
            store, optimizer="grid", optimizer_settings={"max_evaluations": 4}, protocol="online", protocol_settings={}
        )
        result = lab.run(driver)
        records = store.evaluations("run")
        assert [(r.index, r.attempt, r.voided) for r in records] == [
            (0, 0, False), (1, 0, False), (2, 0, True), (2, 1, False), (3, 0, False),
        ]  # fmt: skip
        assert "visibility lost" in records[2].reason and records[2].speed_mps is None
        assert records[2].x == records[3].x
        assert result.status is Status.BUDGET_EXHAUSTED
        assert [e.x for e in result.history] == [r.x for r in records if not r.voided]
        assert all(e.value is not None for e in result.history)
        # After the void: report, then reposition, then the same gait again as attempt 1.
        i = next(k for k, c in enumerate(lab.log) if isinstance(c, Report) and c.record.voided)
        assert isinstance(lab.log[i + 1], Reposition) and lab.log[i + 1].attempt == 1
        assert lab.log[i + 2] == SendGait(records[2].x, 2, 1)
        assert lab.log[i].progress.voided_evaluations == 1
        # online protocol: no reposition otherwise.
        assert sum(isinstance(c, Reposition) for c in lab.log) == 1


def test_a_point_voided_max_attempts_times_fails_the_run(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        lab = FakeLab(store, lost=lambda index, attempt, age: index == 1 and age > 1.0)
        result = lab.run(new_driver(store, max_attempts=3))
        assert result.status is Status.FAILED
        assert "voided 3 times" in result.message and "visibility lost" in result.message
        assert result.evaluations == 1
        run = store.run("run")
        assert run.finished and run.status is Status.FAILED and run.message == result.message
        assert [(r.index, r.attempt) for r in store.evaluations("run")] == [(0, 0), (1, 0), (1, 1), (1, 2)]


def crash_at_report(k):
    """Crash after the k-th evaluation is stored, before the next gait goes out."""
    seen = []

    def crash(event):
        if isinstance(event, Report):
            seen.append(event)
        return len(seen) == k

    return crash


# Factories of crash predicates (fresh state per test).
CRASHES = {
    "before the first gait": lambda: lambda event: isinstance(event, SendGait),
    "after report 7": lambda: crash_at_report(7),
    "mid evaluation": lambda: lambda event: event == ("observation", 250),
}


@pytest.mark.parametrize("where", list(CRASHES))
def test_resume_after_a_crash_loses_and_duplicates_nothing(tmp_path, where):
    with RunStore(tmp_path / "reference.sqlite") as store:
        reference = FakeLab(store).run(new_driver(store))

    path = tmp_path / "crashing.sqlite"
    store = RunStore(path)
    lab = FakeLab(store, crash=CRASHES[where]())
    with pytest.raises(Crash):
        lab.run(new_driver(store))
    before = store.evaluations("run")
    store.close()  # the process is gone; only the file remains

    with RunStore(path) as store:
        [unfinished] = store.find_unfinished(world="flat")
        assert unfinished.run_id == "run"
        driver = EvaluationDriver.resume(store, "run", wall_clock=lambda: 1.8e9)
        assert driver.optimizer.result().evaluations == len(before)
        lab.store, lab.crash = store, (lambda event: False)
        result = lab.run(driver)
        after = store.evaluations("run")
        assert after[: len(before)] == before  # nothing re-evaluated
        assert [r.index for r in after] == list(range(len(after)))  # none lost, none doubled
        assert result == reference
        assert [(r.x, r.speed_mps) for r in after] == [(e.x, e.value) for e in reference.history]
        assert store.run("run").finished
        with pytest.raises(ValueError, match="finished"):
            EvaluationDriver.resume(store, "run")


def test_crash_after_the_last_record_but_before_closing_the_run(tmp_path):
    class DyingStore(RunStore):
        def mark_finished(self, run_id, status, message):
            raise Crash

    path = tmp_path / "s.sqlite"
    store = DyingStore(path)
    with pytest.raises(Crash):
        FakeLab(store).run(new_driver(store, optimizer="grid", optimizer_settings={"max_evaluations": 3}))
    store.close()
    with RunStore(path) as store:
        driver = EvaluationDriver.resume(store, "run")
        [finished] = driver.start(99.0)
        assert isinstance(finished, Finished) and finished.result.status is Status.BUDGET_EXHAUSTED
        assert store.run("run").finished and len(store.evaluations("run")) == 3


def test_resume_optimizer_replays_the_valid_log(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        lab = FakeLab(store, lost=lambda index, attempt, age: index == 1 and attempt == 0 and age > 0.5)
        result = lab.run(new_driver(store))
        optimizer = resume_optimizer(store, "run")
        assert optimizer.result() == result
        fresh = replay(make_optimizer("powell"), [(e.x, e.value) for e in result.history])
        assert fresh.result() == result


def test_driver_rejects_events_out_of_turn(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = new_driver(store)
        with pytest.raises(RuntimeError, match="no reposition pending"):
            driver.on_repositioned(0.0)
        assert driver.on_observation(0.0, 0.0, 0.0, True, True) == []  # not started: ignored
        [reposition] = driver.start(0.0)
        assert reposition == Reposition(0, 0)
        with pytest.raises(RuntimeError, match="already"):
            driver.start(0.0)
        with pytest.raises(ValueError, match="frequency_hz"):
            new_driver(store, run_id="other", frequency_hz=0.0)
        with pytest.raises(ValueError, match="xtol"):
            new_driver(store, run_id="other", optimizer_settings={"xtol": 2.0})


def test_a_silent_tracker_voids_the_evaluation_on_the_sim_clock(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = new_driver(store, protocol="online", protocol_settings={"gap_timeout_s": 0.5})
        [send] = driver.start(10.0)
        assert isinstance(send, SendGait)
        assert driver.on_observation(10.1, 0.0, 0.0, True, True) == []
        assert driver.on_time(10.5) == []
        [report] = driver.on_time(10.7)
        assert report.record.voided and "no observation" in report.record.reason
        assert "tracker_node" in report.record.reason and "/tracker/observation" in report.record.reason
        assert report.record.end_xy_m is None
        assert driver.on_time(20.0) == []  # pending: no attempt is burnt while the tracker stays silent
        assert driver.on_observation(30.0, 0.0, 0.0, True, True) == [Reposition(0, 1)]
        assert [(r.index, r.attempt, r.voided) for r in store.evaluations("run")] == [(0, 0, True)]
        assert driver.optimizer.result().evaluations == 0


# --- evaluation integrity (issue 10) ------------------------------------------------------
def _online_driver(store, **settings):
    return new_driver(store, protocol="online", protocol_settings={"settle_s": 1.0, "measure_s": 1.0, **settings})


def _measure(driver, x, t0, t1, step=0.1):
    """Observations every ``step`` s from t0 to t1 (robot at 0.1 m/s along x); the commands they return."""
    out = []
    t = t0
    while t <= t1 + 1e-9 and not any(isinstance(c, Report) for c in out):
        out += driver.on_observation(round(t, 6), 0.1 * t, 0.0, True, True)
        t += step
    return out


def test_an_evaluation_is_valid_only_when_the_cpg_reported_its_gait_running(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = _online_driver(store)
        [send] = driver.start(0.0)
        driver.on_cpg_gait(0.0, None, True)  # the power-on gait at the send tick: history
        assert driver.on_cpg_gait(0.01, send.x, False) == []
        [report, nxt] = _measure(driver, send.x, 0.1, 2.5)
        assert not report.record.voided and isinstance(nxt, SendGait)
        # the next gait is never reported running (lost on the radio): voided, repeated after a reposition
        [report, reposition] = _measure(driver, nxt.x, 2.1, 4.5)
        assert report.record.voided and "never" in report.record.reason and "/cpg/gait" in report.record.reason
        assert reposition == Reposition(1, 1)


def test_a_cpg_restart_or_another_gait_inside_the_window_voids_it(tmp_path):
    """Regression (issue 10): a CPG restarted mid-evaluation came back with its start-up gait and the
    evaluation was stored VALID although most of its window ran another gait."""
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = _online_driver(store)
        [send] = driver.start(0.0)
        driver.on_cpg_gait(0.01, send.x, False)
        _measure(driver, send.x, 0.1, 1.4)
        [report] = driver.on_cpg_gait(1.5, (0.5, 0.75, 0.5), True)  # restarted with its start-up gait
        assert report.record.voided and "cpg_node reported gait" in report.record.reason
        assert driver.on_observation(1.6, 0.16, 0.0, True, True) == [Reposition(0, 1)]
        [resend] = driver.on_repositioned(1.6)
        driver.on_cpg_gait(1.61, resend.x, False)
        _measure(driver, resend.x, 1.7, 2.5)
        [report] = driver.on_cpg_gait(2.6, resend.x, True)  # same gait, but an MCU restart nobody asked for
        assert report.record.voided and "restarted" in report.record.reason
        assert [(r.index, r.attempt, r.voided) for r in store.evaluations("run")] == [(0, 0, True), (0, 1, True)]


def test_a_reposition_the_run_did_not_ask_for_voids_the_window(tmp_path):
    """Regression (issue 10): a teleport inside a measuring window left the evaluation VALID."""
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = new_driver(store, protocol="reset", protocol_settings={"settle_s": 1.0, "measure_s": 1.0})
        [reposition] = driver.start(0.0)
        assert driver.on_sim_repositioned(0.0) == []  # ours, reported before the service's answer
        [send] = driver.on_repositioned(0.0)
        assert driver.on_sim_repositioned(0.0) == []  # ours, reported after it
        driver.on_cpg_gait(0.01, send.x, False)
        _measure(driver, send.x, 0.1, 1.5)
        [report] = driver.on_sim_repositioned(1.5)
        assert report.record.voided and "repositioned at t = 1.500 s by someone else" in report.record.reason
        assert driver.on_observation(1.6, 0.0, 0.0, True, True) == [Reposition(0, 1)]


def test_a_disturbance_voids_only_an_evaluation_under_way(tmp_path):
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = _online_driver(store)
        assert driver.on_disturbance(0.0, "sim time went back") == []  # not started
        [send] = driver.start(5.0)
        [report] = driver.on_disturbance(0.0, "sim time went back from t = 5.1 s to 0.000 s: sim_bridge restarted")
        assert report.record.voided and "sim_bridge restarted" in report.record.reason
        assert driver.on_disturbance(0.1, "again") == []  # pending: nothing under way


def test_simulation_resets_wait_for_the_frame_pattern_and_restart_the_cpg_at_the_reposition_tick(tmp_path):
    """15 Hz frames on 10 ms ticks repeat every 20 ticks: the reset waits (at most 2 frames) for such a tick."""
    from optimizer_node.driver import frame_pattern_ticks

    assert frame_pattern_ticks(15.0) == 20 and frame_pattern_ticks(16.0) == 25 and frame_pattern_ticks(10.0) == 10
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = new_driver(store, protocol="simulation", protocol_settings={"settle_s": 0.5, "measure_s": 0.5})
        frame_ticks = [-(-k * 100 // 15) for k in range(60)]
        assert driver.on_observation(0.0, 0, 0, True, True) == []
        [reposition] = driver.start(0.0)
        [send] = driver.on_repositioned(0.0)
        assert send.restart and send.apply_at_s == 0.0
        driver.on_cpg_gait(0.0, send.x, True)  # the requested restart, at the reposition tick: no void
        ended = None
        for k in range(1, 60):
            t = frame_ticks[k] / 100
            commands = driver.on_observation(t, 0.1 * t, 0.0, True, True)
            if ended is None and any(isinstance(c, Report) for c in commands):
                ended = k
                assert not commands[0].record.voided
                assert not any(isinstance(c, Reposition) for c in commands), f"frame {k} is no pattern tick"
            elif ended is not None and commands:
                assert commands == [Reposition(1, 0)]
                assert frame_ticks[k] % 20 == 0 and k - ended <= 2
                break
        else:
            pytest.fail(f"no reset after the evaluation that ended at frame {ended}")


@pytest.mark.parametrize("latency_s", [0.0, 0.02, 0.5])
def test_the_requested_reset_is_recognised_however_late_the_radio_delivers_it(tmp_path, latency_s):
    """Regression (issue 22): with --link-latency-ms 20 every `simulation` evaluation was voided as an
    unrequested restart, because the protocol's own reset ran 20 ms after the reposition tick."""
    with RunStore(tmp_path / "s.sqlite") as store:
        driver = new_driver(store, protocol="simulation", protocol_settings={"settle_s": 1.0, "measure_s": 1.0})
        [reposition] = driver.start(0.0)
        [send] = driver.on_repositioned(0.0)
        assert send.restart
        assert driver.on_cpg_gait(latency_s, send.x, True) == []  # the reset asked for
        [report, *_] = _measure(driver, send.x, 0.1, 2.5)
        assert not report.record.voided, report.record.reason
        [resend] = driver.on_repositioned(report.record.sim_time_end_s)
        t_sent = report.record.sim_time_end_s
        assert driver.on_cpg_gait(t_sent + latency_s, resend.x, True) == []
        [report] = driver.on_cpg_gait(t_sent + latency_s + 0.3, resend.x, True)  # a second one: nobody asked
        assert report.record.voided and "unrequested restart" in report.record.reason
