"""The cffi (ABI mode) bindings: `ffi.cdef` over the cbindgen header shipped
in the package (`_native/weirsph.h`, a copy of include/weirsph.h), and
`ffi.dlopen` of the library shipped beside it. Nothing here is declared by
hand: a function the header gains is callable at once, and a signature
cannot drift from the library it was generated with."""

import os
import pathlib
import re

from cffi import FFI

NATIVE = pathlib.Path(__file__).resolve().parent / "_native"
HEADER = NATIVE / "weirsph.h"
LIBRARY = NATIVE / "libweirsph.so"


def cdef_source(text):
    """The header as `ffi.cdef` accepts it: comments removed and the
    preprocessor lines evaluated, with nothing defined (so `__cplusplus`
    blocks go, `#ifndef` include guards stay) and `#include` dropped
    (cffi knows the standard integer types)."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    out, live = [], [True]
    for line in text.splitlines():
        d = line.strip()
        if not d.startswith("#"):
            if all(live):
                out.append(line)
            continue
        word = d[1:].split()
        word = word[0] if word else ""
        if word == "ifdef":
            live.append(False)
        elif word == "ifndef":
            live.append(True)
        elif word == "if":
            live.append(False)
        elif word == "else":
            live[-1] = not live[-1]
        elif word == "endif":
            live.pop()
        elif word in ("include", "define", "pragma", ""):
            pass
        else:
            raise ValueError(f"{HEADER}: unsupported preprocessor line {line!r}")
    if len(live) != 1:
        raise ValueError(f"{HEADER}: unbalanced #if/#endif")
    return "\n".join(out)


def _load():
    for p in (HEADER, LIBRARY):
        if not p.is_file():
            raise ImportError(
                f"{p} is missing: this is the weirsph source folder, not an installed "
                "wheel; build one with `bash python/build_wheel.sh` and pip-install it")
    ffi = FFI()
    ffi.cdef(cdef_source(HEADER.read_text(encoding="utf-8")))
    lib = ffi.dlopen(os.fspath(LIBRARY))
    return ffi, lib


ffi, lib = _load()
