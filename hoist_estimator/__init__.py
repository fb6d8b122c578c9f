"""hoist_estimator: live hook-load estimation for offshore heavy-lift crane vessels.

The source package and the ROS 2 message module generated from ``msg/`` share the name
``hoist_estimator``. In a venv the generated module lives in a separate prefix (see the
Makefile), so this package extends its ``__path__`` with every other ``hoist_estimator``
folder on ``sys.path``; ``hoist_estimator.msg`` then imports from there. After a colcon
build both live in one folder and the extension is a no-op.
"""
from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)

__version__ = "0.1.0"
