"""rclpy nodes in a context of their own, for the command-line tools (echo, play, node), and
the estimator node as a child process that says when it is ready (``make demo``, tests)."""
from __future__ import annotations

import collections
import contextlib
import subprocess
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.signals import SignalHandlerOptions

__all__ = ["own_node", "NODE_READY", "NodeProcess"]

NODE_READY = "ready: model loaded, inputs subscribed"
"""What ``hoist-estimator node`` logs (INFO, on stderr) once its model is loaded (the numba
kernels compiled or read from their cache) and its subscriptions and publishers exist."""


@contextlib.contextmanager
def own_node(name: str, ros_args: list[str] | None = None, **node_kwargs: Any) -> Iterator[Any]:
    """An rclpy node in a context of its own, without rclpy's signal handlers (so Ctrl-C
    raises KeyboardInterrupt as usual in the caller's loop); destroyed on exit.

    ``ros_args`` are what followed ``--ros-args`` on a command line (``-r __ns:=/vessel1``,
    remapping); ``node_kwargs`` go to ``rclpy.create_node`` (default: no parameter services,
    no rosout).

    Raises
    ------
    InputError
        ``ros_args`` that rcl does not accept (one line).
    """
    context = Context()
    args = [name, "--ros-args", *ros_args] if ros_args else None
    try:
        rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001 - rcl reports bad arguments as several types
        from hoist_estimator.errors import InputError

        raise InputError(f"bad ROS arguments {' '.join(ros_args or [])!r}: "
                         f"{' '.join(str(err).split())[:300]}") from None
    node = None
    kwargs = {"start_parameter_services": False, "enable_rosout": False, **node_kwargs}
    try:
        node = rclpy.create_node(name, context=context, **kwargs)
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        context.try_shutdown()


class NodeProcess:
    """``hoist-estimator node`` (or any command that logs :data:`NODE_READY`) in a child process.

    Its stderr (where rclpy logs) is read by a thread from the start, so the pipe never fills
    and blocks the node; the lines are kept (``lines``, with their arrival time) and each is
    handed to ``on_line`` if given. Stdout is discarded.

    Parameters
    ----------
    cmd : sequence of str
        The full command, e.g. ``[sys.executable, "-m", "hoist_estimator.cli", "node"]``
        (a prefix such as ``ip netns exec NAME`` is fine).
    env : dict, optional
        The child's environment.
    on_line : callable(str), optional
        Called with every stderr line (without its newline), in the reader thread.
    keep : int
        Lines kept (the newest).
    """

    def __init__(self, cmd: Sequence[str], env: dict | None = None,
                 on_line: Callable[[str], None] | None = None, keep: int = 5000,
                 **popen_kwargs: Any) -> None:
        self.started = time.monotonic()
        self.ready_at: float | None = None
        self.lines: collections.deque[tuple[float, str]] = collections.deque(maxlen=keep)
        self._on_line = on_line
        self._ready = threading.Event()
        self._lock = threading.Lock()
        self.proc = subprocess.Popen(list(cmd), env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, errors="replace",
                                     **popen_kwargs)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for raw in self.proc.stderr:
            line = raw.rstrip("\n")
            now = time.monotonic()
            with self._lock:
                self.lines.append((now, line))
            if NODE_READY in line and not self._ready.is_set():
                self.ready_at = now
                self._ready.set()
            if self._on_line is not None:
                try:
                    self._on_line(line)
                except Exception:  # noqa: BLE001 - a display callback must not stop reading
                    pass
        self._ready.set()  # EOF: the process ended (wait_ready tells the two apart)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def poll(self) -> int | None:
        return self.proc.poll()

    def wait_ready(self, timeout: float) -> float:
        """Block until the node logged :data:`NODE_READY`; return the seconds since start.

        Raises
        ------
        RuntimeError
            The process ended first, or ``timeout`` [s] passed; the message says which, with
            the last lines the node logged.
        """
        self._ready.wait(timeout)
        if self.ready_at is not None:
            return self.ready_at - self.started
        if self.proc.poll() is not None or not self._reader.is_alive():
            self.proc.wait()
            raise RuntimeError(f"the node exited with code {self.proc.returncode} before it "
                               f"was ready; its last output:\n{self.tail()}")
        raise RuntimeError(f"the node was not ready after {timeout:g} s (it loads the model "
                           f"first: `make setup` compiles it into numba's cache); its last "
                           f"output:\n{self.tail()}")

    def tail(self, n: int = 20) -> str:
        """The last ``n`` stderr lines, one string."""
        with self._lock:
            rows = list(self.lines)[-n:]
        return "\n".join(line for _, line in rows) or "(nothing)"

    def text(self) -> str:
        """Every kept stderr line, one string."""
        with self._lock:
            return "\n".join(line for _, line in self.lines)

    def stop(self, timeout: float = 10.0, sig: int | None = None) -> int:
        """Ask the node to stop (SIGINT, or ``sig``), kill it after ``timeout`` [s]; return
        its exit code once its output has been read to the end."""
        import signal

        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT if sig is None else sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(5.0)
        return self.proc.returncode

    def kill(self) -> int:
        """SIGKILL (as a crash would), then wait."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self._reader.join(5.0)
        return self.proc.returncode
