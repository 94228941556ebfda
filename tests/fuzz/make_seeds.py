#!/usr/bin/env python3
"""Regenerates the fuzz targets' seed corpora and dictionaries (tests/fuzz/), from the presets'
resolved requests as the armbench CLI shows them. Not run by the build: its output is
committed. Needs the build's Python stubs and python3-yaml:

    PYTHONPATH=build/proto/python /usr/bin/python3 tests/fuzz/make_seeds.py build/client/armbench

Seeds: request/ holds each preset's resolved request in protobuf text format, with each
controller, as a SimulateRequest and as one CompareRequest (first line "compare"); and a few
small hand-made ones. scenario_file/ holds the same requests as scenario files, each with a
--set line in front (the first line; empty: none). urdf/ holds the bundled models and texts at
and over each intake bound of scenes/urdf_arm.h (nesting, attributes, entries), kinematic loops,
unreadable numbers, and XML the pre-scan must read as TinyXML does.
"""
import hashlib
import json
import os
import subprocess
import sys

import yaml
from google.protobuf import json_format, text_format
from armbench.v1 import armbench_pb2 as pb

HERE = os.path.dirname(os.path.abspath(__file__))
armbench = sys.argv[1]
CONTROLLERS = [f.name for f in pb.Controller.DESCRIPTOR.oneofs_by_name["params"].fields]


def cli(*args):
    return subprocess.run([armbench, *args], check=True, capture_output=True, text=True).stdout


def strings_as_strings(value, descriptor):
    """YAML reads an expression such as `rho: 1` as a number: make string fields strings."""
    if isinstance(value, dict) and descriptor is not None:
        for key, item in value.items():
            field = descriptor.fields_by_name.get(key)
            if field is None:
                continue
            if field.type == field.TYPE_STRING:
                value[key] = [str(v) for v in item] if isinstance(item, list) else str(item)
            elif field.message_type is not None:
                for element in item if isinstance(item, list) else [item]:
                    strings_as_strings(element, field.message_type)
    return value


def write(corpus, name, text):
    d = os.path.join(HERE, "corpus", corpus)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "w") as f:
        f.write(text)


presets = [line.split()[0] for line in cli("list", "presets").splitlines()[1:] if line.strip()]
for preset in presets:
    for controller in CONTROLLERS:
        shown = cli("show-preset", preset, "--controller", controller)
        request = json_format.ParseDict(
            strings_as_strings(yaml.safe_load(shown), pb.SimulateRequest.DESCRIPTOR),
            pb.SimulateRequest())
        write("request", f"{preset}-{controller}.txtpb", text_format.MessageToString(request))
        write("scenario_file", f"{preset}-{controller}.yaml", "\n" + shown)
    compare = pb.CompareRequest(preset=preset)
    for controller in CONTROLLERS:
        getattr(compare.runs.add(label=controller).controller, controller).SetInParent()
    compare.options.duration = 1.0
    write("request", f"{preset}-compare.txtpb", "compare\n" + text_format.MessageToString(compare))

# Small ones: each field alone is a short path for the mutator to start from.
small = {
    "preset-only.txtpb": 'preset: "paper-arm3"\n',
    "mimo-short.txtpb": 'preset: "paper-mimo2"\noptions { duration: 0.01 }\ncontroller { proposed {} }\n',
    "fault-expression.txtpb": 'preset: "paper-arm3"\noptions { duration: 0.01 }\n'
                              'faults { actuators { segments { t_start: 0 rho: "0.5+0.1*sin(t)" epsilon: "0.2*q1" } } }\n',
    "empty.txtpb": "",
    # The request's own `set` entries (config/overrides.h), applied and bounded by the server.
    "set-entries.txtpb": 'preset: "paper-arm3"\noptions { duration: 0.01 }\ncontroller { proposed {} }\n'
                         'set: "controller.proposed.k=50"\nset: "faults.polarity=negative"\n'
                         'set: "faults.actuators[0].segments[1].t_start=0.005"\n',
    "compare-set-entries.txtpb": 'compare\npreset: "paper-mimo2"\nruns { controller { proposed {} } }\n'
                                 'runs { controller { pd {} } }\nset: "options.duration=0.01"\n'
                                 'set: "controller.pd.kp=100"\n',
}
for name, text in small.items():
    write("request", name, text)
