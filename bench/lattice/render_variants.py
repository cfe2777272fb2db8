#!/usr/bin/env python3
"""Render a set of simulator runs with randomised rigs, cameras and grounds.

The thesis matrix (activelight-sim matrix) varies one condition at a time
around one rig: one mounting, sensor noise 1, vibration 1, no distractors.
This set draws every run's mounting (laser and camera heights with a
0.25-0.6 m baseline, pattern near/far distances and width, camera yaw and
roll, lens distortion), laser power, sensor noise, vibration, compression,
motion blur, red distractors on the ground, surface, lighting and speed from
a generator seeded by the run's seed, so that a detector's accuracy can be
checked on mountings and noise it was not developed on. Runs cycle through
no obstacle (two in eight), box, cylinder, trench, precipice, wall and
sphere, placed ahead of the rover.

    bench/lattice/render_variants.py --first-seed 1000 --count 64 OUT
    activelight-eval --method lattice,camshift --json OUT.json OUT

Each run is a folder OUT/v<seed>_<obstacle>_<surface>-<lighting>_<speed>kmh
holding the clip and its scenario.yaml (the same seed renders the same run).
"""
import argparse
import concurrent.futures
import os
import random
import shutil
import subprocess
import sys

SURFACES = ["indoor", "road", "grass", "sand", "mud_rock"]
LIGHTINGS = ["dark", "neon", "dusk", "daylight"]
OBSTACLES = ["none", "none", "box", "cylinder", "trench", "precipice", "wall", "sphere"]


def scenario(seed: int, index: int) -> tuple[str, str]:
    r = random.Random(seed)
    surface = r.choice(SURFACES)
    lighting = r.choice(LIGHTINGS)
    obstacle = OBSTACLES[index % len(OBSTACLES)]
    laser_h = round(r.uniform(0.8, 1.15), 2)
    camera_h = round(laser_h + r.uniform(0.25, 0.6), 2)
    near = round(r.uniform(1.7, 2.3), 2)
    far = round(near + r.uniform(0.8, 1.4), 2)
    width = round(r.uniform(0.8, 1.3), 2)
    yaw = round(r.uniform(-4, 4), 1)
    roll = round(r.uniform(-3, 3), 1)
    k1 = round(r.uniform(-0.12, 0.08), 3)
    noise = round(r.uniform(0.6, 2.2), 2)
    vibration = round(r.uniform(0.5, 2.0), 2)
    power = round(r.uniform(3, 9), 1)
    speed = r.choice([2, 4, 5, 6, 8, 10])
    compression = r.choice([10, 30, 30, 50, 70])
    blur = "true" if r.random() < 0.3 else "false"
    distractors = r.choice([0, 0, 0, 2, 5])
    name = f"v{seed}_{obstacle}_{surface}-{lighting}_{speed}kmh"
    lines = [
        f"name: {name}",
        f"surface: {surface}",
        f"lighting: {lighting}",
        f"seed: {seed}",
        f"vibration: {vibration}",
        f"distractors: {distractors}",
        f"camera: {{resolution: 320x240, fps: 5, compression: {compression}, colour_level: 100, "
        f"noise: {noise}, motion_blur: {blur}}}",
        f"rover: {{speed_kmh: {speed}}}",
        f"rig: {{laser_height_m: {laser_h}, camera_height_m: {camera_h}, pattern_near_m: {near}, "
        f"pattern_far_m: {far}, pattern_width_m: {width}, camera_yaw_deg: {yaw}, "
        f"camera_roll_deg: {roll}, k1: {k1}, laser_power_mw: {power}}}",
        f"obstacle: {{type: {obstacle}, placement: front}}" if obstacle != "none" else "obstacle: {type: none}",
    ]
    return name, "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="folder receiving one clip folder per run")
    parser.add_argument("--first-seed", type=int, default=1000, help="seed of the first run (default 1000)")
    parser.add_argument("--count", type=int, default=64, help="number of runs (default 64)")
    parser.add_argument("--threads", type=int, default=2, help="runs rendered in parallel (default 2)")
    parser.add_argument("--sim", default=None, help="activelight-sim executable (default: build/ci/bin, then PATH)")
    args = parser.parse_args()
    if args.count < 1 or args.count > 10000:
        parser.error("--count must be in [1, 10000]")
    if args.first_seed < 0 or args.first_seed + args.count > 2147483647:
        parser.error("--first-seed must be in [0, 2147483647 - count]")
    if args.threads < 1 or args.threads > 16:
        parser.error("--threads must be in [1, 16]")
    sim = args.sim
    if sim is None:
        here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "ci", "bin", "activelight-sim")
        sim = here if os.access(here, os.X_OK) else shutil.which("activelight-sim")
    if sim is None or not os.access(sim, os.X_OK):
        parser.error("activelight-sim not found: build it or pass --sim")
    os.makedirs(args.out, exist_ok=True)
    yamls = os.path.join(args.out, "scenarios")
    os.makedirs(yamls, exist_ok=True)
    jobs = []
    for i in range(args.count):
        name, text = scenario(args.first_seed + i, i)
        path = os.path.join(yamls, name + ".yaml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        jobs.append((name, path))

    def render(job: tuple[str, str]) -> tuple[str, int, str]:
        name, path = job
        done = subprocess.run([sim, "render", path, os.path.join(args.out, name)], capture_output=True, text=True)
        return name, done.returncode, done.stderr.strip()

    failed = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.threads) as pool:
        for name, code, err in pool.map(render, jobs):
            if code != 0:
                failed += 1
                print(f"{name}: activelight-sim failed ({code}): {err}", file=sys.stderr)
    print(f"{args.count - failed} of {args.count} runs rendered into {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
