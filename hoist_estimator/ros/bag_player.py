"""Play a bag's sensor topics onto DDS with their recorded timing (a live ``ros2 bag play``).

The schedule follows the bag (log) time of each message: message *k* of a pass is published at
``t_wall(k) = t_wall(0) + (t_bag(k) - t_bag(0)) / rate``, with ``time.monotonic`` and
``time.sleep``; how late each publish was against that schedule is the *lag*, kept in the
returned :class:`PlayStats`. Messages are decoded with rosbags and converted field by field to
rclpy messages, so header stamps are published exactly as recorded (the player does not
restamp). Ground truth (``/truth/...``) is never published.

Each topic is published with the QoS recorded in the bag (the profile its publisher offered:
sensor topics best effort / keep last 5 as REP 2003 asks); a topic without recorded QoS gets the
sensor-data profile if it is a sensor topic and reliable / keep last 10 otherwise.
"""
from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import rclpy
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

from hoist_estimator.ros.session import own_node
from hoist_estimator.errors import BagError, InputError
from hoist_estimator.io.bags import QosInfo, TopicInfo, open_bag, read_messages
from hoist_estimator.ros.convert import from_rosbags, message_class
from hoist_estimator.ros.qos import clock_qos, estimate_qos, qos_from_info, sensor_qos

__all__ = [
    "SENSOR_TOPICS",
    "TRUTH_PREFIX",
    "PlayStats",
    "BagPlayer",
    "is_sensor_topic",
    "topic_qos",
]

SENSOR_TOPICS = ("/mru/motion", "/crane/*/load_pin", "/crane/*/state")
"""Topics played by default (``*`` matches one name segment)."""

TRUTH_PREFIX = "/truth/"
"""Ground-truth topics written by the simulator; never published."""

_NS_PER_S = 1_000_000_000
_SLEEP_SLICE_S = 0.1    # longest single sleep [s] (progress updates, stop requests)
_PROGRESS_PERIOD_S = 0.2
_SETTLE_S = 0.3         # after publishers matched: let the subscribers' side match too [s]


def _pattern(pattern: str) -> re.Pattern[str]:
    parts = (re.escape(x).replace(r"\*", "[^/]+") for x in pattern.split("/"))
    return re.compile("/".join(parts) + r"\Z")


_SENSOR_RES = tuple(_pattern(x) for x in SENSOR_TOPICS)


def is_sensor_topic(topic: str) -> bool:
    """True for ``/mru/motion``, ``/crane/<crane>/load_pin`` and ``/crane/<crane>/state``."""
    return any(x.match(topic) for x in _SENSOR_RES)


def topic_qos(info: TopicInfo) -> Any:
    """rclpy QoS to publish a bag topic with.

    The offered profile recorded in the bag; if the bag recorded several differing ones:
    reliable if any was reliable, transient local only if all were, the largest depth. Without
    recorded QoS: :func:`~hoist_estimator.ros.qos.sensor_qos` for sensor topics,
    :func:`~hoist_estimator.ros.qos.estimate_qos` (reliable, keep last 10) otherwise.
    """
    if not info.qos:
        return sensor_qos() if is_sensor_topic(info.name) else estimate_qos()
    if all(q == info.qos[0] for q in info.qos):
        return sensor_qos() if info.qos[0].profile == "sensor" else qos_from_info(info.qos[0])
    merged = QosInfo(
        reliability=(
            "reliable" if any(q.reliability == "reliable" for q in info.qos) else "best_effort"
        ),
        durability=(
            "transient_local"
            if all(q.durability == "transient_local" for q in info.qos)
            else "volatile"
        ),
        history="keep_last",
        depth=max(q.depth for q in info.qos),
    )
    return qos_from_info(merged)


