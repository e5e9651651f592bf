"""The kernel's machine code loaded without numba: a map starts in a tenth of a second.

When numba loads a function from its cache, it imports itself (and, through
its linear-algebra support, scipy.linalg) and fills its typing and lowering
tables: about a second before the first cell is flown, longer than the
3621-cell map itself takes on two cores. The kernel's code
(:mod:`spiralctl._kernel_jit`) needs none of that at run time: it allocates
no memory and raises no exception, so its machine code calls only the C
library's mathematics. This module keeps that machine code, as numba
compiled it, in one file, and loads it with llvmlite's MCJIT linker (about
50 ms); the two entries are called through ctypes, which releases the GIL,
so the threads of :mod:`spiralctl.kernel` run in parallel.

The file (``spiralctl-kernel-<key>.bin`` in the kernel's cache directory)
is written once per machine and version, by a process that has compiled the
kernel with numba (or loaded numba's cache), and it is trusted only if:

* its key is the one of this process: a digest of the kernel's sources
  (this package's ``kernel.py``, ``_kernel_jit.py`` and the generated
  scalar models), the versions of numba, llvmlite and Python, the host
  CPU's name and features, and numba's ``NUMBA_*`` settings; and
* the SHA-256 digest of its machine code, kept in its header, matches.

Otherwise it is built again. Any failure to load it (another platform, a
symbol the process does not have) falls back to numba's own loading, with
the same machine code. The cache directory must be as trusted as the
package itself: the file is machine code, as numba's cache files are.

The calling convention is numba's own for compiled functions (a status
word, a return slot, an exception slot, then every argument flattened: an
array as its meminfo, parent, size, item size, data pointer, shape and
strides); the header records each entry's argument types and the flattened
LLVM types, checked against each other when the file is built.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import hashlib
import json
import os
import re
import stat
import struct
import sys
import tempfile

import numpy as np

_MAGIC = b"SPIRALCTL-KERNEL-1\n"
#: The entries of the kernel (name in _kernel_jit, signature attribute).
_ENTRIES = (("_classify_range", "CLASSIFY_SIG"), ("_fly_range", "FLY_SIG"))
#: The largest file accepted [bytes] (the kernel's code is about a megabyte).
_MAX_BYTES = 64 * 2**20
_CTYPES = {"ptr": ctypes.c_void_p, "i64": ctypes.c_int64, "double": ctypes.c_double,
           "i8": ctypes.c_uint8}
_SOURCES = ("kernel.py", "_kernel_jit.py", "_generated_scalar.py", "_generated_scalar_free.py")


class NativeKernel:
    """The two entries loaded from machine code, called through ctypes."""

    def __init__(self, engine, funcs, kinds, keep):
        self._engine = engine  # the MCJIT engine owns the code: keep it alive
        self._funcs = funcs
        self._kinds = kinds
        self._keep = keep
        self._ret = ctypes.c_uint64()

    def call(self, name, *args):
        """Run entry `name` on `args` (arrays C-contiguous float64, as numba's
        signature); returns numba's status word (0: success)."""
        packed = []
        for kind, a in zip(self._kinds[name], args):
            if kind.startswith("a"):
                nd = int(kind[1])
                if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == nd
                        and a.flags.c_contiguous and a.flags.writeable):
                    raise TypeError(f"kernel entry {name}: argument not a writeable "
                                    f"C-contiguous float64 array of {nd} dimensions")
                packed += [None, None, a.size, 8, a.ctypes.data, *a.shape, *a.strides]
            else:
                packed.append(a)
        ret, exc = ctypes.c_uint64(), ctypes.c_void_p()
        return self._funcs[name](ctypes.byref(ret), ctypes.byref(exc), *packed)


