"""USB adapters' latency timer: read from sysfs, used as the reply allowance, and a slow one explained to the user."""
import os

from drivers.latency import default_latency_ms, latency_notes, usb_latency_timer_ms


def fake_sysfs(tmp_path, name, value):
    d = tmp_path / "sysfs" / name
    d.mkdir(parents=True)
    (d / "latency_timer").write_text(f"{value}\n")
    return str(tmp_path / "sysfs")


def test_the_ftdi_default_is_read_used_and_explained(tmp_path):
    sysfs = fake_sysfs(tmp_path, "ttyUSB0", 16)
    assert usb_latency_timer_ms("/dev/ttyUSB0", sysfs) == 16
    assert default_latency_ms("/dev/ttyUSB0", sysfs) == 16.0
    (note,) = latency_notes("/dev/ttyUSB0", sysfs)
    assert "latency timer is 16 ms" in note and "~58 Hz" in note
    assert f"echo 1 | sudo tee {sysfs}/ttyUSB0/latency_timer" in note


def test_a_tuned_adapter_gets_a_short_allowance_and_no_note(tmp_path):
    sysfs = fake_sysfs(tmp_path, "ttyUSB1", 1)
    assert default_latency_ms("/dev/ttyUSB1", sysfs) == 4.0      # 4 ms at least: USB jitter is not a lost reply
    assert latency_notes("/dev/ttyUSB1", sysfs) == []


def test_a_by_id_link_is_followed_to_its_tty(tmp_path):
    sysfs = fake_sysfs(tmp_path, "ttyUSB2", 8)
    dev = tmp_path / "dev"
    dev.mkdir()
    (dev / "ttyUSB2").write_text("")
    link = dev / "usb-FTDI_FT232R_A50285BI-if00-port0"
    os.symlink(dev / "ttyUSB2", link)
    assert usb_latency_timer_ms(str(link), sysfs) == 8
    assert "8 ms" in latency_notes(str(link), sysfs)[0]


def test_ports_without_a_timer_keep_their_allowances(tmp_path):
    sysfs = str(tmp_path / "empty")
    assert usb_latency_timer_ms("/dev/ttyACM0", sysfs) is None
    assert default_latency_ms("/dev/ttyACM0", sysfs) == 16.0      # an adapter we cannot read: assume FTDI's default
    assert default_latency_ms("/dev/pts/4", sysfs) == 20.0        # a simulator behind a pty
    assert default_latency_ms("sim://dynamixel2?ids=1", sysfs) == 2.0
    assert latency_notes("/dev/ttyACM0", sysfs) == latency_notes("sim://feetech-sts?ids=1", sysfs) == []
