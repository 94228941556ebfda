#include "server/bindings.h"

#include <gtest/gtest.h>

namespace armbench::server::internal {
namespace {

struct Inner {
  double a{1.0};
};
struct Outer {
  double k{2.0};
  Inner nussbaum{};
};

Bindings<Outer> OuterBindings() {
  Bindings<Outer> out = {Number<Outer>(ARMBENCH_BIND(k), "> 0", "", "gain")};
  return Append(out, Nested<Outer>(ARMBENCH_BIND(nussbaum),
                                   Bindings<Inner>{Number<Inner>(ARMBENCH_BIND(a), "> 0", "",
                                                                 "rate")}));
}

TEST(BindingsTest, AppliesOnlyPresentFieldsAndExportsAll) {
  v1::ProposedParams msg;
  msg.mutable_nussbaum()->set_a(0.5);
  Outer s;
  ASSERT_TRUE(Apply(OuterBindings(), msg, "p.", s).ok());
  EXPECT_EQ(s.k, 2.0);  // unset: kept
  EXPECT_EQ(s.nussbaum.a, 0.5);

  v1::ProposedParams exported;
  Export(OuterBindings(), s, &exported);
  EXPECT_TRUE(exported.has_k());
  EXPECT_EQ(exported.k(), 2.0);
  EXPECT_EQ(exported.nussbaum().a(), 0.5);
}

TEST(BindingsTest, FindPresentSeesNoLeafUnderAnUnsetMessage) {
  v1::ProposedParams msg;
  EXPECT_EQ(FindPresent(msg, "nussbaum.a").first, nullptr);
  EXPECT_EQ(FindPresent(msg, "no_such_field").first, nullptr);
  msg.mutable_nussbaum();
  EXPECT_EQ(FindPresent(msg, "nussbaum.a").first, nullptr);
  msg.mutable_nussbaum()->set_a(0.0);  // optional: zero is present
  EXPECT_NE(FindPresent(msg, "nussbaum.a").first, nullptr);
  EXPECT_EQ(FindMutable(&msg, "nussbaum.nope").first, nullptr);
}

TEST(BindingsTest, EnumNamesAreTheLibrarysNames) {
  const auto* e = v1::NussbaumKind_descriptor();
  EXPECT_EQ(EnumValueForName(e, "zeta2_sin")->number(), v1::NUSSBAUM_KIND_ZETA2_SIN);
  EXPECT_EQ(NameForEnumValue(e->FindValueByNumber(v1::NUSSBAUM_KIND_EXP_SQ_COS)), "exp_sq_cos");
  EXPECT_EQ(EnumValueForName(e, "nonsense"), nullptr);
  EXPECT_EQ(EnumChoices(v1::Polarity_descriptor()),
            (std::vector<std::string>{"positive", "negative"}));
}

}  // namespace
}  // namespace armbench::server::internal
