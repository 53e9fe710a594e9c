"""Joint-name maps from common motion-capture skeletons onto H-Anim 2.0 names.

Built in: ``cmu`` (the CMU BVH conversions), ``mixamo`` (any ``prefix:`` such as ``mixamorig:`` is ignored),
``biovision`` (LeftCollar / LeftShoulder / LeftElbow / LeftWrist, LeftHip / LeftKnee / LeftAnkle, Chest),
``uplow`` (LeftUpArm / LeftLowArm / LeftUpLeg / LeftLowLeg), ``bandai`` (the Bandai-Namco motion data set:
UpperLeg_L, LowerArm_L ...), ``makehuman`` (MakeHuman's default rig: upperleg01.L, lowerarm01.L, spine05 ...) and
``hanim`` (H-Anim 2.0 or 1.x names). The same word means different joints in different conventions (Biovision's
LeftShoulder is the shoulder, CMU's the clavicle), so :func:`detect` picks the one map that explains most of a
file's names rather than merging them, and :func:`coverage` says how many each explains. A user map is a JSON or
TOML table ``{file_name = "hanim_name"}`` read by :func:`load_map`. Joints a map does not name (CMU's zero-length
LHipJoint, twist bones, finger ends ...) are simply not mapped.
"""
from __future__ import annotations

import json
import os
import re
import tomllib
from pathlib import Path

from . import hanim
from .errors import RigError, read_file

_SIDES = (("Left", "l"), ("Right", "r"))


def _cmu() -> dict[str, str]:
    m = {"Hips": "humanoid_root", "LowerBack": "vl5", "Spine": "vt10", "Spine1": "vt1", "Neck": "vc4",
         "Neck1": "vc2", "Head": "skullbase"}
    for side, s in _SIDES:
        m.update({f"{side}UpLeg": f"{s}_hip", f"{side}Leg": f"{s}_knee", f"{side}Foot": f"{s}_talocrural",
                  f"{side}ToeBase": f"{s}_metatarsophalangeal", f"{side}Shoulder": f"{s}_sternoclavicular",
                  f"{side}Arm": f"{s}_shoulder", f"{side}ForeArm": f"{s}_elbow", f"{side}Hand": f"{s}_radiocarpal",
                  f"{side}FingerBase": f"{s}_metacarpophalangeal_3", f"{side[0]}Thumb": f"{s}_carpometacarpal_1"})
    return m


def _mixamo() -> dict[str, str]:
    m = {"Hips": "humanoid_root", "Spine": "vl3", "Spine1": "vt10", "Spine2": "vt1", "Neck": "vc4",
         "Head": "skullbase"}
    fingers = {"Thumb": 1, "Index": 2, "Middle": 3, "Ring": 4, "Pinky": 5}
    for side, s in _SIDES:
        m.update({f"{side}UpLeg": f"{s}_hip", f"{side}Leg": f"{s}_knee", f"{side}Foot": f"{s}_talocrural",
                  f"{side}ToeBase": f"{s}_metatarsophalangeal", f"{side}Shoulder": f"{s}_sternoclavicular",
                  f"{side}Arm": f"{s}_shoulder", f"{side}ForeArm": f"{s}_elbow", f"{side}Hand": f"{s}_radiocarpal"})
        for f, k in fingers.items():
            names = ([f"{s}_carpometacarpal_1", f"{s}_metacarpophalangeal_1", f"{s}_carpal_interphalangeal_1"]
                     if k == 1 else [f"{s}_metacarpophalangeal_{k}", f"{s}_carpal_proximal_interphalangeal_{k}",
                                     f"{s}_carpal_distal_interphalangeal_{k}"])
            for n, target in enumerate(names, start=1):
                m[f"{side}Hand{f}{n}"] = target
    return m


def _expand(middle: dict[str, str], sided: dict[str, str], sides=_SIDES) -> dict[str, str]:
    """A map from midline names and ``{S}``-patterned limb names (``{S}Knee`` -> ``knee``) for both sides."""
    m = dict(middle)
    for side, s in sides:
        m.update({pattern.format(S=side): f"{s}_{joint}" for pattern, joint in sided.items()})
    return m


_LR = (("L", "l"), ("R", "r"))

_BIOVISION = _expand({"Hips": "humanoid_root", "Chest": "vl5", "Chest2": "vt10", "Chest3": "vt6", "Chest4": "vt1",
                      "Neck": "vc4", "Head": "skullbase"},
                     {"{S}Collar": "sternoclavicular", "{S}Shoulder": "shoulder", "{S}Elbow": "elbow",
                      "{S}Wrist": "radiocarpal", "{S}Hip": "hip", "{S}Knee": "knee", "{S}Ankle": "talocrural",
                      "{S}Toe": "metatarsophalangeal"})
_UPLOW = _expand({"Hips": "humanoid_root", "Chest": "vl5", "Neck": "vc4", "Head": "skullbase"},
                 {"{S}Collar": "sternoclavicular", "{S}UpArm": "shoulder", "{S}LowArm": "elbow",
                  "{S}Hand": "radiocarpal", "{S}UpLeg": "hip", "{S}LowLeg": "knee", "{S}Foot": "talocrural",
                  "{S}Toe": "metatarsophalangeal"})
