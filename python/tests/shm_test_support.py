"""Shared by the Python shared-memory tests: the C++ pattern producer (tests/shm/helper)
and the pattern of tests/shm/pattern.h."""

import os
import struct
import subprocess

K = 0x9E3779B97F4A7C15
MASK = (1 << 64) - 1


def pattern_errors(pixels, sequence):
    words = struct.unpack("<%dQ" % (len(pixels) // 8), pixels[:len(pixels) // 8 * 8])
    return sum(1 for i, w in enumerate(words) if w != (sequence * K + i) & MASK)


def pattern_alpha(sequence):
    return -0.25 + sequence / 1048576.0


def pattern_measurement(sequence):
    rails = [tuple(float(sequence) + 0.25 * r + 0.0625 * k for k in range(3)) for r in range(4)]
    return (1.5 + sequence / 1024.0, (sequence % 100) / 4096.0, 1, sequence % 5, rails)


def pattern_geometry(sequence):
    return (1.0 + sequence / 512.0, 700.0 + sequence, 319.5 + sequence / 8.0,
            239.5 - sequence / 8.0, 1.25 + sequence / 256.0, sequence / 4.0, -sequence / 4.0,
            640 + sequence % 7, 480 + sequence % 11)


_counter = [0]


def unique_name(what):
    _counter[0] += 1
    return "divcam-test-%d-py-%s-%d" % (os.getpid(), what, _counter[0])


class PatternProducer:
    """shm_test_producer NAME FRAMES PERIOD_US WIDTH HEIGHT SLOTS FORMAT in a process."""

    def __init__(self, name, frames, period_us, width, height, slots, fmt="GREY"):
        self.name = name
        self.process = subprocess.Popen(
            [os.environ["SHM_TEST_PRODUCER"], name, str(frames), str(period_us), str(width),
             str(height), str(slots), fmt],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        ready = self.process.stdout.readline().split()
        assert ready and ready[0] == "ready", ready
        self.epoch = int(ready[1])

    def publish(self):
        """Publishes all frames and waits until they are out."""
        self.process.stdin.write("go\n")
        self.process.stdin.flush()
        assert self.process.stdout.readline().strip() == "done"

    def start(self):
        self.process.stdin.write("go\n")
        self.process.stdin.flush()

    def finish(self):
        """Lets the producer exit (the segment stays, marked CLOSED)."""
        if self.process.poll() is None:
            self.process.stdin.write("exit\n")
            self.process.stdin.flush()
            self.process.stdin.close()
        self.process.wait(timeout=20)
        self.process.stdout.close()


def remove(name):
    try:
        os.unlink("/dev/shm/" + name)
    except FileNotFoundError:
        pass
