#!/usr/bin/env bash
# cli_test.sh CASE DIVCAM DIVCAMD SOURCE_DIR: one check of the command-line contract.
set -euo pipefail
case_name=$1 divcam=$2 divcamd=$3 src=$4
out=$(mktemp) err=$(mktemp)
trap 'rm -f "$out" "$err"' EXIT
fail() { echo "FAIL: $*" >&2; echo "--- stdout"; cat "$out"; echo "--- stderr"; cat "$err"; exit 1; }

case $case_name in
  help_lists_commands)
    "$divcam" --help >"$out" 2>"$err" || fail "--help exited non-zero"
    for c in point; do grep -q "^  $c " "$out" || fail "--help does not list '$c'"; done
    ;;
  every_command_has_help)
    commands=$("$divcam" --help | awk '/^Subcommands:/{s=1;next} s && /^  [a-z]/{print $1}')
    [ -n "$commands" ] || fail "no commands listed"
    for c in $commands; do
      "$divcam" "$c" --help >"$out" 2>"$err" || fail "$c --help exited non-zero"
      grep -q "Usage:" "$out" || fail "$c --help printed no usage"
    done
    ;;
  version)
    "$divcam" --version >"$out" 2>"$err" || fail "--version"
    grep -qE '^divcam [0-9]+\.[0-9]+\.[0-9]+$' "$out" || fail "version format"
    "$divcamd" --version >"$out" 2>"$err" || fail "divcamd --version"
    grep -qE '^divcamd [0-9]+\.[0-9]+\.[0-9]+$' "$out" || fail "divcamd version format"
    ;;
  measure_norway_video)
    # The real cab video (../shared/data/real/README.md): alpha and the camera's roll learnt
    # from frames spread over it, then every frame measured; skipped (77) without the data.
    video=${DIVCAM_REAL_DATA_DIR:-$src/../shared/data/real}/cab_video_norway/double_track_station.mp4
    [ -f "$video" ] || { echo "SKIP: $video is not there"; exit 77; }
    dir=$(mktemp -d)
    "$divcam" measure "$video" --estimate-alpha --json --json-points 0 --overlay "$dir/o.mp4" >"$dir/m.jsonl" 2>"$err" \
      || fail "measure the video"
    [ -s "$dir/o.mp4" ] || fail "no overlay video"
    python3 - "$dir/m.jsonl" >"$out" <<'PY' || fail "the video's figures"
import json, statistics, sys
rows = [json.loads(line) for line in open(sys.argv[1])]
ok = [r for r in rows if r["ok"]]
print(len(rows), "frames,", len(ok), "with a distance")
assert len(rows) == 924, "every frame once"
# The target is half of the frames (462, docs/accuracy.md); this guards the level the meter
# reaches (500) while it refuses every pair whose two tracks differ in width by more than
# 6 %, and every pair whose spacing changes across the view by much more than its noise.
assert len(ok) >= 485, "a distance in at least 485 frames"
# Frames 220-262 pass a wall on the left whose foot lies about a gauge beyond the left
# track's outer rail, whose inner rail is hard to see: a "track" of that rail and the wall
# shows no sleepers and must never be measured (it gives 5.0-5.9 m, the left track's two
# rails 4.2 m).
def side(r):
    pair = r["pairs"][r["measured_pair"]]
    return "left" if pair["right_track"] == r["reference_track"] else "right"