def cache_dir() -> str:
    """Where the file is kept: ``NUMBA_CACHE_DIR`` if set, else the package's
    ``__pycache__`` if writable (where numba keeps its cache), else the
    user's cache directory."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.environ["NUMBA_CACHE_DIR"]
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__")
    try:
        os.makedirs(here, exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    return os.path.join(os.path.expanduser("~"), ".cache", "spiralctl")


def _key(ll) -> str:
    """The digest that names what the machine code was built from (see the module)."""
    import importlib.util

    import llvmlite

    h = hashlib.sha256()
    spec = importlib.util.find_spec("numba")  # (not imported: its version file read)
    if spec is None or not spec.origin:
        raise ImportError("numba is not installed")
    with open(os.path.join(os.path.dirname(spec.origin), "_version.py"), "rb") as fh:
        h.update(fh.read())
    pkg = os.path.dirname(os.path.abspath(__file__))
    for f in _SOURCES:
        with open(os.path.join(pkg, f), "rb") as fh:
            h.update(f.encode() + b"\0" + fh.read() + b"\0")
    env = sorted((k, v) for k, v in os.environ.items() if k.startswith("NUMBA_"))
    h.update(json.dumps([llvmlite.__version__,
                         sys.version, sys.platform, ll.get_host_cpu_name(),
                         ll.get_host_cpu_features().flatten(), env]).encode())
    return h.hexdigest()[:32]


def _llvm():
    import llvmlite.binding as ll

    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    return ll


def _path(key: str) -> str:
    return os.path.join(cache_dir(), f"spiralctl-kernel-{key}.bin")


def _undefined(obj: bytes) -> list:
    """The undefined symbols of an ELF64 little-endian relocatable object."""
    if obj[:4] != b"\x7fELF" or obj[4] != 2 or obj[5] != 1:
        raise ValueError("not a 64-bit little-endian ELF object")
    shoff, = struct.unpack_from("<Q", obj, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", obj, 0x3A)
    secs = [struct.unpack_from("<IIQQQQIIQQ", obj, shoff + i * shentsize) for i in range(shnum)]
    out = []
    for _name, typ, _fl, _addr, off, size, link, _info, _al, entsize in secs:
        if typ != 2:  # SHT_SYMTAB
            continue
        stroff = secs[link][4]
        for j in range(1, size // entsize):
            st_name, _inf, _oth, shndx, _v, _s = struct.unpack_from("<IBBHQQ", obj,
                                                                    off + j * entsize)
            if shndx == 0 and st_name:
                end = obj.index(b"\0", stroff + st_name)
                out.append(obj[stroff + st_name:end].decode())
    return out


def _kind(t) -> str:
    """A numba argument type as the header says it: a1/a2 (C-contiguous float64
    arrays), f8, b1, i8."""
    from numba import types

    if isinstance(t, types.Array):
        if t.dtype != types.float64 or t.layout != "C":
            raise TypeError(f"kernel entry argument of type {t}")
        return f"a{t.ndim}"
    return {types.float64: "f8", types.boolean: "b1", types.int64: "i8"}[t]


def _flat(kinds) -> list:
    """The LLVM types of numba's flattened arguments for these kinds."""
    out = []
    for k in kinds:
        if k.startswith("a"):
            nd = int(k[1])
            out += ["ptr", "ptr", "i64", "i64", "ptr"] + ["i64"] * (2 * nd)
        else:
            out.append({"f8": "double", "b1": "i8", "i8": "i64"}[k])
    return out


def _target_machine(ll):
    """The host's target machine, as numba's code generator sets it up."""
    return ll.Target.from_default_triple().create_target_machine(
        cpu=ll.get_host_cpu_name(), features=ll.get_host_cpu_features().flatten(), opt=3,
        codemodel="jitdefault", jit=True)


def _wrapper_only(ir: str, names) -> list:
    """Of the symbols `names` that this process cannot resolve (numba's run
    time), those that only numba's Python and C wrappers of the entries use, or
    NRT_decref (which calls a destructor only for memory numba allocated: the
    kernel's arrays all come from the caller); raises if the kernel's own code
    uses one."""
    process = ctypes.CDLL(None)
    missing = [n for n in names if not hasattr(process, n)]
    users = {n: set() for n in missing}
    fn = None
    for line in ir.splitlines():
        if line.startswith("define"):
            fn = re.search(r'@("[^"]+"|[\w.$]+)\(', line).group(1).strip('"')
        elif line.startswith("}"):
            fn = None
        elif fn is not None and "@" in line:
            for n in missing:
                if f"@{n}(" in line:
                    users[n].add(fn)
    for n, fns in users.items():
        own = [f for f in fns if not (f.startswith(("_ZN7cpython", "cfunc.")) or f == "NRT_decref")]
        if own:
            raise RuntimeError(f"the kernel's code calls {n} of numba's run time (in {own[0]})")
    return missing


