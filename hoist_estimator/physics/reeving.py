"""Reeving topology: which wire segments join which sheaves (thesis 3.1, 4.2, Table 4.6, App. B, C).

The reeving of one crane is cut into *circuits*: 1-D chains of nodes joined by wire segments,

    node 0 (drum or dead end) - seg 0 - sheave 0 - seg 1 - ... - sheave n-1 - seg n - node n+1

Thialf (``arrangement="thialf"``, App. B): 4 winches LF, RF, LR, RR.  Each winch wire runs
drum -> serial sheaves in the crane structure (LF/RR: fleeting, boom guide, boom tip lead-in,
main fall lead-in; RF/LR also the two lower crossover sheaves; Table 4.6) -> ``parts = falls/4``
falls alternating down/up between the main fall axle (boom tip) and the block axle (fall 1 from
the main fall lead-in down to block sheave 1, fall 2 up to top sheave 1, ...; ``parts/2`` block
and ``parts/2`` top sheaves, the last top sheave redirecting the wire after the last fall) ->
measuring segment -> equalizer/measuring sheave (load pin).  Two winch wires meet at each
measuring sheave (sensor 1: LF + RF, sensor 2: LR + RR), so a crane has two circuits
``drum A -> ... -> measuring sheave -> ... -> drum B`` (B in mirror order), 102 sheaves for 4x20
(the thesis's 102 DOF) plus the block.

Balder-like (``arrangement="balder"``, thesis 4.7, App. C): 2 winches LF, RF; each wire runs
drum -> measuring segment -> measuring sheave (sensor 1 on LF, 2 on RF) -> serial sheaves ->
``falls/2`` falls -> dead end anchored at the main fall axle.  One circuit per winch.

Coordinates (used by :mod:`hoist_estimator.physics.sheave_chain`): ``u`` [m] is the wire
displacement over a node in the circuit's path direction (node 0 towards node n+1).  A drum at
node 0 has ``u = +payout``, a drum at node n+1 ``u = -payout`` (paying out feeds wire into the
circuit), a dead end ``u = 0``.  Segment j has the elongation

    e_j = (G_j - W_j) - (u_j - u_{j+1}) - a_j z,

with ``G_j`` [m] its geometric length at block height z = 0, ``W_j`` [m] its unstretched wire
length at u = 0, ``a_j = 1`` for a fall (the block going up shortens it) and 0 otherwise.  Serial
segment lengths are given per winch drum side first; the boom-angle dependent segment
(fleeting -> boom guide sheave, eq. 4.17) is inserted after the first entry.  Falls have the
hoist length; adjacent axle sheaves are joined only by falls.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

__all__ = [
    "ReevingGeometry",
    "ReevingTopology",
    "SheaveKind",
    "boom_segment_length_m",
    "build_reeving",
    "build_chain",
]

THIALF_WINCHES = ("LF", "RF", "LR", "RR")
BALDER_WINCHES = ("LF", "RF")

_DEFAULT_SERIAL = MappingProxyType({
    "LF": (27.5, 28.8, 20.5),
    "RF": (31.0, 6.0, 4.0, 20.0, 20.5),
    "LR": (31.0, 6.0, 4.0, 20.0, 20.5),
    "RR": (27.5, 28.8, 20.5),
})

# Serial sheaves are labelled as in thesis Table 4.6, drum side first: <winch>1 fleeting,
# <winch>2 boom guide, (<winch>3, <winch>4 lower crossovers,) then boom tip lead-in and main fall
# lead-in.


class SheaveKind:
    """Integer codes of ``ReevingTopology.sheave_kind``."""

    SERIAL = 0       #: sheave in the crane structure (Table 4.6)
    TOP = 1          #: sheave on the main fall axle (boom tip, fixed)
    BLOCK = 2        #: sheave on the block axle (moves with the block)
    MEASURING = 3    #: equalizer / measuring sheave with the load pin
    OTHER = 4        #: generic sheave of a hand-built chain


def boom_segment_length_m(boom_angle_rad: float, offset_x_m: float = 10.8,
                          offset_z_m: float = -18.0, radius_m: float = 42.2) -> float:
    """Length [m] of the wire from the fleeting sheave to the boom guide sheave (eq. 4.17).

    ``L2 = sqrt((x0 + r cos a)^2 + (z0 + r sin a)^2)``, a the boom angle above the horizontal.
    """
    x = offset_x_m + radius_m * np.cos(boom_angle_rad)
    z = offset_z_m + radius_m * np.sin(boom_angle_rad)
    return float(np.hypot(x, z))


@dataclass(frozen=True)
class ReevingGeometry:
    """Geometry of one crane's hoist reeving (thesis 4.5, Table 4.4; config ``reeving``).

    Attributes
    ----------
    arrangement : {"thialf", "balder"}
        Load pins at the dead end far from the winches (thialf) or next to them (balder).
    falls : int
        Parallel falls between main fall axle and block (80 for 4x20).  Thialf: ``falls/4`` per
        winch, which must be even; Balder: ``falls/2`` per winch, even.
    hoist_length_m : float
        Boom tip (main fall axle) to block [m]: the length of every fall.
    boom_angle_rad : float
        Boom angle above the horizontal [rad] (eq. 4.17).
    measuring_segment_m : float
        Wire between the falls (Thialf) or the drum (Balder) and the measuring sheave [m].
    serial_lengths_m : mapping winch -> sequence of float
        Segment lengths [m] from the drum to the main fall lead-in sheave, drum side first,
        without the boom segment (inserted after the first entry).  3 entries give 4 serial
        sheaves, 5 entries 6 sheaves.
    boom_segment_offset_x_m, boom_segment_offset_z_m, boom_segment_radius_m : float
        x0, z0, r of eq. 4.17 [m].
    measuring_beta_rad : float
        Angle beta [rad] between each wire at the measuring sheave and the pin's measuring
        direction (eq. 3.1); the measuring sheave's wrap angle is ``pi - 2 beta``.
    """

    arrangement: str = "thialf"
    falls: int = 80
    hoist_length_m: float = 60.0
    boom_angle_rad: float = 1.0472
    measuring_segment_m: float = 12.8
    serial_lengths_m: Mapping[str, Sequence[float]] = field(
        default_factory=lambda: dict(_DEFAULT_SERIAL))
    boom_segment_offset_x_m: float = 10.8
    boom_segment_offset_z_m: float = -18.0
    boom_segment_radius_m: float = 42.2
    measuring_beta_rad: float = 0.0

    @property
    def boom_segment_m(self) -> float:
        """Boom segment length L2 [m] at ``boom_angle_rad`` (eq. 4.17)."""
        return boom_segment_length_m(self.boom_angle_rad, self.boom_segment_offset_x_m,
                                     self.boom_segment_offset_z_m, self.boom_segment_radius_m)


@dataclass(frozen=True, eq=False)
class ReevingTopology:
    """Flattened circuits of one crane's reeving (arrays read by the numba kernels).

    Sheaves and segments of all circuits are concatenated; circuit ``c`` owns sheaves
    ``sheave_offset[c]:sheave_offset[c+1]`` and segments ``segment_offset[c]:segment_offset[c+1]``
    (one segment more than sheaves).  Local sheave ``i`` of a circuit sits between its local
    segments ``i`` (in) and ``i+1`` (out).

    Attributes
    ----------
    arrangement : str
        "thialf", "balder" or "chain" (hand-built by :func:`build_chain`).
    winch_names : tuple of str
        Winch labels; index = position in the payout vector.
    falls : int
        Number of falls (segments with ``segment_is_fall``).
    sheave_offset, segment_offset : ndarray of int64, shape (n_circuits + 1,)
    left_winch, right_winch : ndarray of int64, shape (n_circuits,)
        Winch index at node 0 / node n+1 of each circuit, -1 for an anchored dead end.
    segment_geometric_m : ndarray, shape (n_segments,)
        G_j: geometric length at z = 0 [m] (falls: hoist length).
    segment_wire_m : ndarray, shape (n_segments,)
        W_j: unstretched wire length at u = 0 [m] (= G_j unless pretensioned).
    segment_is_fall : ndarray, shape (n_segments,)
        a_j (1.0 for a fall, else 0.0).
    segment_is_boom : ndarray of bool, shape (n_segments,)
        Segments whose length follows the boom angle (eq. 4.17).
    sheave_kind : ndarray of int64, shape (n_sheaves,)
        :class:`SheaveKind` codes.
    sheave_wrap_rad : ndarray, shape (n_sheaves,)
        Wrap angle [rad] (pi, measuring sheave pi - 2 beta).
    sheave_labels : tuple of str
        E.g. ``"LF1"`` (Table 4.6), ``"LF.B3"`` (block sheave 3), ``"LF.T3"`` (top sheave 3),
        ``"M1"`` (measuring sheave of sensor 1).
    measuring_sheave : ndarray of int64, shape (n_sensors,)
        Global index of the measuring sheave of each sensor (sensor id = index + 1).
    measuring_beta_rad : float
        beta of eq. 3.1 [rad].
    fall_segments : ndarray of int64, shape (n_winches, falls_per_winch)
        Global segment index of each winch's falls, ordered from the wire's far end (the
        measuring sheave for Thialf, the dead end for Balder) towards the winch.
    geometry : ReevingGeometry or None
        The geometry it was built from (None for :func:`build_chain`).
    """

    arrangement: str
    winch_names: tuple[str, ...]
    falls: int
    sheave_offset: np.ndarray
    segment_offset: np.ndarray
    left_winch: np.ndarray
    right_winch: np.ndarray
    segment_geometric_m: np.ndarray
    segment_wire_m: np.ndarray
    segment_is_fall: np.ndarray
    segment_is_boom: np.ndarray
    sheave_kind: np.ndarray
    sheave_wrap_rad: np.ndarray
    sheave_labels: tuple[str, ...]
    measuring_sheave: np.ndarray
    measuring_beta_rad: float
    fall_segments: np.ndarray
    geometry: ReevingGeometry | None = None

    @property
    def n_circuits(self) -> int:
        """Number of circuits."""
        return int(self.sheave_offset.size - 1)

    @property
    def n_sheaves(self) -> int:
        """Number of sheave DOFs."""
        return int(self.sheave_offset[-1])

    @property
    def n_segments(self) -> int:
        """Number of wire segments."""
        return int(self.segment_offset[-1])

    @property
    def n_winches(self) -> int:
        """Number of winches (length of the payout vector)."""
        return len(self.winch_names)

    @property
    def n_sensors(self) -> int:
        """Number of load pins."""
        return int(self.measuring_sheave.size)

    def sheave_index(self, label: str) -> int:
        """Global index of the sheave called ``label``."""
        return self.sheave_labels.index(label)

    def circuit_of_sheave(self, i: int) -> int:
        """Circuit owning global sheave ``i``."""
        return int(np.searchsorted(self.sheave_offset, i, side="right") - 1)

    def sheave_segments(self, i: int) -> tuple[int, int]:
        """Global (in, out) segment indices of global sheave ``i``."""
        c = self.circuit_of_sheave(i)
        j_in = int(self.segment_offset[c] + (i - self.sheave_offset[c]))
        return j_in, j_in + 1


class _CircuitBuilder:
    """Accumulates one circuit's segments and sheaves in path order."""

    def __init__(self) -> None:
        self.seg_len: list[float] = []
        self.seg_fall: list[float] = []
        self.seg_boom: list[bool] = []
        self.sh_kind: list[int] = []
        self.sh_wrap: list[float] = []
        self.sh_label: list[str] = []

    def segment(self, length: float, fall: bool = False, boom: bool = False) -> int:
        self.seg_len.append(float(length))
        self.seg_fall.append(1.0 if fall else 0.0)
        self.seg_boom.append(bool(boom))
        return len(self.seg_len) - 1

    def sheave(self, kind: int, label: str, wrap: float = np.pi) -> int:
        self.sh_kind.append(int(kind))
        self.sh_wrap.append(float(wrap))
        self.sh_label.append(label)
        return len(self.sh_kind) - 1


