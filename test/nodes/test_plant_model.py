"""plant_model 'closed_form' stands in for the description only where both are the same robot."""

from pathlib import Path

import pytest
from rhothetaphi_sim.parameters import SimulatorParameterError
from rhothetaphi_sim.plant_model import load_plant_backend

from rhothetaphi_model import RhothetaphiClosedForm, default_robot_file


def test_the_packaged_description_gets_the_closed_form():
    assert isinstance(load_plant_backend("", "closed_form").model, RhothetaphiClosedForm)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("    mass: 0.772\n", "    mass: 1.5\n", "inertia"),  # a heavier telescope
        ("      effort: 60.0\n", "      effort: 30.0\n", "effort_limits"),
        ("gravity: [0.0, 0.0, -9.81]\n", "gravity: [0.0, 0.0, -1.62]\n", "gravity"),
    ],
)
def test_a_different_robot_with_the_same_joints_is_refused(tmp_path, old, new, words):
    text = default_robot_file().read_text()
    assert old in text
    changed = tmp_path / "changed.yaml"
    changed.write_text(text.replace(old, new, 1))
    with pytest.raises(SimulatorParameterError, match=words) as error:
        load_plant_backend(str(changed), "closed_form")
    assert error.value.parameter == "plant_model"
    generic = load_plant_backend(str(changed), "description").model  # the generic model still works
    assert not isinstance(generic, RhothetaphiClosedForm)


def test_paper_closed_form_only_for_the_paper_robot(tmp_path):
    """The controller evaluates the paper's RHOTHETAPHI in closed form, any other description
    (an edited RHOTHETAPHI included) by its generic model."""
    from rhothetaphi_model.closed_form import paper_closed_form

    from rhothetaphi_model import default_robot_file, load_robot

    assert isinstance(paper_closed_form(load_robot(default_robot_file())), RhothetaphiClosedForm)
    changed = tmp_path / "heavier.yaml"
    text = Path(default_robot_file()).read_text()
    changed.write_text(text.replace("    mass: 0.772\n", "    mass: 1.5\n", 1))
    assert paper_closed_form(load_robot(changed)) is None
