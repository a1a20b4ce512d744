"""divcamd as the e2e tests run it: the synthetic rails camera in real time with a fixed
lens, no rails, GREY frames into a shared-memory segment, stopping by itself after
`max_frames`; the output geometry that lens and policy give; the segment's removal."""
import math
import os


def config(shm_name, scene, max_frames, alpha, scale):
    return f"""[source]
uri = "{scene}"
real_time = true
max_frames = {max_frames}
[calibration]
alpha = {alpha}
[undistort]
policy = "scale:{scale}"
format = "GREY"
threads = 1
[rails]
enabled = false
[publish]
shm_name = "{shm_name}"
slots = 8
[http]
enabled = false
"""


def expected_geometry(width, height, scale):
    """The published geometry of a centered lens: half the diagonal / scale pixels per unit,
    the principal point at the image center, no focal length."""
    return {"scale": scale, "pixels_per_unit": 0.5 * math.hypot(width, height) / scale,
            "principal_x": (width - 1) / 2, "principal_y": (height - 1) / 2, "focal_c": 0.0,
            "source_width": width, "source_height": height}


def remove_segment(shm_name):
    try:
        os.unlink("/dev/shm/" + shm_name)
    except FileNotFoundError:
        pass