def _serial_lengths(geom: ReevingGeometry, winch: str) -> list[float]:
    try:
        given = [float(x) for x in geom.serial_lengths_m[winch]]
    except KeyError as err:
        raise ValueError(f"serial_lengths_m has no entry for winch {winch}") from err
    if len(given) not in (3, 5):
        raise ValueError(f"serial_lengths_m[{winch}] must have 3 or 5 entries, got {len(given)}")
    if min(given) <= 0.0:
        raise ValueError(f"serial_lengths_m[{winch}] must be > 0, got {given}")
    return [given[0], geom.boom_segment_m] + given[1:]


def _winch_to_falls(cb: _CircuitBuilder, geom: ReevingGeometry, winch: str,
                    n_falls: int) -> list[int]:
    """Drum -> serial sheaves -> n_falls falls -> last top sheave (path order from the drum).

    Returns the (circuit-local) fall segment indices in path order, i.e. from the winch.
    """
    lengths = _serial_lengths(geom, winch)
    for k, length in enumerate(lengths):
        cb.segment(length, boom=(k == 1))
        cb.sheave(SheaveKind.SERIAL, f"{winch}{k + 1}")
    falls = []
    for f in range(n_falls):
        falls.append(cb.segment(geom.hoist_length_m, fall=True))
        # fall f ends on block sheave B_(f//2+1) (f even, going down) or on top sheave
        # T_(f//2+1) (f odd, going up); the last (odd) fall ends on the last top sheave.
        if f % 2 == 0:
            cb.sheave(SheaveKind.BLOCK, f"{winch}.B{f // 2 + 1}")
        else:
            cb.sheave(SheaveKind.TOP, f"{winch}.T{f // 2 + 1}")
    return falls


