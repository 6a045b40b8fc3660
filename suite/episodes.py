"""Episodes in VLN-CE's R2R_VLNCE format, and the viewpoint graphs their paths live on.

A file is `{split}.json.gz` with `episodes` and `instruction_vocab`, plus `{split}_gt.json.gz`
with the oracle's `locations`, `actions` and `forward_steps`. Our world frame is MuJoCo's
(z up, heading 0 along +x); files we write say so with `"frame": "mujoco-z-up"`. Genuine
R2R_VLNCE files (habitat: y up, agents face -z) are converted on load.
"""

from __future__ import annotations

import gzip
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scenes.fileio import atomic_write
from scenes.navgrid import NavGrid
from suite.instructions import tokenize

FRAME = "mujoco-z-up"
MAX_TOKENS = 200
PAD, UNK = 0, 1


class EpisodeFileError(ValueError):
    """A malformed episode file; the message names the file and the field."""


def _quat_zw(yaw: float) -> tuple[float, float]:
    return round(math.sin(yaw / 2), 8), round(math.cos(yaw / 2), 8)


def canonical_yaw(yaw: float) -> float:
    """A yaw that survives the file round trip bit for bit: writing its rounded quaternion and
    reading it back gives the same float. Simulating GT from exactly this value (and from
    positions rounded as stored) is what makes GT actions replay to GT locations; the
    simulation is chaotic enough that a 1e-9 rad difference can end metres away."""
    for _ in range(20):
        z, w = _quat_zw(yaw)
        back = 2 * math.atan2(z, w)
        if back == yaw:
            return yaw
        yaw = back
    raise ValueError(f"yaw {yaw!r} has no stable quaternion round trip")


def canonical_position(p) -> list[float]:
    return [round(float(v), 4) for v in p]


@dataclass
class Episode:
    episode_id: str
    trajectory_id: int
    scene_id: str                  # house folder name, e.g. "house_0003"
    start_position: list[float]    # [x, y, z] on the floor
    start_yaw: float               # radians, 0 = +x
    goal: list[float] | None       # None in test files (goals live in the GT file)
    goal_radius: float
    geodesic_distance: float | None
    instruction_text: str
    instruction_tokens: list[int]
    reference_path: list[list[float]] | None
    info: dict[str, Any] = field(default_factory=dict)   # annotations agents never see

    @property
    def start_rotation(self) -> list[float]:
        """xyzw quaternion of the start heading about +z."""
        return [0.0, 0.0, *_quat_zw(self.start_yaw)]

    def to_json(self) -> dict[str, Any]:
        d = {
            "episode_id": self.episode_id, "trajectory_id": self.trajectory_id, "scene_id": self.scene_id,
            "start_position": [round(v, 4) for v in self.start_position], "start_rotation": self.start_rotation,
            "info": {"geodesic_distance": None if self.geodesic_distance is None else round(self.geodesic_distance, 4),
                     **self.info},
            "instruction": {"instruction_text": self.instruction_text, "instruction_tokens": self.instruction_tokens},
        }
        if self.goal is not None:
            d["goals"] = [{"position": [round(v, 4) for v in self.goal], "radius": self.goal_radius}]
        if self.reference_path is not None:
            d["reference_path"] = [[round(v, 4) for v in p] for p in self.reference_path]
        return d


@dataclass
class Vocab:
    words: list[str]

    def __post_init__(self) -> None:
        self.index = {w: i for i, w in enumerate(self.words)}

    @classmethod
    def build(cls, token_lists: list[list[str]], min_count: int = 1) -> "Vocab":
        counts: dict[str, int] = {}
        for toks in token_lists:
            for t in toks:
                counts[t] = counts.get(t, 0) + 1
        words = sorted(w for w, c in counts.items() if c >= min_count)
        return cls(["<PAD>", "<UNK>"] + words)

    def encode(self, tokens: list[str], length: int = MAX_TOKENS) -> list[int]:
        ids = [self.index.get(t, UNK) for t in tokens][:length]
        return ids + [PAD] * (length - len(ids))

    def to_json(self) -> dict[str, Any]:
        return {"word_list": self.words, "num_vocab": len(self.words), "PAD_INDEX": PAD, "UNK_INDEX": UNK}


def instruction_tokens(episode: Any, vocab: Vocab | None) -> np.ndarray:
    """The episode's instruction as token ids of the vocabulary the policy was trained with.

    A dataset's ids index its own word list, built from its train text and sorted, so the same
    word gets a different id in a dataset with more train houses: a checkpoint that recorded its
    word list (``config["vocab"]``, passed here as a :class:`Vocab`) re-tokenises the text with it
    (unknown words become UNK),
    exactly as the build tokenised its training episodes. Checkpoints without one use the
    episode's ids, which is right only on the dataset they were trained on."""
    if vocab is None:
        return np.asarray(episode.instruction_tokens, np.int64)
    return np.asarray(vocab.encode(tokenize(episode.instruction_text)), np.int64)


# -- file io ----------------------------------------------------------------------------------

