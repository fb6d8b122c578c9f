"""``--topics FILE``: the topic map of the bag commands (``replay``, ``calibrate``,
``diagnose``, ``batch``): which topic and standard message type each input is in
(:mod:`hoist_estimator.io.topic_map`)."""
from __future__ import annotations

import argparse

TOPICS_HELP = ("topic map: a YAML file with an inputs: section, or the node's parameters file "
               "(inputs: under ros__parameters), e.g. config/hook_load_estimator."
               "standard_messages.params.yaml for a bag of sensor_msgs/Imu, nav_msgs/Odometry, "
               "WrenchStamped and JointState inputs; default: the package's own messages on "
               "/mru/motion, /crane/<c>/load_pin, /crane/<c>/state")


def add_topics_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--topics FILE``."""
    p.add_argument("--topics", default=None, metavar="FILE", help=TOPICS_HELP)


def topic_map(path: str | None, cfg):
    """The topic map of ``--topics`` (None: the default map). A bad file is an InputError
    (one line, exit 1)."""
    if path is None:
        return None
    from hoist_estimator.io.topic_map import load_topic_map

    return load_topic_map(path, cfg)
