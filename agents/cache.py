"""LMDB trajectory cache: frozen-encoder features of whole trajectories, never images.

VLN-CE's DAgger trainer renders each trajectory once, runs the frozen encoders once, and
trains many epochs on the stored outputs; we do the same. One key per trajectory
(``%09d`` of its insertion index, so keys sort in insertion order and "the first n" is a
prefix), the value is a compressed ``.npz`` of that trajectory's arrays (features in fp16,
actions / targets in small integer or float types). ``.npz`` loads with
``allow_pickle=False``, so a cache can be read without executing anything it contains. A
teacher-forcing trajectory of another instruction on an already collected path is stored as
an alias of that record plus its own tokens (:meth:`TrajectoryCache.append_alias`).

Sizing (measured on r2r_mini): compressed, a step costs about 4 KB for Seq2Seq (pooled RGB,
depth vector, 64x7x7 depth map) and about 15 KB for CMA / LAW (plus the 256x7x7 RGB map), so
an 80-step trajectory is 0.3 MB / 1.2 MB. The paper schedule (teacher forcing on ~157 k
augmented episodes plus 10 x 5,000 DAgger episodes) would need ~60 GB for Seq2Seq and ~250 GB
for CMA: more than this disk holds, which is why the RGB map is stored only for agents that
attend over it and ``map_size`` is configurable (LMDB reserves address space only; the file
grows with the data).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Iterator

import lmdb
import numpy as np

__all__ = ["TrajectoryCache", "encode_trajectory", "decode_trajectory"]

_COUNT_KEY = b"__count__"
_ALIAS_KEY = "__alias_back__"   # an alias record: how many records back its base trajectory is


def encode_trajectory(traj: dict[str, np.ndarray]) -> bytes:
    """Arrays -> compressed npz bytes (floating arrays stored as fp16 to halve the size)."""
    buf = io.BytesIO()
    arrays = {k: (v.astype(np.float16) if np.issubdtype(v.dtype, np.floating) and k != "progress" else v)
              for k, v in traj.items()}
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def decode_trajectory(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


class TrajectoryCache:
    """Append-only store of trajectories with a prefix truncation for resuming.

    A run that is killed while collecting may leave trajectories the run state does not know
    about; ``truncate(n)`` drops everything after the first ``n`` so the resumed run
    collects them again and the cache matches an uninterrupted run exactly.
    """

    def __init__(self, path: str | Path, map_size: int = 2 ** 36, readonly: bool = False) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        # locking on for readers too: a run copies another's cache while that run may be appending
        # (its DAgger stage), and an unregistered reader's pages may be reused under it
        self.env = lmdb.open(str(self.path), map_size=int(map_size), subdir=True, readonly=readonly,
                             lock=True, readahead=False, meminit=False, max_dbs=0)

    def __len__(self) -> int:
        with self.env.begin() as txn:
            v = txn.get(_COUNT_KEY)
        return int(v) if v is not None else 0

    @staticmethod
    def _key(i: int) -> bytes:
        return b"%09d" % i

    def append(self, traj: dict[str, np.ndarray]) -> int:
        """Store one trajectory; returns its index. Count and data commit in one transaction."""
        data = encode_trajectory(traj)
        with self.env.begin(write=True) as txn:
            v = txn.get(_COUNT_KEY)
            i = int(v) if v is not None else 0
            txn.put(self._key(i), data)
            txn.put(_COUNT_KEY, str(i + 1).encode())
        return i

    def append_alias(self, base: int, overrides: dict[str, np.ndarray]) -> int:
        """Store a trajectory that is the earlier one at index ``base`` but for ``overrides``
        (another instruction's tokens on the same path, say) without storing its features
        again; returns its index. The alias records how far back its base is, so a copied
        prefix (:meth:`extend_from`) or a truncated one (:meth:`truncate`) keeps it valid."""
        i = len(self)
        if not 0 <= base < i:
            raise KeyError(f"alias of trajectory {base}: the cache {self.path} holds {i}")
        return self.append({_ALIAS_KEY: np.asarray(i - base, np.int64), **overrides})

    def get(self, i: int) -> dict[str, np.ndarray]:
        with self.env.begin() as txn:
            data = txn.get(self._key(int(i)))
        if data is None:
            raise KeyError(f"trajectory {i} is not in the cache {self.path} ({len(self)} stored)")
        traj = decode_trajectory(data)
        if _ALIAS_KEY in traj:
            back = int(traj.pop(_ALIAS_KEY))
            traj = {**self.get(int(i) - back), **traj}
        return traj

    def extend_from(self, other: "TrajectoryCache", n: int, drop: tuple[str, ...] = ()) -> int:
        """Append the first ``n`` trajectories of another cache in one transaction (a run killed
        meanwhile has copied nothing): the stored bytes as they are, or re-encoded without the
        arrays named in ``drop`` (features this run does not read). Returns the new count."""
        if len(other) < n:
            raise KeyError(f"{other.path} holds {len(other)} trajectories, {n} were asked for")
        with other.env.begin() as src, self.env.begin(write=True) as txn:
            v = txn.get(_COUNT_KEY)
            i = int(v) if v is not None else 0
            for j in range(n):
                data = src.get(self._key(j))
                if drop:
                    traj = decode_trajectory(data)
                    if _ALIAS_KEY not in traj:   # an alias holds no features to drop
                        data = encode_trajectory({k: a for k, a in traj.items() if k not in drop})
                txn.put(self._key(i + j), data)
            txn.put(_COUNT_KEY, str(i + n).encode())
        return i + n

    def truncate(self, n: int) -> int:
        """Keep the first ``n`` trajectories; returns how many were dropped."""
        total = len(self)
        if total <= n:
            return 0
        with self.env.begin(write=True) as txn:
            for i in range(n, total):
                txn.delete(self._key(i))
            txn.put(_COUNT_KEY, str(n).encode())
        return total - n

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        for i in range(len(self)):
            yield self.get(i)

    def nbytes(self) -> int:
        """Bytes of stored values (what the data costs on disk, without LMDB overhead)."""
        total = 0
        with self.env.begin() as txn:
            for k, v in txn.cursor():
                if k != _COUNT_KEY:
                    total += len(v)
        return total

    def close(self) -> None:
        self.env.close()