_BANDAI = _expand({"Hips": "humanoid_root", "Spine": "vl5", "Chest": "vt6", "Neck": "vc4", "Head": "skullbase"},
                  {"Shoulder_{S}": "sternoclavicular", "UpperArm_{S}": "shoulder", "LowerArm_{S}": "elbow",
                   "Hand_{S}": "radiocarpal", "UpperLeg_{S}": "hip", "LowerLeg_{S}": "knee", "Foot_{S}": "talocrural",
                   "Toes_{S}": "metatarsophalangeal"}, _LR)
# MakeHuman's default rig: spine05 is the lowest spine bone; the 02 bones of arm and leg are twist bones, unmapped
_MAKEHUMAN = _expand({"root": "humanoid_root", "spine05": "vl5", "spine04": "vl3", "spine03": "vl1", "spine02": "vt10",
                      "spine01": "vt1", "neck01": "vc4", "neck02": "vc2", "head": "skullbase"},
                     {"clavicle.{S}": "sternoclavicular", "shoulder01.{S}": "acromioclavicular",
                      "upperarm01.{S}": "shoulder", "lowerarm01.{S}": "elbow", "wrist.{S}": "radiocarpal",
                      "upperleg01.{S}": "hip", "lowerleg01.{S}": "knee", "foot.{S}": "talocrural",
                      "toe1-1.{S}": "metatarsophalangeal"}, _LR)


BUILTIN = {"cmu": _cmu(), "mixamo": _mixamo(), "biovision": _BIOVISION, "uplow": _UPLOW, "bandai": _BANDAI,
           "makehuman": _MAKEHUMAN}


def _strip(name: str) -> str:
    return name.rsplit(":", 1)[-1]


def _known_hanim() -> set[str]:
    names = set()
    for loa in (1, 2):
        names.update(r[0] for r in hanim.loa_rows(loa)[0])
    return names


_HANIM = _known_hanim()


def apply(names, mapping: dict[str, str] | str) -> dict[str, str]:
    """{file joint name: H-Anim name} for the names a map covers; ``mapping`` is a dict or a built-in's name."""
    if isinstance(mapping, str):
        if mapping == "hanim":
            return {n: hanim.canonical(n) for n in names if hanim.canonical(n) in _HANIM}
        if mapping not in BUILTIN:
            raise RigError(f"unknown name map {mapping!r} (built in: hanim, {', '.join(BUILTIN)})")
        mapping = BUILTIN[mapping]
    out = {}
    for n in names:
        target = mapping.get(n, mapping.get(_strip(n)))
        if target is not None:
            out[n] = hanim.canonical(target)
    return out


def coverage(names) -> dict[str, int]:
    """How many of ``names`` each built-in map explains, best first."""
    names = list(names)
    counts = {k: len(apply(names, k)) for k in ("hanim", *BUILTIN)}
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))  # stable: ties keep the listed order


def detect(names) -> tuple[str, dict[str, str]]:
    """The built-in map that covers most of ``names``: (map name, mapping)."""
    names = list(names)
    best = next(iter(coverage(names)))
    return best, apply(names, best)


def load_map(path: str | os.PathLike) -> dict[str, str]:
    """A user's name map from JSON or TOML: a flat table of file joint name -> H-Anim name."""
    path = Path(path)
    text = read_file(path, "name-map file")
    kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
    try:
        data = json.loads(text, parse_constant=_no_constant) if kind == "JSON" else tomllib.loads(text)
    except json.JSONDecodeError as e:
        raise RigError(f"name map is not valid JSON: {e.msg} (column {e.colno})", path, e.lineno) from None
    except tomllib.TOMLDecodeError as e:
        at = re.search(r"\(at line (\d+), column \d+\)$", str(e))
        raise RigError(f"name map is not valid TOML: {e}", path, int(at.group(1)) if at else None) from None
    except ValueError as e:  # JSON's NaN / Infinity
        raise RigError(f"name map is not valid JSON: {e}", path) from None
    except RecursionError:
        raise RigError(f"name map is not valid {kind}: nested too deeply (a map is one flat table)", path) from None
    if not isinstance(data, dict):
        raise RigError(f"name map must be a table of joint names, not a {type(data).__name__}", path, 1)
    bad = [k for k, v in data.items() if not isinstance(v, str)]
    if bad:
        raise RigError(f"name map entry {bad[0]!r} must map to a joint name string", path, _line_of(text, bad[0]))
    unknown = [(k, v) for k, v in data.items() if hanim.canonical(v) not in _HANIM]
    if unknown:
        k, v = unknown[0]
        raise RigError(f"name map target {v!r} is not an H-Anim joint name", path, _line_of(text, k))
    return dict(data)


def _no_constant(name):
    raise ValueError(f"{name} is not a joint name")


def _line_of(text: str, key: str) -> int | None:
    """The first line that holds ``key`` (bare or quoted): where the entry an error is about is written."""
    for n, line in enumerate(text.splitlines(), 1):
        if key in line:
            return n
    return None
