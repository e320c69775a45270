"""The public catalogue: every name `import hydroservo as hs` lists resolves, documented."""

import hydroservo as hs


def test_every_listed_name_resolves_and_is_documented():
    for name in hs.__all__:
        obj = getattr(hs, name)
        assert obj is not None
        if name != "__version__":
            assert (obj.__doc__ or "").strip(), name
            assert f"    {name} -- " in hs.__doc__, f"{name} has no line in the catalogue"


def test_unknown_names_are_attribute_errors():
    try:
        hs.surely_not_a_name  # noqa: B018
    except AttributeError as exc:
        assert "surely_not_a_name" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("no AttributeError")
