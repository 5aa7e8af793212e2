"""Each design's promised L2 gain, as a closed loop on the simulated arm.

Every controller of the paper promises ``||z||_2 <= gamma ||w||_2`` from *its own*
disturbance ``w`` to *its own* performance output ``z`` (derivations: docs/assumptions.md,
A-L2-1..3). With the physical disturbance torque ``delta`` of eq. (2) acting on the active
joints (``delta_u = 0``, as the paper's tau_d) and held over each control period:

==============  ==============================================  ==========================
design          disturbance ``w`` -> torque ``delta``            performance output ``z``
==============  ==============================================  ==========================
game theory     ``w = M_cc T11 Mbar^-1 delta`` (eq. (15), (30)   ``[Q^1/2 x~; R^1/2 u]``,
(Section V)     with the implemented eq. (33)):                  ``u = -R^-1 B'T0 x~``
                ``delta_a = Mbar T11^-1 M_cc^-1 w``              (eq. (18), (22), (34))
quasi-LPV       ``w = Mbar^-1 delta`` through ``B1 = [I; 0]``    ``[C1 x~; u]`` (Theorem
(Section IV)    (eq. (4), (7)): ``delta_a = Mbar w``             IV.1, C1 = I, eq. (13))
Markovian       ``w`` a joint torque through ``W = B``           ``[e_c; tau]`` (eq. (36),
(Section VII)   (eq. (36)): ``delta = w`` on the motor joints    ``C = [I 0; -K]``, A-MJ-1)
==============  ==============================================  ==========================

``x~ = [dq~_c; q~_c]`` is the paper's tracking error (eq. (3), (6)). :class:`ArmLoop` makes
a design's scenario (:func:`scenario`: the reference of its experiment, the project's
simulator, ``w`` injected through :attr:`replicate.simulation.simulate.Simulation.on_sample`) a
:class:`replicate.theory.l2gain.ClosedLoop` for the estimator, with Jacobians of the simulator's
one-period map by finite differences along the trajectory.

Examples
--------
The quasi-LPV channel of APA_u: ``delta_a = Mbar w`` on the active joints 1 and 3 (the
passive joint 2 gets no disturbance torque):

>>> from replicate.arm.partition import PARTITIONS
>>> part = PARTITIONS["APA_u"]
>>> G = _place(part, _mbar(part, model.inertia(np.zeros(3))))
>>> G.shape, bool(np.all(G[1] == 0.0))
((3, 2), True)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sl

from replicate.arm import model
from replicate.arm.partition import PARTITIONS
from replicate.arm.state import error_state, velocity_first
from replicate.core import io
from replicate.core.vocabulary import CONTROLLED_JOINTS, PHASE_GAINS, l2gain_experiment
from replicate.paper.experiments import build_simulation, controller_factory
from replicate.simulation.simulate import FixedReference, Phase, SampleContext, Simulation
from replicate.theory.l2gain import LTV, Trace, fd_jacobian, ltv_from_jacobians, strided_samples

__all__ = [
    "Design",
    "game_theory_design",
    "quasi_lpv_design",
    "markov_design",
    "scenario",
    "rest_scenario",
    "ArmLoop",
    "frozen_model",
]

GAMMA_KEY = "gamma"


@dataclass
class Design:
    """One design's loop data: its gains, certified gamma, channel and output.

    ``channel(ctx)`` is the (3, w_dim) matrix of the torque per unit ``w`` at a sample;
    ``output(ctx)`` the performance output ``z``; ``envelope(contexts)`` the share of
    samples outside the set the certificate covers (None: no envelope).
    """

    controller: str
    phase: str
    variant: str
    gains: dict[str, str]
    gamma: float
    w_dim: int
    channel: Callable[[SampleContext], np.ndarray]
    output: Callable[[SampleContext], np.ndarray]
    envelope: Callable | None = None
    smooth: bool = True
    meta: dict = field(default_factory=dict)


def _gamma(gains: dict, path) -> float:
    if GAMMA_KEY not in gains:
        raise ValueError(f"{path}: gains table has no {GAMMA_KEY!r} (the certified level)")
    return float(np.asarray(gains[GAMMA_KEY]).ravel()[0])


def _place(part, block: np.ndarray) -> np.ndarray:
    """A (3, m) torque map with ``block`` on the active joints (delta_u = 0)."""
    G = np.zeros((3, block.shape[1]))
    G[list(part.active)] = block
    return G


def _mbar(part, M: np.ndarray) -> np.ndarray:
    """``Mbar = M_ac - M_ar M_ur^-1 M_uc`` of eq. (6) from ``M(q)`` (= ``M_cc`` when no
    joint is unlocked passive): the one matrix of :func:`replicate.arm.partition.
    reduced_dynamics` the channels need, without its velocity terms."""
    ix = part.blocks
    if not ix["u"]:
        return M[ix["ac"]]
    return M[ix["ac"]] - M[ix["ar"]] @ np.linalg.solve(M[ix["ur"]], M[ix["uc"]])


def _error(ctx: SampleContext, joints) -> np.ndarray:
    """The paper's ``x~ = [dq~_c; q~_c]`` (eq. (3), (6)) at a sample."""
    x = ctx.x
    return velocity_first(error_state(x[:3], x[3:], ctx.ref.qd, ctx.ref.dqd, joints))


