"""The protocol table: every place that differs per protocol reads its row, and the real wire never loads the
simulator."""
import subprocess
import sys

import pytest

from drivers import BusError
from drivers.models import get_family, get_model
from drivers.protocols import PROTOCOLS, Protocol, load, protocol, register_protocol


def test_each_shipped_row_names_classes_that_load_and_a_model_of_its_family():
    assert list(PROTOCOLS)[:4] == ["dynamixel2", "dynamixel1", "feetech-sts", "feetech-scs"]
    for name in ("dynamixel2", "dynamixel1", "feetech-sts", "feetech-scs"):
        row = protocol(name)
        assert load(row.bus).protocol == name and callable(load(row.engine))
        assert get_model(row.default_model).family is get_family(row.family)
        assert name in get_family(row.family).protocols and row.sdk_bauds and row.help


def test_homing_signs_say_how_the_reading_uses_homing_offset():
    # what robot calibration reads: Dynamixel X adds Homing_Offset to the reading, Feetech STS subtracts it
    assert {n: protocol(n).homing_sign for n in ("dynamixel2", "dynamixel1", "feetech-sts", "feetech-scs")} == {
        "dynamixel2": 1, "dynamixel1": None, "feetech-sts": -1, "feetech-scs": None}


def test_unknown_names_and_bad_rows_are_one_line_errors():
    with pytest.raises(BusError, match=r"^unknown protocol 'rs485'; known: dynamixel2, dynamixel1, feetech-sts"):
        protocol("rs485")
    with pytest.raises(BusError, match="homing_sign is \\+1, -1 or None, got 2"):
        register_protocol("bad", Protocol("m:C", "m:E", "x", "xl430-w250", (57600,), 2, "bad"))
    assert "bad" not in PROTOCOLS
    with pytest.raises(BusError, match="cannot load 'drivers.nowhere:Bus'"):
        load("drivers.nowhere:Bus")


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


def test_a_real_port_never_imports_the_simulator_and_a_sim_url_needs_no_import():
    real = _run("import sys, drivers\n"
                "try:\n    drivers.open_bus('/dev/no-such-tty', 'dynamixel2')\n"
                "except drivers.PortError as e:\n    print(e)\n"
                "print(sorted(m for m in sys.modules if m.startswith('drivers.sim')))")
    assert real.splitlines() == ["no such port /dev/no-such-tty: is the adapter plugged in? "
                                 "(ls /dev/ttyUSB* /dev/ttyACM*)", "[]"]
    sim = _run("import drivers\n"
               "print(drivers.open_bus('sim://feetech-sts?ids=1-2', 'feetech-sts').scan(range(4)))")
    assert sim == "[{'id': 1, 'model': 'sts3215', 'model_number': 777}, {'id': 2, 'model': 'sts3215', " \
                  "'model_number': 777}]"
