"""Atomic writes: whole files or none, with ordinary permissions."""

import os
import stat

import pytest

from mavplan import atomic


def test_written_file_has_umask_permissions(tmp_path):
    target = tmp_path / "out.txt"
    atomic.write_text(target, "hello")
    umask = os.umask(0)
    os.umask(umask)
    assert target.read_text() == "hello"
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


def test_error_leaves_no_file_and_no_temporary(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_error_keeps_the_previous_file(tmp_path):
    target = tmp_path / "out.txt"
    atomic.write_text(target, "old")
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("new")
            raise RuntimeError("boom")
    assert target.read_text() == "old"


def test_symlink_is_followed_and_kept(tmp_path):
    real = tmp_path / "real" / "mission.plan"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.plan"
    link.symlink_to(real)
    atomic.write_text(link, "new")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == "new"
    assert sorted(p.name for p in real.parent.iterdir()) == ["mission.plan"]  # temporary made and renamed there
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.plan", "real"]


def test_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.plan"
    link.symlink_to(tmp_path / "new.plan")
    atomic.write_text(link, "x")
    assert link.is_symlink() and (tmp_path / "new.plan").read_text() == "x"


@pytest.mark.parametrize("kind, words", [("fifo", "is a FIFO"), ("dir", "is a directory"),
                                         ("link-to-fifo", "is a FIFO")])
def test_non_regular_targets_are_refused(tmp_path, kind, words):
    target = tmp_path / "out.plan"
    special = tmp_path / "special"
    if kind == "dir":
        target.mkdir()
    else:
        os.mkfifo(special if kind == "link-to-fifo" else target)
        if kind == "link-to-fifo":
            target.symlink_to(special)
    with pytest.raises(atomic.OutputError, match=words) as err:
        atomic.write_text(target, "data")
    assert str(err.value).startswith(str(target)) and "\n" not in str(err.value)
    assert stat.S_ISFIFO(os.stat(target).st_mode) or target.is_dir()  # untouched
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_parent_that_is_a_file_is_an_output_error(tmp_path):
    (tmp_path / "afile").write_text("x")
    for target in (tmp_path / "afile" / "x.plan", tmp_path / "afile" / "sub" / "x.plan"):
        with pytest.raises(atomic.OutputError, match="a parent directory is a file"):
            atomic.write_text(target, "data")
    assert (tmp_path / "afile").read_text() == "x"


def test_check_writable_dir(tmp_path):
    (tmp_path / "afile").write_text("x")
    atomic.check_writable_dir(tmp_path / "new" / "deeper", "--out")
    with pytest.raises(atomic.OutputError, match=r"--out: .*afile: exists and is not a directory"):
        atomic.check_writable_dir(tmp_path / "afile", "--out")
    with pytest.raises(atomic.OutputError, match=r"cannot be created, .*afile is a file"):
        atomic.check_writable_dir(tmp_path / "afile" / "sub", "--out")


def test_a_failed_write_is_a_one_line_error_and_leaves_nothing(tmp_path):
    """What a full disk looks like from inside the write: an OSError, reported by name."""
    import errno

    from mavplan.atomic import OutputError, atomic_path

    target = tmp_path / "x.plan"
    with pytest.raises(OutputError) as info:
        with atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert str(target) in str(info.value) and "No space left on device" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_replacing_a_file_keeps_its_permissions(tmp_path):
    from mavplan.atomic import write_text

    target = tmp_path / "private.plan"
    target.write_text("old")
    os.chmod(target, 0o600)
    write_text(target, "new")
    assert target.read_text() == "new" and stat.S_IMODE(target.stat().st_mode) == 0o600
