"""vs-record's heap setting: blocks of an image message's size get their own mapping, freed back to the OS."""

import os
import subprocess
import sys
import textwrap

import pytest

PROBE = textwrap.dedent(
    """
    import ctypes, sys
    class MallInfo2(ctypes.Structure):
        _fields_ = [(n, ctypes.c_size_t) for n in
                    "arena ordblks smblks hblks hblkhd usmblks fsmblks uordblks fordblks keepcost".split()]
    libc = ctypes.CDLL("libc.so.6")
    libc.mallinfo2.restype = MallInfo2
    if sys.argv[1] == "set":
        from vs_interfaces.heap import return_large_blocks_to_the_os
        assert return_large_blocks_to_the_os()
    # a block larger than anything free in a new interpreter's heap, so it is mapped; freeing it raises
    # glibc's dynamic threshold to its size (a 300 kB one came from the heap in a fresh clone's .venv)
    big = bytearray(16 * 2**20); del big
    before = libc.mallinfo2().hblks
    images = [bytearray(230_400) for _ in range(50)]  # 320x240 rgb8 images, more than the heap has free
    print(libc.mallinfo2().hblks - before)
    """
)


def _mapped_blocks_added(mode: str) -> int:
    # a clean environment: no MALLOC_* or GLIBC_TUNABLES of the test run's decide the allocator's behaviour
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}
    out = subprocess.run([sys.executable, "-c", PROBE, mode], capture_output=True, text=True, check=True, env=env)
    return int(out.stdout.split()[-1])


@pytest.mark.process
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_an_image_sized_block_is_mapped_after_a_larger_one_was_freed():
    assert _mapped_blocks_added("default") <= 5  # the default: from the heap, kept by the process when freed
    assert _mapped_blocks_added("set") >= 40  # vs-record's setting: their own mappings, returned when freed
