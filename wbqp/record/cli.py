"""``wbqp record`` and ``wbqp synth-demo`` (argparse only at import; OpenCV is imported by the handlers)."""

from __future__ import annotations

import argparse

#: the highest Savitzky-Golay polynomial order and the most markers a board may be required to show
MAX_SAVGOL_ORDER = 100
MAX_MARKERS = 10_000


def register(subparsers: argparse._SubParsersAction) -> None:
    from wbqp.cli import add_json_flag, add_output_arg, quantity_arg, seed_arg

    positive_duration = quantity_arg("duration", min=0.0, strict_min=True)

    rec = subparsers.add_parser(
        "record", help="record a demonstration: ArUco board poses from a video, image folder or camera",
        description="Track an ArUco grid board in SOURCE (video file, folder of images sorted by name, or a camera "
                    "index) and write its poses as a demonstration YAML (frame, timestamps, positions, "
                    "orientations x y z w, dropped_frames, interpolated).")
    rec.add_argument("source", metavar="SOURCE", help="video file, image folder or camera index")
    rec.add_argument("--camera", required=True, metavar="CAM.yaml", help="intrinsics: width, height, fps, K, dist")
    rec.add_argument("--board", required=True, metavar="BOARD.yaml", help="grid board: dictionary, markers, ...")
    rec.add_argument("--extrinsic", metavar="EXT.yaml",
                     help="T_base_camera; poses are written in base_link (else in the camera frame)")
    add_output_arg(rec, "-o", "--output", required=True, metavar="DEMO.yaml", help="demonstration to write")
    rec.add_argument("--filter", choices=["none", "savgol", "lowpass"], default="none",
                     help="hand-shake filter (default none)")
    rec.add_argument("--savgol-window", type=positive_duration, default=0.3, metavar="S",
                     help="Savitzky-Golay window [s]")
    rec.add_argument("--savgol-order", type=quantity_arg(integer=True, min=0, max=MAX_SAVGOL_ORDER), default=2,
                     metavar="N", help="Savitzky-Golay polynomial order")
    rec.add_argument("--cutoff", type=quantity_arg("frequency", min=0.0, strict_min=True), default=3.0, metavar="HZ",
                     help="low-pass cutoff [Hz]")
    rec.add_argument("--start", type=quantity_arg("time", min=0.0), default=0.0, metavar="S",
                     help="first time to read [s]")
    rec.add_argument("--end", type=quantity_arg("time", min=0.0), default=None, metavar="E",
                     help="last time to read [s]")
    rec.add_argument("--max-gap", type=quantity_arg("duration"), default=0.25, metavar="S",
                     help="longest gap interpolated [s]; longer gaps split the demo (default 0.25)")
    rec.add_argument("--long-gaps", choices=["split", "report"], default="split",
                     help="split: one file per segment (DEMO_1.yaml, ...); report: one file, gaps listed")
    rec.add_argument("--max-reprojection", type=quantity_arg("pixel_error", min=0.0, strict_min=True), default=2.0,
                     metavar="PX",
                     help="reject poses with a larger RMS reprojection error [px]")
    rec.add_argument("--max-jump", type=quantity_arg("length", min=0.0, strict_min=True), default=0.03, metavar="M",
                     help="reject poses farther than this from their neighbours' median [m]")
    rec.add_argument("--min-markers", type=quantity_arg(integer=True, min=1, max=MAX_MARKERS), default=2, metavar="N",
                     help="fewer markers = no board")
    rec.add_argument("--progress-every", type=quantity_arg(integer=True, min=0), default=100, metavar="N",
                     help="print progress to stderr every N frames (0: never)")
    add_json_flag(rec)
    rec.set_defaults(func=_record)

    syn = subparsers.add_parser(
        "synth-demo", help="render a synthetic board video along a known pose trajectory, with its truth",
        description="Render the board along TRAJ.csv (t, x, y, z, qx, qy, qz, qw; base_link with --extrinsic, else "
                    "camera frame) at the camera's fps. Writes VIDEO (.avi MJPG, .mp4 mp4v, or a folder of PNG "
                    "frames) and VIDEO.truth.yaml.")
    syn.add_argument("trajectory", metavar="TRAJ.csv")
    syn.add_argument("--camera", required=True, metavar="CAM.yaml")
    syn.add_argument("--board", required=True, metavar="BOARD.yaml")
    syn.add_argument("--extrinsic", metavar="EXT.yaml")
    add_output_arg(syn, "-o", "--output", kind="video", required=True, metavar="VIDEO")
    syn.add_argument("--seed", type=seed_arg, default=0, help="seed of the noise, background and jitter (default 0)")
    syn.add_argument("--codec", default=None, metavar="FOURCC", help="default: MJPG for .avi, mp4v for .mp4")
    add_output_arg(syn, "--truth", default=None, metavar="TRUTH.yaml", help="default: VIDEO.truth.yaml")
    syn.add_argument("--noise", nargs="*", default=[], metavar="KEY=VALUE",
                     help="blur, pixel, lighting, background, occlusion, jitter, jitter_rotation, jitter_low, "
                          "jitter_high, supersample (see docs/record.md)")
    add_json_flag(syn)
    syn.set_defaults(func=_synth)



