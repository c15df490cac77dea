"""Bad input raises a subclass of cosim.Error carrying the message the CLI prints (file,
field, value), and nothing is simulated."""

import json
import subprocess
from pathlib import Path

import pytest

import cosim

ROOT = Path(__file__).resolve().parents[2]


def scenario(tmp_path, **changes):
    """paper.json with `changes` (dotted paths) written to tmp_path/s.json."""
    doc = json.loads((ROOT / "scenarios" / "paper.json").read_text())
    doc["plant"]["model"] = str(ROOT / "models" / "planar3.xml")
    for dotted, value in changes.items():
        node = doc
        *path, last = dotted.split("__")
        for k in path:
            node = node[k]
        node[last] = value
    p = tmp_path / "s.json"
    p.write_text(json.dumps(doc))
    return str(p)


def cli_error(cli, *args):
    p = subprocess.run([cli, "run", "--no-figures", "--out", "/tmp/cosim-py-never", *args], capture_output=True, text=True)
    assert p.returncode == 2, (p.returncode, p.stderr)
    (line,) = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    return line[len("error: "):]


@pytest.mark.parametrize(
    "changes, cls, needle",
    [
        ({"duration": -1.0}, cosim.ScenarioError, "duration"),
        ({"controller__kind": "no-such-law"}, cosim.ScenarioError, "unknown controller 'no-such-law'"),
        ({"controller__kv": [1, 2, 3]}, cosim.ControllerError, "controller.kv"),
        ({"plant__model": "/nonexistent/arm.xml"}, cosim.ModelError, "/nonexistent/arm.xml"),
        ({"physics_dt": "fast"}, cosim.ScenarioError, "physics_dt"),
    ],
)
def test_bad_scenarios_raise_the_cli_message(cli, tmp_path, changes, cls, needle):
    path = scenario(tmp_path, **changes)
    with pytest.raises(cls) as info:
        cosim.run(path)
    assert isinstance(info.value, cosim.Error)
    message = str(info.value)
    assert needle in message and path in message
    assert message == cli_error(cli, "--scenario", path)


def test_a_missing_scenario_file(cli):
    with pytest.raises(cosim.ScenarioError, match="cannot read scenario nope.json") as info:
        cosim.run("nope.json")
    assert str(info.value) == cli_error(cli, "--scenario", "nope.json")


def test_an_unknown_plant_and_controller_name():
    with pytest.raises(cosim.ScenarioError, match="plant 'bullet': expected 'mujoco' or 'analytic'"):
        cosim.run("scenarios/paper.json", plant="bullet")
    with pytest.raises(cosim.ControllerError, match="unknown controller 'nope'; expected one of paper"):
        cosim.run("scenarios/paper.json", controller="nope")


def test_registration_errors():
    with pytest.raises(cosim.ControllerError, match="'paper' is already registered"):
        cosim.register("paper", lambda model, params: None)
    with pytest.raises(cosim.ControllerError, match="expected lower-case letters, digits and '-'"):
        cosim.register("My Law", lambda model, params: None)
    with pytest.raises(ValueError, match="a number parameter needs a 'default'"):
        cosim.register("needs-default", lambda model, params: None, params=[{"name": "k"}])


def test_a_factory_that_raises_names_the_law():
    def factory(model, params):
        raise KeyError("gain")

    cosim.register("raising-factory", factory)
    with pytest.raises(cosim.ControllerError, match="(?s)the factory of 'raising-factory' raised.*KeyError: 'gain'"):
        cosim.run("scenarios/paper.json", controller="raising-factory")


def test_study_arguments(tmp_path):
    with pytest.raises(cosim.StudyError, match="payload"):
        cosim.sweep("scenarios/paper.json", vary=["payload=a:b:c"], out=tmp_path)
    with pytest.raises(cosim.StudyError, match="criterion 'fast'"):
        cosim.margin("scenarios/paper.json", param="payload", criterion="fast")
    with pytest.raises(cosim.ModelError, match="nope.xml"):
        cosim.verify("nope.xml")


def test_a_study_refuses_a_law_object():
    class Law:
        def start(self, q, qd):
            pass

        def tick(self, s):
            return [0.0, 0.0, 0.0]

    with pytest.raises(cosim.ControllerError, match="register a factory"):
        cosim.margin("scenarios/paper.json", param="payload", controller=Law())
    with pytest.raises(cosim.ControllerError, match="register a factory"):
        cosim.compare("scenarios/paper.json", controllers=["paper", Law()])
