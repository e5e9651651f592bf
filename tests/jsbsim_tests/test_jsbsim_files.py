"""A JSBSim aircraft file is read as every file is (spiralctl.io.read): a regular file
of at most CAPS["jsbsim_xml"] bytes, checked before JSBSim reads it; a file of 100 MB
or a FIFO is one line, not a minute of parsing or a hang."""

import os
import signal
from pathlib import Path

import pytest

pytest.importorskip("jsbsim")

from spiralctl.io.read import CAPS  # noqa: E402
from spiralctl.jsbsim.fdm import FDM, JSBSimError, read_xml  # noqa: E402


@pytest.fixture
def root(tmp_path):
    import jsbsim

    base = Path(jsbsim.get_default_root_dir())
    for d in ("engine", "systems"):
        os.symlink(base / d, tmp_path / d)
    (tmp_path / "aircraft" / "big").mkdir(parents=True)
    return tmp_path


def test_an_aircraft_file_of_100_mb_is_refused_before_jsbsim_reads_it(root):
    with open(root / "aircraft" / "big" / "big.xml", "wb") as fh:
        fh.truncate(100 << 20)
    with pytest.raises(JSBSimError, match=rf"big\.xml: file is 104857600 bytes, larger than "
                                          rf"the {CAPS['jsbsim_xml']} bytes a JSBSim aircraft "
                                          r"file may have"):
        FDM("big", root=root)


def test_an_aircraft_file_that_is_a_fifo_is_refused_without_blocking(root):
    os.mkfifo(root / "aircraft" / "big" / "big.xml")

    def blocked(*_a):
        raise TimeoutError("the read of the FIFO blocked for 20 s")

    old = signal.signal(signal.SIGALRM, blocked)
    signal.setitimer(signal.ITIMER_REAL, 20.0)
    try:
        with pytest.raises(JSBSimError, match=r"big\.xml: is a FIFO, not a regular file"):
            FDM("big", root=root)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def test_a_shipped_aircraft_reads_as_jsbsim_reads_it():
    import jsbsim
    import xml.etree.ElementTree as ET

    p = Path(jsbsim.get_default_root_dir()) / "aircraft" / "c172p" / "c172p.xml"
    ours, theirs = read_xml(p), ET.parse(p).getroot()
    assert ET.tostring(ours) == ET.tostring(theirs)


def test_not_xml_is_one_line(tmp_path):
    (tmp_path / "x.xml").write_text("<fdm_config><unclosed>")
    with pytest.raises(JSBSimError, match=r"x\.xml: not an XML file \(.*\)$"):
        read_xml(tmp_path / "x.xml")
