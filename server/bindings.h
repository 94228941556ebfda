#pragma once
// Declarative proto ↔ struct translation (internal to server/).
//
// A Binding ties one field of a plain library struct S (controllers::ProposedParams,
// scenes::RunOptions, …) to the proto field of the same name and path: the proto mirrors the
// library's field names, so "nussbaum.a" is both ProposedParams::nussbaum.a and the proto's
// `nussbaum.a`, and error paths read the same on both sides. Where the proto's name differs (its
// repeated fields are plural: FaultScenarioSpec::disturbance is `disturbances`), the binding
// names the proto field (ARMBENCH_BIND_AS) and the library's own messages use the proto path. A
// table of bindings then drives all three directions — apply a request's present fields onto S,
// export S into a message with every field set, and describe S's fields (ListControllers) — so
// no field is translated by hand twice.

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "armbench/v1/armbench.pb.h"
#include "google/protobuf/message.h"
#include "google/protobuf/reflection.h"

namespace armbench::server::internal {

namespace pb = google::protobuf;

/// The longest expression a request may give [bytes]; longer: RESOURCE_EXHAUSTED naming the
/// field, like the server's other size limits (the proto's expression fields document it).
inline constexpr std::size_t kMaxExpressionBytes = 4096;

/// OK, or RESOURCE_EXHAUSTED ": must be <= 4096 bytes (server limit), got N" (to be prefixed
/// with the field's path).
inline absl::Status CheckExpressionSize(const std::string& text) {
  if (text.size() <= kMaxExpressionBytes) return absl::OkStatus();
  return absl::ResourceExhaustedError(absl::StrCat(": must be <= ", kMaxExpressionBytes,
                                                   " bytes (server limit), got ", text.size()));
}

/// One field of S bound to the proto field at `path` (dotted, relative to the bound message).
template <class S>
struct Binding {
  std::string path;
  v1::ParamType type{v1::PARAM_TYPE_UNSPECIFIED};  ///< as reported by ListControllers
  std::string bounds;                              ///< "> 0", ">= 0", "finite", …
  std::string unit;                                ///< "1/s"; empty when dimensionless
  std::string doc;                                 ///< one line
  std::vector<std::string> choices;                ///< enums: the allowed names
  /// Present proto field (`f` of `m`) → S. Errors carry a path relative to the field.
  std::function<absl::Status(const pb::Message& m, const pb::FieldDescriptor* f, S& s)> read;
  /// S → proto field `f` of `m` (every value that has a proto form).
  std::function<void(const S& s, pb::Message* m, const pb::FieldDescriptor* f)> write;
  /// S's value as text ("100", "exp_sq_cos", "true").
  std::function<std::string(const S& s)> text;
};

template <class S>
using Bindings = std::vector<Binding<S>>;

/// The leaf field of `path` in `root` and the message holding it, when the leaf and every
/// message on the way are present (repeated: non-empty); else {nullptr, nullptr}.
std::pair<const pb::Message*, const pb::FieldDescriptor*> FindPresent(const pb::Message& root,
                                                                      std::string_view path);
/// The leaf of `path`, creating the messages on the way; {nullptr, nullptr} if a name on the
/// path is not a field (a binding table out of step with the proto).
std::pair<pb::Message*, const pb::FieldDescriptor*> FindMutable(pb::Message* root,
                                                                std::string_view path);

/// The enum value named after a library name ("exp_sq_cos" → NUSSBAUM_KIND_EXP_SQ_COS), null if
/// none; and the reverse. Proto enum values are the library names, upper case, with the enum's
/// prefix (the part of its *_UNSPECIFIED value before UNSPECIFIED).
const pb::EnumValueDescriptor* EnumValueForName(const pb::EnumDescriptor* e,
                                                std::string_view name);
std::string NameForEnumValue(const pb::EnumValueDescriptor* v);
/// Every library name of `e` but the unspecified one.
std::vector<std::string> EnumChoices(const pb::EnumDescriptor* e);

/// `prefix` + the status' message: "controller.proposed." + "k: must be > 0, got -1".
absl::Status Prefixed(const absl::Status& status, absl::string_view prefix);

/// Applies every present field of `msg` onto `s`; errors are prefixed with `prefix` and the path.
template <class S>
absl::Status Apply(const Bindings<S>& bindings, const pb::Message& msg, absl::string_view prefix,
                   S& s) {
  for (const Binding<S>& b : bindings) {
    const auto [leaf, field] = FindPresent(msg, b.path);
    if (leaf == nullptr) continue;
    if (absl::Status st = b.read(*leaf, field, s); !st.ok()) {
      return Prefixed(st, absl::StrCat(prefix, b.path));
    }
  }
  return absl::OkStatus();
}

/// Writes every bound field of `s` into `msg`.
template <class S>
void Export(const Bindings<S>& bindings, const S& s, pb::Message* msg) {
  for (const Binding<S>& b : bindings) {
    const auto [leaf, field] = FindMutable(msg, b.path);
    if (leaf != nullptr) b.write(s, leaf, field);
  }
}

// ---- Binding constructors. `get` is a stateless accessor `[](auto& s) -> auto& {…}` that works
// on both S& and const S&; the BIND macro below writes it and the path from one member name.

/// A double; non-finite values (t_end = forever) have no proto form and stay unset.
template <class S, class Get>
Binding<S> Number(std::string path, Get get, std::string bounds, std::string unit,
                  std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_DOUBLE, std::move(bounds), std::move(unit),
          std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            get(s) = m.GetReflection()->GetDouble(m, f);
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            if (std::isfinite(get(s))) m->GetReflection()->SetDouble(m, f, get(s));
          },
          [get](const S& s) { return absl::StrCat(get(s)); }};
}