def game_theory_design(path, phase: str, arm: model.ArmParameters,
                       variant: str = "stored") -> Design:
    """The game-theory design of ``phase``: eq. (18) with ``w`` of eq. (15)/(30) (A-L2-1)."""
    gains, _ = io.read_gains(path)
    part = PARTITIONS[phase]
    n = part.n_controlled
    T0, R, Q = (np.asarray(gains[k], dtype=float) for k in ("T0", "R", "Q"))
    T11, T12 = T0[:n, :n], T0[:n, n:]
    T11_inv, R_inv = np.linalg.inv(T11), np.linalg.inv(R)
    Qh, Rh = sl.sqrtm(Q).real, sl.sqrtm(R).real
    c = list(part.controlled)

    def channel(ctx):
        M = model.inertia(ctx.x[:3], arm)
        M_cc = M[part.blocks["cc"]]
        return _place(part, _mbar(part, M) @ T11_inv @ np.linalg.inv(M_cc))  # delta_a of w

    def output(ctx):
        x = _error(ctx, c)
        u = -R_inv @ (T11 @ x[:n] + T12 @ x[n:])  # eq. (22) / (34)
        return np.concatenate((Qh @ x, Rh @ u))

    return Design("game_theory", phase, variant, {phase: str(path)}, _gamma(gains, path), n,
                  channel, output, meta={"T11": T11.tolist()})


def _legacy_ranges(meta: dict, part) -> np.ndarray:
    """Velocity ranges (3, 2) of a gains file written before ``certified_envelope`` was
    stored, built as :func:`replicate.controllers.quasi_lpv.certified_envelope` does."""
    vel, out = meta["velocity"], np.full((3, 2), np.nan)
    bound = np.asarray(vel["bound_rad_s"], dtype=float)
    box = np.asarray(meta["box_rad"], dtype=float)
    names = list(meta["scheduling"])
    for j in range(3):
        sched = [i for i, s in enumerate(names) if s == f"dq{j + 1}_err"]
        if j in part.locked:
            continue
        if sched:
            out[j] = box[sched[0]]
        elif vel["velocity_mode"] == "vertices":
            out[j] = [-bound[j], bound[j]]
        else:
            out[j] = [0.0, 0.0]
    return out


