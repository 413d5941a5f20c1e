"""A recorded log as an :class:`~steadyarm.limiter.torque_transmitter.ArmInterface`.

:class:`LogBackend` replays a log one sample per send, so the real-time runner can be timed
without a simulator or an arm; :func:`save_log` writes one.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState

LOG_KEYS = ("q", "dq", "tau_measured", "t")


class LogBackend:
    """An :class:`ArmInterface` that replays a recorded log, one sample per :meth:`send`.

    The log is an ``.npz`` with ``q`` (T, nq), ``dq`` (T, nv), ``tau_measured`` (T, n_arm) [N m]
    and ``t`` (T,) [s] (see :func:`save_log`). At the end it starts again from the first sample
    (``loop``) or holds the last one. The torques sent are counted; the last one is kept.
    """

    def __init__(self, log: str | Path | Mapping[str, np.ndarray], *, loop: bool = True) -> None:
        """Load and check the log.

        Args:
            log: Path of the ``.npz`` file or its arrays.
            loop: Replay from the start after the last sample.

        Raises:
            ConfigError: A field is missing, of the wrong shape or not finite.
        """
        arrays = _load(log)
        t = arrays["t"]
        self.q, self.dq, self.tau_measured, self.t = (
            arrays["q"],
            arrays["dq"],
            arrays["tau_measured"],
            t,
        )
        self.loop = loop
        self.index = 0
        self.sends = 0
        self.laps = 0
        self.last_sent: np.ndarray | None = None

    def __len__(self) -> int:
        """Samples in the log [-]."""
        return len(self.t)

    def read_state(self) -> ArmState:
        """The current sample; its time grows by one log duration per lap [s]."""
        i = self.index
        span = float(self.t[-1] - self.t[0]) + (
            float(self.t[1] - self.t[0]) if len(self.t) > 1 else 1e-3
        )
        return ArmState(
            self.q[i], self.dq[i], self.tau_measured[i], float(self.t[i]) + self.laps * span
        )

    def send(self, tau: np.ndarray) -> None:
        """Take ``tau`` (n_arm,) [N m] and move to the next sample."""
        self.last_sent = np.array(tau, dtype=float)
        self.sends += 1
        if self.index + 1 < len(self.t):
            self.index += 1
        elif self.loop:
            self.index = 0
            self.laps += 1

    def info(self) -> dict[str, Any]:
        """Samples, laps and torques received."""
        return {"samples": len(self), "laps": self.laps, "sends": self.sends}


def save_log(
    path: str | Path, q: np.ndarray, dq: np.ndarray, tau_measured: np.ndarray, t: np.ndarray
) -> Path:
    """Write a log for :class:`LogBackend` (arrays as documented there); returns the path.

    Raises:
        ConfigError: The arrays do not make a log (checked before writing).
    """
    path = Path(path)
    LogBackend({"q": q, "dq": dq, "tau_measured": tau_measured, "t": t})  # checks it
    np.savez(path, q=q, dq=dq, tau_measured=tau_measured, t=t)
    return path


def _load(log: str | Path | Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The log's arrays as floats, each checked (names in the errors: ``log.<key>``)."""
    if isinstance(log, str | Path):
        try:
            with np.load(Path(log)) as f:
                arrays = {k: np.array(f[k], dtype=float) for k in f.files}
        except (OSError, ValueError) as e:
            raise ConfigError("log", str(log), f"a readable .npz file ({e})") from e
    else:
        arrays = {k: np.asarray(v, dtype=float) for k, v in log.items()}
    for key in LOG_KEYS:
        if key not in arrays:
            raise ConfigError(f"log.{key}", None, "this array (q, dq, tau_measured, t)")
    t = arrays["t"]
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 1:
        raise ConfigError("log.t", t.shape, "a non-empty 1-D array of times [s]")
    for key in LOG_KEYS[:3]:
        a = arrays[key]
        if a.ndim != 2 or a.shape[0] != n:
            raise ConfigError(f"log.{key}", a.shape, f"a 2-D array with {n} rows")
    for key, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"log.{key}", "non-finite values", "finite numbers")
    return arrays
