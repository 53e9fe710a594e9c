"""H-Anim 2.0 (ISO/IEC 19774) joint names, 1.x aliases, levels of articulation and standard joint centres.

Frame: right-handed, +Y up, +Z forward (the humanoid faces +Z), +X to the humanoid's left; metres.
Centres of the LOA 1 joints are the standard table (Badler 89-71 data, skull vertex at 1.7504 m). Joints the table
does not give (the extra spine, clavicle, foot and hand joints of LOA 2) are placed between their tabled neighbours
with typical human proportions.

Limits are per rotation axis (about the joint's local x, y, z, which at rest are the world axes), in radians.
Sign conventions that follow from the frame: knee flexion is +x, elbow flexion is -x, hip flexion is -x,
ankle plantar flexion is +x, left-arm and left-leg abduction are +z. The right side mirrors the left through the
YZ plane, which keeps x rotations and negates y and z rotations.
"""
from __future__ import annotations

import math

D = math.radians

#: humanoid height the standard centres were measured on (skull vertex), metres
STANDARD_HEIGHT = 1.7504


def _sagittal_bend(hip, knee, ankle) -> float:
    """Angle (rad) between the thigh (hip -> knee) and the shank (knee -> ankle) in the sagittal (y-z) plane."""
    a = math.atan2(knee[2] - hip[2], hip[1] - knee[1])
    b = math.atan2(ankle[2] - knee[2], knee[1] - ankle[1])
    return a - b


#: The standard centres put the knee about 18 deg bent at rest (knee ahead of the hip-ankle line). A knee limit of
#: 0 would forbid the anatomically straight leg, so walks and stances crouch; the lower knee limit is minus this
#: rest bend, which lets the knee reach straight (and no further: no hyperextension).
_KNEE_REST_BEND = _sagittal_bend((0.0961, 0.9124, -0.0001), (0.1040, 0.4867, 0.0308), (0.1101, 0.0656, -0.0736))

# (name, parent, centre, lower xyz, upper xyz, segment) for the midline and the left side.
_FREE = ((-math.pi, -math.pi, -math.pi), (math.pi, math.pi, math.pi))
_SPINE = ((D(-30), D(-30), D(-25)), (D(30), D(30), D(25)))
_NECK = ((D(-50), D(-70), D(-40)), (D(50), D(70), D(40)))

_LOA1 = [
    ("humanoid_root", None, (0.0, 0.824, 0.0277), *_FREE, "sacrum"),
    ("sacroiliac", "humanoid_root", (0.0, 0.9149, 0.0016), *_SPINE, "pelvis"),
    ("l_hip", "sacroiliac", (0.0961, 0.9124, -0.0001), (D(-120), D(-45), D(-30)), (D(30), D(45), D(50)), "l_thigh"),
    ("l_knee", "l_hip", (0.1040, 0.4867, 0.0308), (-_KNEE_REST_BEND, 0.0, 0.0), (D(150), 0.0, 0.0), "l_calf"),
    ("l_talocrural", "l_knee", (0.1101, 0.0656, -0.0736), (D(-30), D(-20), D(-25)), (D(50), D(20), D(25)), "l_talus"),
    ("l_metatarsophalangeal", "l_talocrural", (0.1086, 0.0001, 0.0368), (D(-60), 0.0, 0.0), (D(30), 0.0, 0.0),
     "l_tarsal_proximal_phalanx"),
    ("vl5", "humanoid_root", (0.0028, 1.0568, -0.0776), *_SPINE, "l5"),
    ("skullbase", "vl5", (0.0044, 1.6209, 0.0236), *_NECK, "skull"),
    ("l_shoulder", "vl5", (0.2029, 1.4376, -0.0387), (D(-180), D(-90), D(-30)), (D(60), D(90), D(180)), "l_upperarm"),
    ("l_elbow", "l_shoulder", (0.2014, 1.1357, -0.0682), (D(-150), 0.0, 0.0), (0.0, 0.0, 0.0), "l_forearm"),
    ("l_radiocarpal", "l_elbow", (0.1984, 0.8663, -0.0583), (D(-80), D(-90), D(-30)), (D(70), D(90), D(20)), "l_hand"),
]

