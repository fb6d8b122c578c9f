"""Play a bag's sensor topics from a node in namespace NS, under relative names.

usage: play_ns.py BAG RATE NS

/mru/motion in the bag is published on NS/mru/motion, and so on (BagPlayer with
relative_topics); waits up to 40 s for the subscribers. Prints the play statistics as JSON.
"""
import json
import sys

from hoist_estimator.ros.bag_player import BagPlayer
from hoist_estimator.ros.session import own_node


def main():
    bag, rate, ns = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    with own_node("hoist_ns_player", namespace=ns) as node:
        stats = BagPlayer(bag, rate=rate, node=node, relative_topics=True,
                          wait_for_subscribers=40.0, progress=False).play()
    print(json.dumps(stats.as_dict()), flush=True)


if __name__ == "__main__":
    main()
