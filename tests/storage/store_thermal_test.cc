// Thermal parameter sets in the store (docs/spec/api.md §10): one version sequence per
// sensor across calibrations and thermal sets, the current set the latest of either, pinned
// versions of both readable, plateaus checked and linked, nothing written on a refusal. The
// same assertions on every backend (store_backend.h).

#include <gtest/gtest.h>

#include "magcal/common/error.h"
#include "store_backend.h"
#include "store_test_util.h"

namespace magcal::storage::testing {
namespace {

store::NewThermalSet Thermal(const std::string& serial, std::vector<std::string> plateaus) {
  store::NewThermalSet t;
  t.serial = serial;
  t.parameters.unit = "V";
  t.parameters.model.matrix = Eigen::Matrix3d::Identity() * 2.5;
  t.parameters.model.offset = Eigen::Vector3d(0.1, -0.2, 0.3);
  t.plateau_ids = std::move(plateaus);
  t.request = "{\"calibrations\":[],\"t0_C\":20}";
  return t;
}

store::RenderedThermalSet RenderThermal(const store::NewThermalSet& t, const store::Assigned& a) {
  return {"{\"id\":\"" + a.id + "\",\"version\":" + std::to_string(*a.version) + "}",
          "{\"t0_C\":20,\"serial\":\"" + t.serial + "\"}", "sha256:thermal-" + a.id};
}

TEST_P(StoreTest, ThermalSetTakesTheNextVersionAndBecomesCurrent) {
  const auto p1 = Add("A", true, 1).calibration;
  const auto p2 = Add("A", true, 2).calibration;
  Add("A", false, 3);
  const auto p3 = Add("A", true, 4).calibration;
  const store::ThermalSetRecord t =
      store_->AddThermalSet(Thermal("A", {p1.id, p2.id, p3.id}), RenderThermal);
  EXPECT_EQ(t.version, 4);
  EXPECT_GT(t.created_at, p3.created_at);
  const auto current = store_->FindCurrentParameters("A");
  ASSERT_TRUE(current);
  EXPECT_EQ(current->version, 4);
  EXPECT_EQ(current->calibration_id, t.id);
  EXPECT_EQ(current->created_at, t.created_at);
  EXPECT_EQ(current->digest, "sha256:thermal-" + t.id);
  EXPECT_EQ(current->temperature, "{\"t0_C\":20,\"serial\":\"A\"}");
  EXPECT_EQ(current->parameters.model.matrix, Eigen::Matrix3d::Identity() * 2.5);
  EXPECT_EQ(current->parameters.model.offset, Eigen::Vector3d(0.1, -0.2, 0.3));
  const auto pinned = store_->FindParameters("A", 4);
  ASSERT_TRUE(pinned);
  EXPECT_EQ(pinned->temperature, current->temperature);
  EXPECT_EQ(pinned->calibration_id, t.id);
  const auto before = store_->FindParameters("A", 3);
  ASSERT_TRUE(before);
  EXPECT_EQ(before->calibration_id, p3.id);
  EXPECT_EQ(before->temperature, "");
  const auto sensor = store_->FindSensor("A");
  ASSERT_TRUE(sensor);
  EXPECT_EQ(sensor->current_version, 4);
  EXPECT_EQ(sensor->calibration_count, 4);  // a thermal set is no calibration
  EXPECT_EQ(sensor->accepted_count, 3);
  EXPECT_EQ(store_->ListSensors({"", 10}).items.at(0).accepted_count, 3);
  // A calibration after it takes version 5 and is current again; version 4 stays.
  const auto next = Add("A", true, 5).calibration;
  EXPECT_EQ(next.version, 5);
  EXPECT_EQ(store_->FindCurrentParameters("A")->calibration_id, next.id);
  EXPECT_EQ(store_->FindCurrentParameters("A")->temperature, "");
  EXPECT_EQ(store_->FindParameters("A", 4)->calibration_id, t.id);
  EXPECT_GT(next.created_at, t.created_at);
}

TEST_P(StoreTest, ThermalSetReadsBackWithItsPlateausInOrder) {
  const auto p1 = Add("A", true, 1).calibration;
  const auto p2 = Add("A", true, 2).calibration;
  const auto p3 = Add("A", true, 3).calibration;
  const auto t = store_->AddThermalSet(Thermal("A", {p3.id, p1.id, p2.id}), RenderThermal);
  const auto found = store_->FindThermalSet(t.id);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->plateau_ids, (std::vector<std::string>{p3.id, p1.id, p2.id}));
  EXPECT_EQ(found->version, t.version);
  EXPECT_EQ(found->document, t.document);
  EXPECT_EQ(found->request, "{\"calibrations\":[],\"t0_C\":20}");
  EXPECT_EQ(found->parameter_digest, t.parameter_digest);
  EXPECT_EQ(found->created_at, t.created_at);
  EXPECT_FALSE(store_->FindThermalSet("0123456789abcdef0123456789abcdef"));
}

TEST_P(StoreTest, ThermalSetOfForeignOrRejectedPlateausIsRefusedAndWritesNothing) {
  const auto p1 = Add("A", true, 1).calibration;
  const auto rejected = Add("A", false, 2).calibration;
  const auto other = Add("B", true, 3).calibration;
  for (const std::string& bad : {rejected.id, other.id, std::string("nope")}) {
    try {
      store_->AddThermalSet(Thermal("A", {p1.id, bad}), RenderThermal);
      ADD_FAILURE() << "stored a thermal set on plateau " << bad;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUnprocessable);
      EXPECT_NE(std::string(e.what()).find("plateau 1 (" + bad + ")"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(store_->FindCurrentParameters("A")->calibration_id, p1.id);
  EXPECT_EQ(Add("A", true, 4).calibration.version, 2);  // no version was taken
  EXPECT_THROW(store_->AddThermalSet(Thermal("A", {}), RenderThermal), Error);
}

TEST_P(StoreTest, ThermalSetsAppearInTheBulkListingAsCurrentSets) {
  const auto p1 = Add("A", true, 1).calibration;
  Add("B", true, 2);
  const auto t = store_->AddThermalSet(Thermal("A", {p1.id}), RenderThermal);
  const auto page = store_->ListCurrentParameters(store::FromUnixMicros(0), {"", 1});
  ASSERT_EQ(page.items.size(), 1U);
  EXPECT_EQ(page.items[0].serial, "B");  // oldest first: A's current set is newer now
  const auto rest =
      store_->ListCurrentParameters(store::FromUnixMicros(0), {page.next_page_token, 10});
  ASSERT_EQ(rest.items.size(), 1U);
  EXPECT_EQ(rest.items[0].calibration_id, t.id);
  EXPECT_EQ(rest.items[0].version, 2);
  EXPECT_FALSE(rest.items[0].temperature.empty());
  const auto since = store_->ListCurrentParameters(t.created_at, {"", 10});
  ASSERT_EQ(since.items.size(), 1U);
  EXPECT_EQ(since.items[0].calibration_id, t.id);
}

}  // namespace
}  // namespace magcal::storage::testing
