"""Measures recorded walks the way an animator's tool sees them: each DIR/agent_ID.bvh that
`agewalk scenario NAME --record DIR` (or the demo's --record) wrote is imported by Blender's own
BVH importer (the `bpy` module from PyPI, `pip install bpy`; Python 3.11), played frame by frame,
and measured from the joints Blender evaluates, without agewalk's code:

- the pelvis's ground point against DIR/trajectories.txt (the same agent and frame): the two
  files must tell one story;
- the foot skating ratio of Guided Motion Diffusion (2023): a foot is in contact when its toe
  joint is under 5 cm high in two adjacent frames, and skates when its horizontal speed is over
  0.5 m/s then; the ratio is the share of frames in which either foot skates. The toe joint is
  the ball of the foot (SMPL's, in the data the metric was made for, and the BVH's ToeBase), its
  height counted from its own lowest in the recording (the ball of a planted foot sits a few
  centimetres above the floor). Measured on the toe's tip (the end site) from the floor instead,
  a swing's toe passing 2-4 cm over the floor (the walk's clearance) would count as skating;
- a stricter slide: the foot's ball (the toe joint) found planted from its own path, a run of at
  least 10 frames within 2 cm of its lowest, and how far it moves along the ground in each frame
  of such a run, leaving out the first and last 2 frames (touch-down and lift-off), and how
  many of the skating frames above fall in such a plant (the rest are swings passing low);
- the walking speed, from the pelvis's ground track while it moves faster than 0.3 m/s; the stride, from one plant of a ball to
  the next; the knee's flexion over the foot's plants while walking (180 deg less the hip-knee-ankle
  angle);
  the trunk's lean from vertical towards the way the pelvis goes (pelvis to neck, while it
  walks faster than 0.3 m/s); with the agent's age from DIR/agents.txt.

    python3 docs/measure_bvh_blender.py DIR [DIR ...]

The joints are named as in the shipped CMU clip (Hips, LeftFoot, LeftToeBase, ...); --left and
--right name another skeleton's toe joints.
"""

import argparse
import math
import pathlib
import sys

import bpy


def load_tracks(path):
    """id -> {frame: (x, y)} from a PedPy text file."""
    tracks = {}
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        i, f, x, y, _z = line.split()
        tracks.setdefault(int(i), {})[int(f)] = (float(x), float(y))
    return tracks


