"""CasADi Functions compiled to C and evaluated over a mesh in one native loop.

`casadi.Function.map` evaluates a mesh in one call, but each call converts every input and
output entry between numpy and CasADi matrices, and for solve_bvp's mesh-sized arrays that
conversion costs more than the arithmetic. Here the same CasADi Functions (nothing is
re-derived) are emitted by CasADi's code generator, a small C driver loops over the mesh
nodes, and numpy buffers are passed by pointer through ctypes: no conversion, no Python loop.

Compiled libraries are cached on disk by the hash of their source, so a problem is compiled
once per machine. Without a C compiler `compile_mapped` returns None and callers keep the
`Function.map` path.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["compiler", "compile_mapped", "CompiledMap"]


def compiler() -> str | None:
    """The C compiler used for compiled evaluation (``$CC``, else cc/gcc/clang), or None."""
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    return None


def _cache_dir() -> Path | None:
    """A private cache folder, or None if the one found is not ours (never load foreign code)."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    path = Path(tempfile.gettempdir()) / f"lander-guidance-jit-{uid if uid is not None else 'user'}"
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        st = path.stat()
    except OSError:
        return None
    if uid is not None and (st.st_uid != uid or st.st_mode & 0o022):
        return None
    return path


class CompiledMap:
    """One compiled Function evaluated node by node over a mesh.

    ``__call__(*inputs)`` takes, per input, a (rows, m) array (one column per node) or a
    (rows, 1) constant, and returns one (rows_out, m) array per output.
    """

    def __init__(self, lib, fun: ca.Function) -> None:
        self.fun = fun
        self._c = getattr(lib, f"map_{fun.name()}")
        self._c.restype = ctypes.c_int
        # Raw addresses (c_void_p) rather than ndarray.ctypes.data_as: the latter costs tens
        # of microseconds per pointer, more than the evaluation itself.
        self._c.argtypes = [ctypes.c_longlong, ctypes.c_longlong] + [ctypes.c_void_p] * (
            fun.n_in() + fun.n_out()
        )
        self.rows_in = [fun.nnz_in(i) for i in range(fun.n_in())]
        self.rows_out = [fun.nnz_out(i) for i in range(fun.n_out())]

    def __call__(self, *inputs):
        m = max(np.shape(a)[1] for a in inputs)
        args, strides = [], 0
        for k, (a, rows) in enumerate(zip(inputs, self.rows_in)):
            a = np.asarray(a, dtype=float)
            if a.shape[0] != rows:
                raise ValueError(f"{self.fun.name()} input {k}: {rows} rows, got {a.shape[0]}")
            if a.shape[1] == m and m > 1:
                buf = np.ascontiguousarray(a.T)  # node-major: node j at buf[j]
            else:
                buf = np.ascontiguousarray(a[:, 0])
                strides |= 1 << k  # constant input: same pointer for every node
            args.append(buf if buf.size else np.zeros(1))
        outs = [np.empty((m, rows)) for rows in self.rows_out]
        ptrs = [a.ctypes.data for a in args + outs]
        if self._c(m, strides, *ptrs):
            raise RuntimeError(f"compiled {self.fun.name()} failed")
        return [o.T for o in outs]


def _driver(fun: ca.Function) -> str:
    """C loop over nodes: input k advances by nnz_in(k) per node unless flagged constant."""
    name = fun.name()
    n_in, n_out = fun.n_in(), fun.n_out()
    params = ", ".join(
        [f"const casadi_real* a{i}" for i in range(n_in)]
        + [f"casadi_real* r{i}" for i in range(n_out)]
    )
    body = [
        f"CASADI_SYMBOL_EXPORT int map_{name}(long long m, long long constant, {params}) {{",
        f"  const casadi_real* arg[{max(fun.sz_arg(), 1)}];",
        f"  casadi_real* res[{max(fun.sz_res(), 1)}];",
        f"  casadi_int iw[{fun.sz_iw() + 1}];",
        f"  casadi_real w[{fun.sz_w() + 1}];",
        "  for (long long j = 0; j < m; ++j) {",
    ]
    for i in range(n_in):
        step = fun.nnz_in(i)
        body.append(f"    arg[{i}] = (constant >> {i}) & 1 ? a{i} : a{i} + j * {step};")
    for i in range(n_out):
        body.append(f"    res[{i}] = r{i} + j * {fun.nnz_out(i)};")
    body += [f"    if ({name}(arg, res, iw, w, 0)) return 1;", "  }", "  return 0;", "}"]
    return "\n".join(body) + "\n"


def compile_mapped(funs: list[ca.Function], *, cc: str | None = None):
    """Compile ``funs`` (dense inputs and outputs) to one library; None if that fails.

    Returns ``{name: CompiledMap}``.
    """
    cc = cc or compiler()
    if cc is None:
        return None
    for f in funs:
        dense = all(f.sparsity_in(i).is_dense() for i in range(f.n_in())) and all(
            f.sparsity_out(i).is_dense() for i in range(f.n_out())
        )
        if not dense:
            return None
    gen = ca.CodeGenerator("bvp_gen.c", {"with_header": False, "casadi_int": "long long int"})
    for f in funs:
        gen.add(f)
    source = gen.dump() + "\n" + "".join(_driver(f) for f in funs)
    digest = hashlib.sha256((source + cc).encode()).hexdigest()[:24]
    folder = _cache_dir()
    if folder is None:
        return None
    lib_path = folder / f"bvp_{digest}.so"
    if not lib_path.exists():
        c_path = folder / f"bvp_{digest}_{os.getpid()}.c"
        tmp_lib = folder / f"bvp_{digest}_{os.getpid()}.so"
        c_path.write_text(source)
        try:
            subprocess.run(
                [cc, "-O2", "-shared", "-fPIC", "-o", str(tmp_lib), str(c_path)],
                check=True,
                capture_output=True,
                timeout=120,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        finally:
            c_path.unlink(missing_ok=True)
        os.replace(tmp_lib, lib_path)  # atomic: concurrent builders race harmlessly
    try:
        lib = ctypes.CDLL(str(lib_path))
        return {f.name(): CompiledMap(lib, f) for f in funs}
    except (OSError, AttributeError):
        return None
