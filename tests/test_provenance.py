"""The code fingerprint keys caches that take hours to fill: it must follow the code, not its prose."""

from pathlib import Path

import lerobot_anydexrt
from lerobot_anydexrt.provenance import _PRESENTATION, _code


def _source(tmp_path: Path, text: str) -> bytes:
    path = tmp_path / "module.py"
    path.write_text(text)
    return _code(path)


def test_comments_docstrings_and_layout_do_not_count_but_code_does(tmp_path):
    base = _source(tmp_path, '"""Doc."""\n\ndef f(x):\n    """Why."""\n    return x + 1  # one\n')
    prose = _source(
        tmp_path, '"""Other words."""\n\n\ndef f(x):\n    """Other reason."""\n    return (x\n            + 1)  # two\n'
    )
    assert prose == base
    assert _source(tmp_path, '"""Doc."""\n\ndef f(x):\n    return x + 2\n') != base
    assert _source(tmp_path, 'def f(x):\n    """Only a docstring."""\n') != _source(
        tmp_path, 'def g(x):\n    """Only a docstring."""\n'
    )


def test_other_files_count_byte_for_byte(tmp_path):
    path = tmp_path / "hand.yaml"
    path.write_text("a: 1  # comment\n")
    first = _code(path)
    path.write_text("a: 1  # other comment\n")
    assert _code(path) != first


def test_every_presentation_file_left_out_exists():
    # A renamed page module would otherwise drop out of the list silently and start keying the caches.
    root = Path(lerobot_anydexrt.__file__).parent
    assert all((root / name).is_file() for name in _PRESENTATION)
