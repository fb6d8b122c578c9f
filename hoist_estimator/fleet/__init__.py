"""Many bags at once: the tasks of ``hoist-estimator batch``, their results table and the
friction trend of each crane across lifts.

ROS-free. Each bag is one task that calls the serial command's own entry point (``replay``,
``calibrate``, ``diagnose``: the module's ``run(args)``) with the options the user gave, so a
batch gives the serial results and an option added to a command reaches the batch too. dask
is imported only where the tasks are scheduled (:mod:`hoist_estimator.fleet.schedule`).

* :mod:`~hoist_estimator.fleet.bags`: finding the bags under the given paths, the lift's date.
* :mod:`~hoist_estimator.fleet.tasks`: one bag's task and its outcome.
* :mod:`~hoist_estimator.fleet.table`: the results table (one row per bag and crane).
* :mod:`~hoist_estimator.fleet.trend`: each crane's fitted friction against the lift date.
* :mod:`~hoist_estimator.fleet.schedule`: the tasks on a dask.distributed cluster.
"""
from hoist_estimator.fleet.bags import find_bags, lift_start_ns
from hoist_estimator.fleet.table import result_rows, write_table
from hoist_estimator.fleet.tasks import BagOutcome, BagTask, run_bag
from hoist_estimator.fleet.trend import friction_trend, plot_trend, write_trend

__all__ = ["find_bags", "lift_start_ns", "BagTask", "BagOutcome", "run_bag", "result_rows",
           "write_table", "friction_trend", "write_trend", "plot_trend"]
