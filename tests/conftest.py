import os

os.environ.setdefault("SPH_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".sph_cache"))
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import pytest  # noqa: E402

import sph  # noqa: E402,F401  (its threading defaults, before any test imports numba)


def pytest_configure(config):
    """Under pytest-xdist (`make test`: 2 workers) each worker's runs take its share of the cores, as a
    sweep's do (validation.sweep.run_local): two workers of two threads each on 2 cores would wait on
    each other. A test that needs more threads sets them (test_golden.py, test_threads.py)."""
    workers = os.environ.get("PYTEST_XDIST_WORKER_COUNT")
    if workers:
        import numba

        numba.set_num_threads(max(1, min(numba.config.NUMBA_NUM_THREADS, (os.cpu_count() or 1) // int(workers))))


@pytest.fixture
def rejected(capsys):
    """The bad-input contract of the command line: `sph <argv>` exits 2 with an error naming every one of
    `words` (on one line where `one_line`), and nothing is written at `out`."""

    def check(argv, out, words, prefix=None, one_line=True):
        from sph.cli import main

        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2, err
        if prefix:
            assert err.startswith(prefix), err
        if one_line:
            assert len(err.strip().splitlines()) == 1, err
        for w in words:
            assert w in err, f"{w!r} not in {err!r}"
        assert not out.exists()
        return err

    return check
