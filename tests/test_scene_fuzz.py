"""Scene files and ``--set`` overrides that never crash (property-based, hypothesis).

Generated scene files (TOML written to a file, sometimes corrupted into invalid TOML) and
overrides hold wrong types, unknown sections and keys, huge and tiny numbers, NaN and inf,
unicode strings and keys, empty sections, lists for scalars and scalars for lists, nested
tables and network files that are not networks. Each either loads, and then dumps and loads
back to the same scene, or is refused with a :class:`SceneError` of one line that names what
is wrong: a key of the input, or for a file that is not TOML its path. ``openmm-shell run``
refuses the same inputs with exit status 2 and one line on stderr. No input is run.
"""

from __future__ import annotations

import datetime
import io
import os
import tomllib
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from openmm_shell.cli import main
from openmm_shell.model.network import fullerene, icosphere
from openmm_shell.run.scenes import SceneError, dump_scene, load_scene, validate
from openmm_shell.run.schema import NUMBER, SCHEMA, key_name

#: Network files that ``network.path`` may name, written by the ``files`` fixture; "@name" in a
#: generated value stands for the file's path.
FILES = ("fullerene.npz", "icosphere1.npz", "compressed.npz", "nan.npz", "float-triangles.npz",
         "no-triangles.npz", "pickled.npz", "strings.npz", "scalar.npz", "inward.npz", "huge-header.npz",
         "short-data.npz", "random.npz", "empty.npz", "zip-of-junk.npz", "scene.toml", "directory", "missing.npz")