def evaluate(bvh, joints, scale):
    """Imports `bvh` into an empty scene; per frame, each of `joints`' world position in the
    file's own axes (Y up; Blender's importer turns Y up into Z up, turned back here), and the
    frame time."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(
        filepath=str(bvh),
        global_scale=scale,
        axis_forward="-Z",
        axis_up="Y",
        rotate_mode="NATIVE",
        use_fps_scale=False,
        update_scene_fps=True,
        update_scene_duration=True,
    )
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    scene = bpy.context.scene
    dt = scene.render.fps_base / scene.render.fps
    # The file's own frame count (Blender's scene range holds one frame more).
    count = next(
        int(line.split(":")[1]) for line in open(bvh) if line.strip().startswith("Frames:")
    )
    frames = []
    for f in range(scene.frame_start, scene.frame_start + count):
        scene.frame_set(f)
        at = {}
        for name, end in joints:
            pb = arm.pose.bones[name]
            p = arm.matrix_world @ (pb.tail if end else pb.head)
            at[(name, end)] = (p.x, p.z, -p.y)
        frames.append(at)
    return frames, dt


def runs(flags, shortest):
    """(start, end) of each run of True at least `shortest` long (end exclusive)."""
    out, start = [], None
    for k, v in enumerate(list(flags) + [False]):
        if v and start is None:
            start = k
        elif not v and start is not None:
            if k - start >= shortest:
                out.append((start, k))
            start = None
    return out


def measure(bvh, tracks, toes, scale, skip, legs, neck):
    joints = [("Hips", False), (neck, False)] + [(t, False) for t in toes]
    joints += [(j, False) for leg in legs for j in leg]
    frames, dt = evaluate(bvh, joints, scale)
    frames = frames[skip:]
    agent = int(bvh.stem.split("_")[1]) if bvh.stem.startswith("agent_") else -1
    track = tracks.get(agent, {})
    # The pelvis's ground point against the trajectory file (frames count from 0 in both).
    worst_track = 0.0 if track else float("nan")
    for k, at in enumerate(frames):
        x, _, z = at[("Hips", False)]
        if k + skip in track:
            tx, ty = track[k + skip]
            worst_track = max(worst_track, math.hypot(x - tx, z - ty))
    lowest = {t: min(at[(t, False)][1] for at in frames) for t in toes}
    # Plants from each ball's own path: runs of at least 10 frames within 2 cm of its lowest
    # whose median move along the ground is under 1 mm a frame (a swing low over the floor,
    # a closing step's, moves 10-15 mm a frame within 2 cm of the ball's standing height).
    planted, slides = {t: set() for t in toes}, []
    for t in toes:
        ball = [at[(t, False)] for at in frames]
        for s, e in runs([p[1] - lowest[t] < 0.02 for p in ball], 10):
            # Trimmed to the frames within 5 mm of the run's lowest: a landing ball comes
            # down through the window over 6-8 frames, still moving, before it stands.
            low = min(p[1] for p in ball[s:e])
            down = [k for k in range(s, e) if ball[k][1] - low <= 0.005]
            s, e = down[0], down[-1] + 1
            if e - s < 10:
                continue
            inner = range(s + 3, e - 2)
            moves = [math.hypot(ball[k][0] - ball[k - 1][0], ball[k][2] - ball[k - 1][2]) for k in inner]
            if sorted(moves)[len(moves) // 2] > 0.001:
                continue
            planted[t].update(inner)
            slides.extend(moves)
    skating, skating_planted = 0, 0
    for k in range(1, len(frames)):
        skates = in_plant = False
        for t in toes:
            b0, b1 = frames[k - 1][(t, False)], frames[k][(t, False)]
            contact = b0[1] - lowest[t] < 0.05 and b1[1] - lowest[t] < 0.05
            speed = math.hypot(b1[0] - b0[0], b1[2] - b0[2]) / dt
            skates |= contact and speed > 0.5
            in_plant |= contact and speed > 0.5 and k in planted[t]
        skating += skates
        skating_planted += in_plant
    hips = [at[("Hips", False)] for at in frames]
    # The walking speed: the pelvis's ground speed over the frames it moves faster than
    # 0.3 m/s (over half a second), so standing at the start or the goal does not count.
    w = max(1, int(round(0.25 / dt)))
    walking, walking_at = [], set()
    for k in range(w, len(hips) - w):
        v = math.hypot(hips[k + w][0] - hips[k - w][0], hips[k + w][2] - hips[k - w][2])
        if v / (2 * w * dt) >= 0.3:
            walking_at.add(k)
            walking.append(math.hypot(hips[k][0] - hips[k - 1][0], hips[k][2] - hips[k - 1][2]))
    # Knee flexion (180 deg less the hip-knee-ankle angle) over each foot's plants while the
    # pelvis walks, and the
    # stride: the ball's travel from one plant to the next of the same foot.
    knees, strides = [], []
    for t, (hip, knee, ankle) in zip(toes, legs):
        for k in sorted(planted[t] & walking_at):
            h, n, a = (frames[k][(j, False)] for j in (hip, knee, ankle))
            u, v = [p - q for p, q in zip(h, n)], [p - q for p, q in zip(a, n)]
            c = sum(p * q for p, q in zip(u, v)) / (math.dist(h, n) * math.dist(a, n))
            knees.append(180.0 - math.degrees(math.acos(max(-1.0, min(1.0, c)))))
        mids = []
        for s, e in runs([k in planted[t] for k in range(len(frames))], 1):
            mids.append(frames[(s + e) // 2][(t, False)])
        strides += [math.hypot(b[0] - a[0], b[2] - a[2]) for a, b in zip(mids, mids[1:])]
    # Trunk flexion: the pelvis-to-neck line's lean from vertical towards the way the pelvis
    # goes (over half a second), while it walks faster than 0.3 m/s.
    trunk = []
    for k in range(w, len(frames) - w):
        fx, fz = hips[k + w][0] - hips[k - w][0], hips[k + w][2] - hips[k - w][2]
        run = math.hypot(fx, fz)
        if run / (2 * w * dt) < 0.3:
            continue
        nk = frames[k][(neck, False)]
        up = [nk[0] - hips[k][0], nk[1] - hips[k][1], nk[2] - hips[k][2]]
        forward = (up[0] * fx + up[2] * fz) / run
        trunk.append(math.degrees(math.atan2(forward, up[1])))
    mean = lambda v: sum(v) / len(v) if v else float("nan")
    slides.sort()
    return {
        "agent": agent,
        "frames": len(frames),
        "track_m": worst_track,
        "skate_ratio": skating / max(1, len(frames) - 1),
        "skate_planted": skating_planted,
        "plant_frames": len(slides),
        "slide_median_mm": 1000 * slides[len(slides) // 2] if slides else float("nan"),
        "slide_p99_mm": 1000 * slides[int(0.99 * (len(slides) - 1))] if slides else float("nan"),
        "slide_max_mm": 1000 * slides[-1] if slides else float("nan"),
        "speed": sum(walking) / (dt * len(walking)) if walking else float("nan"),
        "knee": mean(knees),
        "trunk": mean(trunk),
        "stride": mean(strides),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", type=pathlib.Path, help="recordings (or BVH files)")
    ap.add_argument("--left", default="LeftToeBase")
    ap.add_argument("--right", default="RightToeBase")
    ap.add_argument("--left-leg", default="LeftUpLeg,LeftLeg,LeftFoot", help="hip,knee,ankle")
    ap.add_argument("--right-leg", default="RightUpLeg,RightLeg,RightFoot", help="hip,knee,ankle")
    ap.add_argument("--neck", default="Neck")
    ap.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="metres per BVH unit (recordings are in metres; CMU's clips: 0.0254 / 0.45)",
    )
    ap.add_argument(
        "--skip",
        type=int,
        default=0,
        help="frames to leave out at the start (CMU's clips begin with a reference pose: 1)",
    )
    args = ap.parse_args()
    for d in args.dirs:
        ages = {}
        if d.is_file():
            # A BVH of its own (the base clip): no trajectory to hold it to.
            tracks, bvhs = {}, [d]
        else:
            tracks = load_tracks(d / "trajectories.txt")
            if (d / "agents.txt").exists():
                for line in (d / "agents.txt").read_text().splitlines():
                    if line.strip() and not line.startswith("#"):
                        ages[int(line.split()[0])] = float(line.split()[2])
            bvhs = sorted(d.glob("agent_*.bvh"), key=lambda p: int(p.stem.split("_")[1]))
        if not bvhs:
            sys.exit(f"{d}: no agent_*.bvh")
        print(f"{d}: {len(bvhs)} BVH files, Blender {bpy.app.version_string}")
        print(
            "agent frames  track(mm)  skate-ratio (in plants)  plant-frames"
            "  slide median/p99/max (mm/frame)  speed (m/s)  age  stride (m)"
            "  knee in stance (deg)  trunk (deg)"
        )
        worst = {"track_m": 0.0, "skate_ratio": 0.0, "skate_planted": 0, "slide_max_mm": 0.0}
        for bvh in bvhs:
            legs = [tuple(args.left_leg.split(",")), tuple(args.right_leg.split(","))]
            m = measure(bvh, tracks, [args.left, args.right], args.scale, args.skip, legs, args.neck)
            m["age"] = ages.get(m["agent"], float("nan"))
            print(
                f"{m['agent']:5d} {m['frames']:6d} {1000 * m['track_m']:9.3f} {m['skate_ratio']:12.4f}"
                f" ({m['skate_planted']:4d})"
                f" {m['plant_frames']:13d}   {m['slide_median_mm']:.3f} / {m['slide_p99_mm']:.3f} /"
                f" {m['slide_max_mm']:.3f}   {m['speed']:.3f}  {m['age']:5.1f}  {m['stride']:.3f}"
                f"  {m['knee']:5.1f}  {m['trunk']:5.1f}"
            )
            for k in worst:
                worst[k] = max(worst[k], m[k])
        print(
            f"worst: track {1000 * worst['track_m']:.3f} mm, skate ratio {worst['skate_ratio']:.4f}"
            f" ({worst['skate_planted']} frames in plants),"
            f" slide {worst['slide_max_mm']:.3f} mm/frame"
        )


if __name__ == "__main__":
    main()
