"""Build the optional C kernel; all metadata lives in pyproject.toml.

``qigraph._bitkernel`` is the bit-packed boolean product (qigraph/_bitkernel.c).  It is
optional: where it cannot be compiled, qigraph computes the same products exactly with
float32 BLAS (see qigraph/binary.py), only more slowly on large inputs.
"""

import sys

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "qigraph._bitkernel",
            sources=["qigraph/_bitkernel.c"],
            extra_compile_args=[] if sys.platform == "win32" else ["-O3"],
            optional=True,
        )
    ]
)
