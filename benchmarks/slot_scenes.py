"""The slot family's files and their proof (issue 46; docs/design.md §4b).

    .venv/bin/python benchmarks/slot_scenes.py write            # the shipped files, scenes/slot/*.txt
    .venv/bin/python benchmarks/slot_scenes.py prove --oracle grasp --out docs/results/slot/grasp_only.jsonl
    .venv/bin/python benchmarks/slot_scenes.py prove --oracle push --out docs/results/slot/push_grasp.jsonl
    .venv/bin/python benchmarks/slot_scenes.py check-filter --out docs/results/slot/filter_check.json
    .venv/bin/python benchmarks/slot_scenes.py table docs/results/slot
    .venv/bin/python benchmarks/slot_scenes.py pictures docs/results/slot/push_grasp.jsonl 04_slot_of_4.txt

``prove`` plays each shipped file as written and ``--repeats - 1`` times jittered (as evaluations
do), searches it with one oracle (:mod:`sb3_pushgrasp.experiments.oracles`) in the fast profile's
env, and appends one JSON line per episode; a rerun skips the episodes already in ``--out``, so an
interrupted proof goes on where it stopped. ``table`` writes ``README.md`` there from both files.
``check-filter`` tries grasps the oracles' lenient pad test leaves out, to show it leaves out none
that holds. ``pictures`` plays one file's push-and-grasp plan from such a file again and draws each state from
above (the next action marked) and from the side (``docs/slot_plan.png``), and a grasp across the
middle bar as it happens, seen along the pads (``docs/slot_grasp_frames.png``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from sb3_pushgrasp.envs.push_grasp_env import PushGraspEnv
from sb3_pushgrasp.experiments.oracles import grasp_only_search, push_grasp_search
from sb3_pushgrasp.profiles import get_profile
from sb3_pushgrasp.sim.scene_files import jitter_scene, read_scene_file, write_scene_file
from sb3_pushgrasp.sim.slot_scenes import SLOT_DIR, slot_scene, slot_suite

# (bars, seed): seeds chosen only so that the suite turns its slots several ways.
SUITE = ((3, 1), (3, 2), (3, 3), (4, 4), (4, 5), (4, 6), (5, 7), (5, 8))


def wilson_interval(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score 95 % interval of a proportion (0, 1 for no trials)."""
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * ((p * (1 - p) + z * z / (4 * trials)) / trials) ** 0.5 / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def write_suite() -> None:
    """Write ``scenes/slot/NN_slot_of_B.txt`` for each entry of :data:`SUITE`."""
    for number, (bars, seed) in enumerate(SUITE, start=1):
        spec = slot_scene(np.random.default_rng(seed), bars=bars)
        path = os.path.join(SLOT_DIR, f"{number:02d}_slot_of_{bars}.txt")
        comment = (f"slot {number}: {bars} bars packed between two rails (slot_scene(default_rng({seed}), bars={bars})); "
                   "no grasp is open until a push slides a bar along the slot")
        write_scene_file(spec, path, comment)
        print(path)


def _done(out: str) -> set[tuple[str, int]]:
    """The ``(file, repeat)`` episodes already in ``out``."""
    return {(row["file"], row["repeat"]) for row in _rows(out)} if os.path.exists(out) else set()


def prove(oracle: str, out: str, repeats: int, budget: int | None, only: list[str] | None = None) -> None:
    profile = get_profile("fast")
    primitives = ("grasp",) if oracle == "grasp" else ("push", "grasp")
    env = PushGraspEnv(**profile.env_kwargs, primitives=primitives)
    search = grasp_only_search if oracle == "grasp" else push_grasp_search
    budget = budget or (1500 if oracle == "grasp" else 3000)
    done = _done(out)
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    for path in slot_suite():
        name = os.path.basename(path)
        if only and name not in only:
            continue
        for repeat in range(repeats):
            if (name, repeat) in done:
                continue
            spec = read_scene_file(path)
            if repeat:
                spec = jitter_scene(spec, np.random.default_rng(1_000_000 + repeat))
            start = time.perf_counter()
            result = search(env, spec, budget)
            row = {"file": name, "repeat": repeat, "oracle": oracle, "cleared": result.cleared,
                   "grasped": result.grasped, "objects": result.objects, "pushes": result.pushes,
                   "plan": [str(env.codec.decode(a)) for a in result.actions], "actions": result.actions,
                   "simulated": result.simulated,
                   "exhausted": result.exhausted, "diverged": result.diverged, "seconds": round(time.perf_counter() - start, 1)}
            with open(out, "a", encoding="utf-8") as handle:
                handle.write(json.dumps(row) + "\n")
                handle.flush()
                os.fsync(handle.fileno())
            print(json.dumps({k: v for k, v in row.items() if k != "plan"}), flush=True)
    env.close()