/// An int32.
template <class S, class Get>
Binding<S> Integer(std::string path, Get get, std::string bounds, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_UNSPECIFIED, std::move(bounds), "", std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            get(s) = m.GetReflection()->GetInt32(m, f);
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            m->GetReflection()->SetInt32(m, f, get(s));
          },
          [get](const S& s) { return absl::StrCat(get(s)); }};
}

/// A bool.
template <class S, class Get>
Binding<S> Flag(std::string path, Get get, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_BOOL, "true or false", "", std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            get(s) = m.GetReflection()->GetBool(m, f);
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            m->GetReflection()->SetBool(m, f, get(s));
          },
          [get](const S& s) { return std::string(get(s) ? "true" : "false"); }};
}

/// A library enum with Name()/Parse() functions, bound to the proto enum of the same names.
template <class S, class Get, class NameFn, class ParseFn>
Binding<S> Choice(std::string path, Get get, const pb::EnumDescriptor* e, NameFn name,
                  ParseFn parse, std::string doc) {
  std::vector<std::string> choices = EnumChoices(e);
  std::string bounds = absl::StrJoin(choices, ", ");
  return {std::move(path), v1::PARAM_TYPE_ENUM, std::move(bounds), "", std::move(doc),
          std::move(choices),
          [parse, get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) -> absl::Status {
            const pb::EnumValueDescriptor* v = m.GetReflection()->GetEnum(m, f);
            auto kind = parse(NameForEnumValue(v));
            if (!kind.ok()) {
              return absl::InvalidArgumentError(
                  absl::StrCat(": unknown value ", v->number(), " (", v->name(), ")"));
            }
            get(s) = *kind;
            return absl::OkStatus();
          },
          [e, name, get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            if (const auto* v = EnumValueForName(e, name(get(s)))) {
              m->GetReflection()->SetEnum(m, f, v);
            }
          },
          [name, get](const S& s) { return std::string(name(get(s))); }};
}

/// A string (an expression); the proto's empty string means unset.
template <class S, class Get>
Binding<S> Text(std::string path, Get get, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_UNSPECIFIED, "", "", std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            std::string text = m.GetReflection()->GetString(m, f);
            if (absl::Status st = CheckExpressionSize(text); !st.ok()) return st;
            get(s) = std::move(text);
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            m->GetReflection()->SetString(m, f, get(s));
          },
          [get](const S& s) { return get(s); }};
}

/// A list of expressions (std::vector<std::string>); a non-empty proto list replaces it.
template <class S, class Get>
Binding<S> Expressions(std::string path, Get get, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_EXPRESSION_LIST, "one per joint", "", std::move(doc),
          {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            const auto list = m.GetReflection()->GetRepeatedFieldRef<std::string>(m, f);
            for (int i = 0; i < list.size(); ++i) {
              if (absl::Status st = CheckExpressionSize(list.Get(i)); !st.ok()) {
                return Prefixed(st, absl::StrCat("[", i, "]"));
              }
            }
            get(s).assign(list.begin(), list.end());
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            for (const std::string& x : get(s)) m->GetReflection()->AddString(m, f, x);
          },
          [get](const S& s) { return absl::StrJoin(get(s), ", "); }};
}

