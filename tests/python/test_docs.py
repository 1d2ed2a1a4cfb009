"""The Python page's example runs as written (docs/python.md)."""
import os
import re

from conftest import SOURCE_DIR


def test_the_first_session_of_docs_python_md_runs_verbatim(tmp_path, capsys):
    page = (SOURCE_DIR / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", page, flags=re.S)
    assert blocks, "docs/python.md has no python block"
    # Its paths are the repository's: run it where data/ is, writing nowhere in the repository.
    (tmp_path / "data").symlink_to(SOURCE_DIR / "data")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(blocks[0], "docs/python.md", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "41338 c635 82.674"  # the comment on that line of the page
    assert (tmp_path / "c635-extracted.toml").is_file()
