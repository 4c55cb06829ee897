"""Usage errors caught by argparse print one line ``wbqp: error: ...`` and exit with status 2, like WbqpError."""

from __future__ import annotations

import pytest

from wbqp.cli import main


@pytest.mark.parametrize(("argv", "needle"), [
    (["robot", "fk", "youbot", "--frame"], "robot fk: argument --frame: expected one argument"),
    (["robot", "fk", "youbot"], "robot fk: the following arguments are required: --q"),
    (["robot", "nope"], "robot: argument"),
    (["--no-such-flag"], "unrecognized arguments: --no-such-flag"),
])
def test_usage_errors_are_one_line_with_status_2(capsys, argv, needle):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("wbqp: error: ") and needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_building_the_parser_loads_no_heavy_library():
    """Every area's ``cli`` module imports only argparse-level code: ``wbqp --help`` stays fast."""
    import subprocess
    import sys

    code = ("import sys, wbqp.cli; wbqp.cli.build_parser(); "
            "print(sorted(m for m in ('numpy', 'scipy', 'pinocchio', 'coal', 'cv2', 'meshcat', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout
