"""The keyframes of DynaBARN's official obstacles, read from their compiled Gazebo plugins.

The BARN Challenge's 60 DynaBARN worlds (``jackal_helper/worlds/DynaBARN/world_N.world``) animate each
cylinder with a plugin (``jackal_helper/plugins/<tier>libobs_K.so``) that ``create_plugin_polynomial.py``
wrote from one template and compiled unoptimised: its ``Load`` builds a looped ``PoseAnimation`` and calls
``CreateKeyFrame(t)``, ``Vector3d(x, y, 0)`` and ``Quaterniond(0, 0, 0)`` for each keyframe, with every number
a literal. Unoptimised x86-64 code loads each literal into ``%xmm0`` just before it is used, in one of three
forms: ``movsd disp32(%rip), %xmm0`` (``F2 0F 10 05``) or ``mov disp32(%rip), %rax`` (``48 8B 05``), both
from ``.rodata``, or ``pxor %xmm0, %xmm0`` (``66 0F EF C0``) for a zero. So the literals of ``Load``, in
order, are the animation's length, then per keyframe its time, z, y, x (the arguments are evaluated right to
left) and the rotation's three zeros.

:func:`keyframes` reads them without running anything: the ELF file's section headers, its symbol table for
``Load``'s bytes, those three byte patterns, and ``.rodata`` for the values; a file that is not such a plugin
(not a 64-bit little-endian ELF, no ``Load``, literals that are not 1 + 7 per keyframe with those zeros and
times that never decrease) is a one-line :class:`~planner.errors.SceneError` naming it, never a guess.
``scripts/dynabarn_keyframes.py`` reads the same plugins through binutils' ``objdump`` as a check.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from planner.errors import SceneError
from planner.scene import printable

MAX_PLUGIN_BYTES = 8 << 20
"""A plugin larger than this is refused before it is read [B]."""
MAX_KEYFRAMES = 100
"""The most keyframes a plugin may have (a qfree motion's most waypoints) [-]."""
_MOVSD = b"\xf2\x0f\x10\x05"
_MOV = b"\x48\x8b\x05"
_PXOR = b"\x66\x0f\xef\xc0"


def _sections(data: bytes, source: str) -> list[tuple[str, int, int, int, int, int]]:
    """The section headers, in order: (name, type, address, file offset, size, link)."""
    if len(data) < 64 or data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise SceneError(source, "plugin", "not a 64-bit little-endian ELF file")
    shoff = struct.unpack_from("<Q", data, 0x28)[0]
    entsize, count, names = struct.unpack_from("<HHH", data, 0x3A)
    if entsize != 64 or not 0 < count < 1000 or names >= count or shoff + count * 64 > len(data):
        raise SceneError(source, "plugin", "its section headers do not fit the file")
    raw = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + 64 * k) for k in range(count)]
    for r in raw:
        if r[1] != 8 and r[5] and r[4] + r[5] > len(data):  # NOBITS (.bss) has no bytes in the file
            raise SceneError(source, "plugin", "a section runs past the end of the file")
    _, _, _, _, str_off, str_size, *_ = raw[names]

    def name(at: int) -> str:
        end = data.find(b"\0", str_off + at, str_off + str_size)
        return data[str_off + at : end].decode("ascii", "replace") if end >= 0 else ""

    return [(name(r[0]), r[1], r[3], r[4], r[5], r[6]) for r in raw]


def _section(secs, name: str):
    return next((s for s in secs if s[0] == name), None)


def _load_bytes(data: bytes, secs, source: str) -> tuple[int, bytes]:
    """``Load``'s address and bytes, from the symbol table (``.symtab``, else ``.dynsym``)."""
    text = _section(secs, ".text")
    for table in (".symtab", ".dynsym"):
        sec = _section(secs, table)
        if sec is None or sec[5] >= len(secs):
            continue
        _, _, _, off, size, link = sec
        _, _, _, str_off, str_size, _ = secs[link]
        for k in range(size // 24):
            st_name, info, _, _, value, fsize = struct.unpack_from("<IBBHQQ", data, off + 24 * k)
            end = data.find(b"\0", str_off + st_name, str_off + str_size)
            symbol = data[str_off + st_name : end] if end >= 0 else b""
            if info & 0xF == 2 and b"4LoadE" in symbol and fsize:  # a function named ...::Load(...)
                if text is None or not text[2] <= value < value + fsize <= text[2] + text[4]:
                    raise SceneError(source, "plugin", "its Load lies outside .text")
                start = text[3] + value - text[2]
                return value, data[start : start + fsize]
    raise SceneError(source, "plugin", "no ...::Load function in its symbol table (not a DynaBARN plugin)")


def keyframes(path: Path) -> np.ndarray:
    """A DynaBARN plugin's keyframes, rows (time [s], x [m], y [m]); see the module docstring."""
    source = printable(str(path), 200)
    try:
        size = path.stat().st_size
        if size > MAX_PLUGIN_BYTES:
            raise SceneError(source, "plugin", f"larger than {MAX_PLUGIN_BYTES >> 20} MiB")
        data = path.read_bytes()
    except OSError as exc:
        raise SceneError(source, "plugin", f"cannot be read ({exc.strerror})") from None
    secs = _sections(data, source)
    rodata = _section(secs, ".rodata")
    if rodata is None:
        raise SceneError(source, "plugin", "no .rodata section")
    _, _, ro_addr, ro_off, ro_size, _ = rodata
    base, code = _load_bytes(data, secs, source)
    values: list[float] = []
    k = 0
    while k < len(code):
        for pattern, length in ((_MOVSD, 8), (_MOV, 7)):
            if code.startswith(pattern, k) and k + length <= len(code):
                disp = struct.unpack_from("<i", code, k + length - 4)[0]
                at = base + k + length + disp
                if not ro_addr <= at <= ro_addr + ro_size - 8:
                    raise SceneError(source, "plugin", "a literal of its Load lies outside .rodata")
                values.append(struct.unpack_from("<d", data, ro_off + at - ro_addr)[0])
                k += length
                break
        else:
            if code.startswith(_PXOR, k):
                values.append(0.0)
                k += 4
            else:
                k += 1
    if len(values) < 15 or (len(values) - 1) % 7:
        raise SceneError(source, "plugin", f"its Load has {len(values)} literals, not 1 + 7 a keyframe")
    keys = np.array(values[1:]).reshape(-1, 7)
    if len(keys) > MAX_KEYFRAMES:
        raise SceneError(source, "plugin", f"more than {MAX_KEYFRAMES} keyframes")
    if not np.all(np.isfinite(keys)) or np.any(keys[:, [1, 4, 5, 6]] != 0):
        raise SceneError(source, "plugin", "its literals are not keyframes (t, 0, y, x, 0, 0, 0)")
    times = keys[:, 0]
    if times[0] != 0 or np.any(np.diff(times) < 0) or abs(values[0] - times[-1]) > 0.011:
        raise SceneError(source, "plugin", "its keyframe times do not run from 0 to the animation's length")
    return keys[:, [0, 3, 2]]
