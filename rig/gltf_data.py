"""The checked bytes of a glTF 2.0 file: the .glb container or the .gltf JSON, its buffers and its accessors.

The reader works on the JSON as plain dicts and lists, not on a library's objects, so every index, count, offset and
stride a file states is checked here before it is used: a bad file is a :class:`RigError` naming the accessor,
buffer view, buffer or node, never an IndexError, a garbage array or a MemoryError. What the spec allows and we
refuse (sparse accessors, accessors without a buffer view, external URLs) is said as such.
"""
from __future__ import annotations

import base64
import binascii
import json
import struct
import urllib.parse
from pathlib import Path

import numpy as np

from .errors import RigError, check_numbers, decode_text, read_file

DTYPE = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_NORM = {5121: 255.0, 5123: 65535.0, 5120: 127.0, 5122: 32767.0}
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942
_MISSING = object()


def _reject_constant(name):
    raise ValueError(f"{name} is not a number JSON allows")


def load(path: Path) -> tuple[dict, bytes | None]:
    """The glTF JSON document and the .glb's binary chunk (None for .gltf or a .glb without one)."""
    data = read_file(path, "glTF file", binary=True)
    blob = None
    if data[:4] == _GLB_MAGIC:
        if len(data) < 20:
            raise RigError("GLB file is shorter than its header", path)
        version, length = struct.unpack_from("<II", data, 4)
        if version != 2:
            raise RigError(f"GLB version {version}; only glTF 2.0 is read", path)
        if length > len(data):
            raise RigError(f"GLB header says {length} bytes but the file has {len(data)} (truncated?)", path)
        chunks, at = [], 12
        while at < length:
            if at + 8 > length:
                raise RigError(f"GLB chunk {len(chunks)} header runs past the end of the file", path)
            size, kind = struct.unpack_from("<II", data, at)
            if at + 8 + size > length:
                raise RigError(f"GLB chunk {len(chunks)} runs past the end of the file", path)
            chunks.append((kind, data[at + 8:at + 8 + size]))
            at += 8 + size
        if not chunks or chunks[0][0] != _JSON_CHUNK:
            raise RigError("GLB file does not start with a JSON chunk", path)
        text = _chunk_text(chunks[0][1], path)
        blob = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == _BIN_CHUNK else None
    else:
        text = decode_text(data, path)
    try:
        doc = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as e:
        if blob is not None or data[:4] == _GLB_MAGIC:  # a binary file has no lines: say where in its JSON chunk
            raise RigError(f"not valid glTF JSON: {e.msg} (JSON chunk line {e.lineno}, column {e.colno})",
                           path) from None
        raise RigError(f"not valid glTF JSON: {e.msg} (column {e.colno})", path, e.lineno) from None
    except ValueError as e:  # NaN / Infinity literals
        raise RigError(f"not valid glTF JSON: {e}", path) from None
    except RecursionError:
        raise RigError("glTF JSON is nested too deeply", path) from None
    if not isinstance(doc, dict):
        raise RigError("not a glTF file: the JSON is not an object", path)
    version = obj(doc.get("asset"), "asset", path).get("version")
    if not isinstance(version, str) or not version.startswith("2."):
        raise RigError(f"asset.version is {version!r}; only glTF 2.0 is read", path)
    return doc, blob


def _chunk_text(raw: bytes, path) -> str:
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise RigError(f"GLB JSON chunk is not UTF-8 (byte {e.start})", path) from None


# --- typed access to the JSON ---------------------------------------------------------------------------------
def obj(value, what: str, path) -> dict:
    if not isinstance(value, dict):
        raise RigError(f"{what} must be a JSON object, got {show(value)}", path)
    return value


def items(doc: dict, key: str, path) -> list[dict]:
    """A top-level array of objects (``nodes``, ``accessors`` ...), [] when absent."""
    arr = doc.get(key, [])
    if not isinstance(arr, list):
        raise RigError(f"{key} must be a JSON array, got {show(arr)}", path)
    return [obj(x, f"{key}[{k}]", path) for k, x in enumerate(arr)]


def whole(o: dict, key: str, what: str, path, lo: int = 0, hi: int | None = None, default=_MISSING) -> int:
    """``o[key]`` as an int in ``lo <= v < hi`` (``hi`` None: no upper bound); ``default`` when absent."""
    v = o.get(key, default)
    if v is _MISSING:
        raise RigError(f"{what} has no {key}", path)
    if v is default and default is not _MISSING:
        return v
    if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v >= hi):
        want = f"{lo}..{hi - 1}" if hi is not None else f">= {lo}"
        if hi is not None and hi <= lo:
            want = "none (there are none)"
        raise RigError(f"{what} {key} must be a whole number {want}, got {show(v)}", path)
    return v


def reference(o: dict, key: str, what: str, table: list, table_name: str, path, default=_MISSING) -> int:
    """``o[key]``, an index into ``table``, with an error that says how many there are."""
    v = o.get(key, default)
    if v is default and default is not _MISSING:
        return v
    if v is _MISSING:
        raise RigError(f"{what} has no {key}", path)
    return index_of(v, f"{what} {key}", table, table_name, path)


def index_of(v, what: str, table: list, table_name: str, path) -> int:
    """``v`` checked as an index into ``table``."""
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < len(table):
        raise RigError(f"{what} names {table_name} {show(v)}, but the file has {len(table)}", path)
    return v


