"""The Python consumer's header validation under random headers (the Python side of
fuzz/fuzz_shm_header.cpp): valid headers with one to three fields, the head sequence and the
slots' seqlocks set to values chosen from each field's type boundaries and at random, in
objects of the header's size or another. Whatever the bytes, attaching either fails with
divcam_shm.Error or gives a layout that lies inside the object, and a read ends by its
deadline with a frame inside its slot or with None. A fixed seed makes every run the same
cases; the alarm bounds the whole run. Run by ctest with PYTHONPATH=python."""

import os
import random
import signal
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import divcam_shm  # noqa: E402
from shm_test_support import remove, unique_name  # noqa: E402
from test_shm_hostile import HEAD_SEQUENCE, crafted, write_segment  # noqa: E402

FORMAT = "QIIIIQQQQIIIIQiIq"  # of divcam_shm.Header's fields, as write_segment packs them
CASES = 2000


def interesting(kind, rng):
    """A value of the struct type `kind`: a boundary, a small number or a random one."""
    bits = {"I": 32, "Q": 64, "i": 32, "q": 64}[kind]
    signed = kind in "iq"
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    choices = [low, high, 0, 1, 2, 255, 256, 4095, 4096, 4097, 65535, 65536, high // 2, high - 254]
    value = rng.choice(choices) if rng.random() < 0.7 else rng.randint(low, high)
    return max(low, min(high, value))


class _Overrun(Exception):
    pass


class RandomHeaders(unittest.TestCase):
    def setUp(self):
        self.name = unique_name("fuzz")

    def tearDown(self):
        remove(self.name)

    def test_random_headers_are_refused_or_describe_their_object(self):
        def overrun(*_):
            raise _Overrun()

        rng = random.Random(20261218)
        fields = divcam_shm.Header._fields
        previous = signal.signal(signal.SIGALRM, overrun)
        signal.alarm(60)
        accepted = 0
        try:
            for case in range(CASES):
                header = crafted(slots=rng.randint(2, 4), capacity=rng.choice([16, 64, 640]))
                for _ in range(rng.randint(1, 3)):
                    k = rng.randrange(len(fields))
                    header[fields[k]] = interesting(FORMAT[k], rng)
                if header["segment_size"] > 1 << 20 or header["segment_size"] < 4096:
                    size = rng.choice([4096, 8192, 3 * 4096 + 640])
                else:
                    size = header["segment_size"] if rng.random() < 0.7 else rng.choice([4096, 8192, 20480])
                slot = 4096 + (header["slot_size"] if header["slot_size"] < size else 0)
                words = [(HEAD_SEQUENCE, interesting("Q", rng))]
                if slot + 8 <= size:
                    words.append((slot, interesting("Q", rng)))
                remove(self.name)
                write_segment(self.name, header, size=size, words=words)
                try:
                    reader = divcam_shm.PythonReader(self.name)
                except divcam_shm.Error as e:
                    self.assertTrue(str(e), "case %d: an empty message" % case)
                    continue
                accepted += 1
                with reader:
                    h = reader.header
                    self.assertGreaterEqual(h.slot_count, 2, "case %d" % case)
                    self.assertLessEqual(h.slots_offset + h.slot_count * h.slot_size, size, "case %d" % case)
                    self.assertLessEqual(h.slot_header_size + h.pixel_capacity, h.slot_size, "case %d" % case)
                    frame = reader.latest(timeout=0.0)
                    if frame is not None:
                        self.assertLessEqual(len(frame.pixels), h.pixel_capacity, "case %d" % case)
        except _Overrun:
            self.fail("the cases did not end within 60 s: a read went on past its deadline")
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
        self.assertGreater(accepted, 0, "no case was accepted: the mutations never leave a valid header")


if __name__ == "__main__":
    unittest.main()
