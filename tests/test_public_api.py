"""The public face: each module's ``__all__`` is exactly its public names, and the
top level re-exports the names other code relies on (DESIGN.md, Python API)."""

import importlib
import inspect

import pytest

import qigraph

MODULES = ["binary", "classes", "errors", "graph", "io", "plant", "qi", "rational", "report",
           "structure", "cli", "cli.check", "synthesis", "synthesis.control",
           "synthesis.stacked", "synthesis.disturbance", "synthesis.problem", "synthesis.maps",
           "synthesis.simulate", "synthesis.formulation", "synthesis.invariance",
           "synthesis.export", "synthesis.text", "plot", "cli.solve",
           "certificates", "verifier", "nearest", "explanation", "cli.certify", "cli.verify",
           "cli.explain", "cli.closure", "cli.plot", "progress", "strategies", "sampling", "testing", "symbolic",
           "drops", "sweep", "sweep.families", "sweep.execute", "sweep.checkpoint", "cli.sweep"]


@pytest.mark.parametrize("name", MODULES)
def test_all_lists_the_public_names_defined_in_the_module(name):
    module = importlib.import_module(f"qigraph.{name}")
    defined = {key for key, value in vars(module).items()
               if not key.startswith("_") and getattr(value, "__module__", None) == module.__name__
               and (inspect.isfunction(value) or inspect.isclass(value))}
    assert defined <= set(module.__all__), sorted(defined - set(module.__all__))
    assert all(hasattr(module, key) for key in module.__all__)


def test_top_level_names_of_the_design():
    for key in ("Plant", "InformationStructure", "check", "load", "Problem", "dump",
                "Violation", "QIReport", "sensing", "sensing_communication", "delays",
                "time_varying_delays", "events"):
        assert key in qigraph.__all__
    public = {key for key in dir(qigraph) if not key.startswith("_")}
    submodules = {key for key in public if inspect.ismodule(getattr(qigraph, key))}
    assert public - submodules == set(qigraph.__all__)
