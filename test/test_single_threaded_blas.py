"""The nodes' BLAS on one thread: every OpenBLAS loaded (numpy's and scipy's), and one loaded
later. A fresh interpreter for each case, started with two BLAS threads asked for."""

import json
import os
import subprocess
import sys

LIMIT = """
import json, sys
import numpy, scipy.linalg
from threadpoolctl import threadpool_info
before = [i['num_threads'] for i in threadpool_info()]
from swingfree_ros.runner import single_threaded_blas
left = single_threaded_blas()
after = [i['num_threads'] for i in threadpool_info()]
print(json.dumps({'before': before, 'left': left, 'after': after}))
"""

LATER = """
import json, numpy
from swingfree_ros.runner import single_threaded_blas
single_threaded_blas()
import scipy.linalg  # its own OpenBLAS, loaded after the limit
from threadpoolctl import threadpool_info
print(json.dumps({'after': [i['num_threads'] for i in threadpool_info()]}))
"""


def run(code: str) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS='2')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_every_loaded_blas_is_limited_to_one_thread():
    result = run(LIMIT)
    assert len(result['before']) == 2 and max(result['before']) == 2  # numpy's and scipy's
    assert result['left'] == 1 and result['after'] == [1, 1]


def test_a_blas_loaded_after_the_limit_starts_with_one_thread():
    assert run(LATER)['after'] == [1, 1]
