"""Which profile files a ``CheckPreference`` caller may make the planner read: regular files
under a size limit, inside the package's ``config/profiles`` or a directory of the planner's
``profile_dirs`` parameter. Anything else (another path, ``..``, a symlink out, a hard link
(a file with more than one name: another may be outside), a file on a mount inside the directory,
a FIFO, a device, a directory, a file too big) is refused with a reason before a byte is read, so a
service client cannot make the robot hang on a FIFO, read ``/dev/zero`` until memory runs out,
or probe arbitrary files.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "mine.yaml").write_text("prices: {travel_time: {cost: 1}}")
>>> access = ProfileAccess([d], max_bytes=1000)
>>> access.resolve("mine.yaml") == (d / "mine.yaml").resolve()
True
>>> access.resolve("/etc/passwd")
Traceback (most recent call last):
...
explainable_nav.errors.InputError: check_preference.profile_file: '/etc/passwd' is not in a profile directory ...
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Iterable

from explainable_nav.core.limits import clip
from explainable_nav.errors import InputError
from explainable_nav.navigation.domain import config_dirs

#: Default size limit of a profile file (a profile is a few hundred bytes).
MAX_PROFILE_BYTES = 1024 * 1024
FIELD = "check_preference.profile_file"


def packaged_profile_dirs() -> list[Path]:
    """The ``profiles`` folders of the embedded config (source checkout, pip or colcon install)."""
    return [d / "profiles" for d in config_dirs() if (d / "profiles").is_dir()]


def _aliased(info: os.stat_result, home: Path) -> str:
    """Why a regular file inside an allowed directory may still be another place's file, or "".
    A symlink is resolved (realpath) before this; a hard link is not: every name of a file is
    equal, and nothing says where the others are, so a file with more than one name is refused.
    A file on another file system than its directory (a mount inside it) is refused too."""
    if info.st_nlink > 1:
        return f"has {info.st_nlink} hard links (other names)"
    try:
        if os.stat(home).st_dev != info.st_dev:
            return "is on another file system (a mount inside the profile directory)"
    except OSError:
        return "is in a profile directory that cannot be read"
    return ""


class ProfileAccess:
    """The allowed directories (resolved once, at start-up) and the size limit."""

    def __init__(self, directories: Iterable[str | os.PathLike[str]], max_bytes: int = MAX_PROFILE_BYTES) -> None:
        self.directories = tuple(dict.fromkeys(Path(os.path.expanduser(str(d))).resolve() for d in directories))
        self.max_bytes = int(max_bytes)

    def _where(self) -> str:
        return ", ".join(map(str, self.directories)) or "(none)"

    def resolve(self, name: str) -> Path:
        """The real path of an allowed profile file: ``name`` relative to an allowed directory (the
        first that has it) or an absolute path inside one; else a :class:`~explainable_nav.errors.InputError` saying why."""
        if "\0" in name:
            raise InputError(f"{FIELD}: the name contains a NUL byte; give a file name")
        given = Path(name)
        candidates = [given] if given.is_absolute() else [d / given for d in self.directories]
        for candidate in candidates:
            real = Path(os.path.realpath(candidate))
            home = next((d for d in self.directories if real.is_relative_to(d)), None)
            if home is None:
                if given.is_absolute() or ".." in given.parts or os.path.lexists(candidate):
                    raise InputError(f"{FIELD}: '{clip(name)}' is not in a profile directory ({self._where()}); put the "
                                     "file there or add its directory to the planner's profile_dirs parameter")
                continue  # not in this directory; maybe in the next
            try:
                info = os.stat(real)
            except OSError:
                continue
            if not stat.S_ISREG(info.st_mode):
                raise InputError(f"{FIELD}: '{clip(name)}' is not a regular file (a FIFO, device or directory is never "
                                 "read); give a profile file")
            alias = _aliased(info, home)
            if alias:
                raise InputError(f"{FIELD}: '{clip(name)}' {alias}, so it may be a file from outside the profile "
                                 "directories and is never read; put a copy of the file there instead")
            if info.st_size > self.max_bytes:
                raise InputError(f"{FIELD}: '{clip(name)}' has {info.st_size} bytes, more than the limit "
                                 f"profile_max_bytes = {self.max_bytes}; give a smaller profile file")
            return real
        raise InputError(f"{FIELD}: '{clip(name)}' does not exist in a profile directory ({self._where()})")