walled = [r["frame"] for r in ok if 220 <= r["frame"] <= 262 and side(r) == "left" and r["track_distance_m"] > 4.8]
assert not walled, f"frames {walled} measure the wall's foot as a rail"
# Frames 0-149 pass a platform on the right: the dark foot of its wall and a dark line in
# the ballast before it lie about a gauge apart, concurrent with the rails, and repeat at
# the wall's panels, not at the camera track's sleepers; the only track beside the camera's
# there is on the left, from frame 110.
platform = [r["frame"] for r in ok if r["frame"] < 150 and side(r) == "right"]
assert not platform, f"frames {platform} measure the platform wall's foot as a track"
# Truth-free: both tracks of a measured pair are one gauge wide, so on an image row that
# crosses all four rails their spacings agree (the camera's roll is a tenth of a degree).
def x_at(points, row):
    near = sorted(points, key=lambda p: abs(p[1] - row))[:6]
    if abs(near[0][1] - row) > 15:
        return None
    my = sum(p[1] for p in near) / len(near)
    mx = sum(p[0] for p in near) / len(near)
    v = sum((p[1] - my) ** 2 for p in near)
    return mx + (sum((p[1] - my) * (p[0] - mx) for p in near) / v if v else 0.0) * (row - my)
unequal = 0
for r in ok:
    points = [rail["points"] for rail in r["rails"]]
    row = min(max(p[1] for p in rail) for rail in points) - 5
    x = [x_at(rail, row) for rail in points]
    if None not in x and not 0.85 < (x[1] - x[0]) / (x[3] - x[2]) < 1 / 0.85:
        unequal += 1
print(unequal, "measured frames whose gauges differ by more than 15 % on one row")
assert unequal <= 0.03 * len(ok), "the four rails are two tracks of one gauge"
# Frames 500-599: the ego track and its right neighbour run parallel through a long gentle
# curve to the left, measured on their straight near parts; frames 270-359 run straight.
parallel = [r["track_distance_m"] for r in ok if 500 <= r["frame"] < 600]
assert len(parallel) >= 90, f"{len(parallel)} of the 100 parallel frames measure"
q = statistics.quantiles(parallel, n=10)
print("frames 500-599: p10 %.3f p90 %.3f" % (q[0], q[8]))
assert q[8] - q[0] <= 0.15, "steady along the parallel section"
ahead = sum(r["curve_ahead"] for r in ok if 500 <= r["frame"] < 600)
straight = [r["curve_ahead"] for r in ok if 270 <= r["frame"] < 360]
print(ahead, "of frames 500-599 and", sum(straight), "of the", len(straight), "measured frames 270-359 measure a curve ahead")
assert ahead >= 90 and len(straight) >= 80 and not any(straight), "the curve ahead is told from the straight track"
for r in ok:
    pair = r["pairs"][r["measured_pair"]]
    assert pair["ok"] and abs(pair["track_distance_m"] - r["track_distance_m"]) < 1e-12, "the measured pair is reported"
# Frames 852-923: one track, curving ahead; frames 770-820: one track, straight. Neither has
# a neighbour to measure; the first say why.
def curved(first, last):
    return sum("curved" in r["flags"] for r in rows if first <= r["frame"] <= last)
print(curved(852, 923), "of frames 852-923 and", curved(770, 820), "of frames 770-820 say curved")
assert curved(852, 923) >= 60, "a curve ahead says curved"
assert curved(770, 820) == 0, "a straight track does not"
PY
    rm -rf "$dir"
    ;;
  measure_norway_excerpt)
    # The first 120 frames of the same video: the whole path (learning, tracking, overlay
    # video) on real footage, short enough for the sanitizer run, which leaves out the
    # whole video (label "long"). These frames are the opening curve, which holds no
    # straight section to learn the lens from: the path is checked here, the distances by
    # the whole video's case.
    video=${DIVCAM_REAL_DATA_DIR:-$src/../shared/data/real}/cab_video_norway/double_track_station.mp4
    [ -f "$video" ] || { echo "SKIP: $video is not there"; exit 77; }
    dir=$(mktemp -d)
    "$divcam" measure "$video" --estimate-alpha --json --max-frames 120 --overlay "$dir/o.mp4" \
      >"$dir/m.jsonl" 2>"$err" || fail "measure the excerpt"
    [ -s "$dir/o.mp4" ] || fail "no overlay video"
    python3 - "$dir/m.jsonl" >"$out" <<'PY' || fail "the excerpt's rows"
