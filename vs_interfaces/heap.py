"""The C library's heap settings a node can ask for (no rclpy): glibc's ``mallopt``."""

from __future__ import annotations

import ctypes
import ctypes.util

#: glibc's mallopt parameter M_MMAP_THRESHOLD, and the size from which blocks get their own mapping
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 128 * 1024


def return_large_blocks_to_the_os() -> bool:
    """Give every allocation of ``MMAP_THRESHOLD_BYTES`` or more (an image message: 230 KB; a chunk's buffers) its own
    mapping, returned to the OS when it is freed. glibc's default threshold rises to the largest block freed so
    far (up to 32 MiB), after which such blocks come from the heap, whose freed space the process keeps: the
    recorder's resident memory then sits higher and swings with every chunk. False where the C library is not
    glibc (nothing changed)."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
    except OSError:
        libc = None
    mallopt = getattr(libc, "mallopt", None)
    return bool(mallopt is not None and mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1)
