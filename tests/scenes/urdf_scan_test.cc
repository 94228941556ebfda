#include "scenes/urdf_scan.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tinyxml.h>

#include <algorithm>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "scenes/model_catalogue.h"
#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace urdf_scan_test {

using ::testing::HasSubstr;

std::string Repeat(const std::string& piece, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += piece;
  return out;
}

// `depth` elements nested, one per line after `lines_before` empty lines.
std::string Nested(int depth, int lines_before = 0) {
  return absl::StrCat(Repeat("\n", lines_before), "<robot name=\"r\">\n", Repeat("<a>\n", depth - 1),
                      Repeat("</a>", depth - 1), "</robot>\n");
}

absl::Status Scan(const std::string& text) { return ScanUrdf(text).status(); }

void ExpectRefused(const std::string& text, const std::string& message) {
  const absl::Status s = Scan(text);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << message;
  EXPECT_EQ(std::string(s.message()), message);
}

// What TinyXML built of `text`: its deepest nesting of elements and its largest attribute count.
struct Built {
  int depth{0};
  int attributes{0};
};
void Walk(const TiXmlNode* node, int depth, Built* built) {
  for (const TiXmlNode* c = node->FirstChild(); c != nullptr; c = c->NextSibling()) {
    if (const TiXmlElement* e = c->ToElement()) {
      built->depth = std::max(built->depth, depth + 1);
      int n = 0;
      for (const TiXmlAttribute* a = e->FirstAttribute(); a != nullptr; a = a->Next()) ++n;
      built->attributes = std::max(built->attributes, n);
      Walk(e, depth + 1, built);
    }
  }
}
Built Tinyxml(const std::string& text) {
  TiXmlDocument document;
  document.Parse(text.c_str());
  Built built;
  Walk(&document, 0, &built);
  return built;
}

TEST(UrdfScanTest, TheBundledModelsAreFarWithinEveryBound) {
  for (const BundledModel& model : BundledModels()) {
    const std::string text(model.urdf);
    auto scan = ScanUrdf(text);
    ASSERT_TRUE(scan.ok()) << model.name << ": " << scan.status();
    const Built built = Tinyxml(text);
    EXPECT_LE(built.depth, 4) << model.name;
    EXPECT_LE(built.attributes, 6) << model.name;
    // The joints noted are urdfdom's: every one with its parent and child link.
    EXPECT_GE(scan->joints.size(), 6u) << model.name;
    for (const ScannedJoint& joint : scan->joints) {
      EXPECT_FALSE(joint.parent.empty()) << model.name << " line " << joint.line;
      EXPECT_FALSE(joint.child.empty()) << model.name << " line " << joint.line;
    }
    EXPECT_FALSE(scan->link_names_have_entities);
  }
}

TEST(UrdfScanTest, NestingDeeperThanTheBoundIsRefusedAtItsLine) {
  EXPECT_TRUE(Scan(Nested(kMaxUrdfDepth)).ok());
  // The 65th level opens on line 811 + 65 (811 empty lines, then one element per line).
  ExpectRefused(Nested(kMaxUrdfDepth + 1, 811),
                "urdf: line 876: elements nested deeper than 64 levels");
  // 40,000 levels (280 KB, enough to overflow TinyXML's stack) are refused at the 65th.
  ExpectRefused("<robot name=\"r\">" + Repeat("<a>", 40'000) + Repeat("</a>", 40'000) + "</robot>",
                "urdf: line 1: elements nested deeper than 64 levels");
}

TEST(UrdfScanTest, MoreNodesThanTheBoundAreRefusedAtTheFirstOneOver) {
  // The root and its children: elements, comments and text runs all count.
  const auto text = [](int children) {
    std::string body;
    for (int i = 0; i < children; ++i) body += i % 3 == 0 ? "<a/>\n" : i % 3 == 1 ? "<!---->\n" : "x<b/>\n";
    return "<robot name=\"r\">\n" + body + "</robot>";
  };
  // Each "x<b/>" line is two nodes.
  EXPECT_TRUE(Scan(text(3 * 2499 + 1)).ok());  // 1 + 2500 + 2499 + 2·2499 = 9,998
  EXPECT_TRUE(Scan("<robot name=\"r\">" + Repeat("<a/>", kMaxUrdfNodes - 1) + "</robot>").ok());
  ExpectRefused("<robot name=\"r\">\n" + Repeat("<a/>\n", kMaxUrdfNodes) + "</robot>",
                "urdf: line 10001: more than 10000 XML nodes (elements, text runs, comments, …)");
}

