"""The reader over libdivcam-shm (include/divcam/shm/consumer.h) through ctypes: the C++
consumer's atomic loads give the seqlock its acquire ordering on every CPU, ARM included."""

import ctypes
import os
import struct
import time

from .abi import ABI_VERSION, FRAME, HEADER, HEARTBEAT, Error, Frame, Header

_OK, _TIMEOUT = 0, 1
_READ = struct.Struct("<%dsQQi4x" % FRAME.size)  # divcam_shm_read
_ERROR_SIZE = 512


def load_library():
    """libdivcam-shm of this ABI: $DIVCAM_SHM_LIBRARY if set, else libdivcam-shm.so.ABI
    from the loader's path (LD_LIBRARY_PATH, the ld.so cache). None if there is none; an
    Error if the library found lays out the structs of another ABI."""
    path = os.environ.get("DIVCAM_SHM_LIBRARY") or "libdivcam-shm.so.%d" % ABI_VERSION
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        if os.environ.get("DIVCAM_SHM_LIBRARY"):
            raise Error("DIVCAM_SHM_LIBRARY=%s cannot be loaded" % path) from None
        return None
    lib.divcam_shm_library_abi_version.restype = ctypes.c_uint32
    version = lib.divcam_shm_library_abi_version()
    if version != ABI_VERSION:
        raise Error("%s reads shared-memory ABI version %d, this package version %d"
                    % (path, version, ABI_VERSION))
    lib.divcam_shm_attach_with_owner.restype = ctypes.c_void_p
    lib.divcam_shm_attach_with_owner.argtypes = [ctypes.c_char_p, ctypes.c_int64, ctypes.c_int64,
                                                 ctypes.c_char_p, ctypes.c_size_t]
    lib.divcam_shm_detach.argtypes = [ctypes.c_void_p]
    for read in (lib.divcam_shm_next_frame, lib.divcam_shm_latest_frame):
        read.restype = ctypes.c_int
        read.argtypes = [ctypes.c_void_p, ctypes.c_int64, ctypes.c_void_p,
                         ctypes.POINTER(ctypes.c_void_p)]
    lib.divcam_shm_header_of.restype = ctypes.c_void_p
    lib.divcam_shm_header_of.argtypes = [ctypes.c_void_p]
    lib.divcam_shm_error.restype = ctypes.c_char_p
    lib.divcam_shm_error.argtypes = [ctypes.c_void_p]
    return lib


def _nanoseconds(seconds):
    return -1 if seconds is None else max(0, int(seconds * 1e9))


class NativeReader:
    """The consumer of the segment NAME in libdivcam-shm; the interface of PythonReader."""

    def __init__(self, name, timeout=0.0, producer_uid=None, library=None):
        self._lib = library or load_library()
        if self._lib is None:
            raise Error("libdivcam-shm.so.%d is not installed" % ABI_VERSION)
        self.name = name[1:] if name.startswith("/") else name
        self.reattaches = 0
        error = ctypes.create_string_buffer(_ERROR_SIZE)
        self._consumer = self._lib.divcam_shm_attach_with_owner(
            name.encode(), _nanoseconds(timeout), -1 if producer_uid is None else producer_uid,
            error, _ERROR_SIZE)
        if not self._consumer:
            raise Error(error.value.decode(errors="replace"))
        self._record = ctypes.create_string_buffer(_READ.size)

    @property
    def header(self):
        return Header(*HEADER.unpack(ctypes.string_at(self._header_address(), HEADER.size)))

    @property
    def epoch(self):
        return self.header.epoch

    def heartbeat_age(self):
        """Seconds since the producer's last heartbeat (CLOCK_MONOTONIC)."""
        stamp = struct.unpack("<q", ctypes.string_at(self._header_address() + HEARTBEAT, 8))[0]
        return time.clock_gettime(time.CLOCK_MONOTONIC) - stamp * 1e-9

    def next(self, timeout=None):
        """The frame after the last one read, waiting up to `timeout` seconds (None: no
        limit). None on timeout."""
        return self._read(self._lib.divcam_shm_next_frame, timeout)

    def latest(self, timeout=None):
        """The newest frame (frames in between count as missed)."""
        return self._read(self._lib.divcam_shm_latest_frame, timeout)

    def close(self):
        if self._consumer:
            self._lib.divcam_shm_detach(self._consumer)
            self._consumer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()

    def _header_address(self):
        return self._lib.divcam_shm_header_of(self._consumer)

    def _read(self, function, timeout):
        pixels = ctypes.c_void_p()
        status = function(self._consumer, _nanoseconds(timeout), self._record, ctypes.byref(pixels))
        if status == _TIMEOUT:
            return None
        if status != _OK:
            raise Error(self._lib.divcam_shm_error(self._consumer).decode(errors="replace"))
        record, missed, epoch, reattached = _READ.unpack(self._record.raw)
        fields = FRAME.unpack(record)
        self.reattaches += bool(reattached)
        data = ctypes.string_at(pixels.value, fields[8]) if fields[8] else b""
        return Frame(fields, data, missed, epoch, bool(reattached))