def _qlpv_envelope(meta: dict, part):
    """Share of samples outside a quasi-LPV design's certified envelope (A-L2-5): rho
    outside its box, or a joint velocity outside the range the design's ``A`` covered
    (the gains metadata's ``certified_envelope``, as
    :mod:`replicate.controllers.quasi_lpv_envelope` reads it, or its legacy equivalent)."""
    try:
        env = meta.get("certified_envelope")
        if env is not None:
            ranges = np.array([[np.nan, np.nan] if r is None else r
                               for r in env["velocity_range_rad_s"]], dtype=float)
            box, mode = np.asarray(env["box_rad"], dtype=float), env["velocity_mode"]
        else:
            ranges = _legacy_ranges(meta, part)
            box, mode = np.asarray(meta["box_rad"], dtype=float), meta["velocity"]["velocity_mode"]
        sched = np.asarray(meta["sched_state"], dtype=int)
    except (KeyError, TypeError, ValueError):
        return None
    joints, has = tuple(part.controlled), ~np.isnan(ranges[:, 0])

    def envelope(contexts):
        out_box = out_vel = out_env = 0
        for ctx in contexts:
            rho = _error(ctx, joints)[sched]
            b = bool(np.any(rho < box[:, 0]) or np.any(rho > box[:, 1]))
            dq = ctx.x[3:][has]
            v = bool(np.any((dq < ranges[has, 0]) | (dq > ranges[has, 1])))
            out_box, out_vel, out_env = out_box + b, out_vel + v, out_env + (b or v)
        n = max(len(contexts), 1)
        return {"outside_box": out_box / n, "outside_velocity": out_vel / n,
                "outside_envelope": out_env / n, "velocity_mode": mode}

    return envelope


def quasi_lpv_design(path, phase: str, arm: model.ArmParameters,
                     variant: str = "stored") -> Design:
    """The quasi-LPV design of ``phase``: Theorem IV.1, ``z = [C1 x; u]``, ``w`` via B1.

    ``u`` is eq. (13) of the controller in force at the sample (its ``feedback``, with
    ``rho`` clipped to the box as it applies it)."""
    gains, meta = io.read_gains(path)
    part = PARTITIONS[phase]
    C1 = np.atleast_2d(gains["C1"])
    c = list(part.controlled)

    def channel(ctx):
        return _place(part, _mbar(part, model.inertia(ctx.x[:3], arm)))

    def output(ctx):
        x = _error(ctx, c)
        u, _, _ = ctx.phase.controller.feedback(x)
        return np.concatenate((C1 @ x, u))

    vel = meta.get("velocity", {}) if isinstance(meta.get("velocity"), dict) else {}
    mode = (meta.get("certified_envelope") or {}).get("velocity_mode", vel.get("velocity_mode"))
    return Design("quasi_lpv", phase, variant, {phase: str(path)}, _gamma(gains, path),
                  part.n_controlled, channel, output, _qlpv_envelope(meta, part),
                  meta={"velocity_mode": mode})


def markov_design(path, arm: model.ArmParameters, variant: str = "arm") -> Design:
    """The Markovian design on the arm: ``w`` a torque through ``W = B`` (the motor joints
    in force), ``z = [e_c; tau]`` with ``q_c`` of the phase in force (A-L2-3)."""
    gains, _ = io.read_gains(path)

    def channel(ctx):
        return np.diag(ctx.mask)

    def output(ctx):
        e = ctx.x[:3] - ctx.ref.qd
        z1 = np.zeros(3)
        c = list(CONTROLLED_JOINTS[ctx.phase.name])
        z1[c] = e[c]
        return np.concatenate((z1, ctx.tau))

    return Design("markovian", "all", variant, {"markov": str(path)}, _gamma(gains, path), 3,
                  channel, output, smooth=False)


# long: the three kinds of scenario (one phase of VI-A/VI-B, VI-B's second phase from its
# set point, the whole VII-C run) share the experiment's build and differ in three lines
def scenario(design: Design, cfg: dict, arm: model.ArmParameters, t_end: float) -> Simulation:
    """The design's check scenario: its experiment's reference and plant, no disturbance.

    A phase-wise design runs alone for ``t_end``: AAA on VI-A's reference, APA_u on
    VI-B's first reference (without its end condition), APA_l on VI-B's second from the
    set point of the locked joint (A-L2-4). The Markovian design runs VII-C whole.
    """
    exp_name = l2gain_experiment(design.controller, design.phase)
    base = controller_factory(design.controller, design.gains, arm)

    def factory(phase):  # the experiment's other phases are dropped below
        return base(phase) if design.controller not in PHASE_GAINS or phase in design.gains \
            else None

    sim = build_simulation(exp_name, cfg, factory, arm)
    sim = replace(sim, disturbance=None, t_end=float(t_end))
    if design.controller not in PHASE_GAINS:
        return sim
    names = [ph.name for ph in sim.phases]
    if design.phase not in names:
        raise ValueError(f"experiment {exp_name!r} has no phase {design.phase!r}")
    i = names.index(design.phase)
    ph = replace(sim.phases[i], until=None)
    q0 = np.array(sim.q0, dtype=float)
    if i > 0 and ph.locked:  # a later phase starts with its locked joints at the set point
        qf = np.radians(cfg["experiments"][exp_name]["qf_deg"])
        q0[list(ph.locked)] = qf[list(ph.locked)]
    return replace(sim, phases=[ph], q0=tuple(q0))


