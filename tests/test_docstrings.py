"""Every public module, class and function says what it is (numpydoc, python-control style)."""

import importlib
import inspect
import pkgutil

import hydroservo


def _public_objects():
    for info in pkgutil.walk_packages(hydroservo.__path__, "hydroservo."):
        module = importlib.import_module(info.name)
        yield info.name, module
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj) or hasattr(obj, "py_func"):
                yield f"{info.name}.{name}", obj


def test_every_public_object_has_a_docstring():
    missing = [name for name, obj in _public_objects() if not (obj.__doc__ or "").strip()]
    assert not missing, missing