import json, sys
rows = [json.loads(line) for line in open(sys.argv[1])]
assert [r["frame"] for r in rows] == list(range(120)), "every frame of the excerpt once, in order"
assert all(isinstance(r["ok"], bool) and "flags" in r for r in rows), "each row says whether and why not"
PY
    rm -rf "$dir"
    ;;
  live_view_over_http)
    # divcamd on a looped image, HTTP on a free port: what curl gets from /healthz, / and
    # /stream (multipart JPEG frames, scaled to stream_width).
    dir=$(mktemp -d)
    "$divcam" synth board --alpha -0.2 --size 640x360 -o "$dir/b.png" >"$out" 2>"$err" || fail "synth board"
    port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    cat >"$dir/live.toml" <<EOF
[source]
uri = "$dir/b.png"
loop = true
[calibration]
alpha = -0.2
[rails]
enabled = false
[publish]
shm_name = "divcam-cli-live-$$"
[http]
port = $port
stream_fps = 10
stream_width = 320
EOF
    "$divcamd" --config "$dir/live.toml" >"$dir/d.out" 2>"$err" &
    pid=$!
    trap 'kill "$pid" 2>/dev/null || true; rm -f "$out" "$err"' EXIT
    for _ in $(seq 100); do curl -sf -o "$dir/health" "127.0.0.1:$port/healthz" && break; sleep 0.1; done
    [ "$(cat "$dir/health" 2>/dev/null)" = ok ] || fail "/healthz never said ok"
    curl -sf "127.0.0.1:$port/" -o "$dir/page.html" || fail "GET /"
    grep -q '<img id="stream" src="/stream"' "$dir/page.html" || fail "the page does not show the stream"
    curl -s --max-time 2 -D "$dir/head" "127.0.0.1:$port/stream" -o "$dir/stream" || [ $? -eq 28 ] || fail "GET /stream"
    kill -TERM "$pid"
    wait "$pid" || fail "divcamd exited $? on SIGTERM"
    python3 - "$dir/head" "$dir/stream" >"$out" <<'PY' || fail "the stream"
import re, struct, sys
head = open(sys.argv[1], "rb").read().decode()
boundary = re.search(r"Content-Type: multipart/x-mixed-replace; boundary=(\S+)", head).group(1)
body = open(sys.argv[2], "rb").read()
parts = []
for chunk in body.split(b"--" + boundary.encode() + b"\r\n")[1:]:
    headers, _, rest = chunk.partition(b"\r\n\r\n")
    size = int(re.search(rb"Content-Length: (\d+)", headers).group(1))
    assert b"Content-Type: image/jpeg" in headers
    if len(rest) >= size:
        parts.append(rest[:size])
