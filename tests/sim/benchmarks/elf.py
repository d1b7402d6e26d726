"""A DynaBARN obstacle plugin written as the challenge's compiler lays one out, for the tests: a 64-bit ELF
with ``.text`` (a ``Load`` that loads each literal into ``%xmm0`` the three ways unoptimised code does, with
stores and calls between them), ``.rodata`` (the literals), ``.symtab``, ``.strtab`` and ``.shstrtab``."""

from __future__ import annotations

import struct
from pathlib import Path

TEXT_ADDR = 0x1000
RODATA_ADDR = 0x8000
FILLER = b"\x48\x89\xc7\xe8\x10\x20\x00\x00"  # mov %rax,%rdi; call (a PLT entry)
STORE = b"\xf2\x0f\x11\x45\x80"  # movsd %xmm0,-0x80(%rbp)


def _literals(keys) -> list[float]:
    """The animation's length, then per keyframe t, z, y, x and the rotation's three zeros."""
    out = [keys[-1][0] - keys[0][0]]
    for t, x, y in keys:
        out += [t, 0.0, y, x, 0.0, 0.0, 0.0]
    return out


def plugin_bytes(keys, name: bytes = b"_ZN6gazebo5obs_04LoadEN5boost10shared_ptrEv", drop: int = 0) -> bytes:
    """An ELF plugin whose ``Load`` builds the keyframes ``keys`` ((t, x, y) rows); ``drop`` leaves out that
    many literals at the end (a plugin of another shape)."""
    values = _literals(keys)
    values = values[: len(values) - drop]
    rodata = b"".join(struct.pack("<d", v) for v in values if v != 0.0)
    text, slot = bytearray(b"\x55\x48\x89\xe5"), 0  # push %rbp; mov %rsp,%rbp
    for k, v in enumerate(values):
        if v == 0.0:
            text += b"\x66\x0f\xef\xc0"
        else:
            op = b"\x48\x8b\x05" if k % 2 else b"\xf2\x0f\x10\x05"  # mov ...,%rax or movsd ...,%xmm0
            end = TEXT_ADDR + len(text) + len(op) + 4
            text += op + struct.pack("<i", RODATA_ADDR + 8 * slot - end)
            slot += 1
        text += STORE + FILLER
    text += b"\xc9\xc3"  # leave; ret
    strtab = b"\0" + name + b"\0"
    symtab = bytes(24) + struct.pack("<IBBHQQ", 1, 0x12, 0, 1, TEXT_ADDR, len(text))
    shstr = b"\0.text\0.rodata\0.symtab\0.strtab\0.shstrtab\0"
    names = {
        n: shstr.index(n.encode() + b"\0") for n in (".text", ".rodata", ".symtab", ".strtab", ".shstrtab")
    }
    body = bytearray(64)
    placed = {}
    for sec, data in (
        (".text", bytes(text)),
        (".rodata", rodata),
        (".symtab", symtab),
        (".strtab", strtab),
        (".shstrtab", shstr),
    ):
        placed[sec] = (len(body), len(data))
        body += data
    shoff = len(body)
    headers = bytes(64)
    layout = [
        (".text", 1, TEXT_ADDR, 0),
        (".rodata", 1, RODATA_ADDR, 0),
        (".symtab", 2, 0, 4),
        (".strtab", 3, 0, 0),
        (".shstrtab", 3, 0, 0),
    ]
    for sec, kind, addr, link in layout:
        off, size = placed[sec]
        headers += struct.pack(
            "<IIQQQQIIQQ", names[sec], kind, 0, addr, off, size, link, 0, 1, 24 * (kind == 2)
        )
    head = b"\x7fELF" + bytes([2, 1, 1]) + bytes(9)
    head += struct.pack("<HHIQQQIHHHHHH", 3, 62, 1, 0, 0, shoff, 0, 64, 0, 0, 64, 6, 5)
    body[:64] = head
    return bytes(body) + headers


def write_clone(root: Path, worlds: dict[int, list], radius: str = "0.5000", plugin_name=None) -> Path:
    """A clone's ``jackal_helper``: each world's file in the challenge's form (its ``<pose frame=>``
    included) naming one plugin a cylinder, and the plugins."""
    folder = root / "jackal_helper" / "worlds" / "DynaBARN"
    plugins = root / "jackal_helper" / "plugins"
    folder.mkdir(parents=True)
    plugins.mkdir(parents=True)
    for n, loops in worlds.items():
        models = []
        for k, keys in enumerate(loops):
            name = plugin_name or f"easylibobs_{n}_{k}.so"
            (plugins / name).write_bytes(plugin_bytes(keys))
            models.append(
                f"    <model name='{name[:-3]}'>\n      <static>1</static>\n      <link name='link'>\n"
                f"        <collision name='collision'><geometry><cylinder><radius>{radius}</radius>"
                "<length> 1 </length></cylinder></geometry></collision>\n      </link>\n"
                f"      <plugin name='{name[:-3]}' filename='{name}'/>\n    </model>\n"
            )
        wall = '      <model name="back_wall">\n      <static>1</static>\\   '
        wall += "<pose frame=>-10 0 .5 0 0 0</pose>\n"
        (folder / f"world_{n}.world").write_text(
            "<sdf version='1.6'>\n  <world name='default'>\n"
            + "".join(models)
            + wall
            + "  </world>\n</sdf>\n"
        )
    return root