@dataclass
class PlayStats:
    """What a :meth:`BagPlayer.play` run published.

    Attributes
    ----------
    counts : dict of str to int
        Messages published per topic (every selected topic, 0 if none was published).
    clock_published : int
        ``/clock`` messages published.
    passes : int
        Complete passes through the bag (more than 1 with ``loop``).
    wall_s : float
        Wall time from the first to the last publish [s].
    bag_s : float
        Bag time spanned by the published messages of one pass [s].
    mean_lag_s, max_lag_s : float
        Mean and largest delay of a publish behind its schedule [s] (0 if nothing published).
    subscribers_matched : bool or None
        With ``wait_for_subscribers``: whether every topic had a subscriber before playing.
    interrupted : bool
        Stopped by Ctrl-C or :meth:`BagPlayer.stop` before the end.
    """

    counts: dict[str, int] = field(default_factory=dict)
    clock_published: int = 0
    passes: int = 0
    wall_s: float = 0.0
    bag_s: float = 0.0
    mean_lag_s: float = 0.0
    max_lag_s: float = 0.0
    subscribers_matched: bool | None = None
    interrupted: bool = False

    @property
    def total(self) -> int:
        """Messages published, all topics (``/clock`` not counted)."""
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, Any]:
        """Plain dict (for ``--json``)."""
        return {
            "counts": dict(self.counts),
            "total": self.total,
            "clock_published": self.clock_published,
            "passes": self.passes,
            "wall_s": self.wall_s,
            "bag_s": self.bag_s,
            "mean_lag_s": self.mean_lag_s,
            "max_lag_s": self.max_lag_s,
            "subscribers_matched": self.subscribers_matched,
            "interrupted": self.interrupted,
        }


