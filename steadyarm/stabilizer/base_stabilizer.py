"""Base stabilizer 200 [0035]-[0044]: one low-rate tick from a pose to a stored model.

Base evaluator -> arm evaluator -> torque modeler -> low-speed torque optimizer; the result is
a :class:`~steadyarm.stabilizer.storage.StoredModel` for the arm limiter. ``limit_fraction``
scales the model's base rows about g(q) before the request is optimized, so the stored optimum
and tangent are those of the set the arm limiter limits to.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.params import LimiterParams, StanceParams
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.base_evaluator import BaseEvaluator
from steadyarm.stabilizer.storage import StoredModel
from steadyarm.stabilizer.torque_modeler import (
    TorqueLimitModel,
    TorqueModeler,
    inscribed_ellipsoid,
)
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer, OptimizedTorque


@dataclass(frozen=True)
class BaseUpdate:
    """Result of one base tick.

    Attributes:
        time: Its time [s].
        model: The joint-torque-limit model (unscaled), None on a fault.
        optimized: The optimized request and its local information, None without a request.
        fault: None or a reason code (``"no_allowable_set"``, ``"input_invalid"``).
        detail: Human-readable reason of the fault.
        build_time: Wall time of the tick [s].
    """

    time: float
    model: TorqueLimitModel | None
    optimized: OptimizedTorque | None
    fault: str | None = None
    detail: str = ""
    build_time: float = 0.0


class BaseStabilizer:
    """The base stabilizer of one robot: evaluators, modeler and low-speed optimizer."""

    def __init__(self, robot: Robot, stance: StanceParams, limiter: LimiterParams) -> None:
        """Build the boxes of FIG. 2A from checked parameters.

        Raises:
            ConfigError: The stance does not fit the robot.
        """
        self.robot = robot
        self.limit_fraction = limiter.limit_fraction
        self.kind = limiter.kind
        self.base_evaluator = BaseEvaluator(robot, stance)
        self.modeler = TorqueModeler(robot, self.base_evaluator, limiter.kind)
        self.optimizer = LowSpeedTorqueOptimizer(limiter.projection, limiter.optimizer)
        self._n = robot.n_arm

    def tick(
        self,
        q: np.ndarray,
        tau_request: np.ndarray | None,
        now: float,
        ground: Any = None,
    ) -> tuple[BaseUpdate, StoredModel | None]:
        """Model at ``q``, the request optimized onto it [0041]-[0044]. Never raises.

        Args:
            q: Configuration (nq,), Pinocchio order.
            tau_request: Requested arm torques (n_arm,) [N m], or None; a request of the wrong
                size or with non-finite values is left out (the model is still worth publishing).
            now: Time of the tick [s].
            ground: The ground under the feet from this tick on (see
                :meth:`~steadyarm.stabilizer.base_evaluator.BaseEvaluator.set_ground`); None
                keeps the last.

        Returns:
            The update, and the entry to store (None on a fault).
        """
        t0 = time.perf_counter()
        try:
            if ground is not None:
                self.base_evaluator.set_ground(ground)
            q = self.robot.check_configuration(q)
            state = self.robot.evaluate(q)
            model = self.modeler.build(state)
            optimized = self._optimize(model, self._request(tau_request))
        except SteadyArmError as e:
            reason = "input_invalid" if isinstance(e, ConfigError) else "no_allowable_set"
            return BaseUpdate(now, None, None, reason, str(e), time.perf_counter() - t0), None
        entry = StoredModel(now, state.q, model, model.base_set, optimized)
        return BaseUpdate(now, model, optimized, None, "", time.perf_counter() - t0), entry

    def _request(self, tau_request: np.ndarray | None) -> np.ndarray | None:
        if tau_request is None:
            return None
        request = np.asarray(tau_request, dtype=float)
        if request.shape != (self._n,) or not np.all(np.isfinite(request)):
            return None
        return request

    def _optimize(
        self, model: TorqueLimitModel, request: np.ndarray | None
    ) -> OptimizedTorque | None:
        """The request onto the model with its base rows scaled by ``limit_fraction``."""
        if request is None:
            return None
        g = model.gravity_torques
        limited = model.limited(self.limit_fraction)
        target = limited if self.kind == "polytope" else inscribed_ellipsoid(limited, g)
        return self.optimizer.optimize(target, request, g)