def numbers(o: dict, key: str, n: int, what: str, path) -> np.ndarray | None:
    """``o[key]``, a list of ``n`` finite numbers, as an array; None when absent."""
    v = o.get(key)
    if v is None:
        return None
    if not isinstance(v, list) or len(v) != n or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                      for x in v):
        raise RigError(f"{what} {key} must be {n} numbers, got {show(v)}", path)
    return check_numbers(v, f"{what} {key}", path)


def show(v) -> str:
    s = json.dumps(v)
    return s if len(s) <= 40 else s[:37] + "..."


# --- buffers and accessors ------------------------------------------------------------------------------------
class Data:
    """The buffers of one file, loaded on first use; :meth:`accessor` reads checked arrays."""

    def __init__(self, doc: dict, blob: bytes | None, path: Path):
        self.path, self.blob = path, blob
        self.buffers = items(doc, "buffers", path)
        self.views = items(doc, "bufferViews", path)
        self.accessors = items(doc, "accessors", path)
        self._bytes: dict[int, bytes] = {}

    def buffer(self, i: int) -> bytes:
        if i not in self._bytes:
            self._bytes[i] = self._load_buffer(i)
        return self._bytes[i]

    def _load_buffer(self, i: int) -> bytes:
        b, path, what = self.buffers[i], self.path, f"buffer {i}"
        length = whole(b, "byteLength", what, path, lo=1)
        uri = b.get("uri")
        if uri is None:
            if i != 0 or self.blob is None:
                raise RigError(f"{what} has no uri and the file has no GLB binary chunk for it", path)
            data = self.blob
        elif not isinstance(uri, str):
            raise RigError(f"{what} uri must be a string, got {show(uri)}", path)
        elif uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            if not head.endswith(";base64"):
                raise RigError(f"{what} data URI is not base64", path)
            try:
                data = base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise RigError(f"{what} data URI is not valid base64", path) from None
        elif "://" in uri or uri.startswith("/"):
            raise RigError(f"{what} uri {uri!r} is not a file beside the glTF; only relative files are read", path)
        else:
            try:
                data = read_file(path.parent / urllib.parse.unquote(uri), "buffer file", binary=True)
            except RigError as e:
                raise RigError(f"{what} refers to {uri}: {e.message}", path) from None
        if len(data) < length:
            raise RigError(f"{what} holds {len(data)} bytes but its byteLength says {length}", path)
        return data[:length]

    def accessor(self, index, what: str, types: tuple[str, ...], components: tuple[int, ...],
                 count: int | None = None) -> np.ndarray:
        """Accessor ``index`` as an array (count, width): float for float or normalised components, int for the
        rest. ``what`` says who refers to it (``"mesh 0 primitive 1 POSITION"``); ``types``/``components`` are
        the accessor types and componentTypes that use allows; ``count`` the element count it must have."""
        path = self.path
        k = index_of(index, what, self.accessors, "accessor", path)
        a, name = self.accessors[k], f"accessor {k} ({what})"
        kind = a.get("type")
        if kind not in types:
            raise RigError(f"{name} type must be {' or '.join(types)}, got {show(kind)}", path)
        ctype = a.get("componentType")
        if ctype not in components:
            raise RigError(f"{name} componentType must be {' or '.join(map(str, components))}, got {show(ctype)}",
                           path)
        n = whole(a, "count", name, path, lo=1)
        if count is not None and n != count:
            raise RigError(f"{name} count is {n}, but it must be {count}", path)
        if a.get("sparse") is not None:
            raise RigError(f"{name} is sparse; re-export without sparse accessors", path)
        if a.get("bufferView") is None:
            raise RigError(f"{name} has no bufferView (all zeros); nothing to read", path)
        v = reference(a, "bufferView", name, self.views, "buffer view", path)
        view, vname = self.views[v], f"buffer view {v}"
        b = reference(view, "buffer", vname, self.buffers, "buffer", path)
        dt = np.dtype(DTYPE[ctype]).newbyteorder("<")
        width = WIDTH[kind]
        elem = dt.itemsize * width
        offset = whole(a, "byteOffset", name, path, default=0)
        if offset % dt.itemsize:
            raise RigError(f"{name} byteOffset {offset} is not a multiple of its component size {dt.itemsize}", path)
        v_off = whole(view, "byteOffset", vname, path, default=0)
        v_len = whole(view, "byteLength", vname, path, lo=1)
        stride = whole(view, "byteStride", vname, path, lo=4, hi=253, default=None)
        if stride is not None and (stride % 4 or stride < elem):
            raise RigError(f"{vname} byteStride {stride} must be a multiple of 4 and at least {name}'s element "
                           f"size {elem}", path)
        stride = stride or elem
        data = self.buffer(b)
        if v_off + v_len > len(data):
            raise RigError(f"{vname} (bytes {v_off}..{v_off + v_len}) reaches past buffer {b} ({len(data)} bytes)",
                           path)
        need = offset + stride * (n - 1) + elem
        if need > v_len:
            raise RigError(f"{name} needs {need} bytes of {vname}, which has {v_len}", path)
        raw = np.lib.stride_tricks.as_strided(np.frombuffer(data, np.uint8, count=v_len - offset,
                                                            offset=v_off + offset),
                                              shape=(n, elem), strides=(stride, 1))
        out = np.ascontiguousarray(raw).view(dt).reshape(n, width)
        if ctype == 5126:
            return check_numbers(out, name, path)
        if a.get("normalized") is True and ctype in _NORM:
            return out.astype(float) / _NORM[ctype]
        return out.astype(np.int64)