def _falls_to_winch(cb: _CircuitBuilder, geom: ReevingGeometry, winch: str,
                    n_falls: int) -> list[int]:
    """Mirror of :func:`_winch_to_falls` (top sheaves first, ending at the drum)."""
    lengths = _serial_lengths(geom, winch)
    falls = []
    for f in reversed(range(n_falls)):
        # path order: top sheave T_k, fall, block sheave B_k, fall, ..., fall 1, lead-in
        if f % 2 == 1:
            cb.sheave(SheaveKind.TOP, f"{winch}.T{f // 2 + 1}")
        else:
            cb.sheave(SheaveKind.BLOCK, f"{winch}.B{f // 2 + 1}")
        falls.append(cb.segment(geom.hoist_length_m, fall=True))
    n = len(lengths)
    for k in reversed(range(n)):
        cb.sheave(SheaveKind.SERIAL, f"{winch}{k + 1}")
        cb.segment(lengths[k], boom=(k == 1))
    return falls


def build_reeving(geom: ReevingGeometry) -> ReevingTopology:
    """Build the circuits of one crane from its geometry (see the module docstring).

    Parameters
    ----------
    geom : ReevingGeometry

    Returns
    -------
    ReevingTopology

    Raises
    ------
    ValueError
        Unknown arrangement, a number of falls that does not end the falls at the main fall
        axle, or non-positive lengths.
    """
    if geom.hoist_length_m <= 0.0 or geom.measuring_segment_m <= 0.0:
        raise ValueError("hoist_length_m and measuring_segment_m must be > 0")
    if not 0.0 <= geom.measuring_beta_rad < np.pi / 2:
        raise ValueError(f"measuring_beta_rad must lie in [0, pi/2), got {geom.measuring_beta_rad}")
    wrap_m = np.pi - 2.0 * geom.measuring_beta_rad
    circuits: list[_CircuitBuilder] = []
    ends: list[tuple[int, int]] = []
    fall_lists: dict[str, tuple[str, int, list[int]]] = {}
    meas_local: list[tuple[int, int]] = []   # (circuit, local sheave index)
    if geom.arrangement == "thialf":
        winches = THIALF_WINCHES
        if geom.falls % 4 != 0 or (geom.falls // 4) % 2 != 0 or geom.falls < 8:
            raise ValueError(f"thialf reeving needs falls = 4 x even parts (e.g. 56, 64, 72, 80), "
                             f"got {geom.falls}")
        parts = geom.falls // 4
        for sensor, (wa, wb) in enumerate((("LF", "RF"), ("LR", "RR"))):
            cb = _CircuitBuilder()
            fa = _winch_to_falls(cb, geom, wa, parts)
            cb.segment(geom.measuring_segment_m)
            m = cb.sheave(SheaveKind.MEASURING, f"M{sensor + 1}", wrap_m)
            cb.segment(geom.measuring_segment_m)
            fb = _falls_to_winch(cb, geom, wb, parts)
            circuits.append(cb)
            ends.append((winches.index(wa), winches.index(wb)))
            fall_lists[wa] = ("a", len(circuits) - 1, fa)
            fall_lists[wb] = ("b", len(circuits) - 1, fb)
            meas_local.append((len(circuits) - 1, m))
    elif geom.arrangement == "balder":
        winches = BALDER_WINCHES
        if geom.falls % 2 != 0 or (geom.falls // 2) % 2 != 0 or geom.falls < 4:
            raise ValueError(f"balder reeving needs falls = 2 x even parts, got {geom.falls}")
        parts = geom.falls // 2
        for sensor, w in enumerate(winches):
            cb = _CircuitBuilder()
            cb.segment(geom.measuring_segment_m)
            m = cb.sheave(SheaveKind.MEASURING, f"M{sensor + 1}", wrap_m)
            lengths = _serial_lengths(geom, w)
            for k, length in enumerate(lengths):
                cb.segment(length, boom=(k == 1))
                cb.sheave(SheaveKind.SERIAL, f"{w}{k + 1}")
            fa = []
            for f in range(parts):
                fa.append(cb.segment(geom.hoist_length_m, fall=True))
                if f < parts - 1:
                    if f % 2 == 0:
                        cb.sheave(SheaveKind.BLOCK, f"{w}.B{f // 2 + 1}")
                    else:
                        cb.sheave(SheaveKind.TOP, f"{w}.T{f // 2 + 1}")
            circuits.append(cb)
            ends.append((sensor, -1))
            fall_lists[w] = ("a", len(circuits) - 1, fa)
            meas_local.append((len(circuits) - 1, m))
    else:
        raise ValueError(f"arrangement must be 'thialf' or 'balder', got {geom.arrangement!r}")

    sh_off = np.zeros(len(circuits) + 1, dtype=np.int64)
    seg_off = np.zeros(len(circuits) + 1, dtype=np.int64)
    for c, cb in enumerate(circuits):
        assert len(cb.seg_len) == len(cb.sh_kind) + 1
        sh_off[c + 1] = sh_off[c] + len(cb.sh_kind)
        seg_off[c + 1] = seg_off[c] + len(cb.seg_len)
    fall_segments = np.zeros((len(winches), parts), dtype=np.int64)
    for wi, w in enumerate(winches):
        side, c, local = fall_lists[w]
        glob = [int(seg_off[c]) + j for j in local]
        # side "a": path order runs from the winch -> reverse to far-end first;
        # side "b": path order already runs from the measuring sheave to the winch.
        fall_segments[wi] = glob[::-1] if side == "a" else glob
    seg_len = np.concatenate([np.asarray(cb.seg_len) for cb in circuits])
    topo = ReevingTopology(
        arrangement=geom.arrangement,
        winch_names=tuple(winches),
        falls=int(geom.falls),
        sheave_offset=sh_off,
        segment_offset=seg_off,
        left_winch=np.array([e[0] for e in ends], dtype=np.int64),
        right_winch=np.array([e[1] for e in ends], dtype=np.int64),
        segment_geometric_m=seg_len.copy(),
        segment_wire_m=seg_len.copy(),
        segment_is_fall=np.concatenate([np.asarray(cb.seg_fall) for cb in circuits]),
        segment_is_boom=np.concatenate([np.asarray(cb.seg_boom, dtype=bool) for cb in circuits]),
        sheave_kind=np.concatenate([np.asarray(cb.sh_kind, dtype=np.int64) for cb in circuits]),
        sheave_wrap_rad=np.concatenate([np.asarray(cb.sh_wrap) for cb in circuits]),
        sheave_labels=tuple(lab for cb in circuits for lab in cb.sh_label),
        measuring_sheave=np.array([int(sh_off[c]) + m for c, m in meas_local], dtype=np.int64),
        measuring_beta_rad=float(geom.measuring_beta_rad),
        fall_segments=fall_segments,
        geometry=geom,
    )
    _check_topology(topo)
    return topo


def build_chain(segment_lengths_m: Sequence[float], *, fall: Sequence[bool] | None = None,
                left_winch: int = -1, right_winch: int = -1, n_winches: int = 0,
                pretension_strain: Sequence[float] | float = 0.0,
                wrap_rad: Sequence[float] | float = np.pi) -> ReevingTopology:
    """One hand-built circuit (for analytic checks): ``len(segment_lengths_m) - 1`` sheaves.

    Parameters
    ----------
    segment_lengths_m : sequence of float
        Unstretched wire lengths W_j [m] in path order.
    fall : sequence of bool, optional
        Which segments are falls (default none).
    left_winch, right_winch : int
        Winch index at node 0 / node n+1, -1 for a fixed end.
    n_winches : int
        Length of the payout vector.
    pretension_strain : float or sequence of float
        Initial strain per segment: the geometric length is ``W_j (1 + strain)``.
    wrap_rad : float or sequence of float
        Wrap angle per sheave [rad].
    """
    w = np.asarray(segment_lengths_m, dtype=float)
    n_seg = w.size
    if n_seg < 2 or np.any(w <= 0.0):
        raise ValueError("need >= 2 segments with positive lengths")
    a = np.zeros(n_seg) if fall is None else np.asarray(fall, dtype=float)
    strain = np.broadcast_to(np.asarray(pretension_strain, dtype=float), (n_seg,))
    n_sh = n_seg - 1
    topo = ReevingTopology(
        arrangement="chain",
        winch_names=tuple(f"W{k}" for k in range(n_winches)),
        falls=int(a.sum()),
        sheave_offset=np.array([0, n_sh], dtype=np.int64),
        segment_offset=np.array([0, n_seg], dtype=np.int64),
        left_winch=np.array([left_winch], dtype=np.int64),
        right_winch=np.array([right_winch], dtype=np.int64),
        segment_geometric_m=w * (1.0 + strain),
        segment_wire_m=w.copy(),
        segment_is_fall=a,
        segment_is_boom=np.zeros(n_seg, dtype=bool),
        sheave_kind=np.full(n_sh, SheaveKind.OTHER, dtype=np.int64),
        sheave_wrap_rad=np.broadcast_to(np.asarray(wrap_rad, dtype=float), (n_sh,)).copy(),
        sheave_labels=tuple(f"S{k}" for k in range(n_sh)),
        measuring_sheave=np.zeros(0, dtype=np.int64),
        measuring_beta_rad=0.0,
        fall_segments=np.flatnonzero(a > 0).astype(np.int64).reshape(1, -1),
    )
    _check_topology(topo)
    return topo


def _check_topology(t: ReevingTopology) -> None:
    n_c = t.sheave_offset.size - 1
    for c in range(n_c):
        n_sh = t.sheave_offset[c + 1] - t.sheave_offset[c]
        n_seg = t.segment_offset[c + 1] - t.segment_offset[c]
        if n_seg != n_sh + 1 or n_sh < 1:
            raise ValueError(f"circuit {c}: need n_segments = n_sheaves + 1 >= 2")
    for arr in (t.left_winch, t.right_winch):
        if np.any(arr >= max(t.n_winches, 0)) or np.any(arr < -1):
            raise ValueError("winch index out of range")