def _quiet_opencv() -> None:
    """Silence OpenCV's and FFmpeg's own log lines ([ WARN ], [h264 @ ...]) before cv2 is imported: the command
    reports each failure itself in one ``wbqp: error:`` line. A value the user set in the environment is kept."""
    import os

    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")


def _record(args: argparse.Namespace) -> int:
    import sys

    _quiet_opencv()
    from wbqp.cli import emit
    from wbqp.record.cleaning import CleaningOptions, FilterOptions
    from wbqp.record.models import load_board, load_camera, load_extrinsic
    from wbqp.record.recorder import record, save_recording, stderr_progress

    camera = load_camera(args.camera)
    board = load_board(args.board)
    extrinsic = load_extrinsic(args.extrinsic) if args.extrinsic else None
    cleaning = CleaningOptions(max_reprojection_error=args.max_reprojection, max_jump=args.max_jump,
                               max_gap=args.max_gap)
    filtering = FilterOptions(method=args.filter, savgol_window=args.savgol_window,
                              savgol_order=args.savgol_order, lowpass_cutoff=args.cutoff)
    progress = stderr_progress(args.progress_every) if args.progress_every > 0 else None
    recording = record(args.source, camera, board, extrinsic=extrinsic, start=args.start, end=args.end,
                       cleaning=cleaning, filtering=filtering, long_gap=args.long_gaps,
                       min_markers=args.min_markers, progress=progress)
    for warning in recording.warnings:
        print(f"wbqp: warning: {warning}", file=sys.stderr)
    paths = save_recording(recording, args.output)
    summary = recording.summary() | {"frame": recording.frame, "written": [str(p) for p in paths]}
    text = (f"{summary['frames']} frames, {summary['samples']} samples in {recording.frame}: "
            f"{summary['dropped']} dropped, {summary['rejected']} rejected, {summary['interpolated']} interpolated, "
            f"{len(summary['long_gaps'])} long gaps; {summary['processing_fps']} fps\n"
            + "\n".join(f"wrote {p}" for p in paths))
    emit(args, summary, text)
    return 0


def _synth(args: argparse.Namespace) -> int:
    _quiet_opencv()
    from wbqp.cli import emit
    from wbqp.record.models import load_board, load_camera, load_extrinsic
    from wbqp.record.synth import parse_noise, render_demo

    noise = parse_noise(args.noise)
    camera = load_camera(args.camera)
    board = load_board(args.board)
    extrinsic = load_extrinsic(args.extrinsic) if args.extrinsic else None
    result = render_demo(args.trajectory, camera, board, args.output, extrinsic=extrinsic, seed=args.seed,
                         noise=noise, codec=args.codec, truth_path=args.truth)
    n = len(result.truth["timestamps"])
    data = {"video": str(result.video), "truth": str(result.truth_path), "frames": n,
            "hidden_frames": len(result.truth["hidden_frames"])}
    emit(args, data, f"wrote {result.video} ({n} frames, {data['hidden_frames']} without the board) and "
                     f"{result.truth_path}")
    return 0
