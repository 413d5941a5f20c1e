"""Fixtures shared by the suite: the arithmetic backends of the 1 kHz path by name."""

from __future__ import annotations

import pytest

from steadyarm import kernels

BACKENDS = kernels.available()
"""``("numpy", "compiled")`` where the kernels are built, else ``("numpy",)``."""


@pytest.fixture(params=BACKENDS)
def backend(request: pytest.FixtureRequest) -> str:
    """Each backend the 1 kHz path can run on here, by name."""
    return str(request.param)
