"""Every file spiralctl reads: a regular file, its size capped before it is read, its
JSON nesting bounded (spiralctl.io.read).

A FIFO is refused without blocking, a device without being read, a symbolic link
where the file must be in its folder is refused, and a file larger than its cap
is refused from its size (and, if it lies about its size, after cap + 1 bytes).
"""

import json
import os
import socket

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spiralctl.errors import AircraftFileError, InputError
from spiralctl.io.read import json_depth, load_json, read_bytes, read_text


def test_a_regular_file_is_read_whole(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(b"x" * 1000)
    assert read_bytes(p, limit=1000, what="a file") == b"x" * 1000
    assert read_text(p, limit=1000, what="a file") == "x" * 1000


def test_a_file_one_byte_over_its_cap_is_refused_naming_both_sizes(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(b"x" * 1001)
    with pytest.raises(InputError, match=r"f: file is 1001 bytes, larger than the 1000 bytes "
                                         r"a manifest may have \(hint\)"):
        read_bytes(p, limit=1000, what="a manifest", hint=" (hint)")


def test_a_fifo_is_refused_without_blocking(tmp_path):
    p = tmp_path / "fifo"
    os.mkfifo(p)  # no writer: opening it for reading without O_NONBLOCK would block
    for follow in (True, False):
        with pytest.raises(InputError, match="is a FIFO, not a regular file; a journal must be"):
            read_bytes(p, limit=10, what="a journal", follow=follow)


def test_a_device_is_refused_without_being_read():
    with pytest.raises(AircraftFileError, match="/dev/zero: is a device, not a regular file"):
        read_bytes("/dev/zero", limit=1 << 20, what="an aircraft file", error=AircraftFileError)


def test_a_socket_and_a_directory_are_refused(tmp_path):
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(tmp_path / "sock"))
        with pytest.raises(InputError, match="is a socket, not a regular file"):
            read_bytes(tmp_path / "sock", limit=10, what="a file")
    finally:
        s.close()
    with pytest.raises(InputError, match="is a directory, not a file"):
        read_bytes(tmp_path, limit=10, what="a file")


def test_a_link_is_followed_only_where_the_user_named_the_file(tmp_path):
    (tmp_path / "real").write_bytes(b"data")
    os.symlink(tmp_path / "real", tmp_path / "link")
    os.symlink("/dev/zero", tmp_path / "zero")
    assert read_bytes(tmp_path / "link", limit=10, what="a file") == b"data"
    with pytest.raises(InputError, match="link: is a symbolic link, not a regular file; a part "
                                         "must be a regular file inside its folder"):
        read_bytes(tmp_path / "link", limit=10, what="a part", follow=False)
    # followed, the link to a device is refused as the device
    with pytest.raises(InputError, match="zero: is a device"):
        read_bytes(tmp_path / "zero", limit=10, what="a file")


def test_missing_file_is_marked_missing(tmp_path):
    with pytest.raises(InputError, match="journal not found") as e:
        read_bytes(tmp_path / "none", limit=10, what="a journal")
    assert e.value.missing


def test_a_file_that_lies_about_its_size_is_cut_at_cap_plus_one(monkeypatch):
    """The cap holds on the bytes read too: /proc/self/maps reports a size of 0 and
    holds far more than 100 bytes; it is refused after 101 bytes are read."""
    import spiralctl.io.read as rd

    assert os.stat("/proc/self/maps").st_size == 0
    reads = []
    real_read = os.read
    monkeypatch.setattr(rd.os, "read", lambda fd, n: reads.append(len(real_read(fd, n)))
                        or b"x" * reads[-1])
    with pytest.raises(InputError, match="file is larger than the 100 bytes"):
        read_bytes("/proc/self/maps", limit=100, what="a file")
    assert sum(reads) == 101


def test_json_nested_beyond_the_bound_is_one_line_not_a_recursion_error():
    with pytest.raises(InputError, match=r"m\.json: damaged manifest \(nested 100000 deep, "
                                         r"more than the 32 levels"):
        load_json(b"[" * 100000, what="manifest", where="m.json")
    with pytest.raises(InputError, match=r"not JSON"):
        load_json(b"[" * 30, what="manifest", where="m.json")  # within bounds, still broken
    assert load_json(b'{"a": [[1]]}', what="manifest", where="m.json") == {"a": [[1]]}


def _depth(v):
    if isinstance(v, dict):
        return 1 + max((_depth(x) for x in v.values()), default=0)
    if isinstance(v, list):
        return 1 + max((_depth(x) for x in v), default=0)
    return 0


_TEXT = st.text(alphabet=st.sampled_from('ab[]{}"\\\n\x00é'), max_size=6)
_JSON = st.recursive(st.none() | st.integers() | _TEXT,
                     lambda kids: st.lists(kids, max_size=3) | st.dictionaries(_TEXT, kids,
                                                                               max_size=3),
                     max_leaves=20)


@settings(max_examples=300, deadline=None)
@given(_JSON, st.booleans())
def test_json_depth_is_the_depth_of_the_parsed_document(doc, ascii_only):
    """The depth found on the bytes (strings with brackets, quotes and backslashes in
    them skipped) is the depth of the document, computed on it recursively."""
    raw = json.dumps(doc, ensure_ascii=ascii_only).encode()
    assert json_depth(raw) == _depth(doc)


def test_the_head_of_a_file_is_read_without_the_rest_and_a_fifo_refused(tmp_path):
    from spiralctl.io.read import read_head

    p = tmp_path / "big.png"
    with open(p, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n")
        fh.truncate(1 << 30)  # sparse: the head alone is read
    assert read_head(p, 8, what="a figure") == b"\x89PNG\r\n\x1a\n"
    os.mkfifo(tmp_path / "f.png")
    with pytest.raises(InputError, match="is a FIFO, not a regular file; a figure must be"):
        read_head(tmp_path / "f.png", 8, what="a figure")
