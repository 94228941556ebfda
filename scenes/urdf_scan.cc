#include "scenes/urdf_scan.h"

#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "base/check.h"
#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace urdf_scan_internal {
namespace {

// Each routine below is named after the TinyXML 2.6.2 function (tinyxmlparser.cpp) whose
// extent it follows, and returns where that function returns: the position after the construct,
// or kStop where TinyXML fails (it then parses nothing more) or where the scan refused (status_).
constexpr std::size_t kStop = std::string_view::npos;

// TinyXML's TIXML_ENCODING_*: in a UTF-8 document (a BOM, or a declaration naming UTF-8 or no
// encoding) a lead byte swallows the bytes of its character, quotes and '<' included, and the
// BOM-like sequences EF BB BF, EF BF BE, EF BF BF count as white space.
enum class Encoding { kUnknown, kUtf8, kLegacy };

// TiXmlBase::utf8ByteTable: the bytes a character starting with `b` takes.
int Utf8Length(unsigned char b) {
  if (b >= 0xc2 && b <= 0xdf) return 2;
  if (b >= 0xe0 && b <= 0xef) return 3;
  if (b >= 0xf0 && b <= 0xf4) return 4;
  return 1;
}

// TiXmlBase::IsWhiteSpace in the C locale.
bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r';
}
// TiXmlBase::IsAlpha / IsAlphaNum: ASCII letters (and digits), and every byte from 127 up.
bool IsAlpha(char c) {
  const auto b = static_cast<unsigned char>(c);
  return b >= 127 || (b >= 'a' && b <= 'z') || (b >= 'A' && b <= 'Z');
}
bool IsAlphaNum(char c) { return IsAlpha(c) || (c >= '0' && c <= '9'); }
bool IsNameChar(char c) { return IsAlphaNum(c) || c == '_' || c == '-' || c == '.' || c == ':'; }
bool IsHexDigit(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}
char AsciiLower(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }

// Where an element sits, as far as urdfdom's reading of joints goes.
enum class Context {
  kOther,
  kDocument,  // the document level
  kRobot,     // directly in the first <robot> of the document
  kJoint,     // directly in a <joint> of that <robot>
};

