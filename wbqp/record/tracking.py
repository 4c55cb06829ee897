"""Per-frame board pose: ArUco detection, board point matching and PnP (OpenCV 5 API, SPEC section 3).

For one gray image: ``ArucoDetector.detectMarkers`` (sub-pixel corner refinement) -> keep the board's ids ->
``GridBoard.matchImagePoints`` -> ``cv2.solvePnP`` (IPPE for the planar board, then Levenberg-Marquardt
refinement of the reprojection error) -> ``T_camera_board``. The reprojection error
e = sqrt(mean_i |u_i - proj(K, dist, T, X_i)|^2) [px] is returned for outlier rejection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbqp.errors import InputError
from wbqp.record.models import BoardModel, CameraModel

#: Fewest markers for which the corner-shrink compensation is identifiable (it needs distances between markers).
SHRINK_MIN_MARKERS = 4
#: Alternations pose / offset of the compensation (it converges in 2-3).
SHRINK_ITERATIONS = 3

#: Region tracking: the search region is the board's last image bounding box enlarged by this fraction of its size
#: on each side, plus ROI_MIN_PAD pixels.
ROI_MARGIN = 0.3
ROI_MIN_PAD = 24

#: Corner refinement methods by name (``cv2.aruco.CORNER_REFINE_*``).
CORNER_REFINEMENTS = ("subpix", "none", "contour", "apriltag")


@dataclass(frozen=True)
class BoardObservation:
    """The board seen in one frame: ``rvec``/``tvec`` of ``T_camera_board`` (OpenCV convention, tvec [m]),
    ``reprojection_error`` [px] (RMS over the matched corners) and the number of board markers used."""

    rvec: np.ndarray
    tvec: np.ndarray
    reprojection_error: float
    n_markers: int


class BoardTracker:
    """Detects the board in gray images and returns its pose in the camera frame.

    ``min_markers``: fewer detected board markers count as "no board" (one marker gives an ambiguous pose).
    ``corner_refinement``: one of :data:`CORNER_REFINEMENTS` (``subpix`` is the accurate and fast choice).
    ``shrink_compensation``: estimate a common corner offset with the pose (see :meth:`_compensate_shrink`).
    ``roi_tracking``: search the next frame first in the region around the board's last pose (enlarged by
    :data:`ROI_MARGIN`), and in the whole image when that finds fewer markers than the last frame had.

    Adaptive thresholding runs at two window sizes (5 and 21 px) instead of OpenCV's three (3, 13, 23): about 1.4 x
    faster at the same detection rate and accuracy on the benchmark videos.
    """

    def __init__(self, camera: CameraModel, board: BoardModel, *, min_markers: int = 2,
                 corner_refinement: str = "subpix", shrink_compensation: bool = True, roi_tracking: bool = True):
        import cv2

        if corner_refinement not in CORNER_REFINEMENTS:
            raise InputError(f"corner_refinement: expected one of {list(CORNER_REFINEMENTS)}, "
                             f"got {corner_refinement!r}")
        if min_markers < 1:
            raise InputError(f"min_markers: expected an integer >= 1, got {min_markers}")
        self.camera = camera
        self.board = board
        self.min_markers = min_markers
        self.shrink_compensation = shrink_compensation
        self.roi_tracking = roi_tracking
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = getattr(cv2.aruco, f"CORNER_REFINE_{corner_refinement.upper()}")
        params.adaptiveThreshWinSizeMin = 5
        params.adaptiveThreshWinSizeMax = 21
        params.adaptiveThreshWinSizeStep = 16
        self._detector = cv2.aruco.ArucoDetector(board.dictionary_object(), params)
        self._board = board.cv_board()
        self._K = np.asarray(camera.K, dtype=np.float64)
        self._dist = np.asarray(camera.dist, dtype=np.float64)
        nx, ny = board.markers
        self._id_range = (board.first_id, board.first_id + nx * ny)
        self._all_corners = np.asarray(self._board.getObjPoints(), dtype=np.float64).reshape(-1, 3)
        self._roi: tuple[int, int, int, int] | None = None
        self._last_markers = 0

    def _detect(self, gray: np.ndarray) -> tuple[tuple, np.ndarray]:
        """Board markers (corners, ids) in ``gray``: in the tracked region first, else in the whole image."""
        if self._roi is not None:
            x0, y0, x1, y1 = self._roi
            corners, ids, _ = self._detector.detectMarkers(gray[y0:y1, x0:x1])
            corners, ids = self._board_only(corners, ids)
            if len(ids) >= self._last_markers:
                offset = np.array([x0, y0], dtype=np.float32)
                return tuple(c + offset for c in corners), ids
        corners, ids, _ = self._detector.detectMarkers(gray)
        return self._board_only(corners, ids)

    def _board_only(self, corners: tuple, ids: np.ndarray | None) -> tuple[tuple, np.ndarray]:
        if ids is None or len(ids) == 0:
            return (), np.zeros(0, dtype=np.int32)
        ids = np.asarray(ids).reshape(-1)
        keep = (ids >= self._id_range[0]) & (ids < self._id_range[1])
        return tuple(c for c, k in zip(corners, keep) if k), ids[keep]

    def _track_region(self, rvec: np.ndarray, tvec: np.ndarray, n_markers: int) -> None:
        """Remember where the board is: the bounding box of its projected corners, enlarged by ROI_MARGIN."""
        import cv2

        if not self.roi_tracking:
            return
        proj, _ = cv2.projectPoints(self._all_corners, rvec, tvec, self._K, self._dist)
        proj = proj.reshape(-1, 2)
        lo, hi = proj.min(axis=0), proj.max(axis=0)
        pad = ROI_MARGIN * (hi - lo) + ROI_MIN_PAD
        w, h = self.camera.size
        x0, y0 = np.floor(np.maximum(lo - pad, 0)).astype(int)
        x1, y1 = np.ceil(np.minimum(hi + pad, [w, h])).astype(int)
        self._roi = (int(x0), int(y0), int(x1), int(y1)) if x1 - x0 > 16 and y1 - y0 > 16 else None
        self._last_markers = n_markers

    def observe(self, gray: np.ndarray) -> BoardObservation | None:
        """The board's pose in ``gray`` (uint8 image), or None when fewer than ``min_markers`` markers are found."""
        import cv2

        corners, ids = self._detect(gray)
        self._roi = None
        n_markers = len(ids)
        if n_markers < self.min_markers:
            return None
        obj, img = self._board.matchImagePoints(corners, ids.reshape(-1, 1))
        if obj is None or len(obj) < 4:
            return None
        obj = obj.reshape(-1, 3).astype(np.float64)
        img = img.reshape(-1, 2).astype(np.float64)
        ok, rvec, tvec = cv2.solvePnP(obj, img, self._K, self._dist, flags=cv2.SOLVEPNP_IPPE)
        if not ok:
            return None
        rvec, tvec = cv2.solvePnPRefineLM(obj, img, self._K, self._dist, rvec, tvec)
        if self.shrink_compensation and n_markers >= SHRINK_MIN_MARKERS:
            img, rvec, tvec = self._compensate_shrink(obj, img, rvec, tvec)
        proj, _ = cv2.projectPoints(obj, rvec, tvec, self._K, self._dist)
        err = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img) ** 2, axis=1))))
        self._track_region(rvec, tvec, n_markers)
        return BoardObservation(rvec.reshape(3), tvec.reshape(3), err, n_markers)

    def _compensate_shrink(self, obj: np.ndarray, img: np.ndarray, rvec: np.ndarray, tvec: np.ndarray
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Estimate the pose jointly with a common outward corner offset delta [px] of every marker.

        Sub-pixel refinement places the corners of a black square systematically inside it (by 0.1-0.3 px,
        growing as markers get smaller), which biases the depth by about +0.1 %. Model: detected corner
        u_ij = proj(X_ij) - delta d_ij, d_ij = the unit image direction from marker i's centre to its corner j.
        Alternate: pose by LM on u_ij + delta d_ij, then delta += mean_ij (proj(X_ij) - u_ij - delta d_ij) . d_ij.
        The scale comes from the distances between markers, which delta does not change.
        """
        import cv2

        quad = img.reshape(-1, 4, 2)
        d = quad - quad.mean(axis=1, keepdims=True)
        d = (d / np.linalg.norm(d, axis=2, keepdims=True)).reshape(-1, 2)
        delta = 0.0
        for _ in range(SHRINK_ITERATIONS):
            shifted = img + delta * d
            rvec, tvec = cv2.solvePnPRefineLM(obj, shifted, self._K, self._dist, rvec, tvec)
            proj, _ = cv2.projectPoints(obj, rvec, tvec, self._K, self._dist)
            delta += float(np.mean(np.sum((proj.reshape(-1, 2) - shifted) * d, axis=1)))
        return img + delta * d, rvec, tvec
