"""meshcat scene commands as plain data: the building blocks of :mod:`slamnav.viz.meshcat_scene`.

The meshcat viewer (a three.js page) is driven by a handful of commands, each a MessagePack map
with a ``type`` and a ``path`` in the scene tree:

``set_object``      put a three.js object (JSON format 4.5: geometries, materials, textures,
                    images and the object itself) at a path;
``set_transform``   set the 4 × 4 transform of the path's node (column-major, as three.js reads it);
``set_property``    set one property of a node (``visible``, ``position``, …);
``set_animation``   load animation clips (keyframe tracks per path) and optionally play them.

A :class:`Command` holds one of them. Its :meth:`Command.lower` returns the dict the viewer
decodes, which is also what ``meshcat.Visualizer``'s window sends, so the same list of commands
goes either to a live viewer (:mod:`slamnav.viz.meshcat_live`) or, packed with :func:`pack`, into
a static page (:mod:`slamnav.viz.meshcat_html`) without any server.

Frames: meshcat's world is z-up with x and y those of the arena; three.js's own geometries
(cylinders, cones) are y-up, so they carry an intrinsic rotation in the object's ``matrix``.

Numbers are packed as float32 (``force_float_precision="single"``): sub-micrometre at arena
scale, and half the bytes. Large arrays go as MessagePack extension types that the viewer
decodes straight into typed arrays (0x12 Uint8Array, 0x14 Uint16Array, 0x16 Uint32Array,
0x17 Float32Array).
UUIDs are derived from the path, so the same scene always packs to the same bytes.
"""

from __future__ import annotations

import math
import uuid
from dataclasses import dataclass, field

import numpy as np
import umsgpack

from slamnav.validation import check, one_of, require

#: MessagePack extension codes the meshcat viewer maps to JavaScript typed arrays.
EXT_CODES = {np.dtype(np.uint8): (0x12, "Uint8Array"), np.dtype(np.uint16): (0x14, "Uint16Array"),
             np.dtype(np.uint32): (0x16, "Uint32Array"), np.dtype(np.float32): (0x17, "Float32Array")}

_UUID_NAMESPACE = uuid.UUID("6f1f3c8e-52a4-4c2e-9d8e-1b7a9e0c4d21")

# three.js constants used below.
DOUBLE_SIDE = 2
NEAREST_FILTER = 1003
CLAMP_TO_EDGE = 1001


@dataclass(frozen=True)
class Command:
    """One meshcat command: ``type``, scene ``path`` and the remaining fields in ``body``."""

    type: str
    path: str
    body: dict = field(default_factory=dict)

    def __post_init__(self):
        check(self, type=one_of("set_object", "set_transform", "set_property", "set_animation", "delete"))
        require(self, self.path == "" or self.path.startswith("/"), "path", "must be '' or start with '/'")

    def lower(self) -> dict:
        """The dict meshcat's viewer decodes (``meshcat.visualizer.ViewerWindow.send`` packs it)."""
        return {"type": self.type, "path": self.path, **self.body}


def pack(command: Command) -> bytes:
    """MessagePack bytes of one command, floats as float32: what the viewer's
    ``handle_command_bytearray`` takes."""
    return umsgpack.packb(command.lower(), force_float_precision="single")


def stable_uuid(*parts: str) -> str:
    """A UUID determined by ``parts`` (the path and a role), so pages are reproducible."""
    return str(uuid.uuid5(_UUID_NAMESPACE, "#".join(parts)))


# -- arrays, colours, transforms ------------------------------------------------------------

def typed_array(values, dtype=np.float32) -> umsgpack.Ext:
    """A flat typed array for the viewer (C order), as a MessagePack extension."""
    a = np.ascontiguousarray(np.asarray(values, dtype=dtype))
    code, _ = EXT_CODES[a.dtype]
    return umsgpack.Ext(code, a.tobytes())


