"""The Python consumer (python/divcam_shm) on segments of the C++ producer: its pure-Python
reader, and its reader over libdivcam-shm (ctypes) when DIVCAM_SHM_LIBRARY names the
library. Run by ctest with PYTHONPATH=python and SHM_TEST_PRODUCER set."""

import json
import os
import signal
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import divcam_shm  # noqa: E402
from shm_test_support import (PatternProducer, pattern_alpha, pattern_errors,  # noqa: E402
                              pattern_geometry, pattern_measurement, remove, unique_name)


class PythonConsumer(unittest.TestCase):
    Reader = divcam_shm.PythonReader
    backend = "python"  # what divcam_shm.Reader is in the command line test

    def setUp(self):
        self.name = unique_name(self.id().split(".")[-1])
        self.producers = []

    def tearDown(self):
        for p in self.producers:
            if p.process.poll() is None:
                p.process.kill()
                p.process.wait()
        remove(self.name)

    def producer(self, *args, **kwargs):
        p = PatternProducer(self.name, *args, **kwargs)
        self.producers.append(p)
        return p

    def test_header_fields_match_the_abi(self):
        p = self.producer(0, 0, 24, 6, 5)
        with self.Reader(self.name) as r:
            h = r.header
            self.assertEqual(h.magic, divcam_shm.MAGIC)
            self.assertEqual(h.abi_version, 2)
            self.assertEqual((h.width, h.height, h.stride, h.slot_count), (24, 6, 24, 5))
            self.assertEqual(h.pixel_capacity, 24 * 6)
            self.assertEqual(h.fourcc, int.from_bytes(b"GREY", "little"))
            self.assertEqual(h.epoch, p.epoch)
            self.assertEqual(h.producer_pid, p.process.pid)
            self.assertEqual(h.state, divcam_shm.STATE_LIVE)
            self.assertEqual(h.segment_size, os.stat("/dev/shm/" + self.name).st_size)
        p.publish()
        p.finish()

    def test_every_frame_in_order_with_its_pixels_and_measurement(self):
        p = self.producer(40, 2000, 64, 8, 64)
        with self.Reader(self.name) as r:
            p.start()
            for sequence in range(1, 41):
                f = r.next(timeout=10.0)
                self.assertIsNotNone(f, "frame %d" % sequence)
                self.assertEqual(f.sequence, sequence)
                self.assertEqual(f.missed, 0)
                self.assertEqual(f.epoch, p.epoch)
                self.assertEqual(f.format, "GREY")
                self.assertEqual(len(f.pixels), 64 * 8)
                self.assertEqual(pattern_errors(f.pixels, sequence), 0)
                self.assertEqual(tuple(f.measurement), pattern_measurement(sequence))
                self.assertEqual(tuple(f.geometry), pattern_geometry(sequence))
                self.assertEqual(f.alpha, pattern_alpha(sequence))
                self.assertEqual(f.source_sequence, sequence + 1000)
            self.assertEqual(p.process.stdout.readline().strip(), "done")
            self.assertIsNone(r.next(timeout=0.05))
        p.finish()

    def test_missed_frames_are_counted_exactly(self):
        p = self.producer(20, 0, 32, 4, 4)
        with self.Reader(self.name) as r:
            p.publish()  # 1..20 while nobody reads: the ring keeps 17..20
            f = r.next(timeout=5.0)
            self.assertEqual((f.sequence, f.missed), (17, 16))
            for sequence in (18, 19, 20):
                f = r.next(timeout=5.0)
                self.assertEqual((f.sequence, f.missed), (sequence, 0))
                self.assertEqual(pattern_errors(f.pixels, sequence), 0)
            self.assertIsNone(r.next(timeout=0.0))
        p.finish()

    def test_latest_skips_to_the_newest(self):
        p = self.producer(9, 0, 32, 4, 16)
        with self.Reader(self.name) as r:
            p.publish()
            f = r.latest(timeout=5.0)
            self.assertEqual((f.sequence, f.missed), (9, 8))
        p.finish()

    def test_a_producer_restart_is_noticed_and_reattached(self):
        first = self.producer(3, 0, 32, 4, 8)
        with self.Reader(self.name) as r:
            first.publish()
            first.finish()  # exits: CLOSED, the segment stays
            second = self.producer(2, 0, 48, 4, 8)
            self.assertNotEqual(second.epoch, first.epoch)
            second.publish()
            seen = []
            while True:
                f = r.next(timeout=0.2)
                if f is None:
                    break
                self.assertEqual(pattern_errors(f.pixels, f.sequence), 0)
                seen.append((f.epoch, f.sequence, f.missed, f.reattached, f.width))
            self.assertEqual(seen, [(first.epoch, 1, 0, False, 32), (first.epoch, 2, 0, False, 32),
                                    (first.epoch, 3, 0, False, 32),
                                    (second.epoch, 1, 0, True, 48),
                                    (second.epoch, 2, 0, False, 48)])
            self.assertEqual(r.reattaches, 1)
            second.finish()

    def test_the_mapping_is_read_only(self):  # of the pure-Python reader
        p = self.producer(1, 0, 32, 4, 2)
        code = ("import ctypes, divcam_shm, sys; r = divcam_shm.PythonReader(sys.argv[1]); "
                "ctypes.memset(r._segment.address, 0, 1)")
        child = subprocess.run([sys.executable, "-c", code, self.name], capture_output=True)
        self.assertEqual(child.returncode, -signal.SIGSEGV, child.stderr)
        with self.Reader(self.name) as r:
            self.assertEqual(r.header.magic, divcam_shm.MAGIC)
        p.publish()
        p.finish()

    def test_errors_name_the_problem(self):
        with self.assertRaisesRegex(divcam_shm.Error, "does not exist"):
            self.Reader(self.name)
        with self.assertRaisesRegex(divcam_shm.Error, "invalid"):
            self.Reader("a/b")
        with open("/dev/shm/" + self.name, "wb") as f:
            f.write(b"x" * 8192)
        with self.assertRaisesRegex(divcam_shm.Error, "not a divcam segment"):
            self.Reader(self.name)

    def test_command_line_prints_one_json_object_per_frame(self):
        p = self.producer(300, 20000, 32, 4, 64)  # 6 s of frames: ample for the start-up
        env = dict(os.environ, DIVCAM_SHM_BACKEND=self.backend)
        cli = subprocess.Popen([sys.executable, "-m", "divcam_shm", self.name, "--frames", "3",
                                "--json", "--timeout", "10"], stdout=subprocess.PIPE, text=True,
                               env=env)
        # The reader attaches within the first frames; it prints three consecutive ones.
        p.start()
        out, _ = cli.communicate(timeout=30)
        self.assertEqual(cli.returncode, 0)
        records = [json.loads(line) for line in out.splitlines()]
        self.assertEqual(len(records), 3)
        first = records[0]["sequence"]
        self.assertEqual([r["sequence"] for r in records], [first, first + 1, first + 2])
        self.assertEqual([r["missed"] for r in records], [0, 0, 0])
        for r in records:
            self.assertEqual(r["distance_m"], pattern_measurement(r["sequence"])[0])
            self.assertEqual(r["format"], "GREY")
            self.assertGreaterEqual(r["latency_ms"], 0.0)
        p.process.kill()
        p.process.wait()


@unittest.skipUnless(os.environ.get("DIVCAM_SHM_LIBRARY"), "DIVCAM_SHM_LIBRARY names no library")
class NativeConsumer(PythonConsumer):
    """The same reads through libdivcam-shm; the C++ consumer's own tests look at its mapping."""
    Reader = divcam_shm.NativeReader
    backend = "native"
    test_the_mapping_is_read_only = None


if __name__ == "__main__":
    unittest.main()
