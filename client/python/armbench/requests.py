"""Requests as the CLI builds them: a scenario (YAML file or dict), a preset, a controller and
overrides, all turned into `set` entries ("PATH=VALUE") that the server applies in order."""
import json
import math

import yaml


def load_scenario(path):
    """A scenario file (the SimulateRequest in YAML, as `armbench show-preset` writes it)."""
    with open(path, encoding="utf-8") as f:
        tree = yaml.safe_load(f)
    if tree is None:
        return {}
    if not isinstance(tree, dict):
        raise ValueError(f"{path}: expected a mapping of request fields")
    return tree


def _value_text(value):
    """VALUE of PATH=VALUE: JSON, which is YAML's flow syntax (so strings stay strings)."""
    if value is None:
        return ""  # unset the field
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return {math.inf: ".inf", -math.inf: "-.inf"}.get(value, ".nan")
    return json.dumps(value)


def set_entries(overrides):
    """{"controller.proposed.k": 50, "scene.q0": [0, 0, 0]} → ["controller.proposed.k=50", …];
    a list of "PATH=VALUE" strings passes through."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        return [f"{path}={_value_text(value)}" for path, value in overrides.items()]
    return [str(entry) for entry in overrides]


def fill_request(request, scenario=None, preset=None, controller=None):
    """Puts the scenario (a dict, or a YAML file's path), the preset and the controller into
    `request` in the CLI's order (file, --preset, --controller): the scenario's fields as `set`
    entries, the rest as plain fields when nothing in the scenario competes with them (so that
    `set[i]` in an error counts the caller's own overrides)."""
    tree = load_scenario(scenario) if isinstance(scenario, str) else dict(scenario or {})
    entries = [f"{key}={_value_text(value)}" for key, value in tree.items()]
    if preset is not None:
        if "preset" in tree:
            entries.append(f"preset={_value_text(preset)}")
        else:
            request.preset = preset
    if controller is not None:
        current = tree.get("controller")
        if isinstance(current, dict) and controller in current:
            pass  # the scenario's overrides of it stand
        elif current is not None:
            entries.append(f"controller={_value_text({controller: {}})}")
        else:
            getattr(request.controller, controller).SetInParent()
    request.set.extend(entries)
    return tree
