"""Assertions shared by the CLI tests (imported by the test modules beside it)."""


def assert_one_line_error(proc, *needles):
    """Exit 2, exactly one line on stderr starting with 'pathopt: error: ', no traceback, nothing on
    stdout; every needle in that line. Returns the line."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("pathopt: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert proc.stdout == ""
    return lines[0]
