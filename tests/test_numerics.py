"""Every il process computes with the same numerical kernels on every x86-64 machine with AVX2 (il_msgs_py's
docstring): numpy's dispatch without AVX-512, OpenBLAS on one core type, so that a seed's match does not
depend on the CPU it runs on."""
import json
import os
import subprocess
import sys

import pytest

import il_msgs_py
from il_msgs_py import pinned_kernels

PINNED = ('NPY_DISABLE_CPU_FEATURES', 'OPENBLAS_CORETYPE')
V3 = frozenset('fpu sse4_2 avx avx2 bmi1 bmi2 f16c fma movbe abm xsave'.split())

# what a player's nodes compute with: the shipped nets on fixed inputs, and numpy's dispatch targets in use
PROBE = """
import hashlib, json, sys
if sys.argv[1] == 'il_first':       # as a node: il before numpy
    import il_skills
import numpy as np                  # else numpy loads first, with the kernels the environment names
from il_skills import nets
from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
rng = np.random.default_rng(0)
out = {}
for name in ('intercept', 'pass', 'shoot'):
    net = nets.MLP.load(nets.default_path(name), name)
    x = rng.normal(size=(64, net.n_inputs)).astype(np.float32)
    out[name] = hashlib.sha256(np.stack([net(row) for row in x]).tobytes()).hexdigest()
out['dispatch'] = [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]
print(json.dumps(out))
"""


def probe(order: str, **env) -> dict:
    clean = {k: v for k, v in os.environ.items() if k not in PINNED}
    lines = subprocess.run([sys.executable, '-c', PROBE, order], env={**clean, **env}, capture_output=True,
                           text=True, check=True).stdout
    return json.loads(lines)


def test_the_kernels_pinned_are_avx2_ones_where_the_cpu_has_them_and_the_baseline_elsewhere():
    assert pinned_kernels(V3) == {'NPY_DISABLE_CPU_FEATURES': 'X86_V4 AVX512_ICL AVX512_SPR',
                                  'OPENBLAS_CORETYPE': 'Haswell'}
    assert pinned_kernels(V3 | {'avx512f', 'avx512bw'}) == pinned_kernels(V3)     # AVX-512 left unused
    older = pinned_kernels(V3 - {'avx2'})
    assert older == {'NPY_DISABLE_CPU_FEATURES': 'X86_V3 X86_V4 AVX512_ICL AVX512_SPR',
                     'OPENBLAS_CORETYPE': 'Nehalem'}
    assert pinned_kernels(None) == {}               # not x86-64, or no /proc/cpuinfo: nothing pinned


@pytest.mark.skipif(not il_msgs_py._cpu_flags(), reason='kernels are pinned on x86-64 Linux only')
def test_a_process_that_imports_il_computes_with_the_pinned_kernels():
    pinned = pinned_kernels(il_msgs_py._cpu_flags())
    assert {k: os.environ.get(k) for k in PINNED} == pinned         # this process's children get them
    as_node = probe('il_first')                     # no kernel settings of its own, as `ros2 run` starts it
    assert as_node == probe('numpy_first', **pinned)                # the pinned kernels named outright
    assert not {'X86_V4', 'AVX512_ICL', 'AVX512_SPR'} & set(as_node['dispatch'])
    # a user's own choice wins; here the baseline kernels, all of whose names are needed: numpy does not count
    # AVX512_ICL and AVX512_SPR as part of X86_V4 (a machine with them dispatched to them)
    baseline = pinned_kernels(V3 - {'avx2'})
    mine = probe('il_first', **baseline)
    assert mine['dispatch'] == [] and mine == probe('numpy_first', **baseline)
