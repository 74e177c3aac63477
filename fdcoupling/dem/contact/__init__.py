# SPDX-License-Identifier: MIT
"""Contact laws, one per module, composed into compiled kernels by :mod:`.kernels`.

Each law is a small numba function; a scene's choice of laws is frozen into the kernel at
compile time, so a law that is switched off is not in the compiled code at all.
"""