def build(path: str, key: str) -> None:
    """Compile the kernel's entries with numba and write their machine code to `path`.

    The functions they call come from numba's cache (or are compiled into
    it); each entry is compiled once more outside the cache, so that numba
    gives its whole code as LLVM IR, which is then compiled for this host."""
    import llvmlite.binding as ll
    import numba

    from . import _kernel_jit as kj

    kj.compile_kernel()
    tm = _target_machine(ll)
    entries, blobs, stubs = {}, [], set()
    for name, sig_attr in _ENTRIES:
        fresh = numba.njit(nogil=True, **kj.JIT_OPTIONS)(getattr(kj, name).py_func)
        fresh.compile(getattr(kj, sig_attr))
        (cres,) = fresh.overloads.values()
        ir = cres.library.get_llvm_str()
        mod = ll.parse_assembly(ir)
        symbol = cres.fndesc.llvm_func_name
        kinds = [_kind(t) for t in cres.signature.args]
        llvm = [str(a.type) for a in mod.get_function(symbol).arguments]
        if llvm != ["ptr", "ptr"] + _flat(kinds):
            raise RuntimeError(f"kernel entry {name}: numba's arguments {llvm} are not the "
                               f"expected ones of {kinds}")
        obj = tm.emit_object(mod)
        stubs.update(_wrapper_only(ir, _undefined(obj)))
        entries[name] = {"symbol": symbol, "kinds": kinds, "offset": sum(map(len, blobs)),
                         "size": len(obj)}
        blobs.append(obj)
    body = b"".join(blobs)
    header = json.dumps({"key": key, "entries": entries, "stubs": sorted(stubs),
                         "sha256": hashlib.sha256(body).hexdigest()}).encode()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(_MAGIC + struct.pack("<Q", len(header)) + header + body)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    for old in glob.glob(os.path.join(os.path.dirname(path), "spiralctl-kernel-*.bin")):
        if old != path:  # built for other sources or versions: not loaded again
            with contextlib.suppress(OSError):
                os.unlink(old)


def _read(path: str, key: str):
    """(header, machine code) of the file if it is whole and for this key, else None."""
    try:  # (non-blocking: a FIFO in its place would otherwise hang the open)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    try:
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                return None
            data = f.read(_MAX_BYTES + 1)
    except OSError:
        return None
    n0 = len(_MAGIC) + 8
    if len(data) > _MAX_BYTES or len(data) < n0 or not data.startswith(_MAGIC):
        return None
    (hl,) = struct.unpack_from("<Q", data, len(_MAGIC))
    try:
        header = json.loads(data[n0:n0 + hl])
        body = data[n0 + hl:]
        ok = (header["key"] == key
              and hashlib.sha256(body).hexdigest() == header["sha256"]
              and {n for n, _ in _ENTRIES} == set(header["entries"]))
    except (ValueError, KeyError, TypeError):
        return None
    return (header, body) if ok else None


@ctypes.CFUNCTYPE(None)
def _never():  # pragma: no cover - reached only if numba's wrapper code were run
    sys.stderr.write("spiralctl: the native kernel called a numba wrapper helper\n")
    os.abort()


def load(*, build_missing: bool = True):
    """The native kernel (a NativeKernel), built first if its file is missing or
    stale; None where it cannot be used here (the caller then uses numba)."""
    if sys.platform != "linux" or struct.calcsize("P") != 8 or sys.byteorder != "little":
        return None
    from .kernel import _compile_lock

    ll = _llvm()
    key = _key(ll)
    path = _path(key)
    got = _read(path, key)
    if got is None and build_missing:
        with _compile_lock():
            got = _read(path, key)  # another process may have built it meanwhile
            if got is None:
                build(path, key)
                got = _read(path, key)
    if got is None:
        return None
    header, body = got
    process = ctypes.CDLL(None)
    keep = [_never]
    engine = ll.create_mcjit_compiler(ll.parse_assembly(""), _target_machine(ll))
    funcs, kinds = {}, {}
    for name, e in header["entries"].items():
        obj = body[e["offset"]:e["offset"] + e["size"]]
        for sym in _undefined(obj):
            if ll.address_of_symbol(sym):
                continue  # known to LLVM already (numba registered it in this process)
            try:
                addr = ctypes.addressof(ctypes.c_char.in_dll(process, sym))
            except ValueError:
                if sym not in header["stubs"]:
                    return None  # the code needs something this process lacks
                addr = ctypes.cast(_never, ctypes.c_void_p).value
            ll.add_symbol(sym, addr)
        engine.add_object_file(ll.ObjectFileRef.from_data(obj))
        kinds[name] = e["kinds"]
    engine.finalize_object()
    for name, e in header["entries"].items():
        addr = engine.get_function_address(e["symbol"])
        if not addr:
            return None
        argt = [_CTYPES[t] for t in ["ptr", "ptr"] + _flat(e["kinds"])]
        funcs[name] = ctypes.CFUNCTYPE(ctypes.c_int32, *argt)(addr)
    return NativeKernel(engine, funcs, kinds, keep)