def buffer_attribute(values, dtype=np.float32, normalized: bool = False) -> dict:
    """A three.js ``BufferAttribute`` from an (N, k) array: k values per vertex; ``normalized``
    integers are read as value / max (a uint8 colour 255 → 1.0)."""
    a = np.asarray(values, dtype=dtype)
    a = a.reshape(len(a), -1)
    return {"itemSize": int(a.shape[1]), "type": EXT_CODES[a.dtype][1], "array": typed_array(a, dtype),
            "normalized": bool(normalized)}


def rgb_int(bgr) -> int:
    """0xRRGGBB from an OpenCV BGR triple (the palette of :mod:`slamnav.viz.scene`)."""
    b, g, r = (int(v) for v in bgr)
    return (r << 16) | (g << 8) | b


def pose_matrix(x: float, y: float, theta: float = 0.0, z: float = 0.0, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """4 × 4 homogeneous transform: translation (x, y, z), rotation θ about +z, then a scale
    along the node's own axes: ``T = [R_z(θ) · diag(scale) | t]``."""
    c, s = math.cos(theta), math.sin(theta)
    m = np.eye(4)
    m[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.diag(scale)
    m[:3, 3] = (x, y, z)
    return m


def rotation_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    return m


def column_major(matrix: np.ndarray) -> list[float]:
    """The 16 entries of a 4 × 4 matrix column by column (three.js ``Matrix4.fromArray``)."""
    return [float(v) for v in np.asarray(matrix, dtype=np.float64).T.reshape(16)]


def yaw_quaternion(theta) -> np.ndarray:
    """Quaternions (x, y, z, w) of rotations θ about +z: (0, 0, sin θ/2, cos θ/2); shape (..., 4)."""
    th = np.asarray(theta, dtype=np.float64)
    z = np.zeros_like(th)
    return np.stack([z, z, np.sin(th / 2), np.cos(th / 2)], axis=-1)


# -- three.js JSON ----------------------------------------------------------------------------

def box_geometry(sx: float, sy: float, sz: float) -> dict:
    """An axis-aligned box of extents (sx, sy, sz) centred on its node (three.js's width, height,
    depth are its x, y, z)."""
    return {"type": "BoxGeometry", "width": float(sx), "height": float(sy), "depth": float(sz)}


def cylinder_geometry(radius_top: float, radius_bottom: float, height: float, segments: int = 32) -> dict:
    """A cylinder (a cone when one radius is 0) along three.js's y axis; see :func:`z_up`."""
    return {"type": "CylinderGeometry", "radiusTop": float(radius_top), "radiusBottom": float(radius_bottom),
            "height": float(height), "radialSegments": int(segments)}


def sphere_geometry(radius: float) -> dict:
    return {"type": "SphereGeometry", "radius": float(radius), "widthSegments": 20, "heightSegments": 12}


def plane_geometry(width: float, height: float) -> dict:
    """A rectangle in the node's xy plane (three.js's ``PlaneGeometry``), UV (0, 0) at (−w/2, −h/2)."""
    return {"type": "PlaneGeometry", "width": float(width), "height": float(height)}


def buffer_geometry(positions, colors=None, index=None) -> dict:
    """Vertices (N, 3), optional per-vertex RGB colours (N, 3) in [0, 1] (sent as normalised
    uint8: 3 bytes a vertex), optional triangles (M, 3) (uint16 indices when N ≤ 65 536)."""
    n_vertices = len(np.asarray(positions).reshape(-1, 3))
    attrs = {"position": buffer_attribute(positions)}
    if colors is not None:
        rgb = np.round(255 * np.clip(np.asarray(colors, dtype=np.float64), 0, 1))
        attrs["color"] = buffer_attribute(rgb, np.uint8, normalized=True)
    data = {"attributes": attrs}
    if index is not None:
        dtype = np.uint16 if n_vertices <= 65536 else np.uint32
        data["index"] = buffer_attribute(np.asarray(index).reshape(-1, 1), dtype)
    return {"type": "BufferGeometry", "data": data}


def material(kind: str = "MeshLambertMaterial", color: int = 0xFFFFFF, opacity: float = 1.0,
             vertex_colors: bool = False, **extra) -> dict:
    """A three.js material; ``opacity < 1`` makes it transparent."""
    out = {"type": kind, "color": int(color), "opacity": float(opacity), "transparent": bool(opacity < 1.0),
           "side": DOUBLE_SIDE, "vertexColors": bool(vertex_colors)}
    out.update(extra)
    return out


def object_json(root: dict, geometries: list[dict], materials: list[dict],
                textures: list[dict] = (), images: list[dict] = ()) -> dict:
    """three.js object JSON (format 4.5): a ``root`` object (which may have ``children``) and the
    geometries, materials, textures and images its objects refer to by uuid."""
    data = {"metadata": {"version": 4.5, "type": "Object"}, "geometries": list(geometries),
            "materials": list(materials), "object": root}
    if textures:
        data["textures"], data["images"] = list(textures), list(images)
    return data


def three_object(path: str, kind: str, geometry: dict, mat: dict, intrinsic: np.ndarray | None = None,
                 texture: dict | None = None, image_url: str | None = None) -> dict:
    """The JSON of one three.js object (``Mesh``, ``LineSegments``, ``Line``, ``Points``) with its
    geometry, material and optionally a texture from an image URL (a ``data:`` URL here)."""
    geometry = {**geometry, "uuid": stable_uuid(path, "geometry")}
    mat = {**mat, "uuid": stable_uuid(path, "material")}
    root = {"uuid": stable_uuid(path, "object"), "type": kind, "geometry": geometry["uuid"],
            "material": mat["uuid"], "matrix": column_major(np.eye(4) if intrinsic is None else intrinsic)}
    if texture is None:
        return object_json(root, [geometry], [mat])
    image = {"uuid": stable_uuid(path, "image"), "url": image_url}
    tex = {"uuid": stable_uuid(path, "texture"), "image": image["uuid"], **texture}
    mat["map"] = tex["uuid"]
    return object_json(root, [geometry], [mat], [tex], [image])


def z_up() -> np.ndarray:
    """Intrinsic rotation that stands a three.js y-axis geometry (cylinder, cone) upright on z."""
    return rotation_x(math.pi / 2)


# -- commands ---------------------------------------------------------------------------------

def set_object(path: str, obj: dict) -> Command:
    return Command("set_object", path, {"object": obj})


def set_transform(path: str, matrix: np.ndarray) -> Command:
    return Command("set_transform", path, {"matrix": column_major(matrix)})


def set_property(path: str, key: str, value) -> Command:
    return Command("set_property", path, {"property": key, "value": value})


@dataclass(frozen=True)
class Track:
    """One keyframe track of an animation clip: ``name`` is the animated property (``position``,
    ``quaternion``, ``scale``, ``visible``) of the clip's node, or of a named three.js object
    inside it when ``node`` is given; ``kind`` its three.js type (``vector3``, ``quaternion``,
    ``bool``); ``times`` the frame numbers and ``values`` one row per frame."""

    name: str
    kind: str
    times: np.ndarray
    values: np.ndarray
    node: str = ""

    def lower(self) -> dict:
        # three.js's KeyframeTrack.parse accepts flat ``times``/``values`` arrays in place of a
        # list of {time, value} keys: 4 bytes a number instead of ~10.
        times = typed_array(self.times)
        if self.kind == "bool":
            values = [bool(v) for v in np.asarray(self.values).reshape(-1)]
        else:
            values = typed_array(np.asarray(self.values).reshape(-1))
        return {"name": f"{self.node}.{self.name}", "type": self.kind, "times": times, "values": values}


def set_animation(tracks: dict[str, list[Track]], fps: float, play: bool = True, loop: bool = True) -> Command:
    """One animation with a clip per path: ``tracks`` maps a node path to its tracks; times are
    frame numbers, played at ``fps`` frames per second, forever when ``loop``."""
    animations = [{"path": path, "clip": {"fps": float(fps), "name": "default",
                                          "tracks": [t.lower() for t in ts]}}
                  for path, ts in tracks.items()]
    options = {"play": bool(play), "repetitions": math.inf if loop else 1}
    return Command("set_animation", "", {"animations": animations, "options": options})