class BagPlayer:
    """Publish a bag's topics onto DDS at their recorded timing.

    Parameters
    ----------
    path : str or pathlib.Path
        The bag (rosbag2 directory, ``.mcap`` or ``.db3``).
    topics : sequence of str, optional
        Topics or patterns (``*`` matches one name segment, e.g. ``/crane/*/load_pin``) to
        play. Default: the bag's sensor topics (:data:`SENSOR_TOPICS`). ``/truth/...`` topics
        are refused.
    rate : float
        Playback speed factor [-]: 2 plays twice as fast as recorded.
    publish_clock : bool
        Also publish ``rosgraph_msgs/Clock`` on ``/clock`` (best effort, keep last 1), the bag
        time of each message just before it, for nodes with ``use_sim_time``.
    loop : bool
        Start over at the end of the bag, until Ctrl-C or :meth:`stop`.
    delay : float
        Wait this long [s] after creating the publishers before the first message (DDS
        discovery).
    wait_for_subscribers : float
        Wait up to this long [s] until every played topic has a matched subscriber (then a
        short settling time) before the first message; 0 to not wait.
    node : rclpy.node.Node, optional
        Publish through this node (the caller keeps it); default: a node of the player's own,
        in its own rclpy context.
    progress : bool, optional
        Show a progress line on stderr; default: only when stderr is a terminal.
    relative_topics : bool
        Publish each topic under its name relative to the node's namespace (the leading
        ``/`` dropped), so a player node in ``/vessel1`` publishes ``/mru/motion`` on
        ``/vessel1/mru/motion``; default: the recorded (absolute) names. ``/clock`` stays
        absolute.

    Raises
    ------
    BagError
        The bag cannot be read, or a requested topic is not in it.
    InputError
        ``rate`` not positive/finite, negative ``delay``/``wait_for_subscribers``, a
        ``/truth`` topic requested, no topic selected, or a type unknown to rclpy (raised by
        :meth:`play`).

    Examples
    --------
    >>> stats = BagPlayer("lift.bag", rate=2.0).play()                  # doctest: +SKIP
    >>> stats.counts["/mru/motion"]                                     # doctest: +SKIP
    3000
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        topics: Sequence[str] | None = None,
        rate: float = 1.0,
        publish_clock: bool = False,
        loop: bool = False,
        *,
        delay: float = 0.0,
        wait_for_subscribers: float = 0.0,
        node: Any = None,
        progress: bool | None = None,
        relative_topics: bool = False,
    ) -> None:
        rate = float(rate)
        if not (math.isfinite(rate) and rate > 0):
            raise InputError(f"rate must be a positive number, got {rate}")
        if not delay >= 0 or not wait_for_subscribers >= 0:
            raise InputError("delay and wait_for_subscribers must be >= 0 s")
        self.path = Path(path)
        self.rate = rate
        self.publish_clock = bool(publish_clock)
        self.loop = bool(loop)
        self.delay = float(delay)
        self.wait_for_subscribers = float(wait_for_subscribers)
        self._node = node
        self.progress = progress
        self.relative_topics = bool(relative_topics)
        self._stop = threading.Event()
        self.info = open_bag(self.path, verify=False)
        self.topics = self._select(topics)

    # ----------------------------------------------------------------------------------------

    def _select(self, requested: Sequence[str] | None) -> list[str]:
        present = list(self.info.topics)
        if requested is None:
            chosen = [x for x in present if is_sensor_topic(x)]
            if not chosen:
                raise InputError(
                    f"bag {self.path} has no sensor topics ({', '.join(SENSOR_TOPICS)}); "
                    f"topics: {', '.join(present) or '(none)'}"
                )
            return chosen
        if isinstance(requested, str):
            requested = [requested]
        chosen = []
        for pattern in requested:
            if pattern.startswith(TRUTH_PREFIX) or pattern.rstrip("/") == TRUTH_PREFIX.rstrip("/"):
                raise InputError(f"{pattern}: ground-truth topics are never published")
            regex = _pattern(pattern)
            matches = [x for x in present if regex.match(x)]
            if not matches:
                raise BagError(
                    f"bag {self.path} has no topic {pattern}; "
                    f"topics: {', '.join(present) or '(none)'}"
                )
            chosen.extend(x for x in matches if x not in chosen and not x.startswith(TRUTH_PREFIX))
        if not chosen:
            raise InputError(f"no topic to play in bag {self.path} (ground truth is never played)")
        return chosen

    def stop(self) -> None:
        """Ask a running :meth:`play` (in another thread) to stop after the current message."""
        self._stop.set()

    # ----------------------------------------------------------------------------------------

    def play(self) -> PlayStats:
        """Publish the selected topics; block until the end (or Ctrl-C / :meth:`stop`).

        Returns
        -------
        PlayStats
            Counts per topic and timing; ``interrupted`` is True after Ctrl-C (which is not
            re-raised: the publishers are destroyed and the statistics returned).
        """
        self._stop.clear()
        classes = {topic: message_class(self.info.topics[topic].msgtype) for topic in self.topics}
        if self._node is not None:
            return self._play_on(self._node, classes)
        with own_node(f"hoist_bag_player_{os.getpid()}") as node:
            return self._play_on(node, classes)

    def _play_on(self, node: Any, classes: dict[str, type]) -> PlayStats:
        stats = PlayStats(counts={topic: 0 for topic in self.topics})
        publishers = {
            topic: node.create_publisher(
                cls, topic.lstrip("/") if self.relative_topics else topic,
                topic_qos(self.info.topics[topic]))
            for topic, cls in classes.items()
        }
        clock_pub = None
        if self.publish_clock:
            clock_pub = node.create_publisher(Clock, "/clock", clock_qos())
        show = sys.stderr.isatty() if self.progress is None else bool(self.progress)
        progress = _Progress(sys.stderr, self.info.duration_s) if show else None
        lag_sum = 0.0
        first_wall = last_wall = None
        last_clock_ns = None
        try:
            self._prepare(publishers, stats)
            while not self._stop.is_set():
                pass_first = None
                pass_start = 0.0
                finished = True
                with contextlib.closing(read_messages(self.path, self.topics)) as messages:
                    for topic, t_ns, raw in messages:
                        msg = from_rosbags(raw, classes[topic])
                        if pass_first is None:
                            pass_first, pass_start = t_ns, time.monotonic()
                        bag_s = (t_ns - pass_first) / _NS_PER_S
                        target = pass_start + bag_s / self.rate
                        if not self._sleep_until(target, progress, stats, bag_s):
                            finished = False
                            break
                        lag = max(0.0, time.monotonic() - target)
                        new_time = last_clock_ns is None or t_ns > last_clock_ns
                        if clock_pub is not None and new_time:
                            clock_pub.publish(_clock_message(t_ns))
                            last_clock_ns = t_ns
                            stats.clock_published += 1
                        publishers[topic].publish(msg)
                        last_wall = time.monotonic()
                        first_wall = last_wall if first_wall is None else first_wall
                        stats.counts[topic] += 1
                        lag_sum += lag
                        stats.max_lag_s = max(stats.max_lag_s, lag)
                        stats.bag_s = max(stats.bag_s, bag_s)
                        if progress is not None:
                            progress.update(stats, bag_s, lag)
                if not finished:
                    break
                stats.passes += 1
                if not self.loop or pass_first is None:
                    break
            if self._stop.is_set():
                stats.interrupted = True
        except KeyboardInterrupt:
            stats.interrupted = True
        finally:
            if progress is not None:
                progress.close()
            for pub in publishers.values():
                node.destroy_publisher(pub)
            if clock_pub is not None:
                node.destroy_publisher(clock_pub)
        if stats.total:
            stats.mean_lag_s = lag_sum / stats.total
        if first_wall is not None and last_wall is not None:
            stats.wall_s = last_wall - first_wall
        return stats

    def _prepare(self, publishers: dict[str, Any], stats: PlayStats) -> None:
        if self.wait_for_subscribers > 0:
            deadline = time.monotonic() + self.wait_for_subscribers
            matched = False
            while not self._stop.is_set():
                matched = all(p.get_subscription_count() > 0 for p in publishers.values())
                if matched or time.monotonic() >= deadline:
                    break
                time.sleep(0.02)
            stats.subscribers_matched = matched
            if matched:
                time.sleep(_SETTLE_S)
        if self.delay > 0:
            time.sleep(self.delay)

    def _sleep_until(
        self, target: float, progress: _Progress | None, stats: PlayStats, bag_s: float
    ) -> bool:
        """Sleep until ``target`` (monotonic [s]); False if asked to stop meanwhile."""
        while True:
            if self._stop.is_set():
                return False
            remaining = target - time.monotonic()
            if remaining <= 0:
                return True
            time.sleep(min(remaining, _SLEEP_SLICE_S))
            if progress is not None and remaining > _SLEEP_SLICE_S:
                progress.update(stats, bag_s, None)

def _clock_message(t_ns: int) -> Any:
    """``rosgraph_msgs/Clock`` holding the bag time ``t_ns`` [ns since epoch]."""
    sec, nanosec = divmod(int(t_ns), _NS_PER_S)
    return Clock(clock=Time(sec=sec, nanosec=nanosec))


class _Progress:
    """One self-overwriting status line on a terminal, at most every 0.2 s."""

    def __init__(self, stream: IO[str], span_s: float) -> None:
        self.stream = stream
        self.span_s = span_s
        self.last = -math.inf
        self.width = 0

    def update(self, stats: PlayStats, bag_s: float, lag: float | None) -> None:
        now = time.monotonic()
        if now - self.last < _PROGRESS_PERIOD_S:
            return
        self.last = now
        share = f" ({100 * bag_s / self.span_s:3.0f} %)" if self.span_s > 0 else ""
        lag_text = "" if lag is None else f", lag {1e3 * lag:.1f} ms"
        text = (
            f"playing {bag_s:7.2f} / {self.span_s:.2f} s{share}, "
            f"{stats.total} msgs{lag_text}, max lag {1e3 * stats.max_lag_s:.1f} ms"
        )
        self.width = max(self.width, len(text))
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()

    def close(self) -> None:
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.stream.flush()