def check_filter(out: str, per_file: int) -> None:
    """Try ``per_file`` random grasps per shipped file (as built) that the oracles' lenient pad test
    leaves out, at object pixels: a grasp that holds would be one the grasp-only search missed."""
    from sb3_pushgrasp.experiments.oracles import LENIENT_PAD
    from sb3_pushgrasp.vision.graspability import graspable_pairs

    env = PushGraspEnv(**get_profile("fast").env_kwargs, primitives=("grasp",))
    rng, held, tried, rows, on_bars, bars_held = np.random.default_rng(0), 0, 0, [], 0, 0
    for path in slot_suite():
        spec = read_scene_file(path)
        height = env.reset(options={"scene": spec})[0]["height"][0].astype(np.float32)
        lenient = graspable_pairs(height, env.heightmap_resolution, 16, thickness=LENIENT_PAD[0], width=LENIENT_PAD[1])
        over = {(int(i), int(j)) for i, j in np.argwhere(height > 0.01)
                if env.world.object_under(*(float(v) for v in env.world.grid.pixel_to_world(i, j))) is not None}
        left_out = [(r, i, j) for r, i, j in np.argwhere(~lenient) if (int(i), int(j)) in over]
        for k in rng.choice(len(left_out), size=min(per_file, len(left_out)), replace=False):
            r, i, j = (int(v) for v in left_out[k])
            env.reset(options={"scene": spec})
            target = env.world.object_under(*(float(v) for v in env.world.grid.pixel_to_world(i, j)))
            info = env.step(env.codec.encode("grasp", r, i, j))[4]
            tried, held = tried + 1, held + bool(info["grasp_success"])
            on_bars += bool(target and target.endswith("_bar"))
            bars_held += bool(info["grasp_success"] and info["grasped_object"].endswith("_bar"))
            if info["grasp_success"]:
                rows.append({"file": os.path.basename(path), "rotation": r, "row": i, "col": j,
                             "object": info["grasped_object"]})
        print(f"{os.path.basename(path)}: {len(left_out)} left out, {tried} tried so far, {held} held", flush=True)
    with open(out, "w", encoding="utf-8") as handle:
        json.dump({"tried": tried, "held": held, "tried_at_bars": on_bars, "bars_held": bars_held, "held_grasps": rows,
                   "per_file": per_file}, handle, indent=1)
    print(f"{held} of {tried} left-out grasps held ({bars_held} of the {on_bars} at bars); wrote {out}")
    env.close()


def _rows(path: str) -> list[dict]:
    with open(path, encoding="utf-8") as handle:
        return [json.loads(line) for line in handle if line.strip().endswith("}")]


