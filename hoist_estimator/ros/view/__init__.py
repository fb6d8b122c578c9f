"""``hoist-estimator view``: a live, read-only web page of the estimator's outputs, and an
optional Foxglove WebSocket server fed by the same subscriber.

=====================  ============================================================
:mod:`.state`          what the page shows (ROS-free, thread-safe, tonnes)
:mod:`.subscriber`     the rclpy subscriptions that feed it
:mod:`.server`         the aiohttp server: page, files, server-sent events
:mod:`.foxglove_bridge` the Foxglove SDK WebSocket server (CDR + ros2msg schemas)
:mod:`.app`            the command: all of the above, until Ctrl-C
``static/``            the page (HTML, JavaScript, CSS; no external resources)
=====================  ============================================================
"""
