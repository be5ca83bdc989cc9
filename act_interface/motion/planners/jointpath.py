"""The joint path of a Cartesian motion: path samples solved, checked and fitted by a spline.

Coarse to fine, with the sample count bounded by the error it leaves:

1. **Coarse samples** (every 40 mm / 20 deg, at least 4 segments) are solved one after the
   other by the path tracker, each seeded by extrapolating the previous ones, the
   kinematics' own local solver deciding where the tracker does not converge or a 7-axis
   swivel is asked for (so the posture branch is followed continuously, as before).
2. The C2 spline through them is measured against the path at the segment midpoints (one
   batched FK); from the error ``e`` and the spline's ``h^4`` convergence the count is raised
   by ``ceil((e / target)^(1/4))`` to reach :data:`SPLINE_TARGET_M`.
3. **Fine samples** are seeded on the coarse spline (within ~1 mm) and solved all at once by
   the batched Gauss-Newton tracker (:meth:`PathTracker.track_many
   <act_interface.motion.tracker.PathTracker.track_many>`); a sample that does not converge is
   solved on its own as in step 1.
4. Every sample is checked: reachability, joint soft limits, singularity (the smallest singular
   value of the kept-component Jacobian), branch jumps between neighbours; the final spline's
   midpoint error is measured again (above :data:`SPLINE_TOL_M` the plan is rejected).

Every error names the place (fraction of the path and the control point, in the node's
length unit).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from act_interface.errors import (
    ActValueError,
    JointLimitError,
    SingularityError,
    UnreachableError,
)
from act_interface.geometry import FloatArray
from act_interface.motion.path import JointSpline
from act_interface.motion.tracker import TRACK_TOL
from act_interface.units import REVOLUTE, Units

if TYPE_CHECKING:
    from act_interface.motion.path import ArcPath, LinePath
    from act_interface.motion.planners.cartesian import CartesianPlanner, _Plan
    from act_interface.motion.tracker import PathTracker

__all__ = ['BRANCH_JUMP_M', 'BRANCH_JUMP_RAD', 'COARSE_STEP_M', 'COARSE_STEP_RAD',
           'MAX_SEGMENTS', 'SINGULAR_SIGMA_MIN', 'SPLINE_TARGET_M', 'SPLINE_TOL_M',
           'JointPathSolver']

#: spacing of the coarse samples (translation, m / rotation, rad) and their count bounds
COARSE_STEP_M = 0.040
COARSE_STEP_RAD = math.radians(20.0)
COARSE_MIN = 4
MAX_SEGMENTS = 400
#: the sample count aims at this deviation of the joint spline from the path (m)
SPLINE_TARGET_M = 2e-5
REFINE_AIM = 2.0
#: largest deviation of the uncorrected joint spline from the Cartesian path (m)
SPLINE_TOL_M = 1e-4
#: a joint step between neighbouring samples above this is a posture-branch jump (rad | m)
#: (per coarse step: four times as far apart, a coarse check only catches gross jumps)
BRANCH_JUMP_RAD = math.radians(15.0)
BRANCH_JUMP_M = 0.05
COARSE_JUMP_FACTOR = 3.0
#: Gauss-Newton iterations of the coarse samples solved at once from the joint line
COARSE_ITERS = 10
#: smallest singular value of the task Jacobian (m/rad, rad/rad) accepted along a path
SINGULAR_SIGMA_MIN = 2e-3


class Where:
    """The place on a path for error messages, formatted lazily (the loop is hot)."""

    __slots__ = ('kind', 'u', 'cart_path', 'units')

    def __init__(self, kind: str, u: float, cart_path: LinePath | ArcPath,
                 units: Units) -> None:
        self.kind, self.u, self.cart_path, self.units = kind, u, cart_path, units

    def __str__(self) -> str:
        place = self.units.position_text(self.cart_path.position(self.u))
        return f'{self.kind} path at {self.u * 100:.1f} % {place}'

    def __format__(self, spec: str) -> str:
        return str(self)


class JointPathSolver:
    """Solves the joint path of one Cartesian plan (see the module docstring).

    :param planner: the :class:`~act_interface.motion.planners.cartesian.CartesianPlanner`
        (kinematics, kind, joint names and units).
    :param plan: the plan's shared values (start joints, limits, frames, elbow).
    :param tracker: the :class:`~act_interface.motion.tracker.PathTracker` of the path.
    :param cart_path: the Cartesian path.
    """

    def __init__(self, planner: CartesianPlanner, plan: _Plan, tracker: PathTracker,
                 cart_path: LinePath | ArcPath) -> None:
        self.planner = planner
        assert planner.kin is not None and planner.spec is not None   # a validated plan
        self.kin = planner.kin
        self.kind = planner.kind
        self.spec = planner.spec
        self.n = planner.n
        self.plan = plan
        self.tracker = tracker
        self.cart_path = cart_path
        self.sigma_min = planner.singular_sigma_min
        self.units = planner.units
        self.jump = np.array([BRANCH_JUMP_RAD if kind == REVOLUTE else BRANCH_JUMP_M
                              for kind in planner.cfg.joint_kinds])
        swivel = self.spec.swivel and plan.elbow is not None
        self.e0 = self.kin.elbow_angle(plan.q0) if swivel else 0.0
        self.de = (math.remainder(float(plan.elbow) - self.e0, 2 * math.pi)
                   if swivel and plan.elbow is not None else None)

    def solve(self, length_m: float, angle_rad: float
              ) -> tuple[JointSpline, FloatArray, float, int]:
        """``(spline, samples Q, spline error m, segments)``."""
        segs_c = int(max(COARSE_MIN, math.ceil(length_m / COARSE_STEP_M),
                         math.ceil(angle_rad / COARSE_STEP_RAD)))
        segs_c = min(segs_c, MAX_SEGMENTS)
        us_c = np.linspace(0.0, 1.0, segs_c + 1)
        Q = self.track_batch(us_c)
        self.coarse = 'batch' if Q is not None else 'sequential'
        if Q is None:
            Q = self.track_sequential(us_c)
        spline, err = self.fit(Q)
        for _ in range(2):
            # the spline error falls as h^4; aim below the target (the coarse estimate of
            # the rate is rough) so that one refinement is enough
            factor = math.ceil((REFINE_AIM * err / SPLINE_TARGET_M) ** 0.25 - 1e-9)
            factor = min(factor, MAX_SEGMENTS // (len(Q) - 1))
            if factor <= 1 or err <= SPLINE_TARGET_M:
                break
            Q = self.refine(spline, Q, factor)
            spline, err = self.fit(Q)
        if err > SPLINE_TOL_M:
            length, unit = self.units.length, self.units.length_name
            raise ActValueError(
                f'{self.kind} move: the joint path cannot follow the Cartesian path closely '
                f'enough between samples ({err * length:.3g} {unit} > '
                f'{SPLINE_TOL_M * length:.3g} {unit}; the path passes too near a singularity '
                'or a joint limit); choose another path or use movePTP')
        return spline, Q, err, len(Q) - 1

    # ---------------------------------------------------------------- coarse: all at once
    def track_batch(self, us: FloatArray) -> FloatArray | None:
        """The coarse samples solved at once from the straight joint line to the goal's IK
        solution, or ``None`` when any does not converge or fails a check (then they are
        solved one by one, which follows the branch from the start and reports the reason)."""
        plan = self.plan
        if self.de is not None or plan.q_goal is None:
            return None
        q0, q1 = plan.q0, plan.q_goal
        Q, J, ok = self.tracker.track_many(q0 + us[:, None] * (q1 - q0), us, COARSE_ITERS)
        if not ok.all():
            return None
        Q[0] = q0
        lim = plan.limits
        if np.any(lim.rows_outside(Q)):
            return None
        if np.any(np.abs(np.diff(Q, axis=0)) > self.jump * COARSE_JUMP_FACTOR):
            return None
        r = min(J.shape[1], self.n)
        if np.any(np.linalg.svd(J, compute_uv=False)[:, r - 1] < self.sigma_min):
            return None
        return Q

    # ---------------------------------------------------------------- coarse: one by one
    def track_sequential(self, us: FloatArray) -> FloatArray:
        """Solve the samples at ``us`` one after the other from the start and check them."""
        plan, tracker = self.plan, self.tracker
        q0 = plan.q0
        Q = np.empty((len(us), self.n))
        Q[0] = q0
        prev = prev2 = prev3 = q0
        last = len(us) - 1
        for i, u in enumerate(us.tolist()):
            # formatted only when a check fails
            where = Where(self.kind, u, self.cart_path, self.units)
            if i == 0:
                q, J = q0, tracker.jacobian(q0, 0.0)
            else:
                # quadratic extrapolation of the previous samples: a close seed
                seed = 3.0 * (prev - prev2) + prev3 if i >= 3 else 2.0 * prev - prev2
                q, J = self.track_one(seed, u, where, exact=(i == last))
                plan.limits.check(q, where)
                self.branch_check(prev, q, where, COARSE_JUMP_FACTOR)
            self.singularity_check(J, where)
            Q[i] = q
            prev3, prev2, prev = prev2, prev, q
        return Q

    def track_one(self, seed: FloatArray, u: float, where: Where,
                  exact: bool = False) -> tuple[FloatArray, FloatArray]:
        """One sample: the tracker, else the kinematics' local solver (it reports unreachable
        points and limits with its reasons); the end sample is solved exactly (the target)."""
        q = J = None
        if self.de is None:
            q, J = (self.tracker.track(seed, u, accept_step=1e-9, accept_err=TRACK_TOL)
                    if exact else self.tracker.track(seed, u))
        if q is None:
            e_track = None if self.de is None else self.e0 + u * self.de
            q = self.track_by_ik(seed, u, e_track, where)
            J = self.tracker.jacobian(q, u)
        assert J is not None                  # the tracker returns both or neither
        return q, J

    def track_by_ik(self, seed: FloatArray, u: float, elbow: float | None,
                    where: Where) -> FloatArray:
        plan = self.plan
        try:
            res = self.kin.ik_track(self.cart_path.pose(u), seed, elbow=elbow,
                                    robot_in_base=plan.robot_in_base,
                                    tcp_in_flange=plan.tcp_in_flange, limits=plan.limits.array)
        except UnreachableError as exc:
            raise UnreachableError(f'{where} is unreachable: {exc.message}',
                                   exc.position_miss_m, exc.rotation_miss_rad, u) from None
        except JointLimitError as exc:
            raise JointLimitError(exc.joint, exc.value, exc.lower, exc.upper,
                                  exc.unit, where=str(where)) from None
        return np.asarray(res.q, dtype=float)

    # ---------------------------------------------------------------- fine: all at once
    def refine(self, spline: JointSpline, Q_coarse: FloatArray, factor: int) -> FloatArray:
        """Samples ``factor`` times as dense: the coarse ones kept, the new ones seeded on the
        coarse spline and solved at once, then every new one checked."""
        segs = (len(Q_coarse) - 1) * factor
        us = np.linspace(0.0, 1.0, segs + 1)
        new = np.flatnonzero(np.arange(segs + 1) % factor)
        seeds = spline.eval_many_q(us[new])
        Qn, Jn, ok = self.tracker.track_many(seeds, us[new])
        Q = np.empty((segs + 1, self.n))
        Q[::factor] = Q_coarse
        Q[new] = Qn
        for k in np.flatnonzero(~ok):      # not converged: one by one, the local solver decides
            i = new[k]
            where = Where(self.kind, float(us[i]), self.cart_path, self.units)
            Q[i], Jn[k] = self.track_one(Q[i - 1] + (Q[i - 1] - Q[i - 2] if i > 1 else 0.0),
                                         float(us[i]), where)
        self.check_many(us, Q, new, Jn)
        return Q

    def check_many(self, us: FloatArray, Q: FloatArray, new: NDArray[np.intp],
                   J_new: FloatArray) -> None:
        """Joint limits, branch jumps and singularity of the new samples; the first failure
        along the path raises."""
        lim = self.plan.limits
        bad_lim = lim.rows_outside(Q[new])
        steps = np.abs(np.diff(Q, axis=0))            # step i: from sample i to i + 1
        bad_jump = np.any(steps[new - 1] > self.jump, axis=1) | \
            np.any(steps[np.minimum(new, len(steps) - 1)] > self.jump, axis=1)
        r = min(J_new.shape[1], self.n)
        sig = np.linalg.svd(J_new, compute_uv=False)[:, r - 1]
        bad_sing = sig < self.sigma_min
        bad = bad_lim | bad_jump | bad_sing
        if not bad.any():
            return
        k = int(np.argmax(bad))
        i = int(new[k])
        where = Where(self.kind, float(us[i]), self.cart_path, self.units)
        if bad_lim[k]:
            lim.check(Q[i], where)
        if bad_jump[k]:
            j = i - 1 if np.any(steps[i - 1] > self.jump) else i
            self.branch_check(Q[j], Q[j + 1],
                              Where(self.kind, float(us[j + 1]), self.cart_path, self.units))
        self.singularity_check(J_new[k], where)

    # ---------------------------------------------------------------- checks
    def branch_check(self, q_prev: FloatArray, q: FloatArray, where: Where | str,
                     factor: float = 1.0) -> None:
        lim = self.planner.joint_limits
        for j in range(self.n):
            d, jump = abs(q[j] - q_prev[j]), self.jump[j] * factor
            if d > jump:
                s, unit = lim.scales[j], lim.units[j]
                raise ActValueError(
                    f'{where}: joint {lim.names[j]} jumps by {d * s:.4g} {unit} between '
                    f'neighbouring path samples (posture branch change or wrist flip; limit '
                    f'{jump * s:.4g} {unit}); split the move or use movePTP')

    def singularity_check(self, J: FloatArray, where: Where | str) -> None:
        sig = np.linalg.svd(J, compute_uv=False)
        smin = float(sig[min(J.shape[0], self.n) - 1])
        if smin < self.sigma_min:
            raise SingularityError(
                f'{where} passes too near a singularity (smallest singular value of the '
                f'Jacobian {smin:.3g} < {self.sigma_min:.3g}); choose another path or use '
                'movePTP')

    # ---------------------------------------------------------------- fit
    def fit(self, Q: FloatArray) -> tuple[JointSpline, float]:
        """The C2 spline through the samples (end slopes by one-sided differences) and its
        largest deviation from the path at the segment midpoints (one batched FK; the
        executor's correction step removes it, this bounds what it starts from)."""
        segs = len(Q) - 1
        h = 1.0 / segs
        dq0 = (-3.0 * Q[0] + 4.0 * Q[1] - Q[2]) / (2.0 * h)
        dq1 = (3.0 * Q[-1] - 4.0 * Q[-2] + Q[-3]) / (2.0 * h)
        spline = JointSpline(Q, dq0, dq1)
        um = (np.arange(segs) + 0.5) * h
        Qm = spline.eval_many_q(um)
        pm = self.tracker.batch.positions(Qm, self.plan.tcp_in_flange)
        err = float(np.max(np.linalg.norm(pm - self.tracker.positions_in_base(um), axis=1)))
        return spline, err
