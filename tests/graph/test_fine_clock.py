"""/clock ticks at the telemetry rate inside each lock-step, after the data it covers.

The flight-sequence node ticks flight.separation_start + k / graph.telemetry_rate_hz; the boundary
ticks (every graph.step) open the lock-steps, the ticks between them start nothing and come only
once every participant has finished the step (its data is out). A user's ``use_sim_time`` timer at
the telemetry period fires on the ticks, in order, and never sees the clock ahead of the attitude
samples; the bag's /clock has the telemetry spacing and its data topics are those of a run whose
clock ticked once per step (a regression check against the recorded counts of that cadence).
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import QuaternionStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from oedipus_ros import cdr
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.ros import qos, timebase, topics
from oedipus_ros.scenario import load_scenario

T0, END = 121.0, 124.0
TELEMETRY_HZ = 20.0
PACE = 0.5  # graph.rate: flight seconds per wall second


class UserTimerNode(Node):
    """What a user writes: a ``use_sim_time`` node with a timer at the telemetry period (default
    QoS), that also listens to /clock and to /aft/attitude (the newest stamp it has seen)."""

    def __init__(self, context) -> None:  # noqa: ANN001
        super().__init__("user_timer", namespace="/aft", context=context,
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.fired: list[int] = []
        self.ticks: list[int] = []
        self.newest_attitude = -1
        self.attitude_at_fire: list[int] = []
        self.create_subscription(Clock, topics.CLOCK, lambda m: self.ticks.append(timebase.from_msg(m.clock)), 10)
        self.create_subscription(QuaternionStamped, "attitude", self._on_attitude, qos.INPUT, raw=True)
        self.create_timer(1.0 / TELEMETRY_HZ, self._on_timer)

    def _on_attitude(self, data: bytes) -> None:
        self.newest_attitude = max(self.newest_attitude, cdr.stamp_ns(data))

    def _on_timer(self) -> None:
        self.fired.append(self.get_clock().now().nanoseconds)
        self.attitude_at_fire.append(self.newest_attitude)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    bag = tmp_path_factory.mktemp("fine_clock") / "run.mcap"
    # paced at half real time: the ticks spread over wall time (0.1 s apart), as a user sees them
    sc = load_scenario("aft_tether", overrides={"flight.end": str(END), "record.path": str(bag),
                                                "viz.enabled": "false", "graph.rate": str(PACE)})
    assert sc.graph.telemetry_rate_hz == TELEMETRY_HZ
    users: list[UserTimerNode] = []

    def extra(ctx, _params, _ns):  # noqa: ANN001
        users.append(UserTimerNode(ctx))
        return users

    result = run_mission(sc, executor="single", extra_nodes=extra, record=True, domain_id=-1)
    assert result.ok, result.failure
    return result, users[0], bag


def _grid(t0: float, t1: float) -> list[int]:
    dt = timebase.to_ns(1.0 / TELEMETRY_HZ)
    return list(range(timebase.to_ns(t0), timebase.to_ns(t1) + 1, dt))


def test_clock_ticks_at_the_telemetry_period_and_the_steps_stay_lock_steps(run):
    result, user, _ = run
    assert user.ticks == _grid(T0, END)  # 61 ticks, not the 7 step boundaries
    assert result.steps == int((END - T0) / 0.5) + 1  # the lock-steps (boundaries) are what they were


def test_a_use_sim_time_timer_fires_at_the_ticks_in_order_never_ahead_of_the_data(run):
    """The user's timer fires on the ticks (in order, each at most once), and at every fire after the
    first tick the attitude sample of that flight time has arrived (the clock follows the data).

    Each tick is a separate /clock message; whether a timer fires on every one depends on the
    executor getting to it before the next tick (a ROS timer skips the periods a clock jump passes:
    rcl), so the count of fires, and how many fell inside a lock-step, are reported, not asserted:
    the paced ticks after a step boundary can leave in a catch-up burst once the boundary's step is
    done, and on a loaded machine every step's ticks did (seen: fires on the boundaries only). That
    the clock ticks inside the steps is asserted on the ticks the user heard
    (``test_clock_ticks_at_the_telemetry_period_and_the_steps_stay_lock_steps``)."""
    _, user, _ = run
    ticks = _grid(T0, END)
    assert user.fired, "the user's timer never fired"
    assert user.fired == sorted(set(user.fired)) and set(user.fired) <= set(ticks), user.fired
    step_ns = timebase.to_ns(0.5)
    inside = [t for t in user.fired if (t - timebase.to_ns(T0)) % step_ns]
    # the first tick (separation) opens the flight: the initial samples follow it; every later tick
    # follows the samples up to it
    late = [(t, a) for a, t in zip(user.attitude_at_fire, user.fired) if a < t and t > timebase.to_ns(T0)]
    assert not late, late[:5]
    print(f"timer fired on {len(user.fired)} of {len(ticks)} ticks ({len(inside)} inside a step)")


def test_the_bag_has_the_telemetry_spaced_clock_and_the_same_data(run):
    from mcap.reader import make_reader

    _, _, bag = run
    clock, counts = [], {}
    with open(bag, "rb") as f:
        for _s, channel, message in make_reader(f).iter_messages(log_time_order=True):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == topics.CLOCK:
                clock.append(cdr.stamp_ns(message.data))
    assert clock == _grid(T0, END)
    assert set(np.diff(clock)) == {timebase.to_ns(1.0 / TELEMETRY_HZ)}
    n = int((END - T0) * TELEMETRY_HZ) + 1
    for key in ("attitude", "angular_velocity", "angular_momentum", "boom_modes", "energy", "magnetometer",
                "coning_true", "coning_measured"):
        assert counts[topics.ns_topics("aft")[key]] == n, key
    assert counts[topics.ns_topics("aft")["tether_force"]] == int((END - T0) / 0.5)  # one per step, as before