def rest_scenario(design: Design, sim: Simulation, t_end: float) -> Simulation:
    """The design regulating the arm at rest at the start ``sim.q0`` of its scenario
    (reference constant; same plant, brakes, period), for :func:`frozen_model`."""
    q0 = np.asarray(sim.q0, dtype=float)

    def ref(t):
        return q0, np.zeros(3), np.zeros(3)

    ph = next(p for p in sim.phases if p.name == design.phase)
    phase = Phase(design.phase, ph.controller, reference=FixedReference(ref),
                  locked=tuple(ph.locked))
    return replace(sim, phases=[phase], t_end=float(t_end), dq0=(0.0, 0.0, 0.0))


class ArmLoop:
    """A design's scenario as a :class:`replicate.theory.l2gain.ClosedLoop`.

    ``w`` (``n_inputs`` samples) enters as the torque ``channel(ctx) w_k`` held over each
    period; ``z`` is recorded on all ``sim.n_samples`` samples. :meth:`linearize` takes
    guarded (non-smooth designs) or forward differences of the simulator's one-period map
    (:meth:`replicate.simulation.simulate.Simulation.advance`) at every ``stride``-th sample.
    """

    def __init__(self, sim: Simulation, design: Design, n_inputs: int, *, stride: int = 1,
                 fd_step: float = 1e-6, dense_s: float = 0.0) -> None:
        if not 1 <= n_inputs <= sim.n_samples:
            raise ValueError(f"n_inputs = {n_inputs}: must be in 1..{sim.n_samples}")
        self.sim, self.design = sim, design
        self.Ts, self.n_steps, self.n_inputs = sim.Ts, sim.n_samples, n_inputs
        self.w_dim, self.stride, self.fd_step = design.w_dim, stride, fd_step
        self.dense = max(0, round(dense_s / sim.Ts))

    def simulate(self, w: np.ndarray) -> Trace:
        contexts, zs, held = [], [], []

        def hook(ctx: SampleContext):
            if ctx.k >= self.n_steps:
                return None
            contexts.append(ctx)
            zs.append(self.design.output(ctx))
            if ctx.k >= self.n_inputs:
                return None
            held.append(self.design.channel(ctx) @ w[ctx.k])
            return held[-1]

        replace(self.sim, on_sample=hook).run()
        return Trace(z=np.array(zs), data=contexts, info=self._info(contexts, np.array(held)))

    def _info(self, contexts, held) -> dict:
        dq = np.array([c.x[3:] for c in contexts])
        e = max(float(np.abs((c.x[:3] - c.ref.qd)[list(CONTROLLED_JOINTS[c.phase.name])])
                      .max()) for c in contexts)
        H = self.n_inputs * self.Ts
        info = {"peak_velocity_deg_s": float(np.degrees(np.abs(dq).max())),
                "peak_error_deg": math.degrees(e),
                "rms_torque_Nm": float(math.sqrt(self.Ts * float(np.sum(held ** 2)) / H)),
                "peak_torque_Nm": float(np.abs(held).max(initial=0.0)),
                "switches": [[round(c.t, 9), c.phase.name] for i, c in enumerate(contexts)
                             if i > 0 and c.phase is not contexts[i - 1].phase]}
        if self.design.envelope is not None:
            info.update(self.design.envelope(contexts))
        return info

    def _map(self, ctx: SampleContext, anchor: str | None = None):
        """``(x, w_k) -> [x_{k+1}; z_k]`` at the sample of ``ctx`` (events frozen).

        With ``anchor`` the state is ``[q; dq; a]``, ``a`` the position the brakes hold
        (``_map`` returns ``[x_{k+1}; a_{k+1}; z_k]``): ``"set"`` at the sample a phase
        engages them (``a = q`` there), ``"hold"`` after it. A brake engaged during the run
        holds the position it caught, which the disturbance has moved.
        """
        ctrl = ctx.phase.controller

        def g(x, wk):
            lock, a = ctx.lock, None
            if anchor is not None:
                a = x[:3] if anchor == "set" else x[6:]
                if lock is not None:
                    lock = replace(lock, pos=np.where(lock.k > 0, a, 0.0))
                x = x[:6]
            tau = np.zeros(3) if ctrl is None else np.asarray(
                ctrl(ctx.t, x[:3], x[3:], ctx.ref), dtype=float) * ctx.mask
            c2 = replace(ctx, x=x, tau=tau)
            xn = self.sim.advance(ctx.t, x, tau + self.design.channel(c2) @ wk, lock)
            parts = (xn,) if a is None else (xn, a)
            return np.concatenate((*parts, self.design.output(c2)))

        return g

    def linearize(self, trace: Trace, w: np.ndarray) -> LTV:
        contexts = trace.data
        # every sample just after a phase entry (t = 0, a switch): brakes engage, the
        # controller changes; elsewhere every stride-th sample, interpolated in between
        starts = [k for k in range(len(contexts))
                  if k == 0 or contexts[k].phase is not contexts[k - 1].phase]
        ks = strided_samples(self.n_steps, self.stride,  # and the sample before: no
                             dense=[s + j for s in starts  # interpolation across a switch
                                    for j in range(-1, self.dense + 1)])
        # brakes engaged during the run (not at t = 0) hold a position the state sets
        engaged = [s for s in starts if s > 0 and contexts[s].lock is not None]
        n_x = 9 if engaged else 6
        zero = np.zeros(self.w_dim)
        jacs = []
        for k in ks:
            ctx = contexts[k]
            wk = w[k] if k < self.n_inputs else zero
            mode = None
            if engaged:
                mode = "set" if k in engaged else "hold"
            x = ctx.x if mode is None else np.concatenate((ctx.x, ctx.x[:3] if ctx.lock is None
                                                          else ctx.lock.pos))
            jacs.append(fd_jacobian(self._map(ctx, mode), x, wk, self.fd_step,
                                    guard=not self.design.smooth))
        return ltv_from_jacobians(ks, jacs, self.n_steps, self.n_inputs, n_x)

    def torque_norm(self, trace: Trace, d: np.ndarray) -> float:
        """``sqrt(sum_k |channel_k d_k|^2)`` along ``trace`` (for the amplitude levels)."""
        return math.sqrt(sum(float(np.sum((self.design.channel(c) @ d[c.k]) ** 2))
                             for c in trace.data[: self.n_inputs]))


