"""Synthetic demonstrations with a known truth: the board rendered along a pose trajectory into a video.

Image formation per frame (SPEC section 3), all seeded from one ``numpy`` Generator:

1. pose: the trajectory (CSV rows t, x, y, z, qx, qy, qz, qw, in ``base_link`` with an extrinsic, else in the camera
   frame) sampled at t_k = t_0 + k / fps (positions linearly, orientations by slerp), then hand-shake jitter
   p_k += dp_k, R_k <- exp([dtheta_k]) R_k, where dp, dtheta are sums of sinusoids in a tremor band;
2. geometry: a homography warp of a mip-mapped board texture under the pinhole model,
   u ~ S K [r1 r2 t] [x y 1]^T for board-plane points (x, y), rendered ``supersample`` times finer and
   area-averaged (anti-aliasing), composited over a random background; OpenCV lens distortion applied by a
   remap when ``dist`` is not zero;
3. photometry: optional occluders, a lighting change (slow global gain and a gradient), Gaussian blur,
   additive Gaussian pixel noise.

The ground truth YAML is a demo YAML of :mod:`wbqp.dmp` (``frame``, ``timestamps``, ``positions``, ``orientations``:
the pose actually rendered); under ``meta`` it holds ``intended_positions``/``intended_orientations`` (the trajectory
before jitter), ``camera_positions``/``camera_orientations`` (the rendered pose in the camera frame),
``visible_markers`` per frame, ``hidden_frames`` (fewer than two markers fully visible) and ``occluded_frames``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from wbqp.config import check_range
from wbqp.errors import ConfigError, InputError
from wbqp.io import atomic_path, write_yaml_atomic
from wbqp.ranges import RANGES
from wbqp.record.models import BoardModel, CameraModel
from wbqp.record.poses import Pose, compose, continuous_quaternions, interpolate_poses

#: Default codec per video file ending.
#: the largest anti-aliasing factor of the warp (its texture and image grow with its square)
MAX_SUPERSAMPLE = 8
CODECS_BY_SUFFIX = {".avi": "MJPG", ".mp4": "mp4v", ".mov": "mp4v", ".mkv": "FFV1"}


@dataclass(frozen=True)
class SynthNoise:
    """Image and motion disturbances of the renderer (all optional; zero disables one).

    ``blur``: Gaussian blur sigma [px]; ``pixel``: additive noise std [gray levels of 255];
    ``lighting``: relative amplitude of the gain change over time and across the image;
    ``background``: random textured background (else uniform gray); ``occlusion``: random occluders per second
    (each hides 30-100 % of the board for 0.1-0.4 s); ``jitter``: hand-shake position RMS per axis [m];
    ``jitter_rotation``: hand-shake rotation RMS per axis [deg]; ``jitter_low``/``jitter_high``: tremor band [Hz];
    ``supersample``: anti-aliasing factor of the warp.
    """

    blur: float = 0.6
    pixel: float = 2.0
    lighting: float = 0.15
    background: bool = True
    occlusion: float = 0.0
    jitter: float = 0.0
    jitter_rotation: float = 0.0
    jitter_low: float = 4.0
    jitter_high: float = 10.0
    supersample: int = 2


@dataclass(frozen=True)
class Occlusion:
    """An occluder from ``start`` to ``end`` [s] hiding the fraction ``cover`` (0..1] of the board's image width."""

    start: float
    end: float
    cover: float = 1.0


@dataclass
class SynthResult:
    """What :func:`render_demo` wrote: the video, the truth YAML and the truth itself (a dict of lists)."""

    video: Path
    truth_path: Path
    truth: dict = field(repr=False)


#: the quantity (:data:`wbqp.ranges.RANGES`) of each numeric ``--noise`` key
NOISE_QUANTITIES = {"blur": "blur", "pixel": "gray_level", "lighting": "ratio", "occlusion": "frequency",
                    "jitter": "length", "jitter_rotation": "angle_deg", "jitter_low": "frequency",
                    "jitter_high": "frequency"}


