"""`make bench-peers` without PyPI (a helper's probe, no network): it says up front that it installs from PyPI, and
the failing step names pip's error and the likely cause, exit 11 (was: 'did not install', the cause in a log)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).parents[1]


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_bench_peers_without_an_index_says_pypi_and_which_step(tmp_path):
    shutil.copytree(REPO / "tools", tmp_path / "tools")
    env = {**os.environ, "PIP_CONFIG_FILE": os.devnull, "PIP_INDEX_URL": "http://127.0.0.1:9/simple",
           "PIP_NO_CACHE_DIR": "1", "PIP_RETRIES": "0", "PIP_TIMEOUT": "2", "PIP_FIND_LINKS": "",
           "PYTHON": sys.executable, "PY": sys.executable}
    r = subprocess.run(["bash", "tools/bench_peers.sh"], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 11, r.stderr
    first, *_, last = r.stderr.strip().splitlines()
    assert "from PyPI" in first
    assert "'cython<3.1' of PySPH did not install: ERROR" in last and "is PyPI reachable?" in last
