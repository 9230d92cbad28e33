"""Atomic writes: the new file has the permissions of any new file (umask), and
a failed write leaves the old file and no temporary behind."""

import os
import stat

import pytest

from pantobench.plant.io import atomic_write


@pytest.fixture
def umask():
    """Set a known umask for one test and restore the previous one."""
    old = os.umask(0o022)
    try:
        yield os.umask
    finally:
        os.umask(old)


@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_file_gets_umask_permissions_not_mkstemp_0600(tmp_path, umask, mask, expected):
    umask(mask)
    path = atomic_write(tmp_path / "run.csv", lambda fh: fh.write("t_s\n0.0\n"), mode="w")
    assert stat.S_IMODE(path.stat().st_mode) == expected
    assert path.read_text() == "t_s\n0.0\n"


def test_replacing_a_file_gives_the_new_file_umask_permissions(tmp_path, umask):
    target = tmp_path / "run.npz"
    target.write_bytes(b"old")
    target.chmod(0o600)
    atomic_write(target, lambda fh: fh.write(b"new"))
    assert target.read_bytes() == b"new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o644


def test_failed_write_keeps_old_file_and_leaves_no_temporary(tmp_path, umask):
    target = tmp_path / "r.csv"
    target.write_text("old")

    def boom(fh):
        fh.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, boom, mode="w")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.csv"]


def test_record_written_by_the_cli_is_readable_by_others(tmp_path, umask):
    """The complaint: ``pantobench simulate --out run.csv`` gave a 0600 file."""
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run

    rec = run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), 250,
              x_start=120.0, x_end=200.0, window=(150.0, 190.0))
    path = rec.save(tmp_path / "run.csv")
    assert stat.S_IMODE(path.stat().st_mode) & 0o044 == 0o044


def test_bad_mode():
    with pytest.raises(ValueError, match="mode must be 'wb' or 'w', got 'a'"):
        atomic_write("x", lambda fh: None, mode="a")