sets = ["controller.proposed.k=50", "scene.q0=[0.1,0.2,0.3]", "faults.actuators.1.segments.0.rho=0.5",
        "options.duration=", "faults.polarity=negative", "faults.actuators[0].segments[1].t_start=2"]
base = cli("show-preset", "paper-arm3")
for i, flag in enumerate(sets):
    write("scenario_file", f"set-{i}.yaml", flag + "\n" + base)
write("scenario_file", "minimal.yaml", "\npreset: paper-arm3\noptions: {duration: 0.5}\n")
# A file's own `set:` list (the request's field), beside a --set flag.
write("scenario_file", "set-list.yaml", "options.duration=0.2\npreset: paper-arm3\n"
      "set:\n  - controller.proposed.k=50\n  - faults.polarity=negative\n")

# Dictionaries: every field name (text format "name:" / "name {", YAML "name:"), enum value.
names, values = set(), set()
def walk(descriptor, seen):
    if descriptor.full_name in seen:
        return
    seen.add(descriptor.full_name)
    for field in descriptor.fields:
        names.add(field.name)
        if field.enum_type:
            values.update(v.name for v in field.enum_type.values)
        if field.message_type:
            walk(field.message_type, seen)
for message in (pb.SimulateRequest, pb.CompareRequest):
    walk(message.DESCRIPTOR, set())
with open(os.path.join(HERE, "request.dict"), "w") as f:
    f.write("# Field names and enum values of v1.SimulateRequest/CompareRequest (make_seeds.py)\n")
    for n in sorted(names):
        f.write(f'"{n}: "\n"{n} {{ "\n')
    for v in sorted(values):
        f.write(f'"{v}"\n')
    for token in ["compare\\x0a", "nan", "inf", "-inf", "1e308", "5e-324", "-2147483648",
                  "9223372036854775807", "\\x00"]:
        f.write(f'"{token}"\n')
with open(os.path.join(HERE, "scenario_file.dict"), "w") as f:
    f.write("# Field names, enum suffixes and YAML tokens for scenario files (make_seeds.py)\n")
    for n in sorted(names):
        f.write(f'"{n}: "\n"{n}."\n')
    for v in sorted(values):
        f.write(f'"{v}"\n"{v.split("_", 1)[-1].lower()}"\n')
    for token in ["=", "[", "]", "{", "}", ": ", "- ", "&a ", "*a", "<<: ", "!!str ", "---",
                  "...", ".nan", ".inf", "~", "null", "0x10", "1e999", "-2147483648",
                  "18446744073709551616", "\\x0a  "]:
        f.write(f'"{token}"\n')
# URDF seeds: the bundled models, and small texts at the edges of the intake.
ROOT = os.path.dirname(os.path.dirname(HERE))
for model in ("panda", "ur5"):
    with open(os.path.join(ROOT, "models", f"{model}.urdf")) as f:
        write("urdf", f"{model}.urdf", f.read())
INERTIAL = ('<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{m}"/><inertia ixx="0.1" '
            'ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>')


def joint(name, parent, child, kind="revolute", extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/>{extra}'
            '</joint>\n')


def arm(body):
    return f'<?xml version="1.0"?>\n<robot name="seed">\n<link name="base"/>\n{body}</robot>\n'


def link(name, mass="1"):
    return f'<link name="{name}">{INERTIAL.format(m=mass)}</link>\n'


