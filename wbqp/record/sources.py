"""Frame sources for the recorder: a video file, a folder of images (sorted by name) or a camera index.

Every source yields ``(frame_index, gray_image)``; frame ``k`` is at time ``k / fps`` [s]. Opening errors
name the source and what was expected.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wbqp.errors import InputError

#: Image file name endings read from a folder source.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")
#: Frames decoded ahead by the reader thread (decoding overlaps tracking; memory = depth frames).
PREFETCH_DEPTH = 8
_END = object()


@dataclass
class FrameSource:
    """An opened source. ``total`` is the frame count when known (files, folders), else None (camera)."""

    name: str
    kind: str
    total: int | None
    size: tuple[int, int]
    native_fps: float | None
    _frames: Iterator[tuple[int, np.ndarray]] = field(repr=False)
    _close: object = field(default=None, repr=False)

    _stop: threading.Event = field(default_factory=threading.Event, repr=False)
    _thread: threading.Thread | None = field(default=None, repr=False)

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        """Frames in order, decoded by a reader thread up to :data:`PREFETCH_DEPTH` frames ahead (OpenCV releases the
        GIL while decoding, so decoding and tracking run on two cores). A reader error is raised here."""
        buffer: queue.Queue = queue.Queue(maxsize=PREFETCH_DEPTH)

        def put(item: object) -> bool:
            while not self._stop.is_set():
                try:
                    buffer.put(item, timeout=0.1)
                    return True
                except queue.Full:
                    continue
            return False

        def reader() -> None:
            try:
                for item in self._frames:
                    if not put(item):
                        return
                put(_END)
            except BaseException as exc:  # noqa: BLE001 - handed to the consumer, re-raised there
                put(exc)

        self._thread = threading.Thread(target=reader, name=f"wbqp-reader {self.name}", daemon=True)
        self._thread.start()
        while True:
            item = buffer.get()
            if item is _END:
                return
            if isinstance(item, BaseException):
                raise item
            yield item

    def close(self) -> None:
        """Stop the reader thread and release the capture device or file."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        if self._close is not None:
            self._close()


def _gray(image: np.ndarray) -> np.ndarray:
    import cv2

    if image.ndim == 2:
        return image
    if image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY)
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def _video_frames(cap, first: int, last: int | None, first_frame: np.ndarray | None
                  ) -> Iterator[tuple[int, np.ndarray]]:
    k = first
    if first_frame is not None:
        yield k, _gray(first_frame)
        k += 1
    while last is None or k <= last:
        ok, frame = cap.read()
        if not ok:
            return
        yield k, _gray(frame)
        k += 1


def open_source(source: str | int | Path, start_frame: int = 0, end_frame: int | None = None) -> FrameSource:
    """Open ``source`` and position it at ``start_frame``; frames after ``end_frame`` (inclusive bound) are not read.

    ``source``: an existing video file, an existing folder of images, or a camera index (an int or a string of
    digits). Raises :class:`InputError` naming the source when it does not exist, cannot be opened (unknown
    codec, not a video), yields no frame, or is an empty folder.
    """
    import cv2

    text = str(source)
    if isinstance(source, int) or (isinstance(source, str) and text.isdigit() and not Path(text).exists()):
        return _open_camera(int(text), start_frame, end_frame)
    path = Path(text)
    if not path.exists():
        raise InputError(f"{path}: no such video file, image folder or camera index")
    if path.is_dir():
        return _open_folder(path, start_frame, end_frame)
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise InputError(f"{path}: cannot open as a video (unknown container or a codec OpenCV cannot decode; "
                         "expected e.g. MJPG .avi or mp4v .mp4)")
    total = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    native_fps = float(cap.get(cv2.CAP_PROP_FPS)) or None
    if 0 < total <= start_frame:
        cap.release()
        raise InputError(f"{path}: the start is frame {start_frame} but the video has {total} frames")
    if start_frame > 0:
        cap.set(cv2.CAP_PROP_POS_FRAMES, start_frame)
    ok, frame = cap.read()
    if not ok or frame is None:
        cap.release()
        where = f" at frame {start_frame}" if start_frame else ""
        raise InputError(f"{path}: no frame could be decoded{where} (corrupt file or unsupported codec)")
    size = (frame.shape[1], frame.shape[0])
    last = end_frame if total <= 0 else (total - 1 if end_frame is None else min(end_frame, total - 1))
    count = None if last is None else max(0, last - start_frame + 1)
    return FrameSource(str(path), "video", count, size, native_fps,
                       _video_frames(cap, start_frame, last, frame), cap.release)


def _open_camera(index: int, start_frame: int, end_frame: int | None) -> FrameSource:
    import cv2

    if end_frame is None:
        raise InputError(f"camera {index}: a live camera needs an end time (--end SECONDS)")
    cap = cv2.VideoCapture(index)
    if not cap.isOpened():
        raise InputError(f"camera {index}: cannot open the camera (no such device or it is busy)")
    ok, frame = cap.read()
    if not ok or frame is None:
        cap.release()
        raise InputError(f"camera {index}: the camera opened but delivered no frame")
    size = (frame.shape[1], frame.shape[0])
    for _ in range(start_frame):
        cap.read()
    return FrameSource(f"camera {index}", "camera", end_frame - start_frame + 1, size,
                       float(cap.get(cv2.CAP_PROP_FPS)) or None,
                       _video_frames(cap, start_frame, end_frame, None), cap.release)


def _folder_frames(files: list[Path], start: int) -> Iterator[tuple[int, np.ndarray]]:
    import cv2

    for k, f in enumerate(files, start=start):
        image = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise InputError(f"{f}: cannot read the image (corrupt or unsupported format)")
        yield k, _gray(image)


def _open_folder(path: Path, start_frame: int, end_frame: int | None) -> FrameSource:
    import cv2

    files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise InputError(f"{path}: the folder holds no image (expected files ending in "
                         f"{', '.join(IMAGE_SUFFIXES)})")
    last = len(files) - 1 if end_frame is None else min(end_frame, len(files) - 1)
    chosen = files[start_frame:last + 1]
    if not chosen:
        raise InputError(f"{path}: no image in the requested range (the folder holds {len(files)} images)")
    first = cv2.imread(str(chosen[0]), cv2.IMREAD_UNCHANGED)
    if first is None:
        raise InputError(f"{chosen[0]}: cannot read the image (corrupt or unsupported format)")
    return FrameSource(str(path), "folder", len(chosen), (first.shape[1], first.shape[0]), None,
                       _folder_frames(chosen, start_frame))
