"""numba's cache folder is keyed by the kernels' code, not their prose."""
import hy51lib


def _digest(tmp_path, text):
    f = tmp_path / "k.py"
    f.write_text(text)
    return hy51lib._code_digest(f)


def test_prose_does_not_change_the_key_code_does(tmp_path):
    base = '"""Module."""\n\ndef f(x):\n    """Doc."""\n    return x + 1  # note\n'
    prose = ('"""Module, reworded at length."""\n\n\ndef f(x):\n    """Another doc,\n'
             '    two lines."""\n    # a comment\n    return x + 1\n')
    code = '"""Module."""\n\ndef f(x):\n    """Doc."""\n    return x + 2  # note\n'
    assert _digest(tmp_path, base) == _digest(tmp_path, prose)
    assert _digest(tmp_path, base) != _digest(tmp_path, code)
    # a string that is code (not the first statement) is not a docstring
    assert _digest(tmp_path, 'def f():\n    x = 1\n    "s"\n    return x\n') != \
        _digest(tmp_path, 'def f():\n    x = 1\n    "t"\n    return x\n')
