#include "scenes/model_catalogue.h"

#include <gtest/gtest.h>

#include "scenes/urdf_arm.h"

namespace armbench::scenes {
namespace {

TEST(ModelCatalogueTest, EveryBundledModelParsesAndCitesItsSource) {
  ASSERT_EQ(BundledModels().size(), 2u);
  for (const BundledModel& model : BundledModels()) {
    auto chain = ChainFromUrdf(model.urdf);
    ASSERT_TRUE(chain.ok()) << model.name << ": " << chain.status();
    EXPECT_NE(model.urdf.find("<!--"), std::string_view::npos) << model.name;
    EXPECT_FALSE(model.description.empty());
  }
  EXPECT_EQ(ChainFromUrdf(FindBundledModel("panda")->urdf)->links.size(), 7u);
  EXPECT_EQ(ChainFromUrdf(FindBundledModel("ur5")->urdf)->links.size(), 6u);
  EXPECT_NE(FindBundledModel("panda")->urdf.find("Gaz"), std::string_view::npos);
  EXPECT_NE(FindBundledModel("ur5")->urdf.find("Denavit-Hartenberg"), std::string_view::npos);
}

TEST(ModelCatalogueTest, UnknownNameIsNull) {
  EXPECT_EQ(FindBundledModel("kuka"), nullptr);
  EXPECT_EQ(BundledModelNames(), "panda, ur5");
}

}  // namespace
}  // namespace armbench::scenes
