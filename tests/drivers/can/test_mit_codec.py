import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drivers.can import CanError, Command, Reply, VENDORS, Vendor, clamp_command, pack_command, pack_reply, \
    register_vendor, unpack_command, unpack_reply, vendor
from drivers.can.mit import resolution
from drivers.can.vendors import REPLY_LAYOUTS
from drivers.errors import BusError

MODELS = ["damiao-dm4310", "damiao-dm4340", "damiao-dm8009", "cubemars-ak60-6", "cubemars-ak70-10", "cubemars-ak80-9"]
finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(MODELS), finite, finite, finite, finite, finite)
def test_command_round_trip_within_half_a_step_after_clamping(model, p, v, kp, kd, t):
    row = vendor(model)
    cmd, report = clamp_command(row, Command(p, v, kp, kd, t))
    back = unpack_command(row, pack_command(row, cmd))
    for name, x in zip(("p", "v", "kp", "kd", "t"), (p, v, kp, kd, t)):
        lo, hi = row.range(name)
        want = min(max(x, lo), hi)
        assert abs(getattr(back, name) - want) <= resolution(row, name) / 2 + 1e-9
        assert (want != x) == any(f": {name} " in line for line in report)


@pytest.mark.parametrize("model", MODELS)
def test_out_of_range_lands_on_the_field_edge_never_wraps(model):
    row = vendor(model)
    over = Command(row.p_max + 1, row.v_max * 2, row.kp_max + 1, row.kd_max + 1, row.t_max * 1.1)
    under = Command(-row.p_max - 1, -row.v_max * 2, -1, -1, -row.t_max * 1.1)
    top = pack_command(row, clamp_command(row, over)[0])
    bottom = pack_command(row, clamp_command(row, under)[0])
    assert top == bytes([0xFF] * 8)                   # every field at 2^bits - 1
    assert bottom == bytes(8)                         # every field at 0
    assert len(clamp_command(row, over)[1]) == 5 and len(clamp_command(row, under)[1]) == 5


def test_unclamped_values_never_reach_the_packer():
    with pytest.raises(CanError):
        pack_command(vendor("damiao-dm4310"), Command(t=10.5))
    with pytest.raises(CanError, match="NaN"):
        clamp_command(vendor("damiao-dm4310"), Command(p=math.nan))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(MODELS), st.integers(1, 15), st.floats(-12.5, 12.5), st.floats(-1, 1), st.floats(-1, 1),
       st.integers(0, 150), st.integers(0, 150))
def test_reply_round_trip(model, mid, p, vf, tf, tmos, trot):
    row = vendor(model)
    code = list(row.codes.values())[mid % len(row.codes)]
    r = Reply(mid, p, vf * row.v_max, tf * row.t_max, tmos, trot, code)
    back = unpack_reply(row, pack_reply(row, r))
    assert back.id == mid and back.err == code
    assert abs(back.p - p) <= resolution(row, "p", REPLY_LAYOUTS[row.reply]) / 2 + 1e-9
    assert abs(back.v - r.v) <= resolution(row, "v", REPLY_LAYOUTS[row.reply]) / 2 + 1e-9
    assert abs(back.t - r.t) <= resolution(row, "t", REPLY_LAYOUTS[row.reply]) / 2 + 1e-9
    assert back.t_mos == tmos
    if row.reply == "damiao":
        assert back.t_rotor == trot
    else:                       # CubeMars replies carry one temperature
        assert math.isnan(back.t_rotor)


def test_damiao_reply_byte0_is_id_low_nibble_and_error_high_nibble():
    row = vendor("damiao-dm4310")
    data = pack_reply(row, Reply(0x13, 0.0, 0.0, 0.0, 30, 40, row.codes["over_temp"]))
    assert data[0] == (0x13 & 0xF) | (0xC << 4)
    assert data[6] == 30 and data[7] == 40
    assert row.describe(0xC) == "over-temp" and row.is_fault(0xC) and not row.is_fault(1)


def test_dm4310_command_bytes_match_the_reference_layout():
    row = vendor("damiao-dm4310")
    data = pack_command(row, Command(0.0, 0.0, 0.0, 0.0, 0.0))
    # p mid-range 0x8000 (32767.5 rounds up), v/t 0x800, kp/kd 0
    assert data == bytes([0x80, 0x00, 0x80, 0x00, 0x00, 0x00, 0x08, 0x00])


def test_vendor_rows_are_data_and_extensible():
    assert {"damiao-dm4310", "damiao-dm4340", "damiao-dm8009", "cubemars-ak60-6", "cubemars-ak70-10",
            "cubemars-ak80-9"} <= set(VENDORS)
    row = register_vendor(Vendor("acme-q1", 6.28, 20.0, 5.0, reply="cubemars"), replace_existing=True)
    assert vendor("acme-q1") is row
    assert vendor("damiao-dm4310", {"t_max": 5.0}).t_max == 5.0
    with pytest.raises(BusError, match="unknown CAN motor 'damiao-dm9999'.*register_vendor"):
        vendor("damiao-dm9999")
    with pytest.raises(CanError, match="unknown range"):
        vendor("damiao-dm4310", {"torque": 3})
    with pytest.raises(CanError, match="already registered"):
        register_vendor(Vendor("acme-q1", 6.28, 20.0, 5.0))
    VENDORS.pop("acme-q1")
