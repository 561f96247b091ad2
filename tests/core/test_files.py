"""reflexsim.files.read_regular_file: the one read behind every file input (TOML, vendor
model, ELF, saved detector): each kind of bad file is refused before any blocking read."""

from __future__ import annotations

import os

import pytest

from reflexsim.errors import UnreadableFileError
from reflexsim.files import read_regular_file


def test_a_regular_file_within_the_limit_is_read_whole(tmp_path):
    f = tmp_path / "a.txt"
    f.write_bytes(b"x" * 100)
    assert read_regular_file(f, 100, "a text file") == b"x" * 100


@pytest.mark.parametrize("case, kind, words", [
    ("missing", "missing", "file not found"),
    ("directory", "directory", "is a directory, expected a text file"),
    ("fifo", "special", "not a regular file"),
    ("device", "special", "not a regular file"),
    ("too_big", "too_big", "101 bytes, more than the 100"),
])
def test_each_bad_file_is_one_error_of_its_kind(tmp_path, case, kind, words):
    path = {"missing": tmp_path / "none", "directory": tmp_path, "fifo": tmp_path / "fifo",
            "device": "/dev/zero", "too_big": tmp_path / "big"}[case]
    if case == "fifo":
        os.mkfifo(path)  # opening it would wait for a writer forever
    if case == "too_big":
        path.write_bytes(b"x" * 101)
    with pytest.raises(UnreadableFileError) as err:
        read_regular_file(path, 100, "a text file")
    assert err.value.kind == kind and words in err.value.reason
    assert err.value.size == (101 if case == "too_big" else None)
    assert str(path) in str(err.value)
