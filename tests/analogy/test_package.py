"""The analogy package stays pure: no pybullet, no knowledge or sim imports."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT


def test_analogy_imports_without_pybullet_or_the_other_packages():
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('pybullet', 'sim', 'knowledge'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import analogy, analogy.solve, analogy.teach, analogy.builder\n"
        "print('ok')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_public_names_are_exported_one_by_one():
    import analogy

    assert "*" not in analogy.__all__
    for name in analogy.__all__:
        assert hasattr(analogy, name), name
