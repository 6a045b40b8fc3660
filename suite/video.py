"""Episode videos: the first-person RGB view beside a top-down map with reference and trajectory."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from scenes.categories import CLASS_COLOURS


class EpisodeVideo:
    def __init__(self, semantic: np.ndarray, origin: tuple[float, float], res: float, reference: np.ndarray | None,
                 height: int = 224) -> None:
        self.base = np.flipud(np.array(CLASS_COLOURS, np.uint8)[semantic]).copy()  # +y up
        self.origin, self.res, self.h0 = origin, res, semantic.shape[0]
        self.scale = height / self.base.shape[0]
        self.size = (max(1, int(self.base.shape[1] * self.scale)), height)
        self.base = cv2.resize(self.base, self.size, interpolation=cv2.INTER_NEAREST)
        if reference is not None:
            cv2.polylines(self.base, [self._px(np.asarray(reference)[:, :2])], False, (40, 90, 255), 2, cv2.LINE_AA)
        self.frames: list[np.ndarray] = []

    def _px(self, xy: np.ndarray) -> np.ndarray:
        j = (xy[:, 0] - self.origin[0]) / self.res * self.scale
        i = (self.h0 - (xy[:, 1] - self.origin[1]) / self.res) * self.scale
        return np.stack([j, i], -1).round().astype(np.int32).reshape(-1, 1, 2)

    def add(self, rgb: np.ndarray, trajectory: list[list[float]]) -> None:
        m = self.base.copy()
        pts = self._px(np.asarray(trajectory)[:, :2])
        cv2.polylines(m, [pts], False, (230, 30, 30), 2, cv2.LINE_AA)
        cv2.circle(m, tuple(int(v) for v in pts[-1, 0]), 4, (230, 30, 30), -1)
        rgb = cv2.resize(rgb, (rgb.shape[1] * self.size[1] // rgb.shape[0], self.size[1]))
        self.frames.append(np.concatenate([rgb, m], 1))

    def write(self, path: Path, fps: int = 8) -> None:
        if not self.frames:
            return
        h, w = self.frames[0].shape[:2]
        tmp = Path(path).with_suffix(".tmp.mp4")
        out = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
        for f in self.frames:
            out.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
        out.release()
        tmp.replace(path)
