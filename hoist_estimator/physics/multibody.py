"""Linear multibody model with joints and prescribed vessel motion (thesis 5.2.2, eq. 5.2-5.6).

Bodies (:class:`~hoist_estimator.physics.rigid_body.RigidBody`) have six free-body coordinates
at their CoG (x*, 6 per body, global axes); spring-dashpot connectors
(:class:`~hoist_estimator.physics.connectors.Connector`) join points of two bodies. The model
is assembled in those coordinates (M*, B*, K*) and reduced to the generalized coordinates q by
the joint matrix (eq. 5.2, 5.6)::

    x* = T_joint q,   M = T' M* T,   B = T' B* T,   K = T' K* T (+ springs on q directly)

A body either owns a subset of its six coordinates (the others fixed at zero; a coordinate may
also be a custom 6-vector, e.g. a rotation about a tilted axis), or is attached to a parent body
(moves with it, eq. 5.7), optionally through a hinge that adds one rotation about an axis
through a point (the boom on the vessel). Some coordinates are prescribed (vessel heave, roll,
pitch: measured); they go to the right-hand side (eq. 5.5)::

    M_ff a_f + B_ff v_f + K_ff x_f = F_f - M_fp a_p - B_fp v_p - K_fp x_p

The reference configuration is the static equilibrium under gravity: :meth:`MultibodyModel.
linearise` first solves the statics with the connectors' axial stiffness (least squares on the
elastic stiffness, which fixes the connector tensions uniquely; the mechanisms - pendulum
swings - carry no gravity work if the geometry is an equilibrium, and it is an error if they
do), then adds the geometric stiffness of the static tensions and the moment-arm terms of the
static forces (connector forces and hinge reactions), so that K is the Hessian of the potential
energy at the equilibrium. Dynamic states are increments about that equilibrium (gravity and
static tensions cancel); connector forces are ``T0 + k dL + c dL'``.

Natural periods and mode shapes: ``scipy.linalg.eigh(K_ff, M_ff)`` (:meth:`LinearModel.modes`,
:func:`modes_report`). Time integration: Newmark average acceleration (trapezoidal rule,
beta = 1/4, gamma = 1/2: unconditionally stable, second order, no numerical damping, exact
energy conservation for the undamped linear system) with a pre-factorised propagator and an
allocation-free numba kernel (:class:`NewmarkIntegrator`, :func:`newmark_operator`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numba import njit

from hoist_estimator.physics.connectors import (
    Connector,
    connector_damping,
    connector_stiffness,
    elongation_row,
    nonlinear_elongation,
    nonlinear_tension,
    point_force_hessian,
)
from hoist_estimator.physics.rigid_body import DOF_NAMES, RigidBody, motion_transformation

__all__ = [
    "Hinge",
    "MultibodyModel",
    "LinearModel",
    "NewmarkOperator",
    "NewmarkIntegrator",
    "newmark_operator",
    "frequency_response",
    "describe_mode",
    "modes_report",
]

_MOTION_LABELS = {
    "x": "surge",
    "y": "sway",
    "z": "heave",
    "rx": "roll",
    "ry": "pitch",
    "rz": "yaw",
    "alpha": "rotation",
}


@dataclass(frozen=True)
class Hinge:
    """A revolute joint of a body on its parent: one rotation about ``axis`` through ``point_m``.

    Parameters
    ----------
    point_m : array_like, shape (3,)
        Global position of the hinge at the reference [m].
    axis : array_like, shape (3,)
        Hinge axis (normalised here); positive rotation by the right-hand rule [-].
    dof : str
        Name of the rotation coordinate [rad], e.g. ``"alpha"`` -> ``"boom_ps.alpha"``.
    """

    point_m: np.ndarray
    axis: np.ndarray
    dof: str = "alpha"

    def __post_init__(self) -> None:
        p = np.asarray(self.point_m, dtype=float)
        n = np.asarray(self.axis, dtype=float)
        if p.shape != (3,) or n.shape != (3,) or np.linalg.norm(n) < 1e-12:
            raise ValueError("hinge point and axis must be 3-vectors, axis non-zero")
        object.__setattr__(self, "point_m", p)
        object.__setattr__(self, "axis", n / np.linalg.norm(n))


@dataclass
class _BodyEntry:
    body: RigidBody
    own: list[tuple[str, np.ndarray]]  # own coordinates: (label, 6-vector in x*)
    prescribed: set[str]
    parent: str | None
    hinge: Hinge | None


@dataclass(frozen=True)
class _GenSpring:
    dof: str
    stiffness: float
    damping: float
    kind: str


def _dof_vector(spec: object) -> tuple[str, np.ndarray]:
    if isinstance(spec, str):
        if spec not in DOF_NAMES:
            raise ValueError(
                f"unknown coordinate {spec!r}; use one of {DOF_NAMES} or (label, vec6)")
        v = np.zeros(6)
        v[DOF_NAMES.index(spec)] = 1.0
        return spec, v
    label, vec = spec  # type: ignore[misc]
    v = np.asarray(vec, dtype=float)
    if v.shape != (6,) or np.linalg.norm(v) == 0.0:
        raise ValueError(f"coordinate {label!r}: vector must be a non-zero 6-vector")
    return str(label), v


class MultibodyModel:
    """Builder of a linear multibody model: bodies, joints, connectors, springs on coordinates.

    Parameters
    ----------
    gravity_m_per_s2 : float
        Acceleration of gravity g [m/s^2], acting along -z.

    Examples
    --------
    >>> mb = MultibodyModel()
    >>> mb.add_body(vessel, dofs=("z", "rx", "ry"), prescribed=("z", "rx", "ry"))
    >>> mb.add_body(boom, parent="vessel", hinge=Hinge(h, n))
    >>> mb.add_body(block, dofs=("x", "y", "z"))
    >>> mb.add_connector(Connector("hoist", "boom", tip, "block", tip - [0, 0, 60], 2.4e8))
    >>> lin = mb.linearise()
    """

    def __init__(self, gravity_m_per_s2: float = 9.81) -> None:
        if not (np.isfinite(gravity_m_per_s2) and gravity_m_per_s2 >= 0.0):
            raise ValueError("gravity_m_per_s2 must be >= 0")
        self.gravity_m_per_s2 = float(gravity_m_per_s2)
        self._bodies: dict[str, _BodyEntry] = {}
        self._connectors: list[Connector] = []
        self._springs: list[_GenSpring] = []

    def add_body(
        self,
        body: RigidBody,
        dofs: Sequence[object] = (),
        prescribed: Sequence[str] = (),
        parent: str | None = None,
        hinge: Hinge | None = None,
    ) -> None:
        """Add a body.

        Parameters
        ----------
        body : RigidBody
        dofs : sequence of str or (label, vec6)
            Own coordinates of a body without parent: names from ``DOF_NAMES`` or a label and a
            6-vector in the body's free-body coordinates (e.g. ``("tilt", [0, 0, 0, 1, 0, 0])``).
            The coordinates not listed are fixed at zero (eq. 5.2 joint "fixed").
        prescribed : sequence of str
            Labels of ``dofs`` whose motion is prescribed (moved to the right-hand side, eq. 5.5).
        parent : str, optional
            Name of an already added body this body is attached to (moves with it, eq. 5.7).
        hinge : Hinge, optional
            With ``parent``: a free rotation about the hinge axis (the body's only own
            coordinate). Without: rigidly attached.
        """
        if body.name in self._bodies:
            raise ValueError(f"duplicate body {body.name!r}")
        if parent is not None:
            if parent not in self._bodies:
                raise ValueError(f"body {body.name!r}: parent {parent!r} not added yet")
            if dofs or prescribed:
                raise ValueError(
                    f"body {body.name!r}: an attached body has no own dofs (use hinge)")
            own = []
            if hinge is not None:
                own = [(hinge.dof, np.zeros(6))]  # column built from the hinge geometry
        else:
            if hinge is not None:
                raise ValueError(f"body {body.name!r}: a hinge needs a parent")
            own = [_dof_vector(d) for d in dofs]
        labels = [lab for lab, _ in own]
        if len(set(labels)) != len(labels):
            raise ValueError(f"body {body.name!r}: duplicate coordinate labels {labels}")
        for p in prescribed:
            if p not in labels:
                raise ValueError(f"body {body.name!r}: prescribed {p!r} is not one of its dofs")
        self._bodies[body.name] = _BodyEntry(body, own, set(prescribed), parent, hinge)

    def add_connector(self, connector: Connector) -> None:
        """Add a spring-dashpot connector between two added bodies."""
        for b in (connector.body_a, connector.body_b):
            if b not in self._bodies:
                raise ValueError(f"connector {connector.name!r}: unknown body {b!r}")
        if any(c.name == connector.name for c in self._connectors):
            raise ValueError(f"duplicate connector {connector.name!r}")
        self._connectors.append(connector)

    def add_coordinate_spring(
        self, dof: str, stiffness: float, damping: float = 0.0, kind: str = "spring"
    ) -> None:
        """Add a spring (and dashpot) acting directly on generalized coordinate ``dof``.

        E.g. the boom (luffing) wires as a rotational spring on ``"boom_ps.alpha"``
        [N m/rad, N m s/rad]. Its static moment has no second-order (geometric) term.
        """
        if stiffness < 0 or damping < 0:
            raise ValueError("coordinate spring stiffness and damping must be >= 0")
        self._springs.append(_GenSpring(dof, float(stiffness), float(damping), kind))

    # ---------------------------------------------------------------------------------------
    def _coordinates(self) -> list[tuple[str, str, np.ndarray]]:
        out = []
        for name, e in self._bodies.items():
            for lab, vec in e.own:
                out.append((name, lab, vec))
        return out

    def _joint_matrix(self, q_names: list[str]) -> tuple[np.ndarray, dict[str, slice]]:
        names = list(self._bodies)
        n_q = len(q_names)
        t = np.zeros((6 * len(names), n_q))
        rows: dict[str, slice] = {}
        index = {n: i for i, n in enumerate(q_names)}
        for i, name in enumerate(names):
            e = self._bodies[name]
            sl = slice(6 * i, 6 * i + 6)
            rows[name] = sl
            if e.parent is None:
                for lab, vec in e.own:
                    t[sl, index[f"{name}.{lab}"]] += vec
            else:
                pe = self._bodies[e.parent]
                t[sl] = motion_transformation(pe.body.cog_m, e.body.cog_m) @ t[rows[e.parent]]
                if e.hinge is not None:
                    n = e.hinge.axis
                    col = np.concatenate([np.cross(n, e.body.cog_m - e.hinge.point_m), n])
                    t[sl, index[f"{name}.{e.hinge.dof}"]] += col
        return t, rows

    def linearise(
        self, axial_overrides: Mapping[str, tuple[float, float]] | None = None
    ) -> LinearModel:
        """Solve the statics, add the geometric stiffness and return the :class:`LinearModel`.

        Parameters
        ----------
        axial_overrides : mapping name -> (k, c), optional
            Axial stiffness [N/m] and damping [N s/m] to put in K and B for the named
            connectors instead of their own (e.g. (0, 0) or a tangent stiffness when the
            connector's force is applied as an external force pair, thesis 5.4). The statics
            (static tensions) always use the connector's own stiffness, and the geometric
            stiffness of the static tension is always kept.

        Raises
        ------
        ValueError
            If the reference geometry is not a static equilibrium (gravity does work on a
            mechanism, e.g. a load CoG not under its hook), or a tension-only connector would
            be in compression at the reference.
        """
        overrides = dict(axial_overrides or {})
        for name in overrides:
            if not any(c.name == name for c in self._connectors):
                raise ValueError(f"axial override for unknown connector {name!r}")
        coords = self._coordinates()
        q_names = [f"{b}.{lab}" for b, lab, _ in coords]
        presc = [
            i for i, (b, lab, _) in enumerate(coords) if lab in self._bodies[b].prescribed
        ]
        free = [i for i in range(len(coords)) if i not in presc]
        if not free:
            raise ValueError("the model has no free coordinates")
        t, rows = self._joint_matrix(q_names)
        names = list(self._bodies)
        nb = len(names)
        g = self.gravity_m_per_s2
        index = {n: i for i, n in enumerate(q_names)}
        for s in self._springs:
            if s.dof not in index:
                raise ValueError(f"coordinate spring on unknown coordinate {s.dof!r}")

        m_star = np.zeros((6 * nb, 6 * nb))
        f_grav = np.zeros(6 * nb)
        for name in names:
            b = self._bodies[name].body
            m_star[rows[name], rows[name]] = b.mass_matrix()
            f_grav[rows[name].start + 2] = -b.mass_kg * g

        def scatter(big: np.ndarray, small: np.ndarray, c: Connector) -> None:
            ia, ib = rows[c.body_a], rows[c.body_b]
            idx = np.r_[ia.start : ia.stop, ib.start : ib.stop]
            big[np.ix_(idx, idx)] += small

        cogs = {n: self._bodies[n].body.cog_m for n in names}

        # --- statics: elastic (axial) stiffness only -----------------------------------------
        k_el = np.zeros((6 * nb, 6 * nb))
        conn_rows = np.zeros((len(self._connectors), len(q_names)))
        for i, c in enumerate(self._connectors):
            scatter(k_el, connector_stiffness(c, cogs[c.body_a], cogs[c.body_b], 0.0), c)
            r12 = elongation_row(c, cogs[c.body_a], cogs[c.body_b])
            conn_rows[i] = r12[:6] @ t[rows[c.body_a]] + r12[6:] @ t[rows[c.body_b]]
        k_el_q = t.T @ k_el @ t
        for s in self._springs:
            k_el_q[index[s.dof], index[s.dof]] += s.stiffness
        fg_q = t.T @ f_grav
        kff = k_el_q[np.ix_(free, free)]
        fgf = fg_q[free]
        w, v = np.linalg.eigh(kff)
        tol = 1e-10 * max(abs(w).max(), 1.0)
        keep = w > tol
        x_free = v[:, keep] @ ((v[:, keep].T @ fgf) / w[keep])
        resid = kff @ x_free - fgf
        scale = max(np.linalg.norm(fgf), 1e-300)
        if np.linalg.norm(resid) > 1e-6 * scale:
            worst = free[int(np.argmax(abs(resid)))]
            raise ValueError(
                "reference geometry is not a static equilibrium: gravity does work on a "
                f"mechanism (largest unbalanced generalized force on {q_names[worst]!r}: "
                f"{resid.max():.4g} of {scale:.4g}); put each load CoG under its hook(s)"
            )
        x_static = np.zeros(len(q_names))
        x_static[free] = x_free
        tension0 = np.array(
            [c.stiffness_N_per_m * (conn_rows[i] @ x_static)
             for i, c in enumerate(self._connectors)]
        )
        for i, c in enumerate(self._connectors):
            if c.tension_only and tension0[i] < -1e-9 * scale:
                raise ValueError(
                    f"tension-only connector {c.name!r} would be in compression at the "
                    f"reference ({tension0[i]:.4g} N)"
                )

        # --- dynamics: axial (possibly overridden) + geometric + moment-arm terms ------------
        k_star = np.zeros((6 * nb, 6 * nb))
        b_star = np.zeros((6 * nb, 6 * nb))
        k_axial = np.zeros(len(self._connectors))
        c_axial = np.zeros(len(self._connectors))
        point_forces: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {n: [] for n in names}
        for i, c in enumerate(self._connectors):
            k_ax, c_ax = overrides.get(c.name, (c.stiffness_N_per_m, c.damping_Ns_per_m))
            k_axial[i], c_axial[i] = k_ax, c_ax
            ca, cb = cogs[c.body_a], cogs[c.body_b]
            scatter(k_star, connector_stiffness(c, ca, cb, tension0[i], k_ax), c)
            scatter(b_star, connector_damping(c, ca, cb, c_ax), c)
            point_forces[c.body_a].append((tension0[i] * c.direction, c.point_a_m))
            point_forces[c.body_b].append((-tension0[i] * c.direction, c.point_b_m))
        for name in names:
            e = self._bodies[name]
            if e.hinge is None:
                continue
            # hinge reaction R = -(weight + static connector forces); its moment-arm term
            total = np.array([0.0, 0.0, -e.body.mass_kg * g])
            for f, _ in point_forces[name]:
                total = total + f
            reaction = -total
            sl = rows[name]
            k_star[sl.start + 3 : sl.stop, sl.start + 3 : sl.stop] += point_force_hessian(
                reaction, e.hinge.point_m - e.body.cog_m
            )
        k_q = t.T @ k_star @ t
        b_q = t.T @ b_star @ t
        spring_kinds = []
        for s in self._springs:
            k_q[index[s.dof], index[s.dof]] += s.stiffness
            b_q[index[s.dof], index[s.dof]] += s.damping
            spring_kinds.append((index[s.dof], s.stiffness, s.kind))
        m_q = t.T @ m_star @ t
        sym = lambda a: 0.5 * (a + a.T)  # noqa: E731
        return LinearModel(
            q_names=tuple(q_names),
            free=np.array(free, dtype=np.int64),
            prescribed=np.array(presc, dtype=np.int64),
            mass=sym(m_q),
            damping=sym(b_q),
            stiffness=sym(k_q),
            joint_matrix=t,
            body_names=tuple(names),
            bodies=tuple(self._bodies[n].body for n in names),
            connectors=tuple(self._connectors),
            connector_rows=conn_rows,
            static_tension_N=tension0,
            matrix_axial_stiffness_N_per_m=k_axial,
            matrix_axial_damping_Ns_per_m=c_axial,
            static_displacement=x_static,
            gravity_m_per_s2=g,
            coordinate_springs=tuple(spring_kinds),
            hinges=tuple(
                (n, self._bodies[n].hinge) for n in names if self._bodies[n].hinge is not None
            ),
        )


@dataclass(frozen=True)
class LinearModel:
    """The linearised multibody model about the static equilibrium (eq. 5.2-5.6).

    Attributes
    ----------
    q_names : tuple of str
        Generalized coordinates ``"<body>.<label>"``, length n_q [m or rad].
    free, prescribed : ndarray of int
        Indices of the free (n_f) and prescribed (n_p) coordinates in q.
    mass, damping, stiffness : ndarray, shape (n_q, n_q)
        M, B, K in q [kg, N s/m, N/m and their rotational counterparts].
    joint_matrix : ndarray, shape (6 n_bodies, n_q)
        T_joint: free-body coordinates ``x* = T q`` (eq. 5.6).
    connector_rows : ndarray, shape (n_c, n_q)
        Linearised connector elongations ``dL = rows @ q`` [m].
    static_tension_N : ndarray, shape (n_c,)
        Static tensions T0 at the reference [N].
    matrix_axial_stiffness_N_per_m, matrix_axial_damping_Ns_per_m : ndarray, shape (n_c,)
        Axial stiffness and damping of each connector as put in K and B (after overrides).
    static_displacement : ndarray, shape (n_q,)
        Elastic deflection under gravity from the unstressed state [m, rad] (information only:
        the reference geometry is the loaded equilibrium).
    """

    q_names: tuple[str, ...]
    free: np.ndarray
    prescribed: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    joint_matrix: np.ndarray
    body_names: tuple[str, ...]
    bodies: tuple[RigidBody, ...]
    connectors: tuple[Connector, ...]
    connector_rows: np.ndarray
    static_tension_N: np.ndarray
    matrix_axial_stiffness_N_per_m: np.ndarray
    matrix_axial_damping_Ns_per_m: np.ndarray
    static_displacement: np.ndarray
    gravity_m_per_s2: float
    coordinate_springs: tuple[tuple[int, float, str], ...] = ()
    hinges: tuple = ()
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    # --- partitions (eq. 5.5) ---------------------------------------------------------------
    def _part(self, a: np.ndarray, r: np.ndarray, c: np.ndarray) -> np.ndarray:
        return a[np.ix_(r, c)]

    @property
    def n_free(self) -> int:
        """Number of free coordinates n_f."""
        return int(self.free.size)

    @property
    def n_prescribed(self) -> int:
        """Number of prescribed coordinates n_p."""
        return int(self.prescribed.size)

    @property
    def free_names(self) -> tuple[str, ...]:
        """Names of the free coordinates, in the order of the free vectors."""
        return tuple(self.q_names[i] for i in self.free)

    @property
    def prescribed_names(self) -> tuple[str, ...]:
        """Names of the prescribed coordinates, in the order of the prescribed vectors."""
        return tuple(self.q_names[i] for i in self.prescribed)

    def matrices_ff(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M_ff, B_ff, K_ff), each shape (n_f, n_f)."""
        f = self.free
        return (self._part(self.mass, f, f), self._part(self.damping, f, f),
                self._part(self.stiffness, f, f))

    def matrices_fp(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M_fp, B_fp, K_fp), each shape (n_f, n_p): coupling to the prescribed motion."""
        f, p = self.free, self.prescribed
        return (self._part(self.mass, f, p), self._part(self.damping, f, p),
                self._part(self.stiffness, f, p))

    def prescribed_force(self, x_p: object, v_p: object, a_p: object) -> np.ndarray:
        """Right-hand side of eq. 5.5 from the prescribed motion, ``-(M_fp a + B_fp v + K_fp x)``.

        Parameters
        ----------
        x_p, v_p, a_p : array_like, shape (n_p,) or (n, n_p)
            Prescribed displacement, velocity and acceleration [m, rad and rates].

        Returns
        -------
        f : ndarray, shape (n_f,) or (n, n_f) [N, N m]
        """
        m, b, k = self.matrices_fp()
        return -(np.asarray(a_p) @ m.T + np.asarray(v_p) @ b.T + np.asarray(x_p) @ k.T)

    def assemble_q(self, x_p: object, x_f: object) -> np.ndarray:
        """Full q from prescribed and free parts; shapes (..., n_p), (..., n_f) -> (..., n_q)."""
        xp = np.asarray(x_p, dtype=float)
        xf = np.asarray(x_f, dtype=float)
        shape = np.broadcast_shapes(xp.shape[:-1], xf.shape[:-1])
        q = np.zeros(shape + (len(self.q_names),))
        q[..., self.prescribed] = xp
        q[..., self.free] = xf
        return q

    def quasi_static_free(self, x_p: object, f_free: object | None = None) -> np.ndarray:
        """Free displacement in static equilibrium with prescribed ``x_p`` (and load ``f_free``).

        ``x_f = K_ff^-1 (f - K_fp x_p)`` [m, rad]: a transient-free initial condition (the
        thesis instead ran the simulation twice, 5.1.2).
        """
        _, _, kff = self.matrices_ff()
        _, _, kfp = self.matrices_fp()
        rhs = -kfp @ np.asarray(x_p, dtype=float)
        if f_free is not None:
            rhs = rhs + np.asarray(f_free, dtype=float)
        return np.linalg.solve(kff, rhs)

    def body_force_vector(self, body: str, wrench: object) -> np.ndarray:
        """Generalized force on the free coordinates of a force/moment at a body's CoG.

        Parameters
        ----------
        body : str
            Body name.
        wrench : array_like, shape (6,)
            ``[Fx, Fy, Fz, Mx, My, Mz]`` at the CoG, global axes [N, N m].

        Returns
        -------
        f : ndarray, shape (n_f,)
            ``T_body' wrench`` restricted to the free coordinates (virtual work).
        """
        i = self.body_names.index(body)
        t = self.joint_matrix[6 * i : 6 * i + 6]
        return (np.asarray(wrench, dtype=float) @ t)[self.free]

    # --- connectors ---------------------------------------------------------------------------
    def connector_index(self, name: str) -> int:
        """Index of connector ``name`` in :attr:`connectors`."""
        for i, c in enumerate(self.connectors):
            if c.name == name:
                return i
        raise KeyError(f"unknown connector {name!r}")

    def free_body_motions(self, q: object) -> np.ndarray:
        """Motions of every body at its CoG, ``x* = T_joint q`` (eq. 5.6).

        q shape (n_q,) or (n, n_q) -> shape (n_bodies, 6) or (n, n_bodies, 6) [m, rad].
        """
        x = np.asarray(q, dtype=float) @ self.joint_matrix.T
        return x.reshape(x.shape[:-1] + (len(self.body_names), 6))

    def connector_tensions(self, q: object, qdot: object | None = None) -> np.ndarray:
        """Linear connector tensions ``T0 + k dL + c dL'`` with the connectors' own k, c [N].

        q, qdot shape (n_q,) or (n, n_q) -> (n_c,) or (n, n_c).
        """
        k = np.array([c.stiffness_N_per_m for c in self.connectors])
        c = np.array([c.damping_Ns_per_m for c in self.connectors])
        out = self.static_tension_N + (np.asarray(q) @ self.connector_rows.T) * k
        if qdot is not None:
            out = out + (np.asarray(qdot) @ self.connector_rows.T) * c
        return out

    def connector_tensions_nonlinear(
        self, q: object, qdot: object | None = None, exact_rotation: bool = True
    ) -> np.ndarray:
        """Connector tensions from the geometric elongation (eq. 5.9-5.12), clipped if slack.

        The body motions are ``x* = T_joint q`` (eq. 5.6); the attachment points are moved
        exactly (or with T_motion), the lengths taken exactly. q, qdot shape (n, n_q) or (n_q,).

        A check, not a better estimate: the linear motions do not lift a swinging body, so a
        wire whose ends move sideways by delta gains a spurious chord length delta^2 / (2 L);
        times a stiffness of ~1e8 N/m this is ~30 % of the dynamic hoist tension for 0.3 m
        heave / 0.17 deg roll in the default dual lift (and halves with the amplitude).
        """
        xs = self.free_body_motions(q)
        vs = self.free_body_motions(qdot) if qdot is not None else None
        idx = {n: i for i, n in enumerate(self.body_names)}
        out = []
        for i, c in enumerate(self.connectors):
            ia, ib = idx[c.body_a], idx[c.body_b]
            ca, cb = self.bodies[ia].cog_m, self.bodies[ib].cog_m
            dl, rate = nonlinear_elongation(
                c, ca, cb, xs[..., ia, :], xs[..., ib, :],
                None if vs is None else vs[..., ia, :], None if vs is None else vs[..., ib, :],
                exact_rotation,
            )
            out.append(nonlinear_tension(c, self.static_tension_N[i], dl, rate))
        return np.stack(out, axis=-1)

    # --- modes --------------------------------------------------------------------------------
    def modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Natural modes with the prescribed coordinates held: ``eigh(K_ff, M_ff)``.

        Returns
        -------
        periods_s : ndarray, shape (n_f,)
            Natural periods 2 pi / omega [s], longest first (inf for a mechanism).
        omega_rad_s : ndarray, shape (n_f,)
            Natural angular frequencies [rad/s] (0 for a zero or negative eigenvalue).
        shapes : ndarray, shape (n_f, n_f)
            Mass-normalised mode shapes in columns (phi' M_ff phi = I), free coordinates.
        """
        if "modes" not in self._cache:
            m, _, k = self.matrices_ff()
            lam, phi = scipy.linalg.eigh(k, m)
            # eigenvalues at round-off level of the largest are mechanisms (e.g. the yaw of a
            # load hung from a single hook): omega = 0, period inf
            lam = np.where(lam > 1e-12 * max(abs(lam).max(), 1e-300), lam, 0.0)
            omega = np.sqrt(lam)
            with np.errstate(divide="ignore"):
                periods = np.where(omega > 0, 2 * np.pi / np.where(omega > 0, omega, 1.0), np.inf)
            order = np.argsort(-periods, kind="stable")
            self._cache["modes"] = (periods[order], omega[order], phi[:, order])
        p, w, s = self._cache["modes"]
        return p.copy(), w.copy(), s.copy()

    def modal_damping_ratios(self) -> np.ndarray:
        """Damping ratio of each mode from ``phi' B_ff phi / (2 omega)`` (diagonal part) [-]."""
        _, w, s = self.modes()
        _, b, _ = self.matrices_ff()
        diag = np.einsum("ij,ik,kj->j", s, b, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, diag / (2 * np.where(w > 0, w, 1.0)), np.nan)


# ---------------------------------------------------------------------------------------------
# Mode descriptions
# ---------------------------------------------------------------------------------------------


def describe_mode(lin: LinearModel, shape: np.ndarray, omega: float) -> tuple[str, list[dict]]:
    """Short description of a mode from its dominant coordinates and where it stores energy.

    Parameters
    ----------
    lin : LinearModel
    shape : ndarray, shape (n_f,)
        Mass-normalised mode shape.
    omega : float
        Its natural angular frequency [rad/s].

    Returns
    -------
    description : str
        E.g. ``"heave of load on hoist wires"``, ``"sway-roll of load (pendulum)"``,
        ``"rotation of boom_ps on boom wires"``.
    dominant : list of dict
        ``{"dof": name, "fraction": kinetic-energy fraction}``, largest first, those >= 5 %.
    """
    m, _, _ = lin.matrices_ff()
    ke = shape * (m @ shape)
    ke = ke / max(ke.sum(), 1e-300)
    names = lin.free_names
    order = np.argsort(-ke)
    dominant = [
        {"dof": names[i], "fraction": float(ke[i])} for i in order if ke[i] >= 0.05
    ]
    main = [names[i] for i in order[:3] if ke[i] >= 0.15] or [names[order[0]]]
    by_body: dict[str, list[str]] = {}
    for n in main:
        body, lab = n.split(".", 1)
        by_body.setdefault(body, []).append(_MOTION_LABELS.get(lab, lab))
    motion = " + ".join(f"{'-'.join(labs)} of {body}" for body, labs in by_body.items())
    # where the strain energy sits: axial (elastic) per connector kind, coordinate springs,
    # and the rest (geometric stiffness of the static tensions: pendulum)
    q = np.zeros(len(lin.q_names))
    q[lin.free] = shape
    total = float(omega**2)
    stores: dict[str, float] = {}
    dl = lin.connector_rows @ q
    for i, c in enumerate(lin.connectors):
        elastic_c = lin.matrix_axial_stiffness_N_per_m[i] * dl[i] ** 2
        stores[c.kind] = stores.get(c.kind, 0.0) + elastic_c
    for idx, k, kind in lin.coordinate_springs:
        stores[kind] = stores.get(kind, 0.0) + k * q[idx] ** 2
    elastic = sum(stores.values())
    stores["pendulum"] = max(total - elastic, 0.0)
    where = max(stores, key=stores.__getitem__)
    labels = {"hoist": "on hoist wires", "sling": "on slings", "boom": "on boom wires",
              "pendulum": "(pendulum)"}
    suffix = labels.get(where, f"on {where}")
    if omega <= 0.0:
        suffix = "(mechanism: no restoring)"
    return f"{motion} {suffix}", dominant


def modes_report(model: object) -> list[dict]:
    """Natural periods with a short description, for the ``hoist-estimator modes`` CLI.

    Parameters
    ----------
    model : LinearModel or an object with a ``linear`` attribute (e.g. ``LiftModel``)

    Returns
    -------
    list of dict
        ``{"period_s": float, "description": str, "dominant_dofs": [{"dof", "fraction"}],
        "damping_ratio": float}``, longest period first; a mechanism (no restoring, e.g. the
        yaw of a load on a single hook) has period ``inf`` and damping ratio None.
    """
    lin = model if isinstance(model, LinearModel) else model.linear  # type: ignore[attr-defined]
    periods, omega, shapes = lin.modes()
    zeta = lin.modal_damping_ratios()
    out = []
    for j in range(periods.size):
        desc, dom = describe_mode(lin, shapes[:, j], omega[j])
        out.append(
            {
                "period_s": float(periods[j]),
                "description": desc,
                "dominant_dofs": dom,
                "damping_ratio": None if omega[j] == 0.0 else float(zeta[j]),
            }
        )
    return out


# ---------------------------------------------------------------------------------------------
# Frequency domain (same matrices; force RAO, eq. 5.1)
# ---------------------------------------------------------------------------------------------


def frequency_response(
    lin: LinearModel,
    omega_rad_s: object,
    force_free: object | None = None,
    prescribed_amplitude: object | None = None,
    output_rows: object | None = None,
    output_rate_rows: object | None = None,
) -> np.ndarray:
    """Steady-state harmonic response ``y = (R + i w R_rate) q`` of the linear model.

    Parameters
    ----------
    lin : LinearModel
    omega_rad_s : array_like, shape (n_w,)
        Angular frequencies [rad/s].
    force_free : array_like, shape (n_f,), optional
        Complex amplitude of the generalized force on the free coordinates [N, N m].
    prescribed_amplitude : array_like, shape (n_p,), optional
        Complex amplitude of the prescribed motion [m, rad].
    output_rows : array_like, shape (n_o, n_q), optional
        Outputs proportional to q (default: identity, all of q). For a connector force use
        ``k * connector_rows[i]``.
    output_rate_rows : array_like, shape (n_o, n_q), optional
        Outputs proportional to dq/dt (e.g. ``c * connector_rows[i]``).

    Returns
    -------
    y : ndarray, complex, shape (n_w, n_o)
    """
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
    m, b, k = lin.matrices_ff()
    mfp, bfp, kfp = lin.matrices_fp()
    nf, n_q = lin.n_free, len(lin.q_names)
    fq = np.zeros(nf, complex) if force_free is None else np.asarray(force_free, complex)
    xp = np.zeros(lin.n_prescribed, complex)
    if prescribed_amplitude is not None:
        xp = np.asarray(prescribed_amplitude, complex)
    r = np.eye(n_q) if output_rows is None else np.asarray(output_rows, float)
    rr = np.zeros_like(r) if output_rate_rows is None else np.asarray(output_rate_rows, float)
    out = np.empty((w.size, r.shape[0]), complex)
    for i, wi in enumerate(w):
        dyn = k + 1j * wi * b - wi**2 * m
        rhs = fq - (kfp + 1j * wi * bfp - wi**2 * mfp) @ xp
        xf = np.linalg.solve(dyn, rhs)
        q = np.zeros(n_q, complex)
        q[lin.prescribed] = xp
        q[lin.free] = xf
        out[i] = (r + 1j * wi * rr) @ q
    return out


# ---------------------------------------------------------------------------------------------
# Newmark average-acceleration integrator
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NewmarkOperator:
    """Pre-factorised Newmark step for ``M a + B v + K x = f`` on the free coordinates.

    With ``K_eff = K + gamma/(beta dt) B + 1/(beta dt^2) M`` inverted once, one step is::

        x1 = P @ [x; v; a; x_p1; v_p1; a_p1; f1]                    (propagator, n_f rows)
        a1 = (x1 - x)/(beta dt^2) - v/(beta dt) - (1/(2 beta) - 1) a
        v1 = v + dt ((1 - gamma) a + gamma a1)

    where the prescribed motion at t + dt enters through ``-K_fp, -B_fp, -M_fp`` (eq. 5.5)
    and ``f1`` is the external generalized force on the free coordinates at t + dt.

    Attributes
    ----------
    dt_s : float
        Time step [s].
    propagator : ndarray, shape (n_f, 3 n_f + 3 n_p + n_f)
        P above.
    coeffs : ndarray, shape (5,)
        ``[1/(beta dt^2), 1/(beta dt), 1/(2 beta) - 1, dt, gamma]`` for the kernel.
    n_free, n_prescribed : int
    """

    dt_s: float
    beta: float
    gamma: float
    propagator: np.ndarray
    coeffs: np.ndarray
    n_free: int
    n_prescribed: int


def newmark_operator(
    lin: LinearModel, dt_s: float, beta: float = 0.25, gamma: float = 0.5
) -> NewmarkOperator:
    """Build the :class:`NewmarkOperator` of ``lin`` for time step ``dt_s`` [s].

    beta = 1/4, gamma = 1/2 (default) is the average-acceleration (trapezoidal) rule:
    unconditionally stable, second order, no numerical damping.
    """
    if not (dt_s > 0 and np.isfinite(dt_s)):
        raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
    m, b, k = lin.matrices_ff()
    mfp, bfp, kfp = lin.matrices_fp()
    a0 = 1.0 / (beta * dt_s**2)
    a1 = gamma / (beta * dt_s)
    a2 = 1.0 / (beta * dt_s)
    a3 = 1.0 / (2.0 * beta) - 1.0
    a4 = gamma / beta - 1.0
    a5 = dt_s * (gamma / (2.0 * beta) - 1.0)
    k_eff = k + a1 * b + a0 * m
    lu = scipy.linalg.lu_factor(k_eff)
    blocks = np.hstack(
        [a0 * m + a1 * b, a2 * m + a4 * b, a3 * m + a5 * b, -kfp, -bfp, -mfp, np.eye(lin.n_free)]
    )
    p = scipy.linalg.lu_solve(lu, blocks)
    return NewmarkOperator(
        dt_s=float(dt_s),
        beta=float(beta),
        gamma=float(gamma),
        propagator=np.ascontiguousarray(p),
        coeffs=np.array([a0, a2, a3, dt_s, gamma]),
        n_free=lin.n_free,
        n_prescribed=lin.n_prescribed,
    )


@njit(cache=True)
def _newmark_step(prop, coeffs, state, presc, f_ext, work):  # pragma: no cover - numba
    """One Newmark step in place (allocation-free).

    prop (n, 3n + 3np + n), coeffs (5,), state (3, n) = [x; v; a] at t (overwritten with t+dt),
    presc (3np,) = [x_p; v_p; a_p] at t+dt, f_ext (n,) at t+dt, work (n,) scratch.
    """
    n = state.shape[1]
    npr = presc.shape[0]
    o_p = 3 * n
    o_f = 3 * n + npr
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += prop[i, j] * state[0, j] + prop[i, n + j] * state[1, j] \
                + prop[i, 2 * n + j] * state[2, j] + prop[i, o_f + j] * f_ext[j]
        for j in range(npr):
            s += prop[i, o_p + j] * presc[j]
        work[i] = s
    a0 = coeffs[0]
    a2 = coeffs[1]
    a3 = coeffs[2]
    dt = coeffs[3]
    gam = coeffs[4]
    for i in range(n):
        a_new = a0 * (work[i] - state[0, i]) - a2 * state[1, i] - a3 * state[2, i]
        state[1, i] += dt * ((1.0 - gam) * state[2, i] + gam * a_new)
        state[2, i] = a_new
        state[0, i] = work[i]


@njit(cache=True)
def _outputs(rows_p, rows_f, state, presc, out_y, out_ydot):  # pragma: no cover - numba
    """Outputs y = R_p x_p + R_f x_f and their rates; rows_p (n_o, np), rows_f (n_o, n)."""
    npr = rows_p.shape[1]
    for o in range(rows_f.shape[0]):
        y = 0.0
        yd = 0.0
        for j in range(npr):
            y += rows_p[o, j] * presc[j]
            yd += rows_p[o, j] * presc[npr + j]
        for j in range(rows_f.shape[1]):
            y += rows_f[o, j] * state[0, j]
            yd += rows_f[o, j] * state[1, j]
        out_y[o] = y
        out_ydot[o] = yd


@njit(cache=True)
def _newmark_run(prop, coeffs, state, presc_series, f_series, rows_p, rows_f,
                 out_y, out_ydot, x_hist, work):  # pragma: no cover - numba
    """Run len(presc_series) - 1 steps; sample k is time t0 + k dt (sample 0 = initial state).

    presc_series (nt, 3np); f_series (nt, n) or (0, n) for no external force; outputs
    out_y, out_ydot (nt, n_o); x_hist (nt, n) or (0, n) to skip the state history.
    """
    nt = presc_series.shape[0]
    n = state.shape[1]
    zero_f = np.zeros(n)
    _outputs(rows_p, rows_f, state, presc_series[0], out_y[0], out_ydot[0])
    if x_hist.shape[0] > 0:
        for j in range(n):
            x_hist[0, j] = state[0, j]
    for k in range(1, nt):
        if f_series.shape[0] > 0:
            _newmark_step(prop, coeffs, state, presc_series[k], f_series[k], work)
        else:
            _newmark_step(prop, coeffs, state, presc_series[k], zero_f, work)
        _outputs(rows_p, rows_f, state, presc_series[k], out_y[k], out_ydot[k])
        if x_hist.shape[0] > 0:
            for j in range(n):
                x_hist[k, j] = state[0, j]


class NewmarkIntegrator:
    """Fixed-step Newmark integration of a :class:`LinearModel` (numba kernel, no allocation).

    Parameters
    ----------
    lin : LinearModel
    dt_s : float
        Time step [s] (10 ms in the estimator).
    output_rows : array_like, shape (n_o, n_q), optional
        Outputs y = R q recorded by :meth:`run` and returned by :meth:`outputs` (e.g. the
        hoist-wire elongations); default: the connector elongations.
    beta, gamma : float
        Newmark parameters (default average acceleration).

    Notes
    -----
    The state is ``self.state`` (3, n_f) = [x_f; v_f; a_f]. The kernels ``_newmark_step``,
    ``_outputs`` and ``_newmark_run`` are plain numba functions callable from other numba
    code (e.g. a coupled loop that evaluates the reeving force each step).
    """

    def __init__(
        self,
        lin: LinearModel,
        dt_s: float,
        output_rows: object | None = None,
        beta: float = 0.25,
        gamma: float = 0.5,
    ) -> None:
        self.linear = lin
        self.operator = newmark_operator(lin, dt_s, beta, gamma)
        rows = lin.connector_rows if output_rows is None else np.asarray(output_rows, float)
        if rows.ndim != 2 or rows.shape[1] != len(lin.q_names):
            raise ValueError(f"output_rows must have shape (n_o, {len(lin.q_names)})")
        self.rows_p = np.ascontiguousarray(rows[:, lin.prescribed])
        self.rows_f = np.ascontiguousarray(rows[:, lin.free])
        n = lin.n_free
        self.state = np.zeros((3, n))
        self._work = np.zeros(n)
        self._zero_f = np.zeros(n)
        self._presc = np.zeros(3 * lin.n_prescribed)
        self._y = np.zeros(rows.shape[0])
        self._yd = np.zeros(rows.shape[0])
        m, b, k = lin.matrices_ff()
        self._m_lu = scipy.linalg.cho_factor(m)
        self._b, self._k = b, k

    @property
    def dt_s(self) -> float:
        """Time step [s]."""
        return self.operator.dt_s

    def reset(
        self,
        x_f: object | None = None,
        v_f: object | None = None,
        prescribed: object | None = None,
        f_ext: object | None = None,
    ) -> None:
        """Set the state at t0; the acceleration follows from the equation of motion.

        Parameters
        ----------
        x_f, v_f : array_like, shape (n_f,), optional
            Free displacement and velocity (default 0).
        prescribed : array_like, shape (3 n_p,), optional
            ``[x_p; v_p; a_p]`` at t0 (default 0).
        f_ext : array_like, shape (n_f,), optional
            External generalized force at t0.
        """
        n = self.linear.n_free
        x = np.zeros(n) if x_f is None else np.asarray(x_f, float)
        v = np.zeros(n) if v_f is None else np.asarray(v_f, float)
        npr = self.linear.n_prescribed
        pr = np.zeros(3 * npr) if prescribed is None else np.asarray(prescribed, float)
        npr = self.linear.n_prescribed
        f = self.linear.prescribed_force(pr[:npr], pr[npr : 2 * npr], pr[2 * npr :])
        if f_ext is not None:
            f = f + np.asarray(f_ext, float)
        a = scipy.linalg.cho_solve(self._m_lu, f - self._b @ v - self._k @ x)
        self.state[0], self.state[1], self.state[2] = x, v, a
        self._presc[:] = pr

    def step(self, prescribed: object, f_ext: object | None = None) -> None:
        """Advance one step; ``prescribed`` = [x_p; v_p; a_p] at t + dt, ``f_ext`` (n_f,)."""
        self._presc[:] = prescribed
        f = self._zero_f if f_ext is None else np.ascontiguousarray(f_ext, dtype=float)
        _newmark_step(self.operator.propagator, self.operator.coeffs, self.state, self._presc, f,
                      self._work)

    def outputs(self) -> tuple[np.ndarray, np.ndarray]:
        """Outputs y = R q and dy/dt at the current state (copies), shape (n_o,) each."""
        _outputs(self.rows_p, self.rows_f, self.state, self._presc, self._y, self._yd)
        return self._y.copy(), self._yd.copy()

    def run(
        self,
        prescribed_series: object,
        f_series: object | None = None,
        record_state: bool = False,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Integrate over a prescribed-motion series, starting from the current state.

        Parameters
        ----------
        prescribed_series : array_like, shape (nt, 3 n_p)
            ``[x_p, v_p, a_p]`` at t0 + k dt, k = 0..nt-1 (row 0 is the current time).
        f_series : array_like, shape (nt, n_f), optional
            External generalized force on the free coordinates.
        record_state : bool
            Also return the free displacement history.

        Returns
        -------
        y, ydot : ndarray, shape (nt, n_o)
            Outputs (default: connector elongations [m]) and their rates.
        x_hist : ndarray, shape (nt, n_f) or None
        """
        pr = np.ascontiguousarray(prescribed_series, dtype=float)
        npr = self.linear.n_prescribed
        if pr.ndim != 2 or pr.shape[1] != 3 * npr:
            raise ValueError(f"prescribed_series must have shape (nt, {3 * npr})")
        n = self.linear.n_free
        fs = np.zeros((0, n)) if f_series is None else np.ascontiguousarray(f_series, float)
        if fs.shape[0] not in (0, pr.shape[0]) or fs.shape[1] != n:
            raise ValueError(f"f_series must have shape ({pr.shape[0]}, {n})")
        nt = pr.shape[0]
        y = np.zeros((nt, self.rows_f.shape[0]))
        yd = np.zeros_like(y)
        xh = np.zeros((nt if record_state else 0, n))
        _newmark_run(self.operator.propagator, self.operator.coeffs, self.state, pr, fs,
                     self.rows_p, self.rows_f, y, yd, xh, self._work)
        self._presc[:] = pr[-1]
        return y, yd, (xh if record_state else None)