urdf = {
    "two-links.urdf": arm(joint("j1", "base", "a") + link("a") + joint("j2", "a", "b", "continuous",
                          '<dynamics damping="0.1" friction="0.2"/>') + link("b")),
    "nested-64.urdf": '<robot name="r">' + "<a>" * 63 + "</a>" * 63 + "</robot>",
    "nested-65.urdf": '<robot name="r">' + "<a>\n" * 64 + "</a>" * 64 + "</robot>",
    "attributes-32.urdf": '<robot name="r"><link' + "".join(f' a{i}="{i}"' for i in range(31))
                          + ' name="l"/></robot>',
    "attributes-33.urdf": '<robot name="r"><link' + "".join(f' a{i}="{i}"' for i in range(33))
                          + "/></robot>",
    "entries-9.urdf": arm(joint("j", "base", "a") + '<link name="a"><inertial><origin xyz="'
                          + " ".join(["0"] * 9) + '"/></inertial></link>\n'),
    "repeated-attribute.urdf": '<robot name="r" name="s"><link name="a"/></robot>',
    "loop.urdf": arm(joint("ab", "base", "b") + link("b") + joint("bc", "b", "c") + link("c")
                     + joint("cb", "c", "b")),
    "rootless-loop.urdf": '<robot name="r">' + link("b") + link("c") + joint("bc", "b", "c", "fixed")
                          + joint("cb", "c", "b", "fixed") + "</robot>",
    "self-loop.urdf": arm(joint("j", "base", "a") + link("a") + joint("aa", "a", "a", "fixed")),
    "loop-by-reference.urdf": arm(joint("ab", "base", "b") + link("b") + joint("bc", "b", "c")
                                  + link("c") + joint("cb", "c", "&#98;")),
    "mass-abc.urdf": arm(joint("j", "base", "a") + link("a", "abc")),
    "mass-nan.urdf": arm(joint("j", "base", "a") + link("a", "nan")),
    "mass-inf.urdf": arm(joint("j", "base", "a") + link("a", "inf")),
    "limit-nan.urdf": arm(joint("j", "base", "a").replace('effort="10"', 'effort="nan"') + link("a")),
    "tricky.urdf": ('<?xml version="1.0" encoding="UTF-8"?>\n<?xml-stylesheet href="a.xsl"?>\n'
                    '<!DOCTYPE robot>\n<!-- <a><a><a> -->\n<robot name="r&gt;&#60;" note="<a>">\n'
                    '<![CDATA[<a><a>]]><?pi <a>?>\n<link name="base"/>'
                    + joint("j", "base", "a") + link("a") + "text &amp; &#x3e;&#x<b>x41;\n</robot>\n"),
    "utf8-quote.urdf": '<?xml version="1.0"?>\n<robot name="r"><link a="\u00c3"/>' + "<b>" * 70
                       + "</b>" * 70 + '"/></robot>',
    "latin1-quote.urdf": '<?xml version="1.0" encoding="ISO-8859-1"?>\n<robot name="r"><link a="'
                         + "\u00c3" + '"/>' + "<b>" * 70 + "</b>" * 70 + '"/></robot>',
    "unclosed-comment.urdf": '<robot name="r"><!-- <a>',
    "unclosed-value.urdf": '<robot name="r"><link name="a',
}
for name, text in urdf.items():
    # Latin-1 where its declaration says so: one byte C3 before the quote, not the two of UTF-8.
    data = text.encode("latin-1" if name.startswith("latin1") else "utf-8")
    if name == "utf8-quote.urdf":
        data = data.replace("\u00c3".encode("utf-8"), b"\xc3")
    d = os.path.join(HERE, "corpus", "urdf")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)
with open(os.path.join(HERE, "urdf.dict"), "w") as f:
    f.write("# URDF elements and attributes urdfdom reads, and XML constructs the pre-scan follows "
            "(make_seeds.py)\n")
    for token in ["<robot ", "</robot>", "<link ", "</link>", "<joint ", "</joint>", "<inertial>",
                  "</inertial>", "<mass ", "<inertia ", "<origin ", "<axis ", "<limit ", "<dynamics ",
                  "<parent ", "<child ", "<visual>", "<collision>", "<geometry>", "<box ",
                  "<mimic ", "<material ", "name=\\\"", "link=\\\"", "type=\\\"revolute\\\"",
                  "type=\\\"fixed\\\"", "type=\\\"continuous\\\"", "type=\\\"prismatic\\\"",
                  "value=\\\"", "xyz=\\\"", "rpy=\\\"", "ixx=\\\"", "izz=\\\"", "effort=\\\"",
                  "lower=\\\"", "upper=\\\"", "damping=\\\"", "/>", "</", "<!--", "-->",
                  "<![CDATA[", "]]>", "<?xml ", "?>", "<?pi ", "<!DOCTYPE ", "encoding=\\\"UTF-8\\\"",
                  "encoding=\\\"latin1\\\"", "&#x", "&#", "&amp;", "&lt;", "&quot;", ";",
                  "\\xc3", "\\xe2\\x82", "\\xef\\xbb\\xbf", "\\x00", "nan", "inf", "-inf", "1e999",
                  "abc", " 0 0 0", "<a>", "</a>"]:
        f.write(f'"{token}"\n')
print(f"{len(presets)} presets, {len(CONTROLLERS)} controllers, {len(urdf) + 2} URDF seeds")
