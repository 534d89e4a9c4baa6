"""Foxglove's message types as we write them: per-sample templates and the 3D scene's entities.

Layouts follow Foxglove's schemas (``foxglove.FrameTransform``, ``foxglove.PoseInFrame``,
``foxglove.SceneUpdate``; docs.foxglove.dev "Message schemas"); times are ``{sec, nsec}`` as in
Foxglove's JSON encoding. Every field of every primitive is written (Foxglove's JSON schemas
require them all).

The scene is spread over topics because of how Foxglove's 3D panel seeks: on a seek it clears
what it drew and is handed, per topic, only the latest message at or before the new time
(lichtblick ``IIterableSource.getBackfillMessages``: "the most recent messages per topic";
``Renderer.handleSeek`` clears the renderables). An entity replaces an earlier one with the same
``id`` on the same topic, and one with ``lifetime`` zero stays until replaced or deleted
(docs.foxglove.dev, SceneEntity). So:

- ``/scene``: the hull alone at the first sample, then one message per chunk with the hull and
  the path points new since the previous message as entities ``travelled_path/<k>`` and
  ``reference_path/<k>`` (each strip starts at the previous strip's last point). Played
  forward, the strips add up to the path so far; each point is written once.
- ``/scene/whole_path``: one message, stamped at the first sample and written at close, with
  the whole travelled and reference paths (``travelled_path``, ``reference_path``; at most
  ``WHOLE_PATH_POINTS`` points each). Being the latest message of its topic at any time, it is
  what a seek shows. A file cut short (SIGKILL) has none: its strips still play forward.
- ``/scene/current``: per logged sample from the first block with a current, the current as an
  arrow at the vehicle (frame ``world``, pointing along the current, length the water's
  displacement in ``CURRENT_ARROW_SECONDS``).
"""

from __future__ import annotations

from auvctl.sinks.base import BODY_FRAME, HULL_SIZE, WORLD_FRAME
from auvctl.sinks.mcap.jsonenc import SLOT, Template, compact

S = SLOT
STAMP = '"timestamp":{"sec":' + S + ',"nsec":' + S + "}"
STAMP_COLUMNS = ("sec", "nsec")
POSITION_COLUMNS = ("eta.x", "eta.y", "eta.z")
_XYZ = '{"x":' + S + ',"y":' + S + ',"z":' + S + "}"
_YAW = '{"x":0.0,"y":0.0,"z":' + S + ',"w":' + S + "}"

TF = Template(
    "{" + STAMP + f',"parent_frame_id":"{WORLD_FRAME}","child_frame_id":"{BODY_FRAME}",'
    '"translation":' + _XYZ + ',"rotation":' + _YAW + "}",
    (*STAMP_COLUMNS, *POSITION_COLUMNS, "q.z", "q.w"),
)
POSE = Template(
    "{" + STAMP + f',"frame_id":"{WORLD_FRAME}","pose":{{"position":' + _XYZ + ',"orientation":' + _YAW + "}}",
    (*STAMP_COLUMNS, *POSITION_COLUMNS, "q.z", "q.w"),
)

IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}
HULL_COLOR = {"r": 1.0, "g": 0.75, "b": 0.1, "a": 0.9}
TRAVELLED_COLOR = {"r": 0.1, "g": 0.5, "b": 1.0, "a": 1.0}
REFERENCE_COLOR = {"r": 0.6, "g": 0.6, "b": 0.6, "a": 1.0}
CURRENT_COLOR = {"r": 0.2, "g": 0.8, "b": 0.9, "a": 0.9}
LINE_STRIP = 0  # foxglove.LinePrimitive.Type


def _entity_text(entity_id: str, frame: str, frame_locked: bool, arrows: str = "[]") -> str:
    """A SceneEntity's JSON with its timestamp slots and the given arrows' text."""
    return (
        "{" + STAMP + f',"frame_id":"{frame}","id":"{entity_id}","lifetime":{{"sec":0,"nsec":0}},'
        f'"frame_locked":{"true" if frame_locked else "false"},"metadata":[],"arrows":{arrows},"cubes":[],'
        '"spheres":[],"cylinders":[],"lines":[],"triangles":[],"texts":[],"models":[]}'
    )


# The current's arrow: along +x of a pose at the vehicle, yawed to the current's direction.
_ARROW = (
    '[{"pose":{"position":' + _XYZ + ',"orientation":' + _YAW + '},"shaft_length":' + S + ',"shaft_diameter":0.05,'
    '"head_length":' + S + ',"head_diameter":0.15,"color":' + compact(CURRENT_COLOR).decode() + "}]"
)
CURRENT_ARROW = Template(
    '{"deletions":[],"entities":[' + _entity_text("current", WORLD_FRAME, False, _ARROW) + "]}",
    (*STAMP_COLUMNS, *POSITION_COLUMNS, "arrow.qz", "arrow.qw", "arrow.shaft", "arrow.head"),
)


def stamp(ns: int) -> dict:
    """A Foxglove time ``{sec, nsec}`` of ``ns`` nanoseconds.

    Parameters
    ----------
    ns : int
        A time [ns], not negative.

    Returns
    -------
    dict
        ``{"sec": ns // 10**9, "nsec": ns % 10**9}``.
    """
    return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}


