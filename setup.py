"""The one thing pyproject.toml cannot say: torchdoor's step plugin, a C++ extension
(``torchdoor.backends.pybullet._stepplugin``), compiled where a compiler is found
(``optional``: without one the install goes on and the inner loop runs in Python). PyBullet
loads it with ``loadPlugin``; its C API headers come from PyBullet 3.2.7's source distribution
(zlib licence), vendored in ``torchdoor/backends/pybullet/plugin/include``."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "torchdoor.backends.pybullet._stepplugin",
            sources=["torchdoor/backends/pybullet/plugin/torchdoor_step.cpp"],
            include_dirs=["torchdoor/backends/pybullet/plugin/include"],
            # numpy's arithmetic, in numpy's order: no fused multiply-add
            extra_compile_args=["-O2", "-ffp-contract=off", "-std=c++11"],
            language="c++",
            optional=True,
        )
    ]
)