class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text), n_(text.size()) {}

  absl::StatusOr<UrdfScan> Run() {
    if (const std::size_t nul = text_.find('\0'); nul != std::string_view::npos) {
      return Refuse(nul, "a NUL byte (XML allows none; TinyXML would read on past it)");
    }
    // TinyXML reads a whole multi-byte character: one cut off by the end is read past it.
    for (std::size_t i = n_ >= 3 ? n_ - 3 : 0; i < n_; ++i) {
      if (i + static_cast<std::size_t>(Utf8Length(Byte(i))) > n_) {
        return Refuse(i, "the text ends inside a UTF-8 character");
      }
    }
    // TiXmlDocument::Parse.
    if (n_ >= 3 && Byte(0) == 0xef && Byte(1) == 0xbb && Byte(2) == 0xbf) {
      encoding_ = Encoding::kUtf8;
    }
    std::size_t p = SkipWhiteSpace(0);
    while (p < n_ && ok()) {
      if (text_[p] != '<') break;  // TinyXML ends the document here, without an error
      const bool declaration = CaseEqual(p, "<?xml");
      p = Node(p, 0, Context::kDocument);
      if (p == kStop) break;
      if (declaration && encoding_ == Encoding::kUnknown) {
        encoding_ = declared_utf8_ ? Encoding::kUtf8 : Encoding::kLegacy;
      }
      p = SkipWhiteSpace(p);
    }
    if (!ok()) return status_;
    return std::move(scan_);
  }

 private:
  unsigned char Byte(std::size_t p) const { return static_cast<unsigned char>(text_[p]); }
  // The byte at p, or TinyXML's terminating NUL.
  char At(std::size_t p) const { return p < n_ ? text_[p] : '\0'; }
  bool ok() const { return status_.ok(); }
  bool Equal(std::size_t p, std::string_view tag) const { return text_.substr(p).starts_with(tag); }
  bool CaseEqual(std::size_t p, std::string_view tag) const {
    if (n_ - p < tag.size()) return false;
    for (std::size_t i = 0; i < tag.size(); ++i) {
      if (AsciiLower(text_[p + i]) != tag[i]) return false;
    }
    return true;
  }

  // The 1-based line of position p (positions asked for only grow, but any is answered).
  int Line(std::size_t p) {
    if (p < line_pos_) line_pos_ = 0, line_ = 1;
    for (; line_pos_ < p && line_pos_ < n_; ++line_pos_) {
      if (text_[line_pos_] == '\n') ++line_;
    }
    return line_;
  }
  absl::Status Refuse(std::size_t p, std::string_view what) {
    status_ = absl::InvalidArgumentError(absl::StrCat("urdf: line ", Line(p), ": ", base::ToAbsl(what)));
    return status_;
  }
  std::size_t Stop(std::size_t p, std::string_view what) {
    Refuse(p, what);
    return kStop;
  }

  // TiXmlBase::SkipWhiteSpace.
  std::size_t SkipWhiteSpace(std::size_t p) const {
    while (p < n_) {
      if (encoding_ == Encoding::kUtf8 && Byte(p) == 0xef && p + 2 < n_ &&
          ((Byte(p + 1) == 0xbb && Byte(p + 2) == 0xbf) ||
           (Byte(p + 1) == 0xbf && (Byte(p + 2) == 0xbe || Byte(p + 2) == 0xbf)))) {
        p += 3;
      } else if (IsSpace(text_[p])) {
        ++p;
      } else {
        break;
      }
    }
    return p;
  }

  // TiXmlBase::ReadName: the end of the name at p, or kStop when none starts there.
  std::size_t ReadName(std::size_t p) const {
    if (p >= n_ || !(IsAlpha(text_[p]) || text_[p] == '_')) return kStop;
    while (p < n_ && IsNameChar(text_[p])) ++p;
    return p;
  }

  // TiXmlBase::GetEntity at an '&': a character reference runs to the first ';' after it and
  // must hold only digits between that ';' and its nearest '#' or 'x' (what lies before that is
  // swallowed, '<' and quotes included); anything else is one character.
  std::size_t GetEntity(std::size_t p) {
    if (At(p + 1) != '#' || p + 2 >= n_) return p + 1;
    const bool hex = text_[p + 2] == 'x';
    if (hex && p + 3 >= n_) return kStop;
    const std::size_t semicolon = text_.find(';', p + (hex ? 3 : 2));
    if (semicolon == std::string_view::npos) return kStop;
    for (std::size_t q = semicolon - 1; text_[q] != (hex ? 'x' : '#'); --q) {
      if (!(hex ? IsHexDigit(text_[q]) : (text_[q] >= '0' && text_[q] <= '9'))) return kStop;
    }
    ++references_;
    return semicolon + 1;
  }
  // TiXmlBase::GetChar.
  std::size_t GetChar(std::size_t p) {
    const int length = encoding_ == Encoding::kUtf8 ? Utf8Length(Byte(p)) : 1;
    if (length > 1) return p + static_cast<std::size_t>(length);  // in the text: checked by Run()
    return text_[p] == '&' ? GetEntity(p) : p + 1;
  }

  // TiXmlBase::ReadText of a quoted attribute value starting at p: after the closing quote.
  std::size_t ReadQuoted(std::size_t p, char quote) {
    const std::size_t open = p - 1;
    while (p < n_ && text_[p] != quote) {
      p = GetChar(p);
      if (p == kStop) return kStop;
    }
    if (p >= n_) return Stop(open, "an attribute value is not closed by its quote");
    return p + 1;
  }

  // TiXmlAttribute::Parse at p. The value is [*value_begin, *value_end) as written.
  std::size_t Attribute(std::size_t p, std::size_t* name_end, std::size_t* value_begin,
                        std::size_t* value_end) {
    p = SkipWhiteSpace(p);
    const std::size_t end = ReadName(p);
    if (end == kStop || end >= n_) return kStop;
    *name_end = end;
    p = SkipWhiteSpace(end);
    if (p >= n_ || text_[p] != '=') return kStop;
    p = SkipWhiteSpace(p + 1);
    if (p >= n_) return kStop;
    if (text_[p] == '\'' || text_[p] == '"') {
      *value_begin = p + 1;
      p = ReadQuoted(p + 1, text_[p]);
      if (p == kStop) return kStop;
      *value_end = p - 1;
      return p;
    }
    *value_begin = p;
    while (p < n_ && !IsSpace(text_[p]) && text_[p] != '/' && text_[p] != '>') {
      if (text_[p] == '\'' || text_[p] == '"') return kStop;
      ++p;
    }
    *value_end = p;
    return p;
  }

  // Counts an XML node (TinyXML allocates each): false once over the bound.
  bool CountNode(std::size_t p) {
    if (++nodes_ <= kMaxUrdfNodes) return true;
    Refuse(p, absl::StrCat("more than ", kMaxUrdfNodes,
                           " XML nodes (elements, text runs, comments, …)"));
    return false;
  }

  // TiXmlNode::Identify, then the node's Parse: the node at p (a '<') in an element `depth` deep
  // (0: the document).
  std::size_t Node(std::size_t p, int depth, Context context) {
    if (!CountNode(p)) return kStop;
    if (CaseEqual(p, "<?xml")) return Declaration(p);
    if (Equal(p, "<!--")) {  // TiXmlComment::Parse
      const std::size_t end = text_.find("-->", p + 4);
      if (end == std::string_view::npos) return Stop(p, "a comment is not closed by -->");
      return end + 3;
    }
    if (Equal(p, "<![CDATA[")) {  // TiXmlText::Parse (CDATA)
      const std::size_t end = text_.find("]]>", p + 9);
      if (end == std::string_view::npos) return Stop(p, "a CDATA section is not closed by ]]>");
      return end + 3;
    }
    if (!Equal(p, "<!") && (IsAlpha(At(p + 1)) || At(p + 1) == '_')) {
      return Element(p, depth + 1, context);
    }
    // TiXmlUnknown::Parse (<!DOCTYPE …>, <?pi …?>, </stray>, …): to the first '>'.
    const std::size_t end = text_.find('>', p + 1);
    return end == std::string_view::npos ? n_ : end + 1;
  }

  // TiXmlDeclaration::Parse of "<?xml" at p: only version, encoding and standalone are read as
  // attributes (their quoted values may hold '>'); anything else up to the first '>' is skipped.
  std::size_t Declaration(std::size_t p) {
    const std::size_t start = p;
    declared_utf8_ = true;  // no encoding attribute: UTF-8
    p += 5;
    while (p < n_) {
      if (text_[p] == '>') return p + 1;
      p = SkipWhiteSpace(p);
      if (p >= n_) break;
      const bool encoding = CaseEqual(p, "encoding");
      if (CaseEqual(p, "version") || encoding || CaseEqual(p, "standalone")) {
        std::size_t name_end = 0, value_begin = 0, value_end = 0;
        const std::size_t references = references_;
        p = Attribute(p, &name_end, &value_begin, &value_end);
        if (p == kStop) return kStop;
        if (encoding) {
          if (references_ != references) {
            return Stop(start, "the XML declaration's encoding holds a character reference");
          }
          // TinyXML reads "UTF-8", "UTF8" (as prefixes, any case) and "" as UTF-8.
          declared_utf8_ = value_begin == value_end || CaseEqual(value_begin, "utf-8") ||
                           CaseEqual(value_begin, "utf8");
        }
      } else {
        while (p < n_ && text_[p] != '>' && !IsSpace(text_[p])) ++p;
      }
    }
    return Stop(start, "the XML declaration is not closed by ?>");
  }

  // TiXmlElement::ReadValue from p (after an element's start tag): where its end tag starts.
  std::size_t ReadValue(std::size_t p, int depth, Context context) {
    p = SkipWhiteSpace(p);
    while (p < n_) {
      if (text_[p] != '<') {
        // TiXmlText::Parse: a text run to the next '<', entities and multi-byte characters
        // read whole.
        if (!CountNode(p)) return kStop;
        while (p < n_ && text_[p] != '<') {
          p = IsSpace(text_[p]) ? p + 1 : GetChar(p);
          if (p == kStop) return kStop;
        }
        if (p >= n_) return kStop;
      } else if (At(p + 1) == '/') {
        return p;
      } else {
        p = Node(p, depth, context);
        if (p == kStop) return kStop;
      }
      p = SkipWhiteSpace(p);
    }
    return kStop;
  }

  // Space-separated entries of an attribute value (urdfdom splits vectors on ' '), a character
  // reference counted as one more (it may stand for a space).
  int Entries(std::size_t begin, std::size_t end, std::size_t references) const {
    int entries = static_cast<int>(references);
    bool in_entry = false;
    for (std::size_t i = begin; i < end; ++i) {
      const bool space = text_[i] == ' ';
      if (!space && !in_entry) ++entries;
      in_entry = !space;
    }
    return entries;
  }

  // TiXmlElement::Parse of the element at p (a '<' and a name), `depth` deep (1: the root).
  std::size_t Element(std::size_t p, int depth, Context context) {
    const std::size_t start = p;
    if (depth > kMaxUrdfDepth) {
      return Stop(start, absl::StrCat("elements nested deeper than ", kMaxUrdfDepth, " levels"));
    }
    p = SkipWhiteSpace(p + 1);
    const std::size_t name_end = ReadName(p);
    if (name_end == kStop || name_end >= n_) return kStop;
    const std::string_view name = text_.substr(p, name_end - p);
    for (std::size_t k = 0; k < kIgnoredUrdfElements.size(); ++k) {
      if (name == kIgnoredUrdfElements[k]) ++scan_.ignored_counts[k];
    }
    // What urdfdom reads of this element: a joint's <parent link> and <child link>.
    Context inner = Context::kOther;
    std::string_view* link = nullptr;
    if (context == Context::kDocument && name == "robot" && !robot_seen_) {
      robot_seen_ = true;
      inner = Context::kRobot;
    } else if (context == Context::kRobot && name == "joint") {
      scan_.joints.push_back(ScannedJoint{{}, {}, Line(start)});
      joint_parent_seen_ = joint_child_seen_ = false;
      inner = Context::kJoint;
    } else if (context == Context::kJoint && name == "parent" && !joint_parent_seen_) {
      joint_parent_seen_ = true;
      link = &scan_.joints.back().parent;
    } else if (context == Context::kJoint && name == "child" && !joint_child_seen_) {
      joint_child_seen_ = true;
      link = &scan_.joints.back().child;
    }
    bool link_seen = false;
    int attributes = 0;
    std::string_view names[kMaxUrdfAttributes];  // of the attributes read so far
    p = name_end;
    while (true) {
      p = SkipWhiteSpace(p);
      if (p >= n_) return kStop;
      if (text_[p] == '/') return At(p + 1) == '>' ? p + 2 : kStop;
      if (text_[p] == '>') {
        p = ReadValue(p + 1, depth, inner);
        if (p == kStop) return kStop;
        // The end tag is "</name", white space, '>'.
        if (!Equal(p + 2, name)) return kStop;
        p = SkipWhiteSpace(p + 2 + name.size());
        return At(p) == '>' ? p + 1 : kStop;
      }
      if (++attributes > kMaxUrdfAttributes) {
        return Stop(start, absl::StrCat("an element with more than ", kMaxUrdfAttributes,
                                        " attributes"));
      }
      if (++all_attributes_ > kMaxUrdfAllAttributes) {
        return Stop(p, absl::StrCat("more than ", kMaxUrdfAllAttributes, " attributes in all"));
      }
      const std::size_t attribute = p;
      std::size_t attribute_name_end = 0, value_begin = 0, value_end = 0;
      const std::size_t references = references_;
      p = Attribute(p, &attribute_name_end, &value_begin, &value_end);
      if (p == kStop || p >= n_) return kStop;
      if (Entries(value_begin, value_end, references_ - references) > kMaxUrdfValueEntries) {
        return Stop(attribute, absl::StrCat("an attribute value with more than ",
                                            kMaxUrdfValueEntries, " space-separated entries"));
      }
      const std::size_t name_begin = SkipWhiteSpace(attribute);
      const std::string_view attribute_name =
          text_.substr(name_begin, attribute_name_end - name_begin);
      // TinyXML stops at an attribute named twice (at most kMaxUrdfAttributes compared).
      for (int i = 0; i + 1 < attributes; ++i) {
        if (names[i] == attribute_name) return kStop;
      }
      names[attributes - 1] = attribute_name;
      if (link != nullptr && !link_seen && attribute_name == "link") {
        link_seen = true;
        *link = text_.substr(value_begin, value_end - value_begin);
        if (link->find('&') != std::string_view::npos) scan_.link_names_have_entities = true;
      }
    }
  }

  const std::string_view text_;
  const std::size_t n_;
  Encoding encoding_{Encoding::kUnknown};
  bool declared_utf8_{true};  // what the last declaration's encoding attribute says
  absl::Status status_;
  int nodes_{0};
  int all_attributes_{0};  // of elements
  std::size_t references_{0};  // character references read so far
  std::size_t line_pos_{0};
  int line_{1};
  bool robot_seen_{false};
  bool joint_parent_seen_{false}, joint_child_seen_{false};  // in the current <joint>
  UrdfScan scan_;
};

}  // namespace
}  // namespace urdf_scan_internal

absl::StatusOr<UrdfScan> ScanUrdf(std::string_view urdf) {
  return urdf_scan_internal::Scanner(urdf).Run();
}

}  // namespace armbench::scenes
