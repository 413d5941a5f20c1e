"""The compiled kernels of the 1 kHz path, or ``None`` where they were not built.

``steadyarm._kernels`` is a small C extension, built at install time when a C compiler is
present (see ``setup.py``). Each kernel does in one call the same arithmetic as a NumPy
reference in the package: the input check of :meth:`~steadyarm.controller.ArmController.arm_tick`,
the momentum observer's step, the contact detector's latches, the model rows and task limit of
:class:`~steadyarm.stabilizer.torque_modeler.TorqueRows`, the coarse step
(:meth:`~steadyarm.sets.HalfSpace.segment_point`), the free-motion limit and the Euclidean
active-set step of the high-speed adjuster. The tick is made of many tiny array operations,
each costing NumPy about a microsecond of call overhead; the kernels remove that overhead, not
any approximation. Where a kernel does not apply (more than six joints, a singular case) or
they are not built, the NumPy code runs, about 5x slower.

Set the environment variable ``STEADYARM_NO_KERNELS=1`` before import to use the NumPy code
even where the kernels are built (the tests run both).
"""

from __future__ import annotations

import os
from types import ModuleType


def _load() -> ModuleType | None:
    if os.environ.get("STEADYARM_NO_KERNELS", "") not in ("", "0"):
        return None
    try:
        from steadyarm import _kernels
    except ImportError:
        return None
    return _kernels


compiled: ModuleType | None = _load()
"""The kernel module, or ``None`` (not built, or disabled by ``STEADYARM_NO_KERNELS``)."""
