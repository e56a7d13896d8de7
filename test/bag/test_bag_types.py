"""Message definitions for bags: resolution from .msg files and generated classes, hashes."""

import json
import shutil

import pytest
from bag_synthetic import CONTROLLER_STATE_MSG, STATE_TYPE
from rhothetaphi_recording.bag_types import (
    DefinitionResolver,
    TypeDefinitionError,
    builtin_typestore,
    msg_text_from_python_class,
    normalise_type_name,
    share_prefixes,
)
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


@pytest.fixture
def share_prefix(tmp_path):
    """An install prefix holding only rhothetaphi_msgs/msg/ControllerState.msg."""
    folder = tmp_path / "share" / "rhothetaphi_msgs" / "msg"
    folder.mkdir(parents=True)
    shutil.copy(CONTROLLER_STATE_MSG, folder / "ControllerState.msg")
    return tmp_path


def test_custom_type_definition_includes_nested_types(share_prefix):
    msgdef, rihs01 = DefinitionResolver([share_prefix]).definition(STATE_TYPE)
    assert msgdef.startswith("std_msgs/Header header\n")
    assert "MSG: std_msgs/Header" in msgdef and "MSG: builtin_interfaces/Time" in msgdef
    assert rihs01.startswith("RIHS01_")
    # The definition alone is enough: a store that knows nothing else can parse it.
    store = get_typestore(Stores.EMPTY)
    for part in msgdef.split("=" * 80 + "\n"):
        name, text = (STATE_TYPE, part) if part.startswith("std_msgs") else part.split("\n", 1)
        store.register(get_types_from_msg(text, name.removeprefix("MSG: ")))
    assert store.hash_rihs01(STATE_TYPE) == rihs01


def test_hash_matches_rosidl_when_the_workspace_is_built():
    """Our RIHS01 of ControllerState equals the one rosidl generated (what publishers announce)."""
    generated = [
        p / "share" / "rhothetaphi_msgs" / "msg" / "ControllerState.json" for p in share_prefixes()
    ]
    generated = [p for p in generated if p.is_file()]
    if not generated:
        pytest.skip("rhothetaphi_msgs is not built (no ControllerState.json in AMENT_PREFIX_PATH)")
    hashes = json.loads(generated[0].read_text())["type_hashes"]
    rosidl = {entry["type_name"]: entry["hash_string"] for entry in hashes}
    _, ours = DefinitionResolver().definition(STATE_TYPE)
    assert ours == rosidl[STATE_TYPE]


def test_python_class_fallback_reproduces_the_standard_definition():
    pytest.importorskip("sensor_msgs.msg")
    text = msg_text_from_python_class("sensor_msgs/msg/JointState")
    builtin = builtin_typestore()
    fresh = get_typestore(Stores.EMPTY)
    fresh.register(
        {
            name: builtin.fielddefs[name]
            for name in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
        }
    )
    fresh.register(get_types_from_msg(text, "sensor_msgs/msg/JointState"))
    assert fresh.hash_rihs01("sensor_msgs/msg/JointState") == builtin.hash_rihs01(
        "sensor_msgs/msg/JointState"
    )


def test_unknown_type_error_names_the_type(tmp_path):
    with pytest.raises(TypeDefinitionError, match="nosuch_pkg/msg/Thing"):
        DefinitionResolver([tmp_path]).definition("nosuch_pkg/msg/Thing")


def test_unparsable_msg_file_error_names_the_file(tmp_path):
    folder = tmp_path / "share" / "bad_msgs" / "msg"
    folder.mkdir(parents=True)
    (folder / "Bad.msg").write_text("float64[ broken\n")
    with pytest.raises(TypeDefinitionError, match="Bad.msg"):
        DefinitionResolver([tmp_path]).definition("bad_msgs/msg/Bad")


@pytest.mark.parametrize("name", ["JointState", "a/b/c/d", "pkg/srv/X/Y", ""])
def test_malformed_type_names_are_rejected(name):
    with pytest.raises(TypeDefinitionError, match="pkg/msg/Name"):
        normalise_type_name(name)


def test_short_type_names_are_normalised():
    assert normalise_type_name("std_msgs/Header") == "std_msgs/msg/Header"