def _influencing(A: np.ndarray, C: np.ndarray, rtol: float = 1e-7) -> list[int]:
    """States that can reach the output: those ``C`` reads, closed under ``A``'s coupling."""
    tol = rtol * max(1.0, float(np.abs(A).max()))
    S = {j for j in range(A.shape[0]) if np.abs(C[:, j]).max() > rtol * max(
        1.0, float(np.abs(C).max()))}
    while True:
        more = {j for j in range(A.shape[0]) if j not in S and np.abs(A[sorted(S), j]).max() > tol}
        if not more:
            return sorted(S)
        S |= more


def frozen_model(design: Design, sim: Simulation, at_sample: int = 0, fd_step: float = 1e-6):
    """The sampled loop linearized at sample ``at_sample`` of ``sim`` (after the brakes have
    engaged, for a phase that locks a joint): ``x+ = A x + B w, z = C x + D w`` (discrete
    time, period ``sim.Ts``), on the states that reach ``z`` (an uncontrolled joint's
    position, invisible in ``z``, is dropped: its pole at 1 is not the loop's)."""
    loop = ArmLoop(sim, design, 1)
    trace = loop.simulate(np.zeros((1, design.w_dim)))
    ctx = trace.data[at_sample]
    Jx, Jw = fd_jacobian(loop._map(ctx), ctx.x, np.zeros(design.w_dim), fd_step,
                         guard=not design.smooth)
    A, B, C, D = Jx[:6], Jw[:6], Jx[6:], Jw[6:]
    S = _influencing(A, C)
    return A[np.ix_(S, S)], B[S], C[:, S], D
