// The product tables of every store (docs/spec/api.md §11): installations versioned per
// product serial (rejected ones kept without a version), linked to a stored factory
// calibration, their host and effective set read back exactly, their raw body byte for byte;
// acceptance checks listed newest first per sensor or product. Runs on each backend
// (store_backend.h).

#include <gtest/gtest.h>

#include "magcal/common/error.h"
#include "store_backend.h"

namespace magcal::storage::testing {
namespace {

store::RenderedCalibration RenderInstallation(const store::NewInstallation& i,
                                              const store::Assigned& a) {
  store::RenderedCalibration r;
  r.document = "{\"id\":\"" + a.id + "\",\"product\":\"" + i.product_serial + "\"}";
  if (a.version) r.parameter_digest = "sha256:" + Sha256Hex(a.id);
  return r;
}

TEST_P(StoreTest, InstallationsAreVersionedPerProductAndReadBackExactly) {
  const store::CalibrationRecord factory = Add("S-1", true, 3).calibration;
  const auto first =
      store_->AddInstallation(MakeInstallation(factory, true, 2), RenderInstallation);
  const auto rejected =
      store_->AddInstallation(MakeInstallation(factory, false, 4), RenderInstallation);
  const auto second =
      store_->AddInstallation(MakeInstallation(factory, true, 6), RenderInstallation);
  const auto other =
      store_->AddInstallation(MakeInstallation(factory, true, 1), RenderInstallation);
  EXPECT_EQ(first.version, 1);
  EXPECT_FALSE(rejected.version.has_value());
  EXPECT_EQ(second.version, 2);
  EXPECT_EQ(other.version, 1);  // P-1 counts on its own
  EXPECT_LT(first.created_at, rejected.created_at);
  EXPECT_LT(rejected.created_at, second.created_at);

  const auto current = store_->FindInstallation("P-0", std::nullopt);
  ASSERT_TRUE(current.has_value());
  EXPECT_EQ(current->id, second.id);
  EXPECT_EQ(current->document, second.document);
  EXPECT_EQ(current->parameter_digest, second.parameter_digest);
  const auto pinned = store_->FindInstallation("P-0", 1);
  ASSERT_TRUE(pinned.has_value());
  const store::NewInstallation expected = MakeInstallation(factory, true, 2);
  EXPECT_EQ(pinned->soft_iron, expected.soft_iron);  // exact round trip
  EXPECT_EQ(pinned->hard_iron_nT, expected.hard_iron_nT);
  EXPECT_EQ(pinned->effective.model.matrix, expected.effective.model.matrix);
  EXPECT_EQ(pinned->effective.model.offset, expected.effective.model.offset);
  EXPECT_EQ(pinned->factory_calibration_id, factory.id);
  EXPECT_EQ(pinned->factory_version, 1);
  EXPECT_EQ(pinned->sensor_serial, "S-1");
  EXPECT_EQ(pinned->station_id, "line2-table1");
  EXPECT_FALSE(store_->FindInstallation("P-0", 3).has_value());
  EXPECT_FALSE(store_->FindInstallation("P-9", std::nullopt).has_value());

  const auto listed = store_->ListInstallations("P-0", 10);
  ASSERT_EQ(listed.size(), 3U);
  EXPECT_EQ(listed[0].id, second.id);
  EXPECT_EQ(listed[1].status, store::CalibrationStatus::kRejected);
  EXPECT_EQ(store_->ListInstallations("P-0", 1).size(), 1U);
  EXPECT_THROW(store_->ListInstallations("P-0", 0), Error);

  const auto raw = store_->FindInstallationSamples(rejected.id);
  ASSERT_TRUE(raw.has_value());
  EXPECT_TRUE(raw->bytes == MakeInstallation(factory, false, 4).samples.bytes);
  EXPECT_EQ(raw->content_type, "text/csv");
  EXPECT_FALSE(store_->FindInstallationSamples("0123").has_value());
}

TEST_P(StoreTest, AnInstallationNeedsAStoredFactoryCalibrationAndFiniteNumbers) {
  const store::CalibrationRecord factory = Add("S-1", true, 3).calibration;
  store::NewInstallation i = MakeInstallation(factory, true, 2);
  i.factory_calibration_id = "ffffffffffffffffffffffffffffffff";
  try {
    store_->AddInstallation(i, RenderInstallation);
    FAIL() << "an installation on no stored calibration was written";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConflict);
    EXPECT_NE(std::string(e.what()).find("ffffffffffffffffffffffffffffffff"), std::string::npos);
  }
  i = MakeInstallation(factory, true, 2);
  i.hard_iron_nT(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(store_->AddInstallation(i, RenderInstallation), Error);
  i = MakeInstallation(factory, true, 2);
  i.product_serial = "bad serial";
  EXPECT_THROW(store_->AddInstallation(i, RenderInstallation), Error);
  EXPECT_TRUE(store_->ListInstallations("P-0", 10).empty());
  // A renderer that throws rolls the write back.
  EXPECT_THROW(store_->AddInstallation(MakeInstallation(factory, true, 2),
                                       [](const store::NewInstallation&,
                                          const store::Assigned&) -> store::RenderedCalibration {
                                         throw Error(ErrorKind::kInternal, "render failed");
                                       }),
               Error);
  EXPECT_TRUE(store_->ListInstallations("P-0", 10).empty());
}

TEST_P(StoreTest, ChecksAreKeptPerSubjectNewestFirstWithTheirPoses) {
  store::NewCheck c;
  c.subject = store::CheckSubject::kSensor;
  c.serial = "S-1";
  c.set_version = 2;
  c.passed = true;
  c.station_id = "line2-table1";
  c.samples = {"application/json", "", "{\"poses\":[1,2,3]}"};
  const auto render = [](const store::NewCheck& k, const store::Assigned& a) {
    return "{\"id\":\"" + a.id + "\",\"passed\":" + (k.passed ? "true" : "false") + "}";
  };
  const auto a = store_->AddCheck(c, render);
  c.passed = false;
  const auto b = store_->AddCheck(c, render);
  c.subject = store::CheckSubject::kProduct;
  const auto p = store_->AddCheck(c, render);
  EXPECT_LT(a.created_at, b.created_at);
  const auto sensor = store_->ListChecks(store::CheckSubject::kSensor, "S-1", 10);
  ASSERT_EQ(sensor.size(), 2U);
  EXPECT_EQ(sensor[0].id, b.id);
  EXPECT_FALSE(sensor[0].passed);
  EXPECT_EQ(sensor[0].document, b.document);
  EXPECT_EQ(sensor[1].set_version, 2);
  EXPECT_TRUE(sensor[1].passed);
  const auto product = store_->ListChecks(store::CheckSubject::kProduct, "S-1", 10);
  ASSERT_EQ(product.size(), 1U);
  EXPECT_EQ(product[0].id, p.id);
  EXPECT_EQ(product[0].subject, store::CheckSubject::kProduct);
  EXPECT_EQ(store_->FindCheckSamples(a.id)->bytes, "{\"poses\":[1,2,3]}");
  EXPECT_FALSE(store_->FindCheckSamples("00").has_value());
  c.set_version = 0;
  EXPECT_THROW(store_->AddCheck(c, render), Error);
  EXPECT_THROW(store_->ListChecks(store::CheckSubject::kSensor, "S-1", 1001), Error);
}

}  // namespace
}  // namespace magcal::storage::testing
