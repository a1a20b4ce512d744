"""The pure-Python reader: the segment mapped read-only through libc's mmap, frames copied out
under each slot's seqlock (docs/shm-protocol.md), waiting on the header's futex word.

Memory ordering: its loads are plain loads from Python. That is enough on x86 (loads are
not reordered with loads); on weakly ordered CPUs (ARM) a torn copy could in rare cases go
undetected, which is why divcam_shm.Reader is the NativeReader whenever libdivcam-shm is
installed.
"""

import ctypes
import ctypes.util
import errno
import os
import platform
import struct
import time

from .abi import (FRAME, HEAD_SEQUENCE, HEADER, HEADER_SIZE, HEARTBEAT, MAGIC, ABI_VERSION,
                  MAX_SLOTS, MIN_SLOTS, SLOT_ALIGN, SLOT_HEADER_SIZE, STATE, STATE_LIVE,
                  WAKE_FUTEX, Error, Frame, Header, version_mismatch)

_BYTES_PER_PIXEL = {"GREY": 1, "YUYV": 2, "UYVY": 2, "BGR3": 3, "NV12": 1, "YU12": 1}  # plane 0
_PROT_READ, _MAP_SHARED, _FUTEX_WAIT = 1, 1, 0
_SYS_FUTEX = {"x86_64": 202, "aarch64": 98, "riscv64": 98, "armv7l": 240, "i686": 240}

_libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
_libc.mmap.restype = ctypes.c_void_p
_libc.mmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int,
                       ctypes.c_int, ctypes.c_long]