TEST(UrdfScanTest, MoreAttributesThanTheBoundOnOneElementAreRefusedAtItsLine) {
  const auto element = [](int attributes) {
    std::string e = "<robot name=\"r\">\n\n<link";
    for (int i = 1; i < attributes; ++i) absl::StrAppend(&e, " a", i, "='", i, "'");
    return e + " name=\"l\"/></robot>";
  };
  EXPECT_TRUE(Scan(element(kMaxUrdfAttributes)).ok());
  ExpectRefused(element(kMaxUrdfAttributes + 1),
                "urdf: line 3: an element with more than 32 attributes");
  // And at most kMaxUrdfAllAttributes in all, refused at the first one over.
  const std::string four = "<a b='1' c='2' d='3' e='4'/>\n";
  EXPECT_TRUE(Scan("<robot>\n" + Repeat(four, kMaxUrdfAllAttributes / 4) + "</robot>").ok());
  ExpectRefused("<robot name='r'>\n" + Repeat(four, kMaxUrdfAllAttributes / 4) + "</robot>",
                "urdf: line 5001: more than 20000 attributes in all");
  // 60,000 attributes on one element (minutes of CPU for urdfdom).
  std::string many = "<robot name=\"r\"><link name=\"a\"";
  for (int i = 0; i < 60'000; ++i) absl::StrAppend(&many, " a", i, "=\"\"");
  ExpectRefused(many + "/></robot>", "urdf: line 1: an element with more than 32 attributes");
}

TEST(UrdfScanTest, AnAttributeValueWithMoreEntriesThanTheBoundIsRefused) {
  const auto origin = [](const std::string& xyz) {
    return "<robot name=\"r\">\n<link name=\"l\"><inertial>\n<origin xyz=\"" + xyz +
           "\"/></inertial></link></robot>";
  };
  // Runs of spaces separate, they are no entries.
  EXPECT_TRUE(Scan(origin("  0   0     0  " + Repeat("1 ", kMaxUrdfValueEntries - 3))).ok());
  ExpectRefused(origin(Repeat("0 ", kMaxUrdfValueEntries + 1)),
                "urdf: line 3: an attribute value with more than 8 space-separated entries");
  // A character reference may stand for a space: each counts as an entry.
  ExpectRefused(origin(Repeat("0&#32;", kMaxUrdfValueEntries)),
                "urdf: line 3: an attribute value with more than 8 space-separated entries");
  // A long value of few entries is fine (a name, a path).
  EXPECT_TRUE(Scan(origin(std::string(100'000, '1'))).ok());
}

TEST(UrdfScanTest, TrickyButValidXmlIsAcceptedAndCountedAsTinyxmlReadsIt) {
  // Markup inside comments, CDATA, quoted values, a DOCTYPE and processing instructions is
  // not markup: 100 "<a>" in each would be 100 levels.
  const std::string deep = Repeat("<a>", 100);
  const std::string tricky =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<?xml-stylesheet href=\"robot.xsl\" type=\"text/xsl\"?>\n"
      "<!DOCTYPE robot>\n"
      "<!-- " + deep + " -->\n"
      "<robot name=\"r&gt;&lt;x\" note='" + deep + "' other=\"a>b\">\n"
      "  <![CDATA[" + deep + "]]>\n"
      "  <link name=\"l\">text &amp; &#60;more&#x3e; " + "</link>\n"
      "  <?pi data?>\n"
      "  <!-- <link name=\"hidden\"> -->\n"
      "</robot>\n";
  auto scan = ScanUrdf(tricky);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(Tinyxml(tricky).depth, 2);
  // A character reference swallows all up to its ';' that TinyXML reads as its digits' prefix:
  // 70 levels inside it are text to TinyXML, and to the scan.
  const std::string swallowed =
      "<robot name=\"r\">&#x" + Repeat("<a>", 70) + "x41;</robot>";
  EXPECT_TRUE(Scan(swallowed).ok());
  EXPECT_EQ(Tinyxml(swallowed).depth, 1);
}

TEST(UrdfScanTest, AUtf8DocumentsMultiByteCharactersAreReadWholeAsTinyxmlReadsThem) {
  // In a UTF-8 document the lead byte C3 takes the quote after it: the value runs on to the
  // next quote, over the 70 "<b>". Without the declaration the document is not UTF-8 to TinyXML,
  // the value ends at the quote and the 70 levels are elements.
  const std::string body = "<robot name=\"r\"><link a=\"\xc3\"/>" + Repeat("<b>", 70) +
                           Repeat("</b>", 70) + "\"/></robot>";
  const std::string utf8 = "<?xml version=\"1.0\"?>\n" + body;
  EXPECT_TRUE(Scan(utf8).ok());
  EXPECT_EQ(Tinyxml(utf8).depth, 2);
  EXPECT_GT(Tinyxml(body).depth, kMaxUrdfDepth);
  ExpectRefused(body, "urdf: line 1: elements nested deeper than 64 levels");
  // A declaration naming another encoding is not UTF-8 either.
  ExpectRefused("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n" + body,
                "urdf: line 2: elements nested deeper than 64 levels");
}

TEST(UrdfScanTest, ATextEndingInsideAConstructOrHoldingANulIsRefusedWithItsLine) {
  ExpectRefused("<robot name=\"r\">\n<!-- open", "urdf: line 2: a comment is not closed by -->");
  ExpectRefused("<robot name=\"r\">\n<![CDATA[ open",
                "urdf: line 2: a CDATA section is not closed by ]]>");
  ExpectRefused("<robot name=\"r\">\n<link name=\"open",
                "urdf: line 2: an attribute value is not closed by its quote");
  ExpectRefused("<?xml version=\"1.0\" ", "urdf: line 1: the XML declaration is not closed by ?>");
  ExpectRefused(std::string("<robot name=\"r\">\n<link/>") + '\0' + "<a>",
                "urdf: line 2: a NUL byte (XML allows none; TinyXML would read on past it)");
  ExpectRefused("<robot name=\"r\"/>\xe2\x82",
                "urdf: line 1: the text ends inside a UTF-8 character");
}

TEST(UrdfScanTest, MalformedXmlIsLeftToTinyxmlToReport) {
  // The scan stops where TinyXML stops (it parses nothing after), and accepts.
  for (const std::string text : std::vector<std::string>{
           "<robot name=\"r\"><link name=\"a\"></robot>", "<robot name=r\"x\">", "<robot =\"x\"/>",
        "", "text", "<robot name=\"r\"><a b=\"&#xq;\"/></robot>" + Repeat("<a>", 100),
        // TinyXML stops at an attribute named twice, even on the root (without an error).
        "<robot name=\"r\" name=\"s\">" + Repeat("<a>", 100)}) {
    EXPECT_TRUE(Scan(text).ok()) << text;
  }
}

TEST(UrdfScanTest, NotesEachJointsParentAndChildLinkAsUrdfdomReadsThem) {
  const std::string text =
      "<robot name=\"loop\">\n"
      "<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>\n"
      "<joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint\n >\n"
      "<joint name=\"bc\" type=\"fixed\"><child link='c'/><parent link='b' x='1'/>"
      "<parent link=\"ignored\"/></joint>\n"
      "<joint name=\"cb\" type=\"fixed\"><origin><parent link=\"nested\"/></origin>"
      "<parent link=\"c\"/><child link=\"b&#x20;\"/></joint>\n"
      "<link name=\"d\"><joint><parent link=\"not-a-joint-of-robot\"/></joint></link>\n"
      "</robot>\n"
      "<robot name=\"second\"><joint><parent link=\"x\"/><child link=\"y\"/></joint></robot>";
  auto scan = ScanUrdf(text);
  ASSERT_TRUE(scan.ok()) << scan.status();
  // The first joint's end tag has white space before its '>' (a fuzzer finding: the scan stopped
  // there, and noted none of the joints after it).
  ASSERT_EQ(scan->joints.size(), 3u);
  EXPECT_EQ(scan->joints[0].parent, "a");
  EXPECT_EQ(scan->joints[0].child, "b");
  EXPECT_EQ(scan->joints[0].line, 3);
  EXPECT_EQ(scan->joints[1].line, 5);
  EXPECT_EQ(scan->joints[1].parent, "b");
  EXPECT_EQ(scan->joints[1].child, "c");
  EXPECT_EQ(scan->joints[2].parent, "c");
  EXPECT_EQ(scan->joints[2].child, "b&#x20;");  // as written
  EXPECT_TRUE(scan->link_names_have_entities);
}

}  // namespace urdf_scan_test
}  // namespace armbench::scenes
