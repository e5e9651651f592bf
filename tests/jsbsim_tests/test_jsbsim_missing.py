"""Without JSBSim: the commands that need it fail in one line, reproduce skips its producer.

These run whether or not jsbsim is installed: a child process hides it
(``sys.modules['jsbsim'] = None`` makes ``import jsbsim`` raise ImportError).
"""

import subprocess
import sys

HIDE = "import sys; sys.modules['jsbsim'] = None; "


def _run(code):
    return subprocess.run([sys.executable, "-c", HIDE + code], capture_output=True, text=True,
                          timeout=120)


def test_import_and_crosscheck_say_what_to_install(tmp_path):
    out = tmp_path / "x.toml"
    for argv in (["import-jsbsim", "c172p", "--out", str(out)],
                 ["crosscheck", "--jsbsim", "c172p"]):
        p = _run(f"from spiralctl.cli import main; sys.exit(main({argv!r}))")
        assert p.returncode == 2, p.stderr
        assert p.stderr.strip() == ("spiralctl: error: the jsbsim package is not installed "
                                    "(pip install 'spiralctl[jsbsim]')")
    assert not out.exists()


def test_reproduce_skips_the_jsbsim_producer(tmp_path):
    code = ("from spiralctl.reproduce import reproduce as rp; "
            "p = [x for x in rp.REGISTRY if x.name == 'jsbsim_validation']; "
            f"r = rp.reproduce({str(tmp_path)!r}, producers=p, progress=False); "
            "o = r.outcomes[0]; print(o.skipped); sys.exit(0 if o.skipped and not o.files "
            "and not o.error else 1)")
    p = _run(code)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "needs jsbsim" in p.stdout and "spiralctl[jsbsim]" in p.stdout