/// A list of doubles: std::vector<double> or Eigen::VectorXd; a non-empty proto list replaces it.
template <class S, class Get>
Binding<S> Doubles(std::string path, Get get, std::string unit, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_UNSPECIFIED, "", std::move(unit), std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            const auto list = m.GetReflection()->GetRepeatedFieldRef<double>(m, f);
            auto& out = get(s);
            out.resize(list.size());
            for (int i = 0; i < list.size(); ++i) out[i] = list.Get(i);
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            const auto& v = get(s);
            for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(v.size()); ++i) {
              m->GetReflection()->AddDouble(m, f, v[i]);
            }
          },
          [get](const S& s) {
            const auto& v = get(s);
            return absl::StrJoin(v.data(), v.data() + v.size(), ", ");
          }};
}

/// A fixed-size Eigen vector (Vector3d, Vector4d) bound to a message of as many double fields
/// (Vector3 x, y, z; Quaternion x, y, z, w), in field order. A present message replaces it.
template <class S, class Get>
Binding<S> Fixed(std::string path, Get get, std::string unit, std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_UNSPECIFIED, "", std::move(unit), std::move(doc), {},
          [get](const pb::Message& m, const pb::FieldDescriptor* f, S& s) {
            const pb::Message& v = m.GetReflection()->GetMessage(m, f);
            auto& out = get(s);
            for (int i = 0; i < v.GetDescriptor()->field_count(); ++i) {
              out[i] = v.GetReflection()->GetDouble(v, v.GetDescriptor()->field(i));
            }
            return absl::OkStatus();
          },
          [get](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            pb::Message* v = m->GetReflection()->MutableMessage(m, f);
            for (int i = 0; i < v->GetDescriptor()->field_count(); ++i) {
              v->GetReflection()->SetDouble(v, v->GetDescriptor()->field(i), get(s)[i]);
            }
          },
          [get](const S& s) {
            const auto& v = get(s);
            return absl::StrJoin(v.data(), v.data() + v.size(), ", ");
          }};
}

/// A list of structs E (std::vector<E>) bound to a repeated message whose fields `element`
/// binds; a non-empty proto list replaces it, each element starting from E's defaults.
template <class S, class Get, class E>
Binding<S> Messages(std::string path, Get get, std::shared_ptr<const Bindings<E>> element,
                    std::string doc) {
  return {std::move(path), v1::PARAM_TYPE_UNSPECIFIED, "", "", std::move(doc), {},
          [get, element](const pb::Message& m, const pb::FieldDescriptor* f,
                         S& s) -> absl::Status {
            const pb::Reflection* r = m.GetReflection();
            std::vector<E> out(static_cast<std::size_t>(r->FieldSize(m, f)));
            for (int i = 0; i < r->FieldSize(m, f); ++i) {
              absl::Status st = Apply(*element, r->GetRepeatedMessage(m, f, i),
                                      absl::StrCat("[", i, "]."), out[static_cast<std::size_t>(i)]);
              if (!st.ok()) return st;
            }
            get(s) = std::move(out);
            return absl::OkStatus();
          },
          [get, element](const S& s, pb::Message* m, const pb::FieldDescriptor* f) {
            for (const E& x : get(s)) Export(*element, x, m->GetReflection()->AddMessage(m, f));
          },
          [get](const S& s) { return absl::StrCat(get(s).size(), " entries"); }};
}

/// The bindings of a nested struct (S::nussbaum of type Sub), their paths under `path`.
template <class S, class Get, class Sub>
Bindings<S> Nested(const std::string& path, Get get, const Bindings<Sub>& inner) {
  Bindings<S> out;
  for (const Binding<Sub>& b : inner) {
    out.push_back({absl::StrCat(path, ".", b.path), b.type, b.bounds, b.unit, b.doc, b.choices,
                   [get, read = b.read](const pb::Message& m, const pb::FieldDescriptor* f,
                                        S& s) { return read(m, f, get(s)); },
                   [get, write = b.write](const S& s, pb::Message* m,
                                          const pb::FieldDescriptor* f) { write(get(s), m, f); },
                   [get, text = b.text](const S& s) { return text(get(s)); }});
  }
  return out;
}

/// Appends `more` to `into`.
template <class S>
Bindings<S>& Append(Bindings<S>& into, Bindings<S> more) {
  for (Binding<S>& b : more) into.push_back(std::move(b));
  return into;
}

}  // namespace armbench::server::internal

/// "member", [](auto& s) -> auto& { return s.member; } — a binding's path and accessor from one
/// member name (dotted for nested members), so the two cannot drift apart.
#define ARMBENCH_BIND(member) #member, [](auto& s) -> auto& { return s.member; }

/// "path", [](auto& s) -> auto& { return s.member; } — a binding to the proto field `path` of a
/// library member with another name (the proto's plural names of repeated fields).
#define ARMBENCH_BIND_AS(path, member) path, [](auto& s) -> auto& { return s.member; }