def write_npy_header(archive: zipfile.ZipFile, name: str, shape: tuple[int, ...], data: bytes = b"") -> None:
    """A ``name``.npy member declaring float64 ``shape`` followed by ``data`` (possibly short)."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": "<f8", "fortran_order": False, "shape": shape})
    archive.writestr(f"{name}.npy", buffer.getvalue() + data)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("networks")
    c60 = fullerene()
    c60.save(root / "fullerene.npz")
    icosphere(1).save(root / "icosphere1.npz")
    np.savez_compressed(root / "compressed.npz", positions=c60.positions, triangles=c60.triangles)
    nan = c60.positions.copy()
    nan[3, 1] = np.nan
    np.savez(root / "nan.npz", positions=nan, triangles=c60.triangles)
    triangles = c60.triangles.astype(float)
    triangles[0, 0] = np.nan
    np.savez(root / "float-triangles.npz", positions=c60.positions, triangles=triangles)
    np.savez(root / "no-triangles.npz", positions=c60.positions)
    np.savez(root / "pickled.npz", positions=np.array([{"a": 1}], dtype=object), triangles=c60.triangles)
    np.savez(root / "strings.npz", positions=np.array(["x", "y", "z"]), triangles=c60.triangles)
    np.savez(root / "scalar.npz", positions=np.float64(1.0), triangles=np.int64(0))
    np.savez(root / "inward.npz", positions=c60.positions, triangles=c60.triangles[:, ::-1])
    with zipfile.ZipFile(root / "huge-header.npz", "w") as archive:  # claims 10^12 vertices
        write_npy_header(archive, "positions", (10**12, 3))
        write_npy_header(archive, "triangles", (2 * 10**12, 3))
    with zipfile.ZipFile(root / "short-data.npz", "w") as archive:  # fits, but the data is missing
        write_npy_header(archive, "positions", (1000, 3), b"\0" * 100)
        write_npy_header(archive, "triangles", (1996, 3))
    (root / "random.npz").write_bytes(bytes(range(256)) * 3)
    (root / "empty.npz").write_bytes(b"")
    with zipfile.ZipFile(root / "zip-of-junk.npz", "w") as archive:
        archive.writestr("positions.npy", b"not an array")
        archive.writestr("triangles.npy", b"\x93NUMPY\x09\x00")
    (root / "scene.toml").write_text("[run]\nduration = 1.0\n")
    (root / "directory").mkdir()
    return root


# --- values ---------------------------------------------------------------------------------
NAMES = ["all", "fullerene", "icosphere", "file", "none", "single", "periodic", "nonperiodic", "explicit",
         "negative", "positive", "cubic", "linear", "Reference", "CPU", "CUDA", "OpenCL", "double", "mixed",
         "single", "per-event", "windowed", "", " ", "é", "\u2028", "\x00", "\n", "ünïcødé ✓", "x" * 300]
scalars = st.one_of(
    st.booleans(),
    st.integers(),
    st.sampled_from([0, 1, 2, 3, -1, 12, 2**31, 2**53 + 1, 2**63 - 1, 2**63, -(2**63) - 1, 2**64, 10**30, 10**400]),
    st.floats(),  # NaN, inf, subnormals, huge
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e-9, 0.001, 0.01, 0.5, 1.0, 3.0, 100.0, 1e15, 1e300, 1.7e308,
                     float("inf"), float("-inf"), float("nan")]),
    st.text(max_size=12),
    st.sampled_from(NAMES),
    st.dates(), st.times(), st.datetimes(timezones=st.none() | st.just(datetime.UTC)),
)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)
small_float = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)
index_lists = st.one_of(st.just("all"), st.lists(st.integers(-2, 300), max_size=4), st.lists(values, max_size=3))
event_lists = st.lists(st.one_of(st.tuples(st.one_of(small_float, scalars), st.one_of(st.integers(-1, 300), scalars))
                                 .map(list), values), max_size=4)
#: Values likely to be valid, or nearly, for some keys (so that many scenes load).
PLAUSIBLE: dict[str, st.SearchStrategy] = {
    # 5 to 9 subdivisions fit in memory but take from seconds to hours to build: not drawn
    "network.subdivisions": st.sampled_from([0, 1, 2, 3, 12, 13, 40, 10**6, 2**62, -1]),
    "network.path": st.sampled_from([f"@{name}" for name in FILES] + ["", "x" * 5000, "\udcff"]),
    "network.kind": st.sampled_from(["fullerene", "icosphere", "voronoi", "file"]),
    "network.radius": st.sampled_from([4.0, 1.0, 1e-9, 1e300]),
    "network.scale": st.sampled_from([1.0, 2.0, 1e-9, 1e300]),
    "network.cells": st.sampled_from([4, 32, 100, 3, 10**12]),
    "run.replicas": st.sampled_from([1, 1, 2, 3, 10**4, 10**5, 10**7, 2**62, 0]),
    "run.seed": st.sampled_from([0, 1, 2**32, 2**63 - 1, 2**63, 2**100]),
    "excitations.interval_range": st.lists(st.one_of(small_float, scalars), min_size=0, max_size=3),
    "excitations.events": event_lists,
    "excitations.spring": st.integers(-2, 300),
    "output.triangles": index_lists,
    "output.springs": index_lists,
    "integrator.engine": st.sampled_from(["per-event", "windowed", "no-such-engine"]),
    "pressure.A0": st.sampled_from([600.0, 700.0, 1100.0, 1e300]),
    "output.interval": st.sampled_from([0.1, 1.0, 0.01, 0.001, 1e300, 1e-300]),
}


def often(common: st.SearchStrategy, rare: st.SearchStrategy, odds: int) -> st.SearchStrategy:
    """``rare`` about once in ``odds + 1`` draws, else ``common`` (``a | b`` draws each half the
    time; hypothesis draws 0, the simplest integer, more often than the others)."""
    return st.integers(0, odds).flatmap(lambda i: rare if i == odds else common)


def key_value(section: str, key: str, strict: bool = False) -> st.SearchStrategy:
    """A value for ``section.key``: one plausible for its type (``strict``), or mostly."""
    default, types, check, _ = SCHEMA[section][key]
    plausible = PLAUSIBLE.get(f"{section}.{key}")
    if plausible is None and isinstance(check, tuple):
        plausible = st.sampled_from(check)
    elif plausible is None and types is int:
        plausible = st.integers(0, 5)
    elif plausible is None and default is not None and not isinstance(default, (str, list)):
        plausible = st.sampled_from([default, default, default * 2, default / 3, default * 1e3, 1e300, 1e-300])
    elif plausible is None and types is NUMBER:  # absent by default: a key added without an entry above
        plausible = st.sampled_from([1.0, 0.01, 100.0, 1e-300, 1e300])
    return plausible if strict else often(plausible, values, 3)


@st.composite
def scene_data(draw, strict: bool = False) -> dict:
    """A scene as a dict: known sections (some empty) and keys with their kind of values; unless
    ``strict``, some of any type, sometimes an unknown section or key, or a section that is not
    a table."""
    data: dict[str, Any] = {}
    for section in draw(st.lists(st.sampled_from(list(SCHEMA)), max_size=5, unique=True)):
        keys = draw(st.lists(st.sampled_from(list(SCHEMA[section])), max_size=4, unique=True))
        data[section] = {key: draw(key_value(section, key, strict)) for key in keys}
    if strict and draw(st.integers(0, 2)) == 2:  # reach the network files and the memory estimate
        data["network"] = {"kind": "file", "path": draw(PLAUSIBLE["network.path"])}
    if strict and draw(st.integers(0, 3)) == 3:
        data.setdefault("run", {})["replicas"] = draw(st.sampled_from([10**4, 10**5, 10**7, 2**62]))
    surprise = -1 if strict else draw(st.integers(0, 9))
    if surprise == 9:
        data[draw(st.text(max_size=8))] = draw(st.dictionaries(st.text(max_size=6), values, max_size=2))
    elif surprise == 8 and data:
        section = draw(st.sampled_from(sorted(data)))
        data[section][draw(st.text(max_size=8))] = draw(values)
    elif surprise == 7:
        data[draw(st.sampled_from(list(SCHEMA)))] = draw(scalars)
    return data


#: Texts that tomllib refuses with something other than TOMLDecodeError, or other raw TOML.
RAW = ["[run]\nseed = " + "9" * 5000, "[run]\nseed = " + "[" * 2000 + "]" * 2000, "[network]\npath = \"\\ud800\"",
       "[run]\nseed = 1\n[run]\nseed = 2", "[run.seed]\nx = 1", "[[run]]\nseed = 1", "run.seed = nan",
       "[excitations]\ninterval_range = [nan, inf]", "[output]\ninterval = -inf", "\ufeff[run]\nseed = 1",
       "[integrator]\ndt = 1e-300", "a.b.c = 1", "[\"\\n\"]\n\"\\u2028\" = 1", "[run]\n\"duration\\n\" = 1"]


def corrupt(text: str, cut: int, junk: str) -> str:
    """``text`` with ``junk`` inserted at ``cut`` (of its length): mostly invalid TOML."""
    at = cut % (len(text) + 1)
    return text[:at] + junk + text[at:]


def substitute(value: Any, files: Path) -> Any:
    """``value`` with every "@name" string (a FILES name) replaced by that file's path."""
    if isinstance(value, str) and value.startswith("@") and value[1:] in FILES:
        return str(files / value[1:])
    if isinstance(value, list):
        return [substitute(v, files) for v in value]
    if isinstance(value, dict):
        return {k: substitute(v, files) for k, v in value.items()}
    return value