assert len(parts) >= 5, f"{len(parts)} frames in 2 s at 10 a second"
def size_of(jpeg):  # from the frame header (SOF0..SOF2)
    at = 2
    while at < len(jpeg):
        marker, length = jpeg[at + 1], struct.unpack(">H", jpeg[at + 2:at + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            height, width = struct.unpack(">HH", jpeg[at + 5:at + 9])
            return width, height
        at += 2 + length
for jpeg in parts:
    assert jpeg[:2] == b"\xff\xd8" and jpeg[-2:] == b"\xff\xd9", "a whole JPEG"
    assert size_of(jpeg) == (320, 180), size_of(jpeg)
print(len(parts), "frames of 320x180")
PY
    rm -rf "$dir"
    ;;
  refused_calibration_still_reports)
    # A board too small and central to constrain alpha: refused, non-zero, the reason on
    # stderr, and the report picture written to show what was found.
    dir=$(mktemp -d)
    "$divcam" synth board --board tags:2x2:0.08:0.3 --size 640x360 --coverage 0.2 --alpha 0 --noise 2 \
      -o "$dir/small.png" >"$out" 2>"$err" || fail "synth board"
    if "$divcam" calibrate "$dir/small.png" --board tags:2x2:0.08:0.3 --max-sigma 0.002 --report "$dir/r.png" \
      >"$out" 2>"$err"; then fail "a too-straight board was calibrated"; fi
    grep -q "too straight to constrain alpha" "$err" || fail "the refusal does not say why"
    python3 -c "import sys; sys.exit(0 if open('$dir/r.png','rb').read(8) == b'\\x89PNG\\r\\n\\x1a\\n' else 1)" \
      || fail "no report picture for the refused calibration"
    rm -rf "$dir"
    ;;
  bad_usage_fails)
    # A usage error exits 2, as the README says, for divcam and divcamd.
    status=0; "$divcam" no-such-command >"$out" 2>"$err" || status=$?
    [ "$status" -eq 2 ] || fail "an unknown command exited $status, not 2"
    [ -s "$err" ] || fail "no message on stderr for an unknown command"
    status=0; "$divcam" measure --no-such-option x.png >"$out" 2>"$err" || status=$?
    [ "$status" -eq 2 ] || fail "an unknown option exited $status, not 2"
    status=0; "$divcamd" --no-such-option >"$out" 2>"$err" || status=$?
    [ "$status" -eq 2 ] || fail "divcamd's unknown option exited $status, not 2"
    # The meter's option errors name this command's flags, not divcamd's [rails] keys.
    if "$divcam" measure x.png --alpha 0 --track-width 0.5 >"$out" 2>"$err"; then fail "--track-width without --roll succeeded"; fi
    grep -q -- "--track-width holds only with the roll it was learnt at: set --roll too" "$err" ||
      fail "the --track-width message names no flags: $(cat "$err")"
    if "$divcam" point --alpha -0.2 --size 12x 1 2 >"$out" 2>"$err"; then fail "a bad --size succeeded"; fi
    grep -q "size must be WxH" "$err" || fail "the bad --size message does not say what is allowed"
    [ ! -s "$out" ] || fail "errors must not go to stdout"
    ;;
  record_limits_and_sigterm)
    # A limit given must be one (0, negative and non-finite would record forever), and
    # SIGTERM ends a recording as SIGINT does: the file is complete, summary and footer.
    dir=$(mktemp -d)
    for bad in "--frames 0" "--seconds -1" "--seconds nan" "--seconds inf" "--seconds 0"; do
      # shellcheck disable=SC2086
      if timeout 10 "$divcam" record synth:rails -o "$dir/bad.mcap" $bad >"$out" 2>"$err"; then fail "record $bad succeeded"; fi
      grep -qE -- "--(frames|seconds): must be (a whole number of at least 1|a finite number above 0)" "$err" || fail "record $bad: the message does not say what is allowed"
      [ ! -e "$dir/bad.mcap" ] || fail "record $bad created a file"
    done
    "$divcam" record synth:rails -o "$dir/r.mcap" --json >"$out" 2>"$err" &
    pid=$!
    # Frames are on disk when the first 1 MiB chunk is.
    recorded() { [ "$(stat -c %s "$dir/r.mcap" 2>/dev/null || echo 0)" -gt 1048576 ]; }
    for _ in $(seq 200); do recorded && break; sleep 0.05; done
    recorded || { kill -KILL "$pid"; fail "no frame recorded within 10 s"; }
    kill -TERM "$pid"
    wait "$pid" || fail "record exited non-zero after SIGTERM"
    grep -q '"interrupted":true' "$out" || fail "record did not report the interruption"
    # stderr is a file: the summary line alone, no progress rewritten in place.
    grep -qE '^record: [1-9][0-9]* frames' "$err" || fail "no summary line on stderr"
    if grep -q $'\r' "$err"; then fail "progress lines (\\r) in a file"; fi
    # On a terminal the progress line is rewritten in place.
    script -qec "'$divcam' synth rails --frames 3 --size 320x180 -o '$dir/s_%02d.png'" /dev/null >"$out" 2>&1 || fail "synth under a terminal"
    grep -q $'\r''synth: frame' "$out" || fail "no progress on a terminal: $(cat -v "$out")"
    "$divcam" info "$dir/r.mcap" --json >"$out" 2>"$err" || fail "info of the SIGTERMed recording"
    python3 - "$out" "$dir/r.mcap" <<'PY' || fail "the SIGTERMed recording is not complete"
