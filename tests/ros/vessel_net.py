"""A small vessel network on this machine: network namespaces for the sensors, the estimator
node and a monitor, each with one veth link to a bridge in a fourth namespace (the switch).

Everything lives in namespaces the test creates: no interface, address or route is added to
the machine's own namespace. Names carry the creating process's id (``hx<pid><role>``), so a
network left by a killed run is recognised and removed by the next run (:func:`sweep_leftovers`).

::

    hx<pid>sen  eth0 10.213.0.1/24 --- sen-p ┐
    hx<pid>est  eth0 10.213.0.2/24 --- est-p ├ br0 in hx<pid>sw
    hx<pid>mon  eth0 10.213.0.3/24 --- mon-p ┘

:meth:`VesselNet.cut` sets a role's switch port down (the cable pulled at the switch: the
host's interface keeps its address and loses its carrier); :meth:`VesselNet.restore` sets it
up again.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess

ROLES = ("sen", "est", "mon")
SUBNET = "10.213.0"
_NAME = re.compile(r"^hx(\d+)(sen|est|mon|sw)$")


class NetnsError(RuntimeError):
    """A namespace, link or address could not be created (the command and its error)."""


def _ip(*args: str) -> None:
    r = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)
    if r.returncode != 0:
        raise NetnsError(f"`ip {' '.join(args)}` failed (exit {r.returncode}): "
                         f"{(r.stderr or r.stdout).strip()}")


def _netns_list() -> list[str]:
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, timeout=30)
    return [line.split()[0] for line in r.stdout.splitlines() if line.strip()]


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _kill_inside(ns: str) -> None:
    """SIGKILL what still runs in ``ns`` (only processes the test started live there)."""
    r = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True, timeout=30)
    for word in r.stdout.split():
        try:
            os.kill(int(word), signal.SIGKILL)
        except (ValueError, ProcessLookupError):
            pass


def sweep_leftovers() -> list[str]:
    """Delete the namespaces of this naming scheme whose creating process is gone; return
    their names."""
    gone = []
    for ns in _netns_list():
        m = _NAME.match(ns)
        if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
            _kill_inside(ns)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
            gone.append(ns)
    return gone


def unavailable_reason() -> str | None:
    """Why namespaces cannot be made here (not root, no ``ip``), or None."""
    if shutil.which("ip") is None:
        return "the `ip` command is missing (Debian: apt-get install iproute2)"
    if os.geteuid() != 0:
        return (f"network namespaces need root (CAP_SYS_ADMIN and CAP_NET_ADMIN); running as "
                f"uid {os.geteuid()}")
    return None


class VesselNet:
    """The three hosts and the switch; :meth:`up` builds them, :meth:`down` removes them."""

    def __init__(self) -> None:
        self.tag = f"hx{os.getpid()}"
        self.ns = {role: f"{self.tag}{role}" for role in ROLES}
        self.switch = f"{self.tag}sw"
        self.addr = {role: f"{SUBNET}.{i}" for i, role in enumerate(ROLES, start=1)}

    def up(self) -> None:
        """Create the namespaces, the bridge, the veth pairs and the addresses.

        Raises
        ------
        NetnsError
            The first command that failed, with its error.
        """
        _ip("netns", "add", self.switch)
        _ip("-n", self.switch, "link", "set", "lo", "up")
        _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
        _ip("-n", self.switch, "link", "set", "br0", "up")
        for role, ns in self.ns.items():
            _ip("netns", "add", ns)
            _ip("-n", ns, "link", "set", "lo", "up")
            # both ends are created directly in their namespaces (never in the machine's own)
            _ip("link", "add", f"{role}-p", "netns", self.switch, "type", "veth",
                "peer", "name", "eth0", "netns", ns)
            _ip("-n", self.switch, "link", "set", f"{role}-p", "master", "br0")
            _ip("-n", self.switch, "link", "set", f"{role}-p", "up")
            _ip("-n", ns, "addr", "add", f"{self.addr[role]}/24", "dev", "eth0")
            _ip("-n", ns, "link", "set", "eth0", "up")

    def down(self) -> None:
        """Kill what still runs inside and delete every namespace (their links go with them);
        never raises."""
        for ns in (*self.ns.values(), self.switch):
            try:
                if ns in _netns_list():
                    _kill_inside(ns)
                    subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
            except Exception:  # noqa: BLE001 - teardown must go on with the others
                pass

    def exec_prefix(self, role: str) -> list[str]:
        """``ip netns exec <ns>``: run a command on that host."""
        return ["ip", "netns", "exec", self.ns[role]]

    def cut(self, role: str) -> None:
        """Set the role's switch port down (link lost)."""
        _ip("-n", self.switch, "link", "set", f"{role}-p", "down")

    def restore(self, role: str) -> None:
        """Set the role's switch port up again."""
        _ip("-n", self.switch, "link", "set", f"{role}-p", "up")

    def static_peers(self) -> str:
        """``ROS_STATIC_PEERS`` naming every host's address."""
        return ";".join(self.addr[r] for r in ROLES)