def parse_noise(items: Sequence[str]) -> SynthNoise:
    """``["blur=1.0", "jitter=0.002", "background=false"]`` -> :class:`SynthNoise` (unknown keys are errors; each
    number finite, >= 0 and within the sane range of its quantity, :data:`NOISE_QUANTITIES`)."""
    fields = {f.name: f for f in dataclasses.fields(SynthNoise)}
    values: dict[str, object] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or key not in fields:
            raise InputError(f"--noise {item!r}: expected KEY=VALUE with KEY one of {sorted(fields)}")
        kind = type(getattr(SynthNoise(), key))
        try:
            if kind is bool:
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                values[key] = text.lower() in ("true", "1", "yes")
            else:
                values[key] = kind(text)
        except ValueError:
            raise InputError(f"--noise {item!r}: expected a {kind.__name__} value for {key}") from None
        if kind is not bool and not (math.isfinite(values[key]) and values[key] >= 0):  # type: ignore[arg-type]
            raise InputError(f"--noise {item!r}: expected a finite value >= 0")
        why = RANGES[NOISE_QUANTITIES[key]].violation(values[key]) if key in NOISE_QUANTITIES else None
        if why:
            raise InputError(f"--noise {item!r}: {why}")
    noise = SynthNoise(**values)  # type: ignore[arg-type]
    if not 1 <= noise.supersample <= MAX_SUPERSAMPLE:
        raise InputError(f"--noise supersample: expected an integer from 1 to {MAX_SUPERSAMPLE} (the limit: the warp "
                         f"renders supersample^2 times the camera's pixels), got {noise.supersample}")
    return noise


#: the quantities of a TRAJ.csv row t, x, y, z, qx, qy, qz, qw
TRAJECTORY_QUANTITIES = ("time", "position", "position", "position", *("quaternion",) * 4)


def load_trajectory_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read TRAJ.csv: rows ``t, x, y, z, qx, qy, qz, qw`` (an optional header line; t [s] increasing, x y z [m]).

    Returns (t (n,), positions (n x 3), unit quaternions (n x 4)).
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(p, None, "trajectory CSV does not exist")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(p, None, f"cannot read the file as UTF-8 text ({exc})") from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            values = [float(c) for c in line.split(",")]
        except ValueError:
            if not rows and any(c.strip().lower() == "t" for c in line.split(",")):
                continue
            raise ConfigError(p, f"line {number}", f"expected 8 numbers t,x,y,z,qx,qy,qz,qw, got {line!r}") from None
        if len(values) != 8 or not np.all(np.isfinite(values)):
            raise ConfigError(p, f"line {number}", f"expected 8 finite numbers t,x,y,z,qx,qy,qz,qw, got {line!r}")
        check_range(np.array(values), TRAJECTORY_QUANTITIES, p, f"line {number}")
        rows.append(values)
    if len(rows) < 2:
        raise ConfigError(p, None, "expected at least 2 trajectory rows t,x,y,z,qx,qy,qz,qw")
    data = np.array(rows)
    t = data[:, 0]
    if np.any(np.diff(t) <= 0):
        raise ConfigError(p, "t", "expected strictly increasing times")
    q = data[:, 4:8]
    norms = np.linalg.norm(q, axis=1)
    if np.any(norms < 1e-9):
        raise ConfigError(p, "qx,qy,qz,qw", "expected non-zero quaternions")
    return t, data[:, 1:4], continuous_quaternions(q / norms[:, None])


def save_trajectory_csv(path: str | Path, t: np.ndarray, positions: np.ndarray, quaternions: np.ndarray) -> None:
    """Write TRAJ.csv (header ``t,x,y,z,qx,qy,qz,qw``) atomically."""
    from wbqp.io import write_text_atomic

    rows = ["t,x,y,z,qx,qy,qz,qw"]
    for ti, p, q in zip(t, positions, quaternions):
        rows.append(",".join(f"{v:.9g}" for v in (ti, *p, *q)))
    write_text_atomic(path, "\n".join(rows) + "\n")