def write_json_gz(path: Path, data: Any) -> None:
    """Deterministic gzip (no timestamp, no file name) written atomically."""
    path = Path(path)
    raw = json.dumps(data, sort_keys=True, separators=(",", ":")).encode()
    buf = io.BytesIO()
    with gzip.GzipFile(fileobj=buf, mode="wb", mtime=0, filename="") as f:
        f.write(raw)
    atomic_write(path, buf.getvalue())


def read_json_gz(path: Path) -> Any:
    path = Path(path)
    if not path.exists():
        raise EpisodeFileError(f"{path}: file does not exist")
    try:
        with gzip.open(path, "rt") as f:
            return json.load(f)
    except (OSError, EOFError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise EpisodeFileError(f"{path}: not a readable json.gz file ({type(e).__name__}: {e})") from None


def save(path: Path, episodes: list[Episode], vocab: Vocab, meta: dict[str, Any] | None = None) -> None:
    write_json_gz(path, {"frame": FRAME, "episodes": [e.to_json() for e in episodes],
                         "instruction_vocab": vocab.to_json(), **(meta or {})})


def _habitat_to_ours(p: list[float]) -> list[float]:
    x, y, z = p
    return [x, -z, y]


def _yaw_from_quat(q: list[float], habitat: bool) -> float:
    x, y, z, w = q
    if habitat:  # rotation about +y; agents face -z at identity -> our yaw = theta + pi/2
        theta = 2 * math.atan2(y, w)
        return math.atan2(math.sin(theta + math.pi / 2), math.cos(theta + math.pi / 2))
    return 2 * math.atan2(z, w)


def _get(d: dict, key: str, path: Path, where: str, typ=None):
    if not isinstance(d, dict) or key not in d:
        raise EpisodeFileError(f"{path}: {where}: missing field {key!r}")
    v = d[key]
    if typ is not None and not isinstance(v, typ):
        raise EpisodeFileError(f"{path}: {where}: field {key!r} must be {typ.__name__}, got {type(v).__name__}")
    return v


def load(path: Path) -> tuple[list[Episode], Vocab]:
    """Read a VLN-CE episode file (ours or a genuine R2R_VLNCE one) into our frame."""
    path = Path(path)
    data = read_json_gz(path)
    if not isinstance(data, dict):
        raise EpisodeFileError(f"{path}: top level must be an object with 'episodes'")
    habitat = data.get("frame") != FRAME
    raw = _get(data, "episodes", path, "top level", list)
    vocab_json = data.get("instruction_vocab", {})
    vocab = Vocab(list(vocab_json.get("word_list", ["<PAD>", "<UNK>"])))
    out = []
    conv = _habitat_to_ours if habitat else (lambda p: list(p))
    for k, e in enumerate(raw):
        where = f"episodes[{k}]"
        try:
            instr = _get(e, "instruction", path, where, dict)
            goals = e.get("goals") or []
            goal = conv(goals[0]["position"]) if goals else None
            ref = e.get("reference_path")
            scene = str(_get(e, "scene_id", path, where))
            out.append(Episode(
                episode_id=str(_get(e, "episode_id", path, where)),
                trajectory_id=int(e.get("trajectory_id", -1)),
                scene_id=scene.split("/")[-2] if habitat and "/" in scene else scene,
                start_position=conv(_get(e, "start_position", path, where, list)),
                start_yaw=_yaw_from_quat(_get(e, "start_rotation", path, where, list), habitat),
                goal=goal, goal_radius=float(goals[0].get("radius", 3.0)) if goals else 3.0,
                geodesic_distance=(e.get("info") or {}).get("geodesic_distance"),
                instruction_text=str(_get(instr, "instruction_text", path, where + ".instruction")),
                instruction_tokens=list(instr.get("instruction_tokens", [])),
                reference_path=[conv(p) for p in ref] if ref is not None else None,
                info={k2: v for k2, v in (e.get("info") or {}).items() if k2 != "geodesic_distance"},
            ))
        except (TypeError, ValueError, KeyError, IndexError) as err:
            if isinstance(err, EpisodeFileError):
                raise
            raise EpisodeFileError(f"{path}: {where}: malformed ({type(err).__name__}: {err})") from None
    return out, vocab


def load_gt(path: Path) -> dict[str, dict[str, Any]]:
    data = read_json_gz(path)
    if not isinstance(data, dict):
        raise EpisodeFileError(f"{path}: expected an object keyed by episode id")
    return data


# -- viewpoint graphs and paths -----------------------------------------------------------------

@dataclass
class ViewpointGraph:
    nodes: np.ndarray          # (N, 2) world xy
    edges: list[tuple[int, int, float]]

    def adjacency(self) -> list[list[tuple[int, float]]]:
        adj: list[list[tuple[int, float]]] = [[] for _ in range(len(self.nodes))]
        for a, b, w in self.edges:
            adj[a].append((b, w))
            adj[b].append((a, w))
        return adj


def segment_free(ng: NavGrid, a: np.ndarray, b: np.ndarray, step: float | None = None) -> bool:
    step = step or ng.resolution / 2
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    pts = a[None] + (b - a)[None] * np.linspace(0, 1, n)[:, None]
    return bool(np.all(ng.is_navigable(pts)))


def viewpoint_graph(ng: NavGrid, rng: np.random.Generator, spacing: float = 1.8, clearance: float = 0.3,
                    max_edge: float = 4.0, doorways: list[tuple[float, float]] = (),
                    detour: float = 1.3) -> ViewpointGraph:
    """Poisson-disk viewpoints (about one per `spacing` metres) on the largest component, kept
    away from obstacles like MP3D's panorama positions, plus one in every doorway (where
    MP3D's capture paths pass); edges join mutually visible nodes."""
    from scipy import ndimage

    main = ng.components == 1
    clear = ndimage.distance_transform_edt(main) * ng.resolution
    cand = np.argwhere(clear >= clearance)
    cand = cand[rng.permutation(len(cand))]
    pts = ng.cell_to_world(cand)
    arr = np.empty((0, 2))
    for d in doorways:
        p = ng.snap(np.asarray(d, float))
        if ng.components[tuple(ng.world_to_cell(p))] == 1 and (len(arr) == 0 or np.min(np.hypot(*(arr - p).T)) >= 1.0):
            arr = np.vstack([arr, p])
    for p in pts:
        if len(arr) == 0 or np.min(np.hypot(*(arr - p).T)) >= spacing:
            arr = np.vstack([arr, p])
    edges = []
    for i in range(len(arr)):
        d = np.hypot(*(arr - arr[i]).T)
        near = [int(j) for j in np.flatnonzero((d > 0) & (d <= max_edge)) if j > i]
        if not near:
            continue
        field = ng.geodesic_field(arr[i])
        for j in near:
            # Mutually visible, or joined by a nearly straight walk (around a door frame).
            g = float(field[tuple(ng.world_to_cell(arr[j]))])
            if segment_free(ng, arr[i], arr[j]) or g <= detour * d[j]:
                edges.append((i, j, float(d[j])))
    return ViewpointGraph(arr, edges)


def _dijkstra(adj: list[list[tuple[int, float]]], src: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import heapq

    n = len(adj)
    dist = np.full(n, np.inf)
    hops = np.full(n, -1)
    prev = np.full(n, -1)
    dist[src], hops[src] = 0.0, 0
    heap = [(0.0, src)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, w in adj[u]:
            if d + w < dist[v] - 1e-12:
                dist[v], prev[v], hops[v] = d + w, u, hops[u] + 1
                heapq.heappush(heap, (d + w, v))
    return dist, hops, prev


def sample_paths(graph: ViewpointGraph, rng: np.random.Generator, n: int, edges_p=(0.35, 0.28, 0.37),
                 length=(5.0, 20.0), exclude: set[tuple[int, int]] | None = None,
                 target_length: tuple[float, float] = (9.5, 3.5)) -> list[list[int]]:
    """R2R-like shortest paths of 4-6 edges (shares as in R2R) and 5-20 m, as node lists.

    Candidates are accepted with a Gaussian weight around `target_length` (mean, sd) so the
    length distribution centres near R2R's 9.9 m instead of our graph's longer edges'."""
    adj = graph.adjacency()
    exclude = set(exclude or ())
    out: list[list[int]] = []
    tries = 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        hop = int(rng.choice([4, 5, 6], p=np.asarray(edges_p) / sum(edges_p)))
        s = int(rng.integers(len(graph.nodes)))
        dist, hops, prev = _dijkstra(adj, s)
        ok = np.flatnonzero((hops == hop) & (dist >= length[0]) & (dist <= length[1]))
        if len(ok) == 0:
            continue
        g = int(ok[rng.integers(len(ok))])
        if (s, g) in exclude:
            continue
        mu, sd = target_length
        if rng.random() > math.exp(-0.5 * ((dist[g] - mu) / sd) ** 2) and dist[g] > mu:
            continue
        path = [g]
        while path[-1] != s:
            path.append(int(prev[path[-1]]))
        out.append(path[::-1])
        exclude.add((s, g))
    return out


def sample_walks(graph: ViewpointGraph, rng: np.random.Generator, n: int, edges=(6, 10),
                 length=(10.0, 30.0)) -> list[list[int]]:
    """RxR-like paths: self-avoiding random walks, which are generally not shortest paths."""
    adj = graph.adjacency()
    out: list[list[int]] = []
    tries = 0
    while len(out) < n and tries < 200 * n:
        tries += 1
        target = int(rng.integers(edges[0], edges[1] + 1))
        path = [int(rng.integers(len(graph.nodes)))]
        total = 0.0
        while len(path) <= target:
            nxt = [(v, w) for v, w in adj[path[-1]] if v not in path]
            if not nxt:
                break
            v, w = nxt[int(rng.integers(len(nxt)))]
            path.append(v)
            total += w
        if len(path) - 1 >= edges[0] and length[0] <= total <= length[1]:
            out.append(path)
    return out


def path_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