import json, sys
info = json.loads(open(sys.argv[1]).read())
assert info["indexed"], "read from its summary"
assert info["problems"] == [], info["problems"]
assert info["frames"] >= 1, info
data = open(sys.argv[2], "rb").read()
assert data.endswith(b"\x89MCAP0\r\n"), "the footer's magic ends the file"
PY
    rm -rf "$dir"
    ;;
  measure_refuses_huge_and_truncated_images)
    # A 57-byte PNG declaring 20000x20000 is refused before decoding, naming the size and
    # the limit; a truncated JPEG is an error, not a silent half-grey measurement.
    dir=$(mktemp -d)
    python3 - "$dir/huge.png" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
ihdr = struct.pack(">IIBBBBB", 20000, 20000, 8, 0, 0, 0, 0)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
PY
    if "$divcam" measure "$dir/huge.png" --alpha -0.2 >"$out" 2>"$err"; then fail "measure of a 20000x20000 PNG header succeeded"; fi
    grep -q "declares 20000x20000 = 400000000 pixels, more than the limit of" "$err" || fail "the message names no size and limit"
    "$divcam" synth rails --alpha -0.2 --size 320x240 -o "$dir/r.jpg" >/dev/null 2>"$err" || fail "synth rails"
    size=$(stat -c %s "$dir/r.jpg")
    head -c $((size / 2)) "$dir/r.jpg" >"$dir/cut.jpg"
    if "$divcam" measure "$dir/cut.jpg" --alpha -0.2 >"$out" 2>"$err"; then fail "a truncated JPEG was measured"; fi
    grep -q "cut.jpg: the JPEG of $((size / 2)) bytes does not end with EOI (FF D9): truncated" "$err" || fail "the truncation is not named"
    rm -rf "$dir"
    ;;
  point_maps_through_the_model)
    # Eq. 1 + 3: the pixel at the sensor center stays; a corner moves outwards for alpha < 0.
    "$divcam" point --alpha -0.25 --size 1280x720 --json 639.5 359.5 0 0 >"$out" 2>"$err" || fail "point"
    [ "$(wc -l <"$out")" -eq 2 ] || fail "one JSON line per point expected"
    python3 - "$out" <<'PY' || fail "point results"
