"""docs/scenarios.md's field reference is the proto's: every field a scenario (a SimulateRequest,
in YAML) may hold, by its path, with its type and the comment the proto gives it. Rendered from
the descriptor set protoc writes with source info (proto/CMakeLists.txt) and compared with the
page's text between its markers; ARMBENCH_UPDATE_DOCS=1 rewrites it.

    scenario_fields_doc.py DESCRIPTOR_SET DOCS_PAGE
"""
import os
import sys

from google.protobuf import descriptor_pb2

BEGIN = ("<!-- fields: generated from proto/armbench/v1/armbench.proto; ARMBENCH_UPDATE_DOCS=1 and "
         "tests/config/scenario_fields_doc.py rewrite it -->\n")
END = "<!-- end of fields -->\n"
ROOT = ".armbench.v1.SimulateRequest"
TYPES = {
    descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE: "number",
    descriptor_pb2.FieldDescriptorProto.TYPE_FLOAT: "number",
    descriptor_pb2.FieldDescriptorProto.TYPE_INT64: "integer",
    descriptor_pb2.FieldDescriptorProto.TYPE_UINT64: "integer",
    descriptor_pb2.FieldDescriptorProto.TYPE_INT32: "integer",
    descriptor_pb2.FieldDescriptorProto.TYPE_UINT32: "integer",
    descriptor_pb2.FieldDescriptorProto.TYPE_BOOL: "bool",
    descriptor_pb2.FieldDescriptorProto.TYPE_STRING: "text",
    descriptor_pb2.FieldDescriptorProto.TYPE_BYTES: "bytes",
}


def load(path):
    files = descriptor_pb2.FileDescriptorSet()
    with open(path, "rb") as f:
        files.ParseFromString(f.read())
    messages, enums, comments = {}, {}, {}
    for file in files.file:
        # A comment's location path: [4, message index, 2, field index] (nested: 3, index …).
        for location in file.source_code_info.location:
            comments[(file.name, tuple(location.path))] = location.leading_comments.strip()

        def walk(prefix, path, message):
            name = f"{prefix}.{message.name}"
            messages[name] = (file.name, path, message)
            for i, nested in enumerate(message.nested_type):
                walk(name, path + (3, i), nested)
            for enum in message.enum_type:
                enums[f"{name}.{enum.name}"] = enum

        for i, message in enumerate(file.message_type):
            walk(f".{file.package}", (4, i), message)
        for enum in file.enum_type:
            enums[f".{file.package}.{enum.name}"] = enum
    return messages, enums, comments


def rows(messages, enums, comments):
    out = []

    def visit(type_name, prefix, seen):
        file, path, message = messages[type_name]
        if message.options.map_entry:
            return
        for i, field in enumerate(message.field):
            if prefix == "" and field.name in ("set", "context", "summary_only"):
                continue  # the request's own, not the scenario's
            where = f"{prefix}{field.name}"
            repeated = field.label == descriptor_pb2.FieldDescriptorProto.LABEL_REPEATED
            comment = " ".join(comments.get((file, path + (2, i)), "").split())
            if field.type == descriptor_pb2.FieldDescriptorProto.TYPE_MESSAGE:
                target = messages[field.type_name][2]
                if target.options.map_entry:
                    kind = "mapping"
                elif field.type_name in (".armbench.v1.Vector3", ".armbench.v1.Quaternion"):
                    kind = field.type_name.rsplit(".", 1)[1]
                else:
                    kind = "list of mappings" if repeated else "mapping"
            elif field.type == descriptor_pb2.FieldDescriptorProto.TYPE_ENUM:
                values = [v.name for v in enums[field.type_name].value]
                kind = "one of " + ", ".join(f"`{v}`" for v in values)
            else:
                kind = TYPES[field.type] + (" list" if repeated else "")
            if field.HasField("oneof_index") and not field.proto3_optional:
                kind += f" (one of `{message.oneof_decl[field.oneof_index].name}`)"
            out.append((where + ("[i]" if repeated and "list of" in kind else ""), kind, comment))
            if (field.type == descriptor_pb2.FieldDescriptorProto.TYPE_MESSAGE
                    and field.type_name not in seen
                    and field.type_name not in (".armbench.v1.Vector3", ".armbench.v1.Quaternion")
                    and not messages[field.type_name][2].options.map_entry):
                child = where + ("[i]." if repeated else ".")
                visit(field.type_name, child, seen | {field.type_name})

    visit(ROOT, "", {ROOT})
    return out


def markdown(table):
    def cell(text):
        return text.replace("|", "\\|")
    lines = ["| field | value | what it is |", "|---|---|---|"]
    lines += [f"| `{path}` | {cell(kind)} | {cell(doc)} |" for path, kind, doc in table]
    return "\n".join(lines) + "\n"


def main():
    descriptor_set, page = sys.argv[1], sys.argv[2]
    want = markdown(rows(*load(descriptor_set)))
    with open(page, encoding="utf-8") as f:
        doc = f.read()
    begin, end = doc.find(BEGIN), doc.find(END)
    assert begin >= 0 and end > begin, f"{page} lacks the markers {BEGIN.strip()} … {END.strip()}"
    start = begin + len(BEGIN)
    if os.environ.get("ARMBENCH_UPDATE_DOCS") == "1":
        with open(page, "w", encoding="utf-8") as f:
            f.write(doc[:start] + want + doc[end:])
        print(f"rewrote {page}'s field reference ({want.count(chr(10)) - 2} fields)")
        return
    if doc[start:end] != want:
        sys.exit(f"{page}'s field reference differs from the proto; regenerate it with "
                 "ARMBENCH_UPDATE_DOCS=1 and this test")
    print(f"{page}: {want.count(chr(10)) - 2} fields, as the proto declares them")


if __name__ == "__main__":
    main()
