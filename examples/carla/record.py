#!/usr/bin/env python3
"""Record a drive in CARLA and give it rainforge's rain.

Spawns a car on autopilot with three cameras on its roof (RGB, depth and
semantic segmentation, one pose), records FRAMES frames in synchronous mode
and writes the folder `rainforge augment` reads:

    OUT/drive/rgb/000000.png        the RGB camera
    OUT/drive/depth/000000.png      the depth camera, raw (CARLA's 24-bit encoding)
    OUT/drive/semantic/000000.png   the semantic camera, raw (the tag in red)
    OUT/drive/poses.jsonl           each frame's camera-to-world, in rainforge's
                                    world: metres, y up, the camera looking down -z
    OUT/spec.ron                    the augment spec (preset, intrinsics, poses)

then runs `rainforge augment OUT/spec.ron --out OUT/rainy` (with --no-augment
it stops after recording).

    python3 record.py --out drive1 --frames 200 --preset heavy-rain

Needs a running CARLA server (0.9.14 or later: its semantic tags are what
the spec's `ids: Carla` reads; for 0.9.13 and earlier pass --legacy-tags)
and its Python API (`pip install carla`). Not run in rainforge's CI: the
folder layout it writes is the one the tests of `augment` read.
"""

import argparse
import json
import math
import os
import queue
import subprocess
import sys


def carla_to_rainforge(transform):
    """A CARLA (Unreal: left-handed, z up, x forward, metres) camera transform as a column-major camera-to-world matrix in
    rainforge's world (right-handed, y up), the camera looking down -z."""
    import numpy as np

    # Unreal's axes as rainforge's: x forward -> -z (the camera looks
    # down -z), y right -> x, z up -> y
    m = np.array(transform.get_matrix())  # row-major 4x4, Unreal world
    # a point in the camera's own frame, rainforge convention (x right,
    # y up, -z forward), to Unreal's camera frame (x forward, y right, z up)
    cam = np.array([[0, 0, -1, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    # Unreal's world to rainforge's world: x_rf = y_ue, y_rf = z_ue,
    # z_rf = -x_ue. Both this and `cam` mirror (Unreal is left-handed), so
    # what they make of Unreal's rotation is a rotation again
    world = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [-1, 0, 0, 0], [0, 0, 0, 1]], float)
    rf = world @ m @ cam
    return [float(v) for v in rf.T.reshape(-1)]  # column-major


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--host", default="localhost")
    p.add_argument("--port", type=int, default=2000)
    p.add_argument("--out", default="carla_drive")
    p.add_argument("--frames", type=int, default=100)
    p.add_argument("--fps", type=float, default=10.0)
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=720)
    p.add_argument("--fov", type=float, default=90.0)
    p.add_argument("--preset", default="heavy-rain")
    p.add_argument("--legacy-tags", action="store_true")
    p.add_argument("--no-augment", action="store_true")
    p.add_argument("--rainforge", default="rainforge")
    a = p.parse_args()

    import carla

    drive = os.path.join(a.out, "drive")
    for sub in ("rgb", "depth", "semantic"):
        os.makedirs(os.path.join(drive, sub), exist_ok=True)

    client = carla.Client(a.host, a.port)
    client.set_timeout(20.0)
    world = client.get_world()
    settings = world.get_settings()
    original = world.get_settings()
    settings.synchronous_mode = True
    settings.fixed_delta_seconds = 1.0 / a.fps
    world.apply_settings(settings)
    traffic = client.get_trafficmanager()
    traffic.set_synchronous_mode(True)

    library = world.get_blueprint_library()
    car = world.spawn_actor(library.filter("vehicle.*")[0], world.get_map().get_spawn_points()[0])
    car.set_autopilot(True, traffic.get_port())
    mount = carla.Transform(carla.Location(x=0.8, z=1.6))
    sensors, queues = [], {}
    for kind in ("rgb", "depth", "semantic_segmentation"):
        bp = library.find(f"sensor.camera.{kind}")
        bp.set_attribute("image_size_x", str(a.width))
        bp.set_attribute("image_size_y", str(a.height))
        bp.set_attribute("fov", str(a.fov))
        s = world.spawn_actor(bp, mount, attach_to=car)
        q = queue.Queue()
        s.listen(q.put)
        sensors.append(s)
        queues[kind] = q

    poses = []
    try:
        for _ in range(20):  # let the car start moving
            world.tick()
            for q in queues.values():
                q.get(timeout=10.0)
        for k in range(a.frames):
            world.tick()
            images = {kind: q.get(timeout=10.0) for kind, q in queues.items()}
            name = f"{k:06d}.png"
            # raw: the depth's 24-bit encoding and the tag in red, as
            # `encoding: Carla` and `ids: Carla` read them
            images["rgb"].save_to_disk(os.path.join(drive, "rgb", name))
            images["depth"].save_to_disk(os.path.join(drive, "depth", name))
            images["semantic_segmentation"].save_to_disk(os.path.join(drive, "semantic", name))
            poses.append({"frame": f"{k:06d}", "camera_to_world": carla_to_rainforge(images["rgb"].transform)})
            print(f"frame {k + 1}/{a.frames}", end="\r", file=sys.stderr)
    finally:
        for s in sensors:
            s.destroy()
        car.destroy()
        world.apply_settings(original)

    with open(os.path.join(drive, "poses.jsonl"), "w") as f:
        for row in poses:
            f.write(json.dumps(row) + "\n")
    ids = "CarlaLegacy" if a.legacy_tags else "Carla"
    with open(os.path.join(a.out, "spec.ron"), "w") as f:
        f.write(f"""(
    format_version: 1,
    name: "carla drive",
    preset: "{a.preset}",
    frames: "drive",
    depth: (folder: "depth", encoding: Carla),
    classes: Some((folder: "semantic", ids: {ids})),
    intrinsics: Fov({a.fov}),
    poses: Some("poses.jsonl"),
    fps: {a.fps},
)
""")
    print(f"\nrecorded {a.frames} frames into {drive}", file=sys.stderr)
    if not a.no_augment:
        out = os.path.join(a.out, "rainy")
        subprocess.run([a.rainforge, "augment", os.path.join(a.out, "spec.ron"), "--out", out], check=True)


if __name__ == "__main__":
    main()