_libc.munmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
_libc.syscall.restype = ctypes.c_long


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class _Segment:
    """A read-only mapping of one segment object."""

    def __init__(self, path, producer_uid):
        self.fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
        self.address = None
        try:
            st = os.fstat(self.fd)
            _check_owner(path, st, producer_uid)
            self.inode = (st.st_dev, st.st_ino)
            self.size = st.st_size
            if self.size < HEADER_SIZE:
                raise _NotReady()
            address = _libc.mmap(None, self.size, _PROT_READ, _MAP_SHARED, self.fd, 0)
            if address in (None, ctypes.c_void_p(-1).value):
                raise Error("%s: mmap: %s" % (path, os.strerror(ctypes.get_errno())))
            self.address = address
            self.header = Header(*HEADER.unpack(self.read(0, HEADER.size)))
            self._check(path)
        except BaseException:
            self.close()
            raise

    def _check(self, path):
        h = self.header
        if h.magic == 0:
            raise _NotReady()
        if h.magic != MAGIC:
            raise Error("%s is not a divcam segment (wrong magic)" % path)
        if h.abi_version != ABI_VERSION:
            raise Error(version_mismatch(path, h.abi_version))
        if h.header_size != HEADER_SIZE or h.slot_header_size != SLOT_HEADER_SIZE:
            raise Error("%s: its header or slot header size differs from ABI version %d"
                        % (path, ABI_VERSION))
        if not MIN_SLOTS <= h.slot_count <= MAX_SLOTS:
            raise Error("%s: it has %d slots, allowed %d to %d"
                        % (path, h.slot_count, MIN_SLOTS, MAX_SLOTS))
        # Python's integers do not wrap, so the sums are exact; they must give the object.
        slot_size = -(-(SLOT_HEADER_SIZE + h.pixel_capacity) // SLOT_ALIGN) * SLOT_ALIGN
        if (h.slots_offset != HEADER_SIZE or h.slot_size != slot_size
                or h.segment_size != h.slots_offset + h.slot_count * h.slot_size
                or h.segment_size != self.size):
            raise Error("%s: its layout (%d slots of %d pixel bytes) is inconsistent with the "
                        "object's %d bytes" % (path, h.slot_count, h.pixel_capacity, self.size))
        # A format this reader does not know is no error; a known one must fit.
        fmt = struct.pack("<I", h.fourcc).decode("ascii", "replace")
        if fmt in _BYTES_PER_PIXEL:
            if not (1 <= h.width <= 65535 and 1 <= h.height <= 65535):
                raise Error("%s: its frame size %dx%d is outside 1x1 to 65535x65535"
                            % (path, h.width, h.height))
            if h.stride < h.width * _BYTES_PER_PIXEL[fmt]:
                raise Error("%s: its stride %d is less than a row of %d pixels"
                            % (path, h.stride, h.width))
            rows = h.height + ((h.height + 1) // 2 if fmt in ("NV12", "YU12") else 0)
            if rows * h.stride > h.pixel_capacity:
                raise Error("%s: its %dx%d frames do not fit into its pixel capacity of %d bytes"
                            % (path, h.width, h.height, h.pixel_capacity))

    def read(self, offset, size):
        return ctypes.string_at(self.address + offset, size)

    def u64(self, offset):
        return ctypes.c_uint64.from_address(self.address + offset).value

    def u32(self, offset):
        return ctypes.c_uint32.from_address(self.address + offset).value

    def close(self):
        if self.address is not None:
            _libc.munmap(self.address, self.size)
            self.address = None
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class _NotReady(Exception):
    pass


def _check_owner(path, st, producer_uid):
    """Trusts a segment of this user, root or producer_uid that only its owner may write."""
    if st.st_uid not in (os.geteuid(), 0, producer_uid):
        raise Error("%s is not trusted: it is owned by uid %d, not by this user (uid %d), root "
                    "or %s" % (path, st.st_uid, os.geteuid(),
                               "the producer uid %d" % producer_uid if producer_uid is not None
                               else "a configured producer uid"))
    if st.st_mode & 0o022:
        raise Error("%s is not trusted: others than its owner may write it (mode %04o)"
                    % (path, st.st_mode & 0o7777))


class PythonReader:
    """A consumer of the segment NAME (without the leading '/'). Trusted are segments of
    this user, root and, if given, producer_uid (the user the producer runs as)."""

    def __init__(self, name, timeout=0.0, producer_uid=None):
        name = name[1:] if name.startswith("/") else name
        if not name or "/" in name or name in (".", "..") or len(name) > 200:
            raise Error("shared-memory name %r is invalid: allowed are 1 to 200 characters "
                        "without '/'" % name)
        self.name = name
        self.producer_uid = producer_uid
        self._path = "/dev/shm/" + name  # where glibc's shm_open keeps the objects
        self.torn_reads = 0
        self.reattaches = 0
        self._reattached = False
        deadline = time.monotonic() + timeout
        while True:
            try:
                self._segment = _Segment(self._path, producer_uid)
                break
            except (FileNotFoundError, _NotReady):
                if time.monotonic() >= deadline:
                    raise Error("shared memory /%s does not exist or is still being created"
                                % name) from None
                time.sleep(0.01)
        head = self._segment.u64(HEAD_SEQUENCE)
        self._last = head - 1 if head > 0 else 0  # history before attaching is not missed

    @property
    def header(self):
        return self._segment.header

    @property
    def epoch(self):
        return self._segment.header.epoch

    def heartbeat_age(self):
        """Seconds since the producer's last heartbeat (CLOCK_MONOTONIC)."""
        stamp = struct.unpack("<q", self._segment.read(HEARTBEAT, 8))[0]
        return time.clock_gettime(time.CLOCK_MONOTONIC) - stamp * 1e-9

    def next(self, timeout=None):
        """The frame after the last one read, waiting up to `timeout` seconds (None: no
        limit). None on timeout."""
        return self._read(timeout, latest=False)

    def latest(self, timeout=None):
        """The newest frame (frames in between count as missed)."""
        return self._read(timeout, latest=True)

    def close(self):
        self._segment.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _read(self, timeout, latest):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            s = self._segment
            wake = s.u32(WAKE_FUTEX)  # before the head: a commit in between ends the wait
            head = s.u64(HEAD_SEQUENCE)
            # Wanted frames that are all being rewritten (a producer that died mid-frame
            # leaves its slot odd) are waited for like new ones: next commit or deadline.
            if head > self._last:
                frame = self._copy(head, latest, deadline)
                if frame is not None:
                    return frame
            if s.u32(STATE) != STATE_LIVE and self._reattach():
                continue
            remaining = None
            if deadline is not None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if self._reattach():
                        continue
                    return None
            self._futex_wait(s, wake, remaining)

    def _copy(self, head, latest, deadline):
        s, h = self._segment, self._segment.header
        want = head if latest else self._last + 1
        if head - want >= h.slot_count:
            want = head - h.slot_count + 1
        while want <= head:
            slot = h.slots_offset + ((want - 1) % h.slot_count) * h.slot_size
            before = s.u64(slot)
            if before & 1:
                want += 1
                continue
            fields = FRAME.unpack(s.read(slot + 8, FRAME.size))
            pixels = s.read(slot + SLOT_HEADER_SIZE, min(fields[8], h.pixel_capacity))
            if s.u64(slot) != before:
                self.torn_reads += 1
                if deadline is not None and time.monotonic() >= deadline:
                    return None
                continue
            if fields[0] != want:
                want += 1
                continue
            frame = Frame(fields, pixels, want - self._last - 1, h.epoch, self._reattached)
            self._reattached = False
            self._last = want
            return frame
        return None

    def _reattach(self):
        try:
            st = os.stat(self._path)
            if (st.st_dev, st.st_ino) == self._segment.inode:
                return False
            successor = _Segment(self._path, self.producer_uid)
        except (OSError, _NotReady, Error):
            return False
        self._segment.close()
        self._segment = successor
        self._last = 0
        self._reattached = True
        self.reattaches += 1
        return True

    @staticmethod
    def _futex_wait(segment, expected, remaining):
        number = _SYS_FUTEX.get(platform.machine())
        if number is None:  # unknown ABI: sleep briefly instead
            time.sleep(min(remaining, 0.001) if remaining is not None else 0.001)
            return
        ts = None
        if remaining is not None:
            ts = _Timespec(int(remaining), int((remaining % 1) * 1e9))
        r = _libc.syscall(ctypes.c_long(number), ctypes.c_void_p(segment.address + WAKE_FUTEX),
                          ctypes.c_int(_FUTEX_WAIT), ctypes.c_uint32(expected),
                          ctypes.byref(ts) if ts is not None else None, None, ctypes.c_int(0))
        if r == -1 and ctypes.get_errno() not in (errno.EAGAIN, errno.EINTR, errno.ETIMEDOUT):
            raise Error("futex wait: %s" % os.strerror(ctypes.get_errno()))