def hand_shake(n: int, fps: float, amplitude: float, band: tuple[float, float], rng: np.random.Generator,
               n_components: int = 6) -> np.ndarray:
    """Tremor-like disturbance (n x 3): per axis a sum of sinusoids with random frequencies in ``band`` [Hz] and
    phases, d(t) = sum_j a sin(2 pi f_j t + phi_j), scaled to an RMS of ``amplitude`` per axis."""
    if amplitude <= 0 or n == 0:
        return np.zeros((n, 3))
    t = np.arange(n) / fps
    freqs = rng.uniform(band[0], band[1], size=(3, n_components))
    phases = rng.uniform(0, 2 * np.pi, size=(3, n_components))
    d = np.sin(2 * np.pi * freqs[:, :, None] * t[None, None, :] + phases[:, :, None]).sum(axis=1).T
    rms = np.sqrt(np.mean(d ** 2, axis=0))
    return d * (amplitude / np.where(rms > 0, rms, 1.0))


class BoardRenderer:
    """Renders the board at a pose ``T_camera_board`` into a gray pinhole image of the camera's size.

    The texture is the board printed with a white margin (``margin`` [m], default half a marker), stored as a
    pyramid of area-averaged levels so that each warp samples a level close to the output resolution.
    """

    def __init__(self, camera: CameraModel, board: BoardModel, *, supersample: int = 2,
                 margin: float | None = None):
        import cv2

        self.camera = camera
        self.board = board
        self.ss = int(supersample)
        fx = float(max(camera.K[0, 0], camera.K[1, 1]))
        ppm = 250.0
        while ppm < 2.0 * fx * self.ss / 0.25:
            ppm *= 2.0
        n_levels = int(np.log2(ppm / 250.0)) + 1
        margin = board.marker_length / 2 if margin is None else margin
        m_px = round(margin * ppm)
        bw, bh = board.size
        block = 2 ** (n_levels - 1)
        w = int(np.ceil((bw * ppm + 2 * m_px) / block) * block)
        h = int(np.ceil((bh * ppm + 2 * m_px) / block) * block)
        tex = np.full((h, w), 255, dtype=np.uint8)
        cv_board = board.cv_board()
        dictionary = board.dictionary_object()
        cells = dictionary.markerSize + 2
        for marker_id, corners in zip(np.asarray(cv_board.getIds()).reshape(-1), cv_board.getObjPoints()):
            c = np.asarray(corners)
            x0, y0 = round(float(c[:, 0].min()) * ppm) + m_px, round(float(c[:, 1].min()) * ppm) + m_px
            x1, y1 = round(float(c[:, 0].max()) * ppm) + m_px, round(float(c[:, 1].max()) * ppm) + m_px
            bits = cv2.aruco.generateImageMarker(dictionary, int(marker_id), cells, borderBits=1)
            tex[y0:y1, x0:x1] = cv2.resize(bits, (x1 - x0, y1 - y0), interpolation=cv2.INTER_NEAREST)
        self._levels = [tex]
        self._ppm = [ppm]
        for _ in range(n_levels - 1):
            prev = self._levels[-1]
            self._levels.append(cv2.resize(prev, (prev.shape[1] // 2, prev.shape[0] // 2),
                                           interpolation=cv2.INTER_AREA))
            self._ppm.append(self._ppm[-1] / 2.0)
        self._masks = [np.full_like(level, 255) for level in self._levels]
        self._origin = m_px / ppm
        tw, th = w / ppm - self._origin, h / ppm - self._origin
        self._outline = np.array([[-self._origin, -self._origin, 0], [tw, -self._origin, 0], [tw, th, 0],
                                  [-self._origin, th, 0]])
        self._corners = np.asarray(cv_board.getObjPoints(), dtype=np.float64)
        s = float(self.ss)
        self._S = np.array([[s, 0, (s - 1) / 2], [0, s, (s - 1) / 2], [0, 0, 1.0]])
        self._distort_map = self._make_distort_map() if camera.has_distortion else None

    def _make_distort_map(self) -> tuple[np.ndarray, np.ndarray]:
        """For each distorted pixel, the pinhole pixel it shows: K undistort(u_d) (for ``cv2.remap``)."""
        import cv2

        w, h = self.camera.size
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        und = cv2.undistortPoints(pts, self.camera.K, self.camera.dist, R=None, P=self.camera.K,
                                  criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-8))
        und = und.reshape(h, w, 2).astype(np.float32)
        return und[..., 0].copy(), und[..., 1].copy()

    def marker_corners_image(self, rotation: np.ndarray, translation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image points (markers x 4 x 2) [px] of the marker corners at ``T_camera_board`` and their depth [m]."""
        import cv2

        pts = self._corners.reshape(-1, 3)
        depth = (pts @ rotation.T + translation)[:, 2]
        rvec = cv2.Rodrigues(rotation)[0]
        img, _ = cv2.projectPoints(pts, rvec, translation.astype(np.float64), self.camera.K, self.camera.dist)
        return img.reshape(-1, 4, 2), depth.reshape(-1, 4)

    @staticmethod
    def faces_camera(rotation: np.ndarray, translation: np.ndarray) -> bool:
        """Whether the camera sees the printed side: the board's z axis (away from the print, as OpenCV's GridBoard
        object points define it) points away from the camera, ``R[:, 2] . t > 0`` for ``T_camera_board`` = (R, t)."""
        return float(rotation[:, 2] @ translation) > 0.0

    def render(self, rotation: np.ndarray, translation: np.ndarray, background: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """Board composited over ``background`` (float32 h x w, 0..255) at ``T_camera_board`` = (R, t).

        Returns the pinhole image (float32, before distortion and photometry) and the board's coverage
        alpha (float32 0..1). A board seen from its back (:meth:`faces_camera` false) is not drawn: its markers
        would otherwise appear mirrored, which no real board shows.
        """
        import cv2

        w, h = self.camera.size
        outline = self._outline @ rotation.T + translation
        if np.any(outline[:, 2] <= 0.05) or not self.faces_camera(rotation, translation):
            return background.copy(), np.zeros((h, w), np.float32)
        H = self._S @ self.camera.K @ np.column_stack([rotation[:, 0], rotation[:, 1], translation])
        # only the output pixels the texture can cover are rendered (its outline's bounding box + 2 px)
        proj = (self.camera.K @ outline.T).T
        uv = proj[:, :2] / proj[:, 2:3]
        x0, y0 = np.maximum(np.floor(uv.min(axis=0)).astype(int) - 2, 0)
        x1, y1 = np.minimum(np.ceil(uv.max(axis=0)).astype(int) + 3, [w, h])
        if x1 <= x0 or y1 <= y0:
            return background.copy(), np.zeros((h, w), np.float32)
        scale = self.ss * float(self.camera.K[0, 0]) / float(outline[:, 2].min())
        level = 0
        while level + 1 < len(self._levels) and self._ppm[level + 1] >= scale:
            level += 1
        ppm = self._ppm[level]
        A = np.array([[1 / ppm, 0, 0.5 / ppm - self._origin], [0, 1 / ppm, 0.5 / ppm - self._origin], [0, 0, 1]])
        shift = np.array([[1.0, 0, -x0 * self.ss], [0, 1.0, -y0 * self.ss], [0, 0, 1]])
        M = shift @ H @ A
        size = ((x1 - x0) * self.ss, (y1 - y0) * self.ss)
        tex = cv2.warpPerspective(self._levels[level], M, size, flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        alpha = cv2.warpPerspective(self._masks[level], M, size, flags=cv2.INTER_LINEAR,
                                    borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        if self.ss > 1:
            tex = cv2.resize(tex, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
            alpha = cv2.resize(alpha, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        a = np.zeros((h, w), np.float32)
        a[y0:y1, x0:x1] = alpha.astype(np.float32) * (1.0 / 255.0)
        image = background.copy()
        image[y0:y1, x0:x1] = background[y0:y1, x0:x1] * (1.0 - a[y0:y1, x0:x1]) + tex.astype(np.float32)
        return image, a

    def distort(self, image: np.ndarray) -> np.ndarray:
        """Apply the camera's lens distortion to a pinhole image (identity without distortion)."""
        import cv2

        if self._distort_map is None:
            return image
        return cv2.remap(image, self._distort_map[0], self._distort_map[1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)


def random_background(size: tuple[int, int], rng: np.random.Generator, textured: bool) -> np.ndarray:
    """A float32 background (h x w, 0..255): smooth random shading plus random gray rectangles, or uniform gray."""
    import cv2

    w, h = size
    if not textured:
        return np.full((h, w), 128.0, np.float32)
    coarse = rng.uniform(50, 200, size=(max(2, h // 40), max(2, w // 40))).astype(np.float32)
    bg = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    for _ in range(12):
        x0, y0 = int(rng.integers(0, w)), int(rng.integers(0, h))
        x1, y1 = x0 + int(rng.integers(w // 20, w // 4)), y0 + int(rng.integers(h // 20, h // 4))
        bg[y0:y1, x0:x1] = float(rng.uniform(30, 220))
    return np.clip(bg, 0, 255)


def _random_occlusions(duration: float, rate: float, rng: np.random.Generator) -> list[Occlusion]:
    out: list[Occlusion] = []
    if rate <= 0:
        return out
    t = float(rng.exponential(1.0 / rate))
    while t < duration:
        length = float(rng.uniform(0.1, 0.4))
        out.append(Occlusion(t, t + length, float(rng.uniform(0.3, 1.0))))
        t += length + float(rng.exponential(1.0 / rate))
    return out


def _default_codec(path: Path) -> str:
    codec = CODECS_BY_SUFFIX.get(path.suffix.lower())
    if codec is None:
        raise InputError(f"{path}: unknown video file ending; expected one of {sorted(CODECS_BY_SUFFIX)} "
                         "or pass a codec")
    return codec


def render_frames(t: np.ndarray, positions: np.ndarray, quaternions: np.ndarray, camera: CameraModel,
                  board: BoardModel, *, extrinsic: Pose | None = None, seed: int = 0,
                  noise: SynthNoise = SynthNoise(), occlusions: Sequence[Occlusion] = ()
                  ) -> tuple[dict, Iterator[np.ndarray]]:
    """Sample the trajectory at the camera's fps and render it.

    Returns the truth (a dict: timestamps, poses rendered and intended, visibility) and an iterator of gray uint8
    frames. Frame k shows the pose at t[0] + k / fps, for every k with that time <= t[-1] (within 1e-6 frame).
    ``truth["visible_markers"]`` (an int array) and ``truth["occluded_frames"]`` are filled while the frames are
    iterated.
    """
    import cv2

    rng = np.random.default_rng(seed)
    n = int(np.floor((t[-1] - t[0]) * camera.fps + 1e-6)) + 1
    times = np.minimum(t[0] + np.arange(n) / camera.fps, t[-1])
    pos_i, quat_i = interpolate_poses(t, positions, quaternions, times)
    band = (noise.jitter_low, noise.jitter_high)
    pos_r = pos_i + hand_shake(n, camera.fps, noise.jitter, band, rng)
    dtheta = hand_shake(n, camera.fps, np.deg2rad(noise.jitter_rotation), band, rng)
    quat_r = continuous_quaternions((Rotation.from_rotvec(dtheta) * Rotation.from_quat(quat_i)).as_quat())
    to_camera = extrinsic.inverse() if extrinsic is not None else Pose.identity()
    pos_c, quat_c = compose(to_camera, pos_r, quat_r)
    rot_c = Rotation.from_quat(quat_c).as_matrix()
    occl = list(occlusions) + _random_occlusions(float(times[-1] - times[0]), noise.occlusion, rng)
    renderer = BoardRenderer(camera, board, supersample=noise.supersample)
    background = random_background(camera.size, rng, noise.background)
    w, h = camera.size
    light_phase = float(rng.uniform(0, 2 * np.pi))
    light_freq = float(rng.uniform(0.1, 0.3))
    gx, gy = rng.normal(size=2)
    gradient = ((np.arange(w, dtype=np.float32) / w - 0.5) * gx)[None, :] \
        + ((np.arange(h, dtype=np.float32) / h - 0.5) * gy)[:, None]
    spatial_gain = (1.0 + noise.lighting * gradient).astype(np.float32)
    visible = np.zeros(n, dtype=int)
    occluded: list[int] = []
    pixel_noise_seeds = rng.integers(0, 2 ** 31, size=n)

    def frames() -> Iterator[np.ndarray]:
        for k in range(n):
            image, alpha = renderer.render(rot_c[k], pos_c[k], background)
            img_pts, depth = renderer.marker_corners_image(rot_c[k], pos_c[k])
            inside = ((img_pts[..., 0] >= 2) & (img_pts[..., 0] <= w - 3) & (img_pts[..., 1] >= 2)
                      & (img_pts[..., 1] <= h - 3) & (depth > 0.05)).all(axis=1)
            inside &= renderer.faces_camera(rot_c[k], pos_c[k])
            tk = times[k] - times[0]
            for oc in occl:
                if oc.start <= tk < oc.end and alpha.any():
                    cols = np.flatnonzero(alpha.max(axis=0) > 0)
                    rows = np.flatnonzero(alpha.max(axis=1) > 0)
                    x0, x1 = cols[0] - 4, cols[0] + int(np.ceil(oc.cover * (cols[-1] - cols[0] + 9)))
                    y0, y1 = max(rows[0] - 4, 0), rows[-1] + 5
                    image[y0:y1, max(x0, 0):x1] = 90.0
                    inside &= (img_pts[..., 0] > x1).all(axis=1)
                    if k not in occluded:
                        occluded.append(k)
            visible[k] = int(inside.sum())
            gain = 1.0 + noise.lighting * np.sin(2 * np.pi * light_freq * tk + light_phase)
            image = renderer.distort(cv2.multiply(image, spatial_gain, scale=float(gain)))
            if noise.blur > 0:
                image = cv2.GaussianBlur(image, (0, 0), noise.blur)
            if noise.pixel > 0:
                grain = np.random.default_rng(int(pixel_noise_seeds[k])).standard_normal(image.shape, np.float32)
                grain *= noise.pixel
                image += grain
            image += 0.5
            yield np.clip(image, 0, 255, out=image).astype(np.uint8)

    truth = {
        "frame": "base_link" if extrinsic is not None else "camera",
        "timestamps": (times - times[0]).tolist(),
        "positions": pos_r.tolist(),
        "orientations": quat_r.tolist(),
        "intended_positions": pos_i.tolist(),
        "intended_orientations": quat_i.tolist(),
        "camera_positions": pos_c.tolist(),
        "camera_orientations": quat_c.tolist(),
        "visible_markers": visible,
        "occluded_frames": occluded,
        "seed": int(seed),
        "noise": dataclasses.asdict(noise),
    }
    return truth, frames()


def _write_frame_folder(out: Path, frames: Iterator[np.ndarray]) -> None:
    """PNG frames ``frame_00000.png``... into the folder ``out``: rendered into a temporary folder beside it and moved
    in only when every frame was written (the old ``frame_*.png`` of ``out`` are then removed first)."""
    import cv2

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        for k, frame in enumerate(frames):
            if not cv2.imwrite(str(tmp / f"frame_{k:05d}.png"), frame):
                raise InputError(f"{out}: cannot write PNG frames there")
        out.mkdir(exist_ok=True)
        for old in out.glob("frame_*.png"):
            old.unlink()
        for new in sorted(tmp.iterdir()):
            os.replace(new, out / new.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def render_demo(trajectory: str | Path | tuple[np.ndarray, np.ndarray, np.ndarray], camera: CameraModel,
                board: BoardModel, output: str | Path, *, extrinsic: Pose | None = None, seed: int = 0,
                noise: SynthNoise = SynthNoise(), occlusions: Sequence[Occlusion] = (), codec: str | None = None,
                truth_path: str | Path | None = None) -> SynthResult:
    """Render a synthetic demonstration video and its ground-truth YAML (``<output>.truth.yaml`` by default).

    ``trajectory`` is a TRAJ.csv path or arrays (t, positions n x 3, quaternions n x 4). ``output`` is a video file
    (``.avi`` -> MJPG, ``.mp4`` -> mp4v unless ``codec`` says otherwise) or a folder (PNG frames
    ``frame_00000.png``..., see :func:`_write_frame_folder`). No output replaces an existing file unless the whole
    rendering succeeded.
    """
    import cv2

    if isinstance(trajectory, (str, Path)):
        t, positions, quaternions = load_trajectory_csv(trajectory)
    else:
        t, positions, quaternions = (np.asarray(a, dtype=float) for a in trajectory)
        quaternions = continuous_quaternions(quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True))
    out = Path(output)
    truth_file = Path(truth_path) if truth_path is not None else out.with_name(out.name + ".truth.yaml")
    truth, frames = render_frames(t, positions, quaternions, camera, board, extrinsic=extrinsic, seed=seed,
                                  noise=noise, occlusions=occlusions)
    if out.suffix == "":
        _write_frame_folder(out, frames)
    else:
        fourcc = codec or _default_codec(out)
        if len(fourcc) != 4:
            raise InputError(f"codec {fourcc!r}: expected a four-character code such as MJPG or mp4v")
        with atomic_path(out) as tmp:
            writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*fourcc), camera.fps, camera.size, True)
            if not writer.isOpened():
                raise InputError(f"{out}: cannot open a video writer with codec {fourcc} (H.264 cannot be written "
                                 "here; use MJPG with .avi or mp4v with .mp4)")
            try:
                for frame in frames:
                    writer.write(cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
            finally:
                writer.release()
    visible = truth["visible_markers"]
    truth["visible_markers"] = visible.tolist()
    truth["hidden_frames"] = np.flatnonzero(visible < 2).tolist()
    truth["video"] = out.name
    truth["camera"] = camera.source
    truth["board"] = board.source
    write_yaml_atomic(truth_file, truth_to_demo_yaml(truth))
    return SynthResult(out, truth_file, truth)


#: Keys of the truth that are demo keys of :mod:`wbqp.dmp` (the rest goes under ``meta``).
TRUTH_DEMO_KEYS = ("frame", "timestamps", "positions", "orientations")


def truth_to_demo_yaml(truth: dict) -> dict:
    """The truth as a demo YAML mapping (loadable by :func:`wbqp.dmp.load_demo`): the demo keys, the rest in
    ``meta``."""
    data = {k: truth[k] for k in TRUTH_DEMO_KEYS}
    data["dof_names"] = ["x", "y", "z"]
    data["meta"] = {k: v for k, v in truth.items() if k not in TRUTH_DEMO_KEYS}
    return data


def load_truth(path: str | Path) -> dict:
    """Read a truth YAML written by :func:`render_demo` back into the flat dict of :attr:`SynthResult.truth`."""
    from wbqp.config import load_yaml

    node = load_yaml(path)
    data = dict(node.data)
    meta = data.pop("meta", None) or {}
    data.pop("dof_names", None)
    return data | meta