import json, sys
a, b = [json.loads(l) for l in open(sys.argv[1])]
assert abs(a["u_out"] - 639.5) < 1e-9 and abs(a["v_out"] - 359.5) < 1e-9, a
# x = (2u + 1 - W)/D at u = 0; xi = x / (1 + alpha |x|^2); back to pixels.
D = (1280**2 + 720**2) ** 0.5
x, y = (1 - 1280) / D, (1 - 720) / D
f = 1 / (1 - 0.25 * (x * x + y * y))
assert abs(b["u_out"] - (x * f * D + 1280 - 1) / 2) < 1e-9, b
assert abs(b["v_out"] - (y * f * D + 720 - 1) / 2) < 1e-9, b
PY
    ;;
  daemon_check_config)
    # The examples name a recording and a calibration file of a deployment (under
    # /var/lib/divcam, /etc/divcam), absent here: only that may fail.
    for f in "$src"/config/*.toml; do
      if ! "$divcamd" --check-config "$f" >"$out" 2>"$err"; then
        grep -Eq "key '(source.uri|calibration.file)' = '(file:)?/(var/lib|etc)/divcam/" "$err" ||
          fail "example config $f does not validate: $(cat "$err")"
      fi
    done
    bad=$(mktemp --suffix=.toml)
    printf '[rails]\ngauge = 1.5\n' >"$bad"
    if "$divcamd" --check-config "$bad" >"$out" 2>"$err"; then fail "a bad config validated"; fi
    grep -q "$bad:2: unknown key 'rails.gauge'" "$err" || fail "the error does not name file, line and key"
    rm -f "$bad"
    ;;
  export_camera_files)
    # `divcam export`: the ROS camera_info read back by PyYAML (K, D, size, the stated
    # residual, which a pure-Python plumb_bob of OpenCV's formula against Eq. 3 reproduces),
    # the other formats, and the errors.
    dir=$(mktemp -d)
    for lens in barrel:-0.2 pincushion:0.15; do
      name=${lens%%:*} alpha=${lens#*:}
      cat >"$dir/$name.toml" <<TOML
format = "divcam-calibration"
version = 1
[image]
width = 640
height = 480
[lens]
model = "division"
alpha = $alpha
alpha_sigma = 0.001
c = 1.1
alpha_hat = 0.0
center_px = [3.0, -2.0]
[fit]
lines = 10
points = 1000
frames = 1
rms_px = 0.1
p95_px = 0.2
coverage = 0.5
TOML
      "$divcam" export "$dir/$name.toml" --format ros --model plumb_bob >"$dir/$name.yaml" 2>"$err" || fail "export $name"
      grep -q "^ros camera_info of the raw camera, plumb_bob: worst residual .* px over the image$" "$err" \
        || fail "no residual on stderr"
      python3 - "$dir/$name.yaml" "$alpha" >"$out" <<'PY' || fail "the $name camera_info"
import math, re, sys, yaml
text = open(sys.argv[1]).read()
alpha, c, w, h, du, dv = float(sys.argv[2]), 1.1, 640, 480, 3.0, -2.0
info = yaml.safe_load(text)
assert (info["image_width"], info["image_height"]) == (w, h)
assert info["distortion_model"] == "plumb_bob"
f = c * math.hypot(w, h) / 2
K = info["camera_matrix"]["data"]
assert info["camera_matrix"]["rows"] == 3 and info["camera_matrix"]["cols"] == 3
cx, cy = (w - 1) / 2 + du, (h - 1) / 2 + dv
for got, want in zip(K, [f, 0, cx, 0, f, cy, 0, 0, 1]):
    assert abs(got - want) < 1e-6, (K, f, cx, cy)
k1, k2, p1, p2, k3 = info["distortion_coefficients"]["data"]
assert p1 == 0 and p2 == 0
assert info["projection_matrix"]["data"] == [K[0], 0, K[2], 0, 0, K[4], K[5], 0, 0, 0, 1, 0]
stated = float(re.search(r"# worst residual of the approximation over the image: (\S+) px", text).group(1))
worst = 0.0
diag = math.hypot(w, h)
for v in list(range(0, h - 1, 3)) + [h - 1]:      # the last row and column hold corners
    for u in list(range(0, w - 1, 3)) + [w - 1]:
        x, y = (2 * (u - du) + 1 - w) / diag, (2 * (v - dv) + 1 - h) / diag
        d = 1 + alpha * (x * x + y * y)                     # Eq. 3
        X, Y = x / d / c, y / d / c                         # the ray, Eq. 2
        r2 = X * X + Y * Y
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3  # OpenCV's plumb_bob
        pu, pv = f * X * radial + cx, f * Y * radial + cy
        worst = max(worst, math.hypot(pu - u, pv - v))
print("stated", stated, "measured", worst)
assert 0 < stated < 1.0 and abs(worst - stated) <= 0.03 * stated, (stated, worst)
PY
    done
    "$divcam" export "$dir/barrel.toml" --format opencv -o "$dir/cv.yaml" --json \
      >"$out" 2>"$err" || fail "export opencv"
    head -1 "$dir/cv.yaml" | grep -q '^%YAML:1.0' || fail "not a FileStorage YAML"
    python3 - "$out" "$dir/cv.yaml" <<'PY' || fail "the --json summary"
import json, re, sys
j = json.loads(open(sys.argv[1]).read())
stated = float(re.search(r"worst residual of the approximation over the image: (\S+) px", open(sys.argv[2]).read()).group(1))
assert j["format"] == "opencv" and j["distortion_model"] == "rational_polynomial" and len(j["distortion_coefficients"]) == 8
assert abs(j["worst_residual_px"] - stated) <= 1e-9 * max(1, stated), (j, stated)
PY
    "$divcam" export "$dir/pincushion.toml" --format kalibr --model radtan --camera undistorted --policy fit >"$out" 2>"$err" \
      || fail "export kalibr undistorted"
    grep -q "^  distortion_coeffs: \[0, 0, 0, 0\]$" "$out" || fail "the undistorted camera has distortion"
    # Errors: a broken file, a model of another format, a policy for the raw camera, no c.
    printf 'format = "divcam-calibration"\nversion = 1\n[lens]\nalpha = "x"\n' >"$dir/bad.toml"
    if "$divcam" export "$dir/bad.toml" --format ros >"$out" 2>"$err"; then fail "a bad file exported"; fi
    grep -q "$dir/bad.toml" "$err" || fail "the error does not name the file"
    if "$divcam" export "$dir/missing.toml" --format ros >"$out" 2>"$err"; then fail "a missing file exported"; fi
    grep -q "missing.toml" "$err" || fail "the error does not name the missing file"
    if "$divcam" export "$dir/barrel.toml" --format kalibr --model plumb_bob >"$out" 2>"$err"; then fail "kalibr plumb_bob"; fi
    grep -q "the kalibr format takes the distortion model equidistant, radtan, not plumb_bob" "$err" || fail "model error"
    if "$divcam" export "$dir/barrel.toml" --format ros --policy fit >"$out" 2>"$err"; then fail "policy of raw"; fi
    grep -q "give --camera undistorted" "$err" || fail "policy error"
    sed 's/^c = 1.1$/c = 0.0/' "$dir/barrel.toml" >"$dir/nofocal.toml"
    if "$divcam" export "$dir/nofocal.toml" --format ros >"$out" 2>"$err"; then fail "no c exported"; fi
    grep -q "no adjusted focal length c.*give it with --focal C" "$err" || fail "focal error"
    "$divcam" export "$dir/nofocal.toml" --format ros --focal 1.1 >"$out" 2>"$err" || fail "--focal"
    # calibrate --export writes the same file as export does from the calibration it wrote.
    "$divcam" synth board --alpha -0.3 --style kalibr -o "$dir/k.png" >"$out" 2>"$err" || fail "synth board"
    "$divcam" calibrate "$dir/k.png" --board kalibr:6x6:0.088:0.3 -o "$dir/k.toml" --export "ros:$dir/k.yaml" \
      --json >"$out" 2>"$err" || fail "calibrate --export"
    "$divcam" export "$dir/k.toml" --format ros >"$dir/again.yaml" 2>"$err" || fail "export the calibration"
    cmp -s "$dir/k.yaml" "$dir/again.yaml" || fail "calibrate --export and export differ"
    python3 -c 'import json, sys; e = json.load(sys.stdin)["exports"]; assert len(e) == 1 and e[0]["format"] == "ros"' \
      <"$out" || fail "no exports in calibrate's --json"
    if "$divcam" calibrate "$dir/k.png" --board kalibr:6x6:0.088:0.3 --export "matlab:$dir/m" >"$out" 2>"$err"; then
      fail "an unknown --export format"
    fi
    grep -q "export format must be ros, opencv or kalibr, got 'matlab'" "$err" || fail "--export format error"
    rm -rf "$dir"
    ;;
  *) fail "unknown case $case_name" ;;
esac
echo "ok: $case_name"
