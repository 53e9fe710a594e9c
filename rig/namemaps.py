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


def _biovision() -> dict[str, str]:
    m = {"Hips": "humanoid_root", "Chest": "vl5", "Chest2": "vt10", "Chest3": "vt6", "Chest4": "vt1", "Neck": "vc4",
         "Head": "skullbase"}
    for side, s in _SIDES:
        m.update({f"{side}Collar": f"{s}_sternoclavicular", f"{side}Shoulder": f"{s}_shoulder",
                  f"{side}Elbow": f"{s}_elbow", f"{side}Wrist": f"{s}_radiocarpal", f"{side}Hip": f"{s}_hip",
                  f"{side}Knee": f"{s}_knee", f"{side}Ankle": f"{s}_talocrural",
                  f"{side}Toe": f"{s}_metatarsophalangeal"})
    return m


def _uplow() -> dict[str, str]:
    m = {"Hips": "humanoid_root", "Chest": "vl5", "Neck": "vc4", "Head": "skullbase"}
    for side, s in _SIDES:
        m.update({f"{side}Collar": f"{s}_sternoclavicular", f"{side}UpArm": f"{s}_shoulder",
                  f"{side}LowArm": f"{s}_elbow", f"{side}Hand": f"{s}_radiocarpal", f"{side}UpLeg": f"{s}_hip",
                  f"{side}LowLeg": f"{s}_knee", f"{side}Foot": f"{s}_talocrural",
                  f"{side}Toe": f"{s}_metatarsophalangeal"})
    return m


def _bandai() -> dict[str, str]:
    m = {"Hips": "humanoid_root", "Spine": "vl5", "Chest": "vt6", "Neck": "vc4", "Head": "skullbase"}
    for s, side in (("l", "L"), ("r", "R")):
        m.update({f"Shoulder_{side}": f"{s}_sternoclavicular", f"UpperArm_{side}": f"{s}_shoulder",
                  f"LowerArm_{side}": f"{s}_elbow", f"Hand_{side}": f"{s}_radiocarpal", f"UpperLeg_{side}": f"{s}_hip",
                  f"LowerLeg_{side}": f"{s}_knee", f"Foot_{side}": f"{s}_talocrural",
                  f"Toes_{side}": f"{s}_metatarsophalangeal"})
    return m


def _makehuman() -> dict[str, str]:
    # spine05 is the lowest spine bone; the 02 bones of arm and leg are twist bones, left unmapped
    m = {"root": "humanoid_root", "spine05": "vl5", "spine04": "vl3", "spine03": "vl1", "spine02": "vt10",
         "spine01": "vt1", "neck01": "vc4", "neck02": "vc2", "head": "skullbase"}
    for s, side in (("l", "L"), ("r", "R")):
        m.update({f"clavicle.{side}": f"{s}_sternoclavicular", f"shoulder01.{side}": f"{s}_acromioclavicular",
                  f"upperarm01.{side}": f"{s}_shoulder", f"lowerarm01.{side}": f"{s}_elbow",
                  f"wrist.{side}": f"{s}_radiocarpal", f"upperleg01.{side}": f"{s}_hip",
                  f"lowerleg01.{side}": f"{s}_knee", f"foot.{side}": f"{s}_talocrural",
                  f"toe1-1.{side}": f"{s}_metatarsophalangeal"})
    return m


BUILTIN = {"cmu": _cmu(), "mixamo": _mixamo(), "biovision": _biovision(), "uplow": _uplow(), "bandai": _bandai(),
           "makehuman": _makehuman()}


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
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        line = getattr(e, "lineno", None)
        raise RigError(f"name map is not valid {path.suffix.lstrip('.').upper() or 'TOML'}: {e}", path, line) from None
    bad = [k for k, v in data.items() if not isinstance(v, str)]
    if bad:
        raise RigError(f"name map entry {bad[0]!r} must map to a joint name string", path)
    unknown = [v for v in data.values() if hanim.canonical(v) not in _HANIM]
    if unknown:
        raise RigError(f"name map target {unknown[0]!r} is not an H-Anim joint name", path)
    return dict(data)