def table(folder: str) -> None:
    grasp = _rows(os.path.join(folder, "grasp_only.jsonl"))
    push = _rows(os.path.join(folder, "push_grasp.jsonl"))
    lines = ["# The slot family: what grasping alone and pushing first can clear", "",
             "Written by `benchmarks/slot_scenes.py table` from the two oracles' episode files here "
             "(`prove --oracle grasp|push`; the fast profile's env: 112 x 112 height map, 16 rotations). "
             "Each shipped file is played as written and jittered along its rails.", "",
             "| file | objects | grasp only: cleared | objects grasped | push + grasp: cleared | pushes | "
             "objects grasped |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in sorted({r["file"] for r in grasp + push}):
        g = [r for r in grasp if r["file"] == name]
        p = [r for r in push if r["file"] == name]
        objects = (g or p)[0]["objects"]
        lines.append(f"| {name} | {objects} | {sum(r['cleared'] for r in g)}/{len(g)} | "
                     f"{', '.join(str(r['grasped']) for r in g)} | {sum(r['cleared'] for r in p)}/{len(p)} | "
                     f"{', '.join(str(r['pushes']) for r in p)} | {', '.join(str(r['grasped']) for r in p)} |")
    for label, rows in (("grasp only", grasp), ("push + grasp", push)):
        cleared = sum(r["cleared"] for r in rows)
        low, high = wilson_interval(cleared, len(rows))
        exhausted = sum(r["exhausted"] for r in rows)
        lines.append(f"\n{label}: {cleared} of {len(rows)} episodes cleared ({cleared / max(len(rows), 1):.0%}, "
                     f"Wilson 95 % [{low:.0%}, {high:.0%}]); searches that ended within their budget: "
                     f"{exhausted} of {len(rows)}; {sum(r['simulated'] for r in rows)} actions simulated, "
                     f"{sum(r['seconds'] for r in rows) / 60:.0f} min.")
    for label, rows in (("grasp only", grasp), ("push + grasp", push)):
        replayed = sum("diverged" not in r for r in rows)  # written before tries started from saved states
        if replayed:
            lines.append(f"\n{label}: {replayed} of {len(rows)} searches replayed every try from the spec (the "
                         "oracles before saved states; the same search, exact and slower).")
    diverged = [r for r in grasp + push if r.get("diverged")]
    lines.append(f"\nPlans whose search (on replayed states) cleared the table but which, replayed once more from "
                 f"the spec, did not (counted as not cleared): {len(diverged)}.")
    short = [r for r in push if not r["cleared"]]
    if short:
        left = ", ".join(f"{r['file']} (repeat {r['repeat']}): {r['objects'] - r['grasped']} left"
                         + ("" if r["exhausted"] else ", budget spent") for r in short)
        lines.append(f"\nWhere pushing first did not clear the table: {left}.")
    lines.append("\nGrasping alone tries every candidate it offers, so the order it tries them in changes nothing it "
                 "finds; pushing first tries the first 24 grasps of a state, then pushes.")
    checked = os.path.join(folder, "filter_check.json")
    if os.path.exists(checked):
        with open(checked, encoding="utf-8") as handle:
            check = json.load(handle)
        lines.append(f"\nThe grasps the lenient pad test leaves out (`check-filter`, {check['per_file']} drawn at random "
                     f"per file over the objects, as built): {check['held']} of {check['tried']} held, "
                     f"{check['bars_held']} of the {check['tried_at_bars']} aimed at a bar.")
    with open(os.path.join(folder, "README.md"), "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def _mark(axis, env: PushGraspEnv, action: int) -> None:
    """Draw a push (an arrow of the push distance) or a grasp (the closing line, pads as bars) on a map."""
    decoded = env.codec.decode(action)
    x, y = (float(v) for v in env.world.grid.pixel_to_world(decoded.row, decoded.col))
    angle = env.codec.angle(decoded.rotation)
    dx, dy = math.cos(angle), math.sin(angle)
    if decoded.primitive == "push":
        axis.annotate("", xy=(x + env.push_distance * dx, y + env.push_distance * dy), xytext=(x, y),
                      arrowprops=dict(arrowstyle="-|>", color="red", lw=2.5, mutation_scale=22))
        return
    axis.plot([x - 0.04 * dx, x + 0.04 * dx], [y - 0.04 * dy, y + 0.04 * dy], color="red", lw=1.5)
    for side in (-1, 1):
        cx, cy = x + side * 0.047 * dx, y + side * 0.047 * dy
        axis.plot([cx - 0.0105 * dy, cx + 0.0105 * dy], [cy + 0.0105 * dx, cy - 0.0105 * dx], color="red", lw=3)


def pictures(plans: str, name: str) -> None:
    """Draw one file's push-and-grasp plan (module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sb3_pushgrasp.experiments.figures import top_down_map
    from sb3_pushgrasp.sim.cameras import CameraConfig, capture

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from frames import grasp_side_frames, save_frame_rows

    row = next(r for r in _rows(plans) if r["file"] == name and r["repeat"] == 0)
    spec = read_scene_file(os.path.join(SLOT_DIR, name))
    env = PushGraspEnv(**get_profile("fast").env_kwargs, render_mode="rgb_array")
    actions = row["actions"]
    rail = spec.walls[0]
    middle = np.mean([[o.x, o.y] for o in spec.objects if o.shape == "bar"], axis=0)
    along = np.array([math.cos(rail.yaw), math.sin(rail.yaw)])
    across = np.array([-math.sin(rail.yaw), math.cos(rail.yaw)])
    eye = middle + 0.30 * along + 0.30 * across  # beside the slot's end, so both the slot and what leaves it show
    side = CameraConfig(position=(float(eye[0]), float(eye[1]), 0.22), target=(float(middle[0]), float(middle[1]), 0.0),
                        fov_deg=35.0, image_size=(480, 360), name="side")
    env.reset(options={"scene": spec})
    shown = actions[:4]
    figure, axes = plt.subplots(len(shown) + 1, 2, figsize=(10, 4.2 * (len(shown) + 1)), squeeze=False)
    for step in range(len(shown) + 1):
        hm = env.heightmap
        title = "as built" if step == 0 else f"after action {step} ({env.codec.decode(actions[step - 1]).primitive})"
        top_down_map(axes[step][0], hm.color, env.world.bounds, f"{title}: from above, the next action in red")
        if step < len(shown):
            _mark(axes[step][0], env, actions[step])
        axes[step][1].imshow(capture(env.world.sim, side).rgb)
        axes[step][1].set_title(f"{title}: from the side and above", fontsize=10)
        axes[step][1].set_xticks([])
        axes[step][1].set_yticks([])
        if step < len(shown):
            env.step(actions[step])
    figure.suptitle(f"{name}: the push-and-grasp oracle's plan ({row['pushes']} push(es), {row['grasped']} of "
                    f"{row['objects']} objects grasped); rails 4 cm high, bars 9 x 2.5 x 2.5 cm", fontsize=11)
    figure.tight_layout(rect=(0, 0, 1, 0.98))
    figure.savefig("docs/slot_plan.png", dpi=80)
    plt.close(figure)
    print("wrote docs/slot_plan.png")
    env.reset(options={"scene": spec})
    bars = [o for o in spec.objects if o.shape == "bar"]
    target = bars[len(bars) // 2]
    across_angle = target.yaw + math.pi / 2
    frames, result = grasp_side_frames(env.world, target.x, target.y, 0.01, across_angle, count=6)
    frames2, result2 = grasp_side_frames(env.world, target.x, target.y, 0.01, target.yaw + math.radians(67.5), count=6)
    save_frame_rows([(f"the middle bar, closing across the slot: {'held' if result.success else 'not held'} "
                      f"({result.reason or 'held'})", frames),
                     (f"the same bar, closing at 67.5 degrees to it: {'held' if result2.success else 'not held'} "
                      f"({result2.reason or 'held'})", frames2)],
                    "docs/slot_grasp_frames.png", f"{name}, as built: grasps into the slot seen along the pads (the "
                    "pads come down on the neighbouring bars or the rails, stop there and close in the air)", (3.2, 2.6))
    env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("write")
    proof = sub.add_parser("prove")
    proof.add_argument("--oracle", choices=("grasp", "push"), required=True)
    proof.add_argument("--out", required=True)
    proof.add_argument("--repeats", type=int, default=2)
    proof.add_argument("--files", nargs="+", help="only these files of the suite (names; default: all)")
    proof.add_argument("--budget", type=int, default=None,
                       help="simulated actions per episode at most (default: 1500 grasping alone, 3000 pushing too)")
    tabled = sub.add_parser("table")
    tabled.add_argument("folder")
    checked = sub.add_parser("check-filter")
    checked.add_argument("--out", required=True)
    checked.add_argument("--per-file", type=int, default=30)
    drawn = sub.add_parser("pictures")
    drawn.add_argument("plans")
    drawn.add_argument("file")
    args = parser.parse_args()
    if args.command == "write":
        write_suite()
    elif args.command == "prove":
        prove(args.oracle, args.out, args.repeats, args.budget, args.files)
    elif args.command == "check-filter":
        check_filter(args.out, args.per_file)
    elif args.command == "table":
        table(args.folder)
    else:
        pictures(args.plans, args.file)


if __name__ == "__main__":
    main()
