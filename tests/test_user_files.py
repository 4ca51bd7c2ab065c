"""Every file a user hands the workbench (a tunnel here; scenario files the same way) is read
with one-line errors: exit 2, the file named, no traceback, nothing run."""

import pytest

from workbench.cli import main
from workbench.planning.tunnel import TUNNELS, load_tunnel

GOOD = (TUNNELS / "appendix2.yaml").read_text()

BAD = {
    "tab.yaml": ("wall_a: [[0, 0],\n\t[1, 1]]\n", "malformed YAML: while scanning"),
    "nul.yaml": (GOOD + "\x00\n", "holds a NUL byte"),
    "python_tag.yaml": ("wall_a: !!python/object:os.system [ls]\n", "malformed YAML"),
    "unclosed.yaml": ("wall_a: [[0, 0], [1\n", "malformed YAML"),
    "colons.yaml": (": : :\n", "malformed YAML"),
    "latin1.yaml": (b"wall_a: [[0, 0]] # caf\xe9\n", "a UTF-8 text file"),
    "unknown_key.yaml": (GOOD + "walls: 3\n", "tunnel file unknown_key.yaml: "),
    "huge.yaml": ("# " + "x" * 1_100_000 + "\n" + GOOD, "a file of at most 1000000 bytes"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_a_bad_tunnel_file_is_one_line_and_exit_2(tmp_path, capsys, name):
    content, message = BAD[name]
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    code = main(["run", "snake-tunnel-lab", "--duration", "0.01", "--set", f"tunnel.name={path}"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "tunnel file" in err and message in err, err


def test_a_folder_in_place_of_a_tunnel_file(tmp_path, capsys):
    (tmp_path / "folder.yaml").mkdir()
    code = main(["run", "snake-tunnel-lab", "--set", f"tunnel.name={tmp_path / 'folder.yaml'}"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot be read (Is a directory)" in err and err.count("\n") == 1


def test_a_good_tunnel_file_elsewhere_on_disk_loads_as_the_shipped_one(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(GOOD)
    assert load_tunnel(path) == load_tunnel("appendix2")
