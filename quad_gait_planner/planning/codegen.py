"""Compile a CasADi function and its forward derivatives to C once, and keep the library on disk.

The gait NLP spends its time evaluating the symbolic ZMP at hundreds of samples and its
derivatives; CasADi's virtual machine is several times slower than compiled C, and CasADi's own
JIT recompiles in every process.  Here the C code of the function and of its forward derivatives
with 1..N directions (the ones a colored Jacobian asks for) is generated, compiled in parallel
and cached under a key of the function's serialized form, the flags and the CasADi version; the
result is loaded with ``casadi.external``, which finds the derivatives by their names.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

CACHE_DIR = Path(os.environ.get("QUAD_GAIT_CACHE", Path.home() / ".cache" / "quad_gait_planner"))
COMPILER_FLAGS = ("-O1", "-fPIC")
"""-O1: the answers and evaluation speed of -O2 (bench_paired), a quarter less compile time."""
FORWARD_DIRECTIONS = (1, 2, 3, 4)


def _key(function: ca.Function, directions: tuple[int, ...]) -> str:
    digest = hashlib.sha256()
    digest.update(function.serialize().encode())
    digest.update(" ".join(COMPILER_FLAGS).encode())
    digest.update(ca.__version__.encode())
    digest.update(repr(directions).encode())
    return digest.hexdigest()[:20]


def _compile_library(parts: list[ca.Function], library: Path) -> None:
    """Generate one C file per function, compile them in parallel, link one shared library."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError("codegen: no C compiler (cc or gcc) on PATH")
    with tempfile.TemporaryDirectory() as build:
        sources = []
        for index, part in enumerate(parts):
            generator = ca.CodeGenerator(f"part{index}.c")
            generator.add(part)
            generator.generate(build + os.sep)
            sources.append(Path(build) / f"part{index}.c")

        def compile_one(source: Path) -> Path:
            target = source.with_suffix(".o")
            subprocess.run(
                [compiler, *COMPILER_FLAGS, "-c", str(source), "-o", str(target)],
                check=True,
                capture_output=True,
            )
            return target

        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            objects = list(pool.map(compile_one, sources))
        staging = Path(build) / library.name
        subprocess.run(
            [compiler, "-shared", *map(str, objects), "-o", str(staging)],
            check=True,
            capture_output=True,
        )
        library.parent.mkdir(parents=True, exist_ok=True)
        # Atomic: a concurrent process either sees the whole library or none.
        temporary = library.with_suffix(f".{os.getpid()}.tmp")
        shutil.copyfile(staging, temporary)
        os.replace(temporary, library)


def compiled(
    function: ca.Function,
    directions: tuple[int, ...] = FORWARD_DIRECTIONS,
    cache_dir: Path = CACHE_DIR,
) -> ca.Function:
    """``function`` as compiled C with its forward derivatives of ``directions`` directions, from
    the disk cache if present."""
    library = Path(cache_dir) / f"{function.name()}-{_key(function, directions)}.so"
    if not library.exists():
        parts = [function] + [function.forward(n) for n in directions]
        _compile_library(parts, library)
    return ca.external(function.name(), str(library))
