"""The Python consumer on crafted segments (docs/faults.md): headers that do not describe
their object, slots that stay half-written, untrusted owners and modes. Each segment is
written byte by byte at the offsets of include/divcam/shm_abi.h. Run by ctest with
PYTHONPATH=python."""

import os
import signal
import struct
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import divcam_shm  # noqa: E402
from shm_test_support import remove, unique_name  # noqa: E402

GREY = int.from_bytes(b"GREY", "little")
HEAD_SEQUENCE = 136


def crafted(slots=2, capacity=64, **fields):
    """A header (as a dict of shm_abi.h fields) a producer of `slots` one-row GREY slots of
    `capacity` bytes would write, with `fields` changed."""
    slot_size = (256 + capacity + 4095) // 4096 * 4096
    h = dict(magic=divcam_shm.MAGIC, abi_version=2, header_size=4096, slot_header_size=256,
             slot_count=slots, slot_size=slot_size, slots_offset=4096,
             segment_size=4096 + slots * slot_size, pixel_capacity=capacity, fourcc=GREY,
             width=capacity, height=1, stride=capacity, epoch=1, producer_pid=0,
             state=divcam_shm.STATE_LIVE, created_realtime_ns=0)
    h.update(fields)
    return h


def write_segment(name, header, size=None, words=(), mode=0o600):
    """/dev/shm/NAME of `size` bytes (default: the header's segment_size) holding the
    header and the 64-bit (offset, value) `words`."""
    data = bytearray(header["segment_size"] if size is None else size)
    struct.pack_into("<QIIIIQQQQIIIIQiIq", data, 0, *(header[f] for f in divcam_shm.Header._fields))
    for offset, value in words:
        struct.pack_into("<Q", data, offset, value)
    path = "/dev/shm/" + name
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        os.write(fd, bytes(data))
        os.fchmod(fd, mode)
    finally:
        os.close(fd)
    return path


class _Spinning(Exception):
    pass


class HostileSegments(unittest.TestCase):
    def setUp(self):
        self.name = unique_name(self.id().split(".")[-1])

    def tearDown(self):
        remove(self.name)

    def stuck(self):
        """Two slots whose seqlocks stay odd under a head of 5: no frame will ever be readable."""
        h = crafted()
        write_segment(self.name, h, words=[(HEAD_SEQUENCE, 5), (4096, 9), (4096 + h["slot_size"], 11)])

    def test_a_stuck_segment_ends_every_read_at_its_deadline(self):
        self.stuck()

        def spinning(*_):
            raise _Spinning()

        # Before, the reader retried at 100% CPU forever: the alarm bounds that.
        previous = signal.signal(signal.SIGALRM, spinning)
        signal.alarm(10)
        try:
            with divcam_shm.PythonReader(self.name) as r:
                for timeout in (0.0, 0.1):
                    for read in (r.next, r.latest):
                        wall, cpu = time.monotonic(), time.process_time()
                        self.assertIsNone(read(timeout=timeout))
                        waited = time.monotonic() - wall
                        used = time.process_time() - cpu
                        self.assertGreaterEqual(waited, timeout)
                        self.assertLess(waited, timeout + 1.0)
                        self.assertLess(used, waited / 2 + 0.02, "it spun instead of sleeping")
        except _Spinning:
            self.fail("a read went on past its deadline")
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)

    def test_the_command_line_reader_ends_on_a_stuck_segment(self):
        self.stuck()
        run = subprocess.run([sys.executable, "-m", "divcam_shm", self.name, "--timeout", "1"],
                             capture_output=True, text=True, timeout=10)
        self.assertEqual(run.returncode, 1)
        self.assertIn("no frame from /%s within 1 s" % self.name, run.stderr)

    def test_headers_that_do_not_describe_their_object_are_refused(self):
        size = crafted()["segment_size"]
        cases = [  # the file has the header's segment_size, or `size`
            ("older ABI", crafted(abi_version=1), None,
             "its producer writes ABI version 1, this reader reads version 2 (update the "
             "producer, divcamd)"),
            ("newer ABI", crafted(abi_version=3), None,
             "its producer writes ABI version 3, this reader reads version 2 (update the "
             "consumer, divcam_shm)"),
            ("one slot", crafted(slots=1), None, "it has 1 slots, allowed 2 to 1024"),
            ("many slots", crafted(slot_count=2000), size, "it has 2000 slots, allowed 2 to 1024"),
            ("wrapping", crafted(pixel_capacity=2**64 - 255), size,
             "is inconsistent with the object's"),
            ("offset", crafted(slots_offset=0, segment_size=8192), size, "is inconsistent"),
            ("beyond", crafted(slots=4), size, "is inconsistent with the object's 12288 bytes"),
            ("frame size", crafted(width=100, height=100, stride=100), size,
             "its 100x100 frames do not fit into its pixel capacity of 64 bytes"),
            ("stride", crafted(stride=10), size, "its stride 10 is less than a row of 64 pixels"),
        ]
        for what, header, file_size, message in cases:
            with self.subTest(what):
                remove(self.name)
                write_segment(self.name, header, size=file_size)
                with self.assertRaises(divcam_shm.Error) as raised:
                    divcam_shm.PythonReader(self.name)
                self.assertIn(message, str(raised.exception))

    def test_a_segment_others_may_write_is_refused(self):
        write_segment(self.name, crafted(), mode=0o660)
        with self.assertRaises(divcam_shm.Error) as raised:
            divcam_shm.PythonReader(self.name, producer_uid=os.geteuid())
        self.assertIn("is not trusted: others than its owner may write it (mode 0660)",
                      str(raised.exception))
        os.chmod("/dev/shm/" + self.name, 0o640)
        divcam_shm.PythonReader(self.name).close()

    @unittest.skipUnless(os.geteuid() == 0, "needs root to give a segment to another uid")
    def test_only_this_user_root_or_the_producer_uid_is_trusted(self):
        path = write_segment(self.name, crafted())
        os.chown(path, 12345, -1)
        with self.assertRaises(divcam_shm.Error) as raised:
            divcam_shm.PythonReader(self.name)
        self.assertIn("is not trusted: it is owned by uid 12345, not by this user (uid 0), root "
                      "or a configured producer uid", str(raised.exception))
        with divcam_shm.PythonReader(self.name, producer_uid=12345) as r:
            self.assertEqual(r.header.slot_count, 2)
        run = subprocess.run([sys.executable, "-m", "divcam_shm", self.name, "--timeout", "0.1",
                              "--producer-uid", "12345"], capture_output=True, text=True, timeout=10)
        self.assertIn("no frame from", run.stderr)  # attached, then timed out


if __name__ == "__main__":
    unittest.main()