# Sites (end effectors): name -> (joint, world position at rest)
_SITES_LOA1 = [
    ("skull_vertex", "skullbase", (0.0044, STANDARD_HEIGHT, 0.0)),
    ("l_hand_tip", "l_radiocarpal", (0.1984, 0.6760, -0.0500)),
    ("l_toe_tip", "l_metatarsophalangeal", (0.1086, 0.0001, 0.1400)),
    ("l_heel", "l_talocrural", (0.1101, 0.0001, -0.1150)),
]


def _lerp(a, b, t):
    return tuple(x + (y - x) * t for x, y in zip(a, b))


def _loa2_rows():
    c = {row[0]: row[2] for row in _LOA1}
    vt1 = (0.0065, 1.4951, -0.0387)
    rows = [
        ("humanoid_root", None, c["humanoid_root"], *_FREE, "sacrum"),
        ("sacroiliac", "humanoid_root", c["sacroiliac"], *_SPINE, "pelvis"),
    ]
    leg = {r[0]: r for r in _LOA1 if r[0].startswith("l_") and r[0] in
           ("l_hip", "l_knee", "l_talocrural", "l_metatarsophalangeal")}
    rows += [leg["l_hip"], leg["l_knee"], leg["l_talocrural"]]
    rows.append(("l_tarsometatarsal", "l_talocrural", (0.1092, 0.0250, -0.0150), (D(-10), D(-10), D(-10)),
                 (D(10), D(10), D(10)), "l_metatarsal"))
    mtp = leg["l_metatarsophalangeal"]
    rows.append((mtp[0], "l_tarsometatarsal", *mtp[2:]))
    rows.append(("l_tarsal_interphalangeal", "l_metatarsophalangeal", (0.1080, 0.0001, 0.0950), (D(-40), 0.0, 0.0),
                 (D(40), 0.0, 0.0), "l_tarsal_distal_phalanx"))
    spine = [("vl5", 0.0), ("vl3", 0.16), ("vl1", 0.32), ("vt10", 0.52), ("vt6", 0.74)]
    parent = "humanoid_root"
    for name, t in spine:
        rows.append((name, parent, _lerp(c["vl5"], vt1, t), *_SPINE, name.replace("v", "", 1)))
        parent = name
    rows.append(("vt1", parent, vt1, *_SPINE, "t1"))
    rows.append(("vc4", "vt1", _lerp(vt1, c["skullbase"], 0.40), *_NECK, "c4"))
    rows.append(("vc2", "vc4", _lerp(vt1, c["skullbase"], 0.72), *_NECK, "c2"))
    rows.append(("skullbase", "vc2", c["skullbase"], *_NECK, "skull"))
    rows.append(("l_sternoclavicular", "vt1", (0.0820, 1.4488, -0.0353), (D(-15), D(-30), D(-10)),
                 (D(15), D(30), D(30)), "l_clavicle"))
    rows.append(("l_acromioclavicular", "l_sternoclavicular", (0.1600, 1.4650, -0.0440), (D(-10), D(-10), D(-10)),
                 (D(10), D(10), D(10)), "l_scapula"))
    arm = {r[0]: r for r in _LOA1}
    rows.append(("l_shoulder", "l_acromioclavicular", *arm["l_shoulder"][2:]))
    rows += [arm["l_elbow"], arm["l_radiocarpal"][:5] + ("l_carpal",)]
    rows += _hand_rows(arm["l_radiocarpal"][2])
    return rows


_FINGER_Z = {1: 0.025, 2: 0.022, 3: 0.006, 4: -0.010, 5: -0.024}
_FLEX = ((D(-10), D(-10), D(-100)), (D(10), D(10), D(10)))  # left fingers curl toward -x (the palm): -z


def _hand_rows(w):
    rows = []
    add = lambda p, d: (p[0] + d[0], p[1] + d[1], p[2] + d[2])  # noqa: E731
    for k in range(1, 6):
        z = _FINGER_Z[k]
        cmc_name, mcp_name = f"l_carpometacarpal_{k}", f"l_metacarpophalangeal_{k}"
        if k == 1:
            cmc, mcp = add(w, (-0.005, -0.015, 0.015)), add(w, (-0.010, -0.045, 0.040))
        else:
            cmc, mcp = add(w, (0.0, -0.020, 0.6 * z)), add(w, (0.0, -0.095, z))
        rows.append((cmc_name, "l_radiocarpal", cmc, (D(-20), D(-20), D(-20)), (D(20), D(20), D(20)),
                     f"l_metacarpal_{k}"))
        rows.append((mcp_name, cmc_name, mcp, *_FLEX, f"l_carpal_proximal_phalanx_{k}"))
        if k == 1:
            rows.append(("l_carpal_interphalangeal_1", mcp_name, add(mcp, (-0.005, -0.030, 0.012)), *_FLEX,
                         "l_carpal_distal_phalanx_1"))
        else:
            pip = add(mcp, (0.0, -0.035 if k == 5 else -0.045, 0.0))
            rows.append((f"l_carpal_proximal_interphalangeal_{k}", mcp_name, pip, *_FLEX,
                         f"l_carpal_middle_phalanx_{k}"))
            rows.append((f"l_carpal_distal_interphalangeal_{k}", f"l_carpal_proximal_interphalangeal_{k}",
                         add(pip, (0.0, -0.025, 0.0)), *_FLEX, f"l_carpal_distal_phalanx_{k}"))
    return rows


