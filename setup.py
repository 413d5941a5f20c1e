"""The compiled kernels (the 1 kHz path, the base rate's facets); the rest is in pyproject.toml.

The extension is optional: without a C compiler the package installs and runs on its NumPy
reference code, slower (see steadyarm.kernels). steadyarm/_kernels.c is the CPython binding; the
maths is plain C in steadyarm/csrc/, one file per kernel family, all linked into one extension.
"""

import numpy
from setuptools import Extension, setup

CSRC = "steadyarm/csrc/"
MATHS = [
    "linalg",
    "spatial",
    "ray",
    "observer",
    "torque_rows",
    "free_motion",
    "euclidean",
    "symmetric6",
    "coplanar",
    "hull_refit",
    "rigid_body",
]

setup(
    ext_modules=[
        Extension(
            "steadyarm._kernels",
            ["steadyarm/_kernels.c"] + [f"{CSRC}{name}.c" for name in MATHS],
            include_dirs=[numpy.get_include()],
            # a changed header rebuilds the extension too
            depends=[f"{CSRC}view.h"] + [f"{CSRC}{name}.h" for name in MATHS],
            extra_compile_args=["-O3", "-std=c99", "-fno-math-errno"],
            optional=True,
        )
    ]
)
