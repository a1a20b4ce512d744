"""Frame.image() of the Python consumer: numpy arrays in the layout of each pixel format.
Fails where numpy is not installed (Debian: python3-numpy, from scripts/install-deps)."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

try:
    import numpy as np
except ImportError:
    print("numpy is not installed: run scripts/install-deps (Debian package python3-numpy)")
    sys.exit(1)

import divcam_shm  # noqa: E402
from shm_test_support import PatternProducer, remove, unique_name  # noqa: E402


class NumpyImage(unittest.TestCase):
    def frame_of(self, fmt, width, height):
        name = unique_name("numpy-" + fmt)
        p = PatternProducer(name, 1, 0, width, height, 2, fmt)
        try:
            with divcam_shm.PythonReader(name) as r:
                p.publish()
                return r.next(timeout=5.0)
        finally:
            p.finish()
            remove(name)

    def test_grey_is_height_by_width(self):
        f = self.frame_of("GREY", 24, 5)
        image = f.image()
        self.assertEqual(image.shape, (5, 24))
        self.assertEqual(image.dtype, np.uint8)
        self.assertEqual(image.tobytes(), f.pixels)

    def test_bgr24_is_height_by_width_by_three(self):
        f = self.frame_of("BGR24", 8, 4)
        image = f.image()
        self.assertEqual(image.shape, (4, 8, 3))
        self.assertEqual(image.tobytes(), f.pixels)
        self.assertEqual(image[1, 2, 0], f.pixels[1 * 24 + 2 * 3])

    def test_nv12_has_one_and_a_half_planes_of_rows(self):
        f = self.frame_of("NV12", 16, 4)
        self.assertEqual(f.image().shape, (6, 16))


if __name__ == "__main__":
    unittest.main()