def _mirror_name(name: str) -> str:
    return "r_" + name[2:] if name.startswith("l_") else name


def _with_right_side(rows):
    """Append the mirrored right side after each left joint, keeping parents before children."""
    out = []
    for name, parent, centre, lo, hi, seg in rows:
        out.append((name, parent, centre, lo, hi, seg))
    for name, parent, centre, lo, hi, seg in rows:
        if name.startswith("l_"):
            out.append((_mirror_name(name), _mirror_name(parent), (-centre[0], centre[1], centre[2]),
                        (lo[0], -hi[1], -hi[2]), (hi[0], -lo[1], -lo[2]), _mirror_name(seg)))
    return out


def _with_right_sites(sites):
    out = list(sites)
    for name, joint, p in sites:
        if name.startswith("l_"):
            out.append((_mirror_name(name), _mirror_name(joint), (-p[0], p[1], p[2])))
    return out


def _hand_sites():
    rows = {r[0]: r[2] for r in _hand_rows(_LOA1[-1][2])}
    sites = []
    for k in range(1, 6):
        last = "l_carpal_interphalangeal_1" if k == 1 else f"l_carpal_distal_interphalangeal_{k}"
        p = rows[last]
        sites.append((f"l_digit{k}_tip", last, (p[0], p[1] - 0.022, p[2] + (0.005 if k == 1 else 0.0))))
    return sites


def loa_rows(loa: int):
    """Joint rows (name, parent, centre, lower, upper, segment) and site rows of a built-in level of articulation."""
    if loa == 0:
        return [_LOA1[0]], []
    if loa == 1:
        return _with_right_side(_LOA1), _with_right_sites(_SITES_LOA1)
    if loa == 2:
        sites = [s for s in _SITES_LOA1 if s[0] != "l_hand_tip"]
        sites = [(n, "l_tarsal_interphalangeal" if n == "l_toe_tip" else j, p) for n, j, p in sites]
        return _with_right_side(_loa2_rows()), _with_right_sites(sites + _hand_sites())
    raise ValueError(f"level of articulation {loa} is not built in (0, 1 and 2 are); load LOA 3 from a file")


#: H-Anim 1.x names (and a few common spellings) -> H-Anim 2.0 names
ALIASES: dict[str, str] = {"HumanoidRoot": "humanoid_root"}
for _side in ("l", "r"):
    ALIASES.update({
        f"{_side}_ankle": f"{_side}_talocrural",
        f"{_side}_wrist": f"{_side}_radiocarpal",
        f"{_side}_midtarsal": f"{_side}_metatarsophalangeal",
        f"{_side}_metatarsal": f"{_side}_tarsometatarsal",
        f"{_side}_thumb1": f"{_side}_carpometacarpal_1",
        f"{_side}_thumb2": f"{_side}_metacarpophalangeal_1",
        f"{_side}_thumb3": f"{_side}_carpal_interphalangeal_1",
    })
    for _k, _finger in enumerate(("index", "middle", "ring", "pinky"), start=2):
        ALIASES.update({
            f"{_side}_{_finger}0": f"{_side}_carpometacarpal_{_k}",
            f"{_side}_{_finger}1": f"{_side}_metacarpophalangeal_{_k}",
            f"{_side}_{_finger}2": f"{_side}_carpal_proximal_interphalangeal_{_k}",
            f"{_side}_{_finger}3": f"{_side}_carpal_distal_interphalangeal_{_k}",
        })


def canonical(name: str) -> str:
    """The H-Anim 2.0 name for a 2.0 or 1.x joint name (unknown names come back unchanged)."""
    return ALIASES.get(name, name)
