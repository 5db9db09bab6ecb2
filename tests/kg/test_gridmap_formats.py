"""Grid-map formats: MovingAI, ROS map_server YAML + PGM/PNG, numpy; poses; IRIs; errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from kg.errors import MapFormatError
from kg.gridmap import GridMap, load_map, map_iri
from ontology.errors import InputError

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "movingai"


def _write_map(path: Path, rows: list[str]) -> Path:
    text = f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows) + "\n"
    path.write_text(text)
    return path


def test_movingai_characters(tmp_path: Path) -> None:
    gm = load_map(_write_map(tmp_path / "a.map", [".G@S", "OTW."]))
    assert gm.blocked.tolist() == [[False, False, True, False], [True, True, True, False]]
    assert gm.resolution == 1.0
    assert gm.source == str(tmp_path / "a.map")
    assert gm.iri == map_iri(gm.blocked, 1.0)


def test_movingai_bad_character_names_line_and_column(tmp_path: Path) -> None:
    p = _write_map(tmp_path / "b.map", ["....", "..x."])
    with pytest.raises(MapFormatError) as info:
        load_map(p)
    assert info.value.line == 6 and info.value.column == 3
    assert "b.map:6:3" in str(info.value)
    assert isinstance(info.value, InputError)


def test_movingai_short_line(tmp_path: Path) -> None:
    p = tmp_path / "c.map"
    p.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n..\n")
    with pytest.raises(MapFormatError) as info:
        load_map(p)
    assert info.value.line == 6


def test_movingai_missing_rows_and_header(tmp_path: Path) -> None:
    p = tmp_path / "d.map"
    p.write_text("type octile\nheight 3\nwidth 3\nmap\n...\n")
    with pytest.raises(MapFormatError, match="expected 3 grid lines"):
        load_map(p)
    p.write_text("type octile\nheight x\nwidth 3\nmap\n...\n")
    with pytest.raises(MapFormatError, match="height is not an integer"):
        load_map(p)
    p.write_text("type octile\nfoo 3\n")
    with pytest.raises(MapFormatError) as info:
        load_map(p)
    assert info.value.line == 2


def test_unknown_extension_and_missing_file(tmp_path: Path) -> None:
    (tmp_path / "m.txt").write_text("x")
    with pytest.raises(MapFormatError, match="unknown map format"):
        load_map(tmp_path / "m.txt")
    with pytest.raises(MapFormatError, match="no such map file"):
        load_map(tmp_path / "none.map")


def _ros(tmp_path: Path, pixels: np.ndarray, yaml_extra: str = "", image: str = "m.pgm") -> Path:
    Image.fromarray(pixels.astype(np.uint8), mode="L").save(tmp_path / image)
    y = tmp_path / "m.yaml"
    y.write_text(
        f"image: {image}\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\n"
        f"occupied_thresh: 0.65\nfree_thresh: 0.196\n{yaml_extra}"
    )
    return y


def test_ros_trinary_thresholds(tmp_path: Path) -> None:
    # p = (255 - v) / 255: 254 -> 0.004 free, 0 -> 1.0 occupied, 205 -> 0.196.. unknown (blocked)
    px = np.array([[254, 0, 205], [255, 100, 50]])
    gm = load_map(_ros(tmp_path, px, "negate: 0\n"))
    # 100 -> p = 0.608: between the thresholds -> unknown -> blocked; 50 -> 0.80 occupied
    assert gm.blocked.tolist() == [[False, True, True], [False, True, True]]
    assert gm.resolution == 0.05
    assert gm.origin == (-1.0, 2.0)


def test_ros_negate_png_and_scale(tmp_path: Path) -> None:
    px = np.array([[0, 255, 100]])
    gm = load_map(_ros(tmp_path, px, "negate: 1\n", image="m.png"))
    assert gm.blocked.tolist() == [[False, True, True]]
    # scale: in-between values are not unknown, so they stay passable
    gm = load_map(_ros(tmp_path, np.array([[254, 0, 100]]), "mode: scale\n"))
    assert gm.blocked.tolist() == [[False, True, False]]


def test_ros_raw_mode(tmp_path: Path) -> None:
    # raw: the value is the occupancy 0..100; > 100 is unknown
    gm = load_map(_ros(tmp_path, np.array([[0, 64, 65, 100, 200]]), "mode: raw\n"))
    assert gm.blocked.tolist() == [[False, False, True, True, True]]


def test_ros_yaml_errors_name_field_and_line(tmp_path: Path) -> None:
    y = _ros(tmp_path, np.zeros((2, 2)), "mode: fancy\n")
    with pytest.raises(MapFormatError) as info:
        load_map(y)
    assert "'mode'" in str(info.value) and info.value.line == 6
    y.write_text("image: m.pgm\nresolution: -1\n")
    with pytest.raises(MapFormatError, match="resolution"):
        load_map(y)
    y.write_text("image: nothere.pgm\nresolution: 0.1\n")
    with pytest.raises(MapFormatError, match="no such file"):
        load_map(y)
    y.write_text("image: [unclosed\n")
    with pytest.raises(MapFormatError) as info:
        load_map(y)
    assert info.value.line is not None
    (tmp_path / "m.pgm").write_bytes(b"P5 garbage")
    y.write_text("image: m.pgm\nresolution: 0.1\n")
    with pytest.raises(MapFormatError, match="cannot read the map image"):
        load_map(y)


def test_npy_occupancy_and_costs(tmp_path: Path) -> None:
    np.save(tmp_path / "b.npy", np.array([[True, False]]))
    assert load_map(tmp_path / "b.npy").blocked.tolist() == [[True, False]]
    np.save(tmp_path / "i.npy", np.array([[0, 1]], dtype=np.int8))
    assert load_map(tmp_path / "i.npy").blocked.tolist() == [[False, True]]
    np.save(tmp_path / "c.npy", np.array([[1.0, 2.5, np.inf, 0.0]]))
    gm = load_map(tmp_path / "c.npy", resolution=0.25)
    assert gm.blocked.tolist() == [[False, False, True, True]]
    assert gm.costs is not None and gm.costs[0, :2].tolist() == [1.0, 2.5]
    assert gm.resolution == 0.25
    np.save(tmp_path / "bad.npy", np.zeros(3))
    with pytest.raises(MapFormatError, match="2-D"):
        load_map(tmp_path / "bad.npy")
    (tmp_path / "junk.npy").write_bytes(b"nope")
    with pytest.raises(MapFormatError, match=r"junk\.npy"):
        load_map(tmp_path / "junk.npy")


def test_same_grid_same_iri_across_formats(tmp_path: Path) -> None:
    gm1 = load_map(_write_map(tmp_path / "a.map", ["..@", "@.."]))
    np.save(tmp_path / "a.npy", gm1.blocked)
    assert load_map(tmp_path / "a.npy").iri == gm1.iri
    assert load_map(tmp_path / "a.map", resolution=0.5).iri != gm1.iri
    assert gm1.iri.startswith("https://w3id.org/intero/map/") and len(gm1.iri.rsplit("/")[-1]) == 32


def test_pose_conventions_hand_computed() -> None:
    gm = GridMap(blocked=np.zeros((10, 20), bool), resolution=0.5, origin=(1.0, -2.0))
    # cell (9, 0) is the lower-left one: its lower-left corner is the origin
    assert gm.pose_of(9, 0) == (1.25, -1.75)
    assert gm.pose_of(0, 19) == (10.75, 2.75)  # 1 + 19.5 * 0.5, -2 + 9.5 * 0.5
    assert gm.cell_of(1.0, -2.0) == (9, 0)
    assert gm.cell_of(0.99, -2.0) == (9, -1)
    assert gm.cell_of(10.99, 2.99) == (0, 19)
    assert not gm.in_bounds(10, 0) and gm.in_bounds(9, 19)


@given(
    st.integers(1, 30),
    st.integers(1, 30),
    st.floats(0.01, 5.0),
    st.floats(-100, 100),
    st.floats(-100, 100),
    st.data(),
)
def test_pose_round_trip(
    rows: int, cols: int, res: float, ox: float, oy: float, data: st.DataObject
) -> None:
    gm = GridMap(blocked=np.zeros((rows, cols), bool), resolution=res, origin=(ox, oy))
    r = data.draw(st.integers(0, rows - 1))
    c = data.draw(st.integers(0, cols - 1))
    assert gm.cell_of(*gm.pose_of(r, c)) == (r, c)


@pytest.mark.skipif(not DATA.is_dir(), reason="needs ../shared/data/movingai (MovingAI maps)")
def test_real_movingai_maps() -> None:
    gm = load_map(DATA / "den520d.map")
    assert gm.shape == (257, 256)
    arena = load_map(DATA / "arena.map")
    assert arena.shape == (49, 49)
    assert arena.blocked[0].all() and not arena.blocked[1:-1, 1:-1].all()


def test_ros_colour_16bit_and_transparency(tmp_path: Path) -> None:
    # colour: map_server takes the mean of the channels; (255, 0, 255) -> 170 -> p = 0.33: unknown
    rgb = np.zeros((1, 3, 3), np.uint8)
    rgb[0, 0], rgb[0, 2] = (254, 254, 254), (255, 0, 255)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    (tmp_path / "c.yaml").write_text("image: c.png\nresolution: 0.1\n")
    assert load_map(tmp_path / "c.yaml").blocked.tolist() == [[False, True, True]]
    # 16-bit grey is scaled to 0..255
    Image.fromarray(np.array([[65535, 0]], np.uint16)).save(tmp_path / "w.png")
    (tmp_path / "w.yaml").write_text("image: w.png\nresolution: 0.1\n")
    assert load_map(tmp_path / "w.yaml").blocked.tolist() == [[False, True]]
    # a transparent pixel is unknown, hence blocked, even in scale mode
    la = np.zeros((1, 2, 2), np.uint8)
    la[0, 0], la[0, 1] = (254, 255), (254, 0)
    Image.fromarray(la, "LA").save(tmp_path / "a.png")
    (tmp_path / "a.yaml").write_text("image: a.png\nresolution: 0.1\nmode: scale\n")
    assert load_map(tmp_path / "a.yaml").blocked.tolist() == [[False, True]]
