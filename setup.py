"""The compiled kernels of the 1 kHz path; everything else is in pyproject.toml.

The extension is optional: without a C compiler the package installs and runs on its NumPy
reference code, slower (see steadyarm.kernels).
"""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "steadyarm._kernels",
            ["steadyarm/_kernels.c"],
            include_dirs=[numpy.get_include()],
            extra_compile_args=["-O3", "-std=c99", "-fno-math-errno"],
            optional=True,
        )
    ]
)
