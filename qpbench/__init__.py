"""qpbench: build, solve and certify the QPs of redundant-manipulator control."""

from .kernel_cache import refresh_kernel_cache

refresh_kernel_cache()  # before any kernel loads from numba's disk cache
