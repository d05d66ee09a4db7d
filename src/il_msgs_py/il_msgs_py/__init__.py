"""The il message contract. Submodules: field, contract, messages (ROS-free); qos, markers (need ROS).

Importing this package (every il package imports it first) also pins the numerical kernels of this process
and of the processes it starts, unless the user set their own (`pinned_kernels`). numpy picks its vectorised
kernels by CPU (np.tanh, which the nets use, has AVX2 ones; exp, log and the trigonometric functions AVX-512
ones) and OpenBLAS its matrix products by CPU type; they differ in the last bit, and a match turns a last bit
into another game: `./run match` ended 12:0 for seed 0 on the machines of earlier sessions and 14:0 on an AMD
EPYC with AVX2, the same at all 6001 cycles twice. Pinned, a seed gives one match on every x86-64 machine
with AVX2 (and one on every machine without), as the README says. numpy and OpenBLAS read these as they
load: a process that loaded numpy before importing il keeps its CPU's kernels (its children get the pinned).
"""
import os as _os
import platform as _platform

# what x86-64-v3 needs (numpy's X86_V3 dispatch target and OpenBLAS's Haswell kernels); abm is LZCNT
_V3_FLAGS = frozenset(('avx', 'avx2', 'bmi1', 'bmi2', 'f16c', 'fma', 'movbe', 'abm', 'xsave'))


def pinned_kernels(cpu_flags: frozenset | None) -> dict[str, str]:
    """The environment that pins numpy's dispatch and OpenBLAS's kernels for a CPU with these /proc/cpuinfo
    flags (None: unknown, nothing pinned): with x86-64-v3, its AVX2 kernels, never AVX-512's; without, the
    baseline's."""
    if cpu_flags is None:
        return {}
    if _V3_FLAGS <= cpu_flags:
        return {'NPY_DISABLE_CPU_FEATURES': 'X86_V4 AVX512_ICL AVX512_SPR', 'OPENBLAS_CORETYPE': 'Haswell'}
    return {'NPY_DISABLE_CPU_FEATURES': 'X86_V3 X86_V4 AVX512_ICL AVX512_SPR', 'OPENBLAS_CORETYPE': 'Nehalem'}


def _cpu_flags() -> frozenset | None:
    if _platform.machine().lower() not in ('x86_64', 'amd64'):
        return None
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('flags'):
                    return frozenset(line.partition(':')[2].split())
    except OSError:
        pass
    return None


for _name, _value in pinned_kernels(_cpu_flags()).items():
    _os.environ.setdefault(_name, _value)