def with_paths(item: str, files: Path) -> str:
    """An override item with every "@name" (a FILES name) replaced by that file's path."""
    for name in FILES:
        item = item.replace(f"@{name}", str(files / name))
    return item


def toml_text(value: Any) -> str:
    """``value`` as the right-hand side of ``--set section.key=...``."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{tomli_w.dumps({k: 0}).split(' = ')[0]} = {toml_text(v)}"
                               for k, v in value.items()) + "}"
    return tomli_w.dumps({"v": value}).partition("v = ")[2].strip()


@st.composite
def override_items(draw) -> str:
    kind = draw(st.integers(0, 11))
    if kind <= 8:
        section = draw(st.sampled_from(list(SCHEMA)))
        key = draw(st.sampled_from(list(SCHEMA[section])))
        value = draw(key_value(section, key))
        text = toml_text(value) if kind <= 6 else (value if isinstance(value, str) else str(value)[:40])
        return f"{section}.{key}={text}"
    if kind == 9:
        return draw(st.text(max_size=24))
    if kind == 10:
        return f"{draw(st.text(max_size=8))}.{draw(st.text(max_size=8))}={draw(st.text(max_size=8))}"
    return draw(st.sampled_from(["a.b.c=1", "run.seed.x=1", "run.seed", "=1", ".x=1", "run.=1", "run.seed=",
                                 "run. seed = 2", "network.path=\udcff", "run.duration=1e400", "run.seed=" + "9" * 5000,
                                 "output.springs=" + "[" * 3000, "integrator.dt=5e-324", "excitations.events=[[]]",
                                 "excitations.events=[[nan, 1]]", "excitations.events=[[true, 1]]",
                                 "excitations.interval_range=[nan, 1]", "excitations.mode=explicit",
                                 "run.replicas=10000000", "output.trajectory_interval=1.0", "run.replicas=3"]))


def named(message: str, data: Any, overrides: list[str]) -> bool:
    """Whether ``message`` names a key or section of the input (or the malformed --set item)."""
    names = []
    if isinstance(data, dict):
        for section, body in data.items():
            names.append(f"[{key_name(section)}]")
            if isinstance(body, dict):
                names += [key_name(section, key) for key in body]
    for item in overrides:
        key, _, _ = item.partition("=")
        section, _, name = key.partition(".")
        names += ["--set", f"[{key_name(section.strip())}]", key_name(section.strip(), name.strip())]
    return any(name in message for name in names)


def load_or_refuse(path: Path, overrides: list[str]) -> tuple[dict | None, str | None]:
    """``load_scene(path, overrides)``: (scene, None), or (None, the one-line message). Any other
    exception, or a warning, fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return load_scene(path, overrides), None
        except SceneError as exc:
            message = str(exc)
    assert len(message.splitlines()) == 1, repr(message)
    return None, message


