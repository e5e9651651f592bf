"""The kernel's machine code loaded without numba: a map starts in a tenth of a second.

When numba loads a function from its cache, it imports itself (and, through
its linear-algebra support, scipy.linalg) and fills its typing and lowering
tables: about a second before the first cell is flown, longer than the
3621-cell map itself takes on two cores. The kernel's code
(:mod:`spiralctl._kernel_jit`) needs none of that at run time: it allocates
no memory and raises no exception, so its machine code calls only the C
library's mathematics. This module keeps that machine code, as numba
compiled it, in one file, and loads it with llvmlite's MCJIT linker (about
50 ms); the entries are called through ctypes, which releases the GIL,
so the threads of :mod:`spiralctl.kernel` run in parallel.

The file (``spiralctl-kernel-<key>.bin`` in the kernel's cache directory)
is written once per machine and version, by a process that has compiled the
kernel with numba (or loaded numba's cache), and it is trusted only if:

* its key is the one of this process: a digest of the kernel's sources
  (this package's ``kernel.py``, ``_kernel_jit.py``, this module and the
  generated scalar models), the versions of numba, llvmlite and Python,
  the host CPU's name and features, and numba's settings that change code
  (the ``NUMBA_*`` variables but those of threads, caching and messages,
  and a ``.numba_config.yaml`` in the working directory); and
* the SHA-256 digest of its header and machine code, kept in front of
  them, matches.

Otherwise it is built again, from a compilation of the whole kernel that
does not use numba's cache (numba tells its cached functions apart by their
own source files only: a cached integrator would survive a change of the
generated model it calls). Any failure to load a verified file (another
platform, a symbol the process does not have) falls back to numba's own
loading, with code compiled from the same sources. The cache directory
must be as trusted as the package itself: the file is machine code, as
numba's cache files are.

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

_MAGIC = b"SPIRALCTL-KERNEL-2\n"
#: The entries of the kernel (their names in _kernel_jit).
_ENTRIES = ("_classify_range", "_classify_lanes", "_fly_range", "_trim_range")
#: The largest file accepted [bytes] (the kernel's code is about 1 MB).
_MAX_BYTES = 64 * 2**20
_CTYPES = {"ptr": ctypes.c_void_p, "i64": ctypes.c_int64, "double": ctypes.c_double,
           "i8": ctypes.c_uint8}
_SOURCES = ("kernel.py", "_kernel_jit.py", "_kernel_native.py", "../model/generated_scalar.py",
            "../model/generated_scalar_free.py")
#: numba settings that do not change the code (left out of the key).
_NOT_CODE = frozenset({"NUMBA_CACHE_DIR", "NUMBA_NUM_THREADS", "NUMBA_THREADING_LAYER",
                       "NUMBA_THREADING_LAYER_PRIORITY", "NUMBA_DEBUG_CACHE",
                       "NUMBA_DISABLE_PERFORMANCE_WARNINGS", "NUMBA_WARNINGS",
                       "NUMBA_COLOR_SCHEME", "NUMBA_HIGHLIGHT_DUMPS", "NUMBA_SHOW_HELP",
                       "NUMBA_CAPTURED_ERRORS", "NUMBA_DEVELOPER_MODE", "NUMBA_FULL_TRACEBACKS"})
#: Files of other keys kept in the cache directory (the newest; the rest removed).
_KEEP = 4


class BuildRefused(RuntimeError):
    """The kernel's code is not fit for loading without numba (a check of
    :func:`build` failed): a property of the sources, the same on every try."""


class NativeKernel:
    """The entries loaded from machine code, called through ctypes."""

    def __init__(self, engine, funcs, kinds, keep):
        self._engine = engine  # the MCJIT engine owns the code: keep it alive
        self._funcs = funcs
        self._kinds = kinds
        self._keep = keep

    def call(self, name, *args):
        """Run entry `name` on `args` (arrays C-contiguous float64, as numba's
        signature); returns numba's status word (0: success)."""
        kinds = self._kinds[name]
        if len(args) != len(kinds):
            raise TypeError(f"kernel entry {name}: {len(kinds)} arguments expected, "
                            f"got {len(args)}")
        packed = []
        for kind, a in zip(kinds, args):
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
    user's cache directory (``~/.cache/spiralctl``, or a directory of the
    user's in the temporary directory without a home)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.environ["NUMBA_CACHE_DIR"]
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__")
    try:
        os.makedirs(here, exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    home = os.path.expanduser("~")
    if home.startswith("~"):  # no home directory: the temporary one, per user
        return os.path.join(tempfile.gettempdir(), f"spiralctl-kernel-{os.getuid()}")
    return os.path.join(home, ".cache", "spiralctl")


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
    env = sorted((k, v) for k, v in os.environ.items()
                 if k.startswith("NUMBA_") and k not in _NOT_CODE)
    for f in (".numba_config.yaml", ".numba_config.yml"):  # numba reads them from here
        with contextlib.suppress(OSError), open(f, "rb") as fh:
            env.append((f, fh.read(65536).decode("utf-8", "replace")))
    from .kernel import vector_math

    env.append(("vector math", vector_math()))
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


def _target_machine(ll, cpu=None, features=None, opt=3):
    """A target machine for this host (or the CPU and features given), as numba's
    code generator sets one up."""
    return ll.Target.from_default_triple().create_target_machine(
        cpu=cpu or ll.get_host_cpu_name(),
        features=ll.get_host_cpu_features().flatten() if features is None else features,
        opt=opt, codemodel="jitdefault", jit=True)


def _wrapper_only(ir: str, names) -> list:
    """Of the symbols `names` that this process cannot resolve (numba's run
    time), those that only numba's Python and C wrappers of the entries use, or
    NRT_decref (which calls a destructor only for memory numba allocated: the
    kernel's arrays all come from the caller); raises if the kernel's own code
    (or a global's initializer) refers to one, called or not."""
    process = _process()
    missing = [n for n in names if not hasattr(process, n)]
    refs = {n: re.compile(r'@"?' + re.escape(n) + r'"?(?![\w.$])') for n in missing}
    fn = None
    for line in ir.splitlines():
        if line.startswith("define"):
            fn = re.search(r'@("[^"]+"|[\w.$]+)\(', line).group(1).strip('"')
            continue
        if line.startswith("}"):
            fn = None
            continue
        if "@" not in line or line.startswith("declare"):
            continue
        for n, pat in refs.items():
            if pat.search(line) and not (fn is not None and (
                    fn.startswith(("_ZN7cpython", "cfunc.")) or fn == "NRT_decref")):
                raise BuildRefused(f"the kernel's code refers to {n} of numba's run time "
                                   f"(in {fn or 'a global'})")
    return missing


def _fresh_kernel(**flags):
    """The kernel's code compiled anew, outside numba's cache: its module run
    once more under another name, with caching off (and `flags`, globals the
    module reads as it is run, such as the profile build's _PROFILE_PARTS)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "spiralctl._kernel_jit_build", os.path.join(os.path.dirname(__file__), "_kernel_jit.py"))
    mod = importlib.util.module_from_spec(spec)
    mod._NUMBA_CACHE = False  # read by the module as it is run
    for k, v in flags.items():
        setattr(mod, k, v)
    spec.loader.exec_module(mod)
    mod.compile_kernel()
    return mod


def build(path: str, key: str) -> None:
    """Compile the kernel with numba and write its entries' machine code to `path`.

    The whole kernel is compiled without numba's cache (see the module), so
    that numba gives each entry's code, with everything it calls, as LLVM IR,
    which is then compiled for this host (or numba's ``NUMBA_CPU_NAME``)."""
    import llvmlite.binding as ll
    from numba.core import config

    kj = _fresh_kernel()
    cpu, features = config.CPU_NAME, config.CPU_FEATURES
    opt = min(max(int(config.OPT), 0), 3)
    tm = _target_machine(ll, cpu, features, opt)
    entries, blobs, stubs = {}, [], set()
    for name in _ENTRIES:
        (cres,) = getattr(kj, name).overloads.values()
        ir = cres.library.get_llvm_str()
        mod = ll.parse_assembly(ir)
        symbol = cres.fndesc.llvm_func_name
        kinds = [_kind(t) for t in cres.signature.args]
        llvm = [str(a.type) for a in mod.get_function(symbol).arguments]
        if llvm != ["ptr", "ptr"] + _flat(kinds):
            raise BuildRefused(f"kernel entry {name}: numba's arguments {llvm} are not the "
                               f"expected ones of {kinds}")
        obj = tm.emit_object(mod)
        stubs.update(_wrapper_only(ir, _undefined(obj)))
        entries[name] = {"symbol": symbol, "kinds": kinds, "offset": sum(map(len, blobs)),
                         "size": len(obj)}
        blobs.append(obj)
    body = b"".join(blobs)
    header = json.dumps({"key": key, "entries": entries, "stubs": sorted(stubs),
                         "cpu": cpu or ll.get_host_cpu_name(), "opt": opt}).encode()
    rest = struct.pack("<Q", len(header)) + header + body
    from ..io.output import write_atomic

    d = os.path.dirname(path)
    os.makedirs(d, exist_ok=True)
    write_atomic(path, _MAGIC + hashlib.sha256(rest).digest() + rest, "the kernel's cache")
    with contextlib.suppress(OSError):  # readable by the others sharing the directory
        os.chmod(path, 0o644)
    _tidy(d, path)


def _tidy(d: str, path: str) -> None:
    """Keep the newest _KEEP files of other keys (other settings or versions that
    share the directory would otherwise rebuild each other's); remove older
    ones, and temporary files (spiralctl.output.write_atomic's) left for more
    than an hour by a killed build."""
    import time

    def mtime(f):
        try:
            return os.path.getmtime(f)
        except OSError:
            return 0.0

    others = sorted((f for f in glob.glob(os.path.join(d, "spiralctl-kernel-*.bin"))
                     if f != path), key=mtime, reverse=True)
    old_tmp = [f for f in glob.glob(os.path.join(d, ".tmp-*.bin"))
               if time.time() - mtime(f) > 3600]
    for f in others[_KEEP:] + old_tmp:
        with contextlib.suppress(OSError):
            os.unlink(f)


def _read(path: str, key: str):
    """(header, machine code) of the file if it is whole, verified and for this
    key, else None."""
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
    n0 = len(_MAGIC) + 32
    if (len(data) > _MAX_BYTES or len(data) < n0 + 8 or not data.startswith(_MAGIC)
            or hashlib.sha256(data[n0:]).digest() != data[len(_MAGIC):n0]):
        return None
    (hl,) = struct.unpack_from("<Q", data, n0)
    try:
        header = json.loads(data[n0 + 8:n0 + 8 + hl])
        body = data[n0 + 8 + hl:]
        ok = (header["key"] == key and set(_ENTRIES) == set(header["entries"])
              and all(isinstance(x, str) for x in header["stubs"])
              and all(isinstance(e["symbol"], str) and set(e["kinds"]) <= set(_KINDS)
                      and 0 <= e["offset"] and 0 < e["size"]
                      and e["offset"] + e["size"] <= len(body)
                      for e in header["entries"].values()))
    except (ValueError, KeyError, TypeError, AttributeError):
        return None
    return (header, body) if ok else None


#: The argument kinds of the header (see _kind).
_KINDS = ("a1", "a2", "a3", "f8", "b1", "i8")


@ctypes.CFUNCTYPE(None)
def _never():  # pragma: no cover - reached only if numba's wrapper code were run
    sys.stderr.write("spiralctl: the native kernel called a numba wrapper helper\n")
    os.abort()


def load(*, build_missing: bool = True):
    """The native kernel (a NativeKernel), built first if its file is missing or
    does not verify; None where this platform is not supported. Raises where a
    verified file cannot be linked here (the caller then uses numba)."""
    if sys.platform != "linux" or struct.calcsize("P") != 8 or sys.byteorder != "little":
        return None
    from .kernel import _compile_lock

    ll = _llvm()
    key = _key(ll)
    path = _path(key)
    refused = path[:-4] + ".refused"  # a build of this key that a check refused
    got = _read(path, key)
    if got is None and build_missing:
        with _compile_lock("native"):
            got = _read(path, key)  # another process may have built it meanwhile
            if got is None:
                if os.path.isfile(refused):
                    with open(refused, "rb") as f:
                        why = f.read(500).decode("utf-8", "replace")
                    raise BuildRefused(f"refused when built: {why}")
                try:
                    build(path, key)
                except BuildRefused as e:  # (not retried by every later process)
                    with contextlib.suppress(OSError), open(refused, "w") as f:
                        f.write(str(e))
                    raise
                got = _read(path, key)
    if got is None:
        raise RuntimeError(f"the kernel's file {path} was not written or does not verify")
    return _link(ll, *got)


def _process():
    """This process's symbols, as the kernel's code needs them: glibc's libmvec
    among them where the lane search calls it (see kernel.vector_math)."""
    from .kernel import vector_math

    vector_math()  # (loads it, its symbols global)
    return ctypes.CDLL(None)


def _link(ll, header, body) -> NativeKernel:
    """Link the verified machine code into this process (llvmlite's MCJIT)."""
    process = _process()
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
                    raise RuntimeError(f"the kernel's code needs {sym}, which this process "
                                       f"does not have") from None
                addr = ctypes.cast(_never, ctypes.c_void_p).value
            ll.add_symbol(sym, addr)
        engine.add_object_file(ll.ObjectFileRef.from_data(obj))
        kinds[name] = e["kinds"]
    engine.finalize_object()
    for name, e in header["entries"].items():
        addr = engine.get_function_address(e["symbol"])
        if not addr:
            raise RuntimeError(f"the kernel's entry {e['symbol']} is not in its code")
        argt = [_CTYPES[t] for t in ["ptr", "ptr"] + _flat(e["kinds"])]
        funcs[name] = ctypes.CFUNCTYPE(ctypes.c_int32, *argt)(addr)
    return NativeKernel(engine, funcs, kinds, [_never])