def entity(ns: int, frame: str, eid: str, frame_locked: bool, *, cubes=(), lines=()) -> dict:
    """A complete SceneEntity (every primitive list present, empty where unused).

    Parameters
    ----------
    ns : int
        The message's time [ns] (the entity's timestamp).
    frame : str
        The frame the entity is drawn in (``world`` or ``base_link``).
    eid : str
        The entity's id: a later entity with the same id on the same topic replaces it.
    frame_locked : bool
        Whether the entity moves with its frame (True for the hull in ``base_link``).
    cubes, lines : sequence of dict
        The entity's ``CubePrimitive`` and ``LinePrimitive`` objects.

    Returns
    -------
    dict
        The ``foxglove.SceneEntity`` as a JSON-ready dict, lifetime zero (it stays until
        replaced).
    """
    return {
        "timestamp": stamp(ns),
        "frame_id": frame,
        "id": eid,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [],
        "cubes": list(cubes),
        "spheres": [],
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": [],
        "models": [],
    }


def hull(ns: int) -> dict:
    """The hull: a cube of ``HULL_SIZE`` in ``base_link``, frame-locked (it moves with /tf).

    Parameters
    ----------
    ns : int
        The message's time [ns] (the entity's timestamp).

    Returns
    -------
    dict
        The ``hull`` SceneEntity.
    """
    lx, ly, lz = HULL_SIZE
    cube = {"pose": IDENTITY_POSE, "size": {"x": float(lx), "y": float(ly), "z": float(lz)}, "color": HULL_COLOR}
    return entity(ns, BODY_FRAME, "hull", True, cubes=[cube])


def line(ns: int, eid: str, points, color: dict, thickness: float = 3.0) -> dict:
    """A line strip through ``points`` (n, 3) in ``world`` (thickness in pixels).

    Non-finite points (a diverged run) are left out: JSON has no NaN.

    Parameters
    ----------
    ns : int
        The message's time [ns] (the entity's timestamp).
    eid : str
        The entity's id (``travelled_path/<k>``, ``reference_path``, ...).
    points : numpy.ndarray
        The strip's points, world ``x, y, z`` [m], shape ``(n, 3)``.
    color : dict
        RGBA ``{"r", "g", "b", "a"}``, each in 0..1.
    thickness : float
        Line width [px] (scale-invariant: the same on screen at any zoom).

    Returns
    -------
    dict
        A SceneEntity in ``world`` holding one ``LINE_STRIP`` primitive.
    """
    pts = [{"x": x, "y": y, "z": z} for x, y, z in points.tolist() if abs(x) + abs(y) + abs(z) < float("inf")]
    prim = {
        "type": LINE_STRIP,
        "pose": IDENTITY_POSE,
        "thickness": thickness,
        "scale_invariant": True,
        "points": pts,
        "color": color,
        "colors": [],
        "indices": [],
    }
    return entity(ns, WORLD_FRAME, eid, False, lines=[prim])


def scene(entities: list[dict]) -> bytes:
    """A SceneUpdate of ``entities`` (no deletions), compact JSON.

    Parameters
    ----------
    entities : list of dict
        SceneEntity dicts (from :func:`entity`, :func:`hull`, :func:`line`).

    Returns
    -------
    bytes
        The ``foxglove.SceneUpdate`` message's JSON payload.
    """
    return compact({"deletions": [], "entities": entities})


def hull_update(ns: int) -> bytes:
    """/scene at the first sample: the hull.

    Parameters
    ----------
    ns : int
        The first logged sample's time [ns].

    Returns
    -------
    bytes
        The SceneUpdate's JSON payload.
    """
    return scene([hull(ns)])


def segment_update(ns: int, k: int, travelled, reference) -> bytes:
    """/scene at the end of chunk ``k``: the hull and the new path strips.

    Parameters
    ----------
    ns : int
        The message's time [ns] (the chunk's last logged sample).
    k : int
        The chunk's number: the strips are entities ``travelled_path/<k>`` and
        ``reference_path/<k>``.
    travelled, reference : numpy.ndarray
        The new strips' points, world ``x, y, z`` [m], shape ``(n, 3)`` (from
        :meth:`~auvctl.sinks.paths.PathTrace.segment`).

    Returns
    -------
    bytes
        The SceneUpdate's JSON payload.
    """
    return scene(
        [
            hull(ns),
            line(ns, f"reference_path/{k}", reference, REFERENCE_COLOR),
            line(ns, f"travelled_path/{k}", travelled, TRAVELLED_COLOR),
        ]
    )


def whole_update(ns: int, travelled, reference) -> bytes:
    """/scene/whole_path: the whole paths (thinner and paler than the strips drawn over them).

    Parameters
    ----------
    ns : int
        The message's time [ns]: the first logged sample's, so that it is the latest message of
        its topic at any time.
    travelled, reference : numpy.ndarray
        The whole paths, world ``x, y, z`` [m], shape ``(n, 3)`` (from
        :meth:`~auvctl.sinks.paths.PathTrace.whole`).

    Returns
    -------
    bytes
        The SceneUpdate's JSON payload (entities ``travelled_path`` and ``reference_path``).
    """
    faint = {**TRAVELLED_COLOR, "a": 0.5}
    return scene(
        [
            line(ns, "reference_path", reference, {**REFERENCE_COLOR, "a": 0.6}, 2.0),
            line(ns, "travelled_path", travelled, faint, 2.0),
        ]
    )
