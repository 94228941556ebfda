"""Requests as the CLI builds them: a scenario (YAML file or dict), a preset, a controller and
overrides, all turned into `set` entries ("PATH=VALUE") that the server applies in order;
controller names and the CLI's variant syntax (`proposed:k=50`) checked against the proto's
Controller oneof, the one list of laws."""
import json
import math

import yaml
from google.protobuf import json_format

from armbench.v1 import armbench_pb2 as pb


class ArmbenchError(RuntimeError):
    """A failed call: `code` is the gRPC status code ("INVALID_ARGUMENT"), `details` the
    server's message, which names the field (`set[1]: options.durration: no such field …`), or
    the client's for what it refuses before sending (an unknown controller, with the known
    ones). DATA_LOSS: the client rejected the stream, `details` says what "the server sent …"
    (see armbench.stream_check; also a stream silent for the client's idle_timeout). What
    arrived before a run's call failed is kept: `run` is the run (simulate, run_controller) and
    `runs` {label: Run} (compare) of every run whose header came, each with the summary the
    server sent, or, when none came, the client's: reason "cancelled", `stream` "cut off" or
    "rejected" and `stream_error` why. None when no header came."""

    def __init__(self, code, details):
        super().__init__(f"{code}: {details}")
        self.code = code
        self.details = details
        self.run = None
        self.runs = None


def controller_names():
    """The laws a request may name: the fields of the proto's Controller oneof, in order."""
    return [f.name for f in pb.Controller.DESCRIPTOR.oneofs_by_name["params"].fields]


def check_controller(name):
    """`name` when it is a law; else ArmbenchError INVALID_ARGUMENT listing the known ones (the
    CLI's wording)."""
    names = controller_names()
    if name not in names:
        raise ArmbenchError("INVALID_ARGUMENT",
                            f"unknown controller '{name}' (known: {', '.join(names)})")
    return name


def _nested(path, value):
    """{"a": {"b": value}} of the dotted path "a.b"."""
    tree = value
    for key in reversed(path.split(".")):
        tree = {key: tree}
    return tree


def _merge(into, tree):
    for key, value in tree.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value


def _enum_suffixes(descriptor, tree):
    """`tree` (a dict for a message of `descriptor`) with enum values given by their suffix, as
    the CLI writes them ("exp_sq_cos" for NUSSBAUM_KIND_EXP_SQ_COS), spelled in full."""
    for key, value in tree.items():
        field = descriptor.fields_by_name.get(key) or descriptor.fields_by_camelcase_name.get(key)
        if field is None:
            continue  # ParseDict names it
        if field.message_type is not None and isinstance(value, dict):
            _enum_suffixes(field.message_type, value)
        elif field.enum_type is not None and isinstance(value, str):
            for name in field.enum_type.values_by_name:
                if name.lower().endswith("_" + value.lower()) or name.lower() == value.lower():
                    tree[key] = name
                    break
    return tree


def parse_variants(entries):
    """The CLI's `--controllers` entries: NAME or NAME:PARAM=VALUE[:PARAM=VALUE…] (VALUE YAML,
    spaces around the parts ignored), each labelled by the entry without spaces, a repeated one
    "proposed#2". Returns [(label, pb.Controller)]; an unknown law or parameter raises
    ArmbenchError INVALID_ARGUMENT naming the entry."""
    if isinstance(entries, str):
        entries = [entries]
    parsed, seen = [], {}
    for raw in entries:
        parts = [p.strip() for p in str(raw).strip().split(":")]
        name = parts[0]
        if not name:
            raise ArmbenchError("INVALID_ARGUMENT", f"controllers: empty entry '{raw}' (expected "
                                                    "NAME or NAME:PARAM=VALUE[:...])")
        check_controller(name)
        label, params = name, {}
        for param in parts[1:]:
            path, eq, text = param.partition("=")
            if not eq or not path.strip():
                raise ArmbenchError("INVALID_ARGUMENT", f"controllers '{raw}': expected "
                                                        f"{name}:PARAM=VALUE, got '{param}'")
            _merge(params, _nested(path.strip(), yaml.safe_load(text) if text.strip() else None))
            label += ":" + param
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            label = f"{label}#{seen[label]}"
        controller = pb.Controller()
        try:
            json_format.ParseDict(_enum_suffixes(pb.Controller.DESCRIPTOR, {name: params}),
                                  controller)
        except json_format.ParseError as error:
            raise ArmbenchError("INVALID_ARGUMENT",
                                f"controllers '{label}': {error}") from None
        parsed.append((label, controller))
    return parsed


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
        check_controller(controller)
        current = tree.get("controller")
        if isinstance(current, dict) and controller in current:
            pass  # the scenario's overrides of it stand
        elif current is not None:
            entries.append(f"controller={_value_text({controller: {}})}")
        else:
            getattr(request.controller, check_controller(controller)).SetInParent()
    request.set.extend(entries)
    return tree