#: Every example is checked in well under a second; the whole file takes about 15 s.
#: CI replays a fixed set of examples (a run that lands is reproducible); elsewhere each run explores new ones.
SETTINGS = settings(deadline=None, derandomize=bool(os.environ.get("CI")),
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def check_scene_file(directory: Path, text: str, overrides: list[str], capsys) -> None:
    """Write ``text`` as a scene file; it loads and round-trips, or load_scene and the command
    line refuse it with the same line, naming the file (not TOML) or a key of the input."""
    path = directory / "scene.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    try:  # as a TOML reader sees the file: UTF-8, a byte-order mark allowed
        parsed, valid_toml = tomllib.loads(path.read_bytes().decode("utf-8-sig")), True
    except Exception:  # whatever tomllib raises, load_scene must refuse the file naming it
        parsed, valid_toml = None, False

    scene, message = load_or_refuse(path, overrides)
    if scene is not None:  # it loads: the resolved scene dumps and loads back to itself
        assert valid_toml
        again = directory / "again.toml"
        again.write_text(dump_scene(scene))
        assert load_scene(again) == scene
        assert dump_scene(load_scene(again)) == dump_scene(scene)
        return
    if not valid_toml:
        assert str(path) in message, message
    else:
        assert named(message, parsed, overrides), (message, parsed, overrides)

    # the command line refuses it the same way, before any output
    out = directory / "out"
    capsys.readouterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        status = main(["run", str(path), "--out", str(out), "--quiet", *(f"--set={item}" for item in overrides)])
    captured = capsys.readouterr()
    assert status == 2, captured
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0] == f"openmm-shell: error: {message}", captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out.exists()


@settings(SETTINGS, max_examples=250)
@given(data=scene_data(), raw=often(st.none(), st.sampled_from(RAW), 7), junk=often(st.none(), st.text(max_size=6), 3),
       cut=st.integers(0, 10**6), overrides=st.lists(override_items(), max_size=3))
def test_scene_files_load_or_are_refused_with_one_line(files, tmp_path_factory, capsys, data, raw, junk, cut,
                                                       overrides):
    """Anything: wrong types, unknown keys, invalid TOML."""
    text = raw if raw is not None else tomli_w.dumps(substitute(data, files))
    if junk is not None:
        text = corrupt(text, cut, junk)
    check_scene_file(tmp_path_factory.mktemp("fuzz"), text, [with_paths(item, files) for item in overrides], capsys)


@settings(SETTINGS, max_examples=150)
@given(data=scene_data(strict=True))
def test_well_typed_scenes_load_or_are_refused_with_one_line(files, tmp_path_factory, capsys, data):
    """Values of the right kind, so that the checks between keys, of memory and of the network
    files are reached."""
    check_scene_file(tmp_path_factory.mktemp("fuzz"), tomli_w.dumps(substitute(data, files)), [], capsys)


@settings(SETTINGS, max_examples=150)
@given(overrides=st.lists(override_items(), min_size=1, max_size=4))
def test_overrides_of_a_builtin_load_or_are_refused_with_one_line(overrides):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            scene = load_scene("single-tr1", overrides)
        except SceneError as exc:
            message = str(exc)
            assert len(message.splitlines()) == 1, repr(message)
            assert named(message, {}, overrides), (message, overrides)
            return
    assert validate(tomllib.loads(dump_scene(scene))) == scene
