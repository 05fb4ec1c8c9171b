#!/usr/bin/python3
"""What a first touch of memory costs on this machine (issue 16; docs/benchmarks.md,
"First touches"): a fresh 64 MiB anonymous mapping written once, in 4 KiB pages and with
MADV_HUGEPAGE, and the huge-page case again after 0 to 8 s of idle. On a VM whose balloon
reports free pages to the host, memory freed a few seconds ago has been handed back and
costs a host fault again; memory freed just now has not.

    /usr/bin/python3 tests/benchmarks/first_touch.py [MiB]
"""
import mmap
import sys
import time

size = (int(sys.argv[1]) if len(sys.argv) > 1 else 64) << 20
block = b"\x01" * size


def touch(huge: bool) -> float:
    m = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    if huge:
        m.madvise(mmap.MADV_HUGEPAGE)
    start = time.perf_counter()
    m[:] = block
    elapsed = time.perf_counter() - start
    m.close()
    return elapsed * 1e3


def main() -> None:
    mib = size >> 20
    with open("/sys/kernel/mm/transparent_hugepage/enabled") as f:
        print(f"transparent huge pages: {f.read().strip()}")
    rewrite = mmap.mmap(-1, size)
    rewrite[:] = block
    start = time.perf_counter()
    rewrite[:] = block
    print(f"{mib} MiB written again (no fault): {(time.perf_counter() - start) * 1e3:.1f} ms")
    rewrite.close()
    for _ in range(2):
        print(f"{mib} MiB first touch, 4 KiB pages: {touch(False):.1f} ms")
    for idle in (0, 0, 0.5, 1, 2, 4, 8, 0):
        time.sleep(idle)
        print(f"{mib} MiB first touch, huge pages, after {idle:.1f} s idle: {touch(True):.1f} ms")


if __name__ == "__main__":
    main()
