#include "spir/engine/record_store.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <thread>

namespace spir {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;

CameraModel testCamera() {
  return CameraModel::fromVerticalFov(kWidth, kHeight, 1.0);
}

const std::vector<std::uint8_t>& jpegBytes(unsigned seed = 1) {
  static std::map<unsigned, std::vector<std::uint8_t>> cache;
  auto it = cache.find(seed);
  if (it == cache.end()) {
    it = cache.emplace(seed, encodeJpeg(test::testCard(kWidth, kHeight, seed), 50)).first;
  }
  return it->second;
}

ImageMessage message(double stamp, unsigned seed = 1) {
  return ImageMessage{robotTime(stamp), jpegBytes(seed), testCamera(), Pose3::Identity(),
                      planarPose(stamp, 0.0, 0.0)};
}

std::vector<double> stamps(const RecordStore& store) {
  std::vector<double> out;
  for (const RecordPtr& r : store.snapshot()) out.push_back(toSeconds(r->stamp));
  return out;
}

TEST(RecordStore, StoresAValidRecordAndItsDecodedImage) {
  RecordStore store;
  const auto result = store.insert(message(1.5));
  ASSERT_TRUE(result.ok()) << result.detail;
  const RecordPtr record = store.find(result.id);
  ASSERT_TRUE(record);
  EXPECT_DOUBLE_EQ(toSeconds(record->stamp), 1.5);
  EXPECT_EQ(record->jpeg, jpegBytes());
  EXPECT_EQ(record->header.width, kWidth);
  EXPECT_DOUBLE_EQ(record->world_T_robot.translation().x(), 1.5);
  EXPECT_EQ(store.newest(), record);
  EXPECT_EQ(store.bytes(), jpegBytes().size());
  // The insert's validation decode is reused: the first lookup is a hit.
  const DecodedImage image = store.decoded(result.id);
  ASSERT_TRUE(image);
  EXPECT_EQ(image->cols, kWidth);
  EXPECT_EQ(store.cache().hits(), 1u);
  EXPECT_EQ(store.cache().misses(), 0u);
  EXPECT_EQ(store.count(RecordInsert::kStored), 1u);
}

TEST(RecordStore, LooksUpThePoseAtTheCaptureStampInTheHistory) {
  PoseHistory history;
  for (int i = 0; i <= 10; ++i) {
    RobotState s;
    s.stamp = robotTime(i * 0.1);
    s.world_T_robot = planarPose(i * 0.1, 2.0, 0.0);
    history.insert(s);
  }
  ImageMessage m = message(0.55);
  m.world_T_robot.reset();
  RecordStore store;
  const auto result = store.insert(m, &history);
  ASSERT_TRUE(result.ok()) << result.detail;
  EXPECT_NEAR(store.find(result.id)->world_T_robot.translation().x(), 0.55, 1e-12);

  ImageMessage late = message(1.5);  // beyond the newest pose: no extrapolation
  late.world_T_robot.reset();
  const auto refused = store.insert(late, &history);
  EXPECT_EQ(refused.outcome, RecordInsert::kNoPose);
  EXPECT_NE(refused.detail.find("after the newest"), std::string::npos) << refused.detail;
  ImageMessage no_history = message(0.3);
  no_history.world_T_robot.reset();
  EXPECT_EQ(store.insert(no_history).outcome, RecordInsert::kNoPose);
  EXPECT_EQ(store.size(), 1u);
}

// Every kind of bad input: a specific outcome, counted, and the store unchanged.
TEST(RecordStore, RejectionsAreSpecificCountedAndLeaveTheStoreAsItWas) {
  RecordStore store;
  ASSERT_TRUE(store.insert(message(1.0)).ok());
  const auto before = stamps(store);
  const std::size_t bytes_before = store.bytes();

  std::vector<std::pair<ImageMessage, RecordInsert>> cases;
  {
    ImageMessage m = message(2.0);
    m.jpeg.resize(m.jpeg.size() / 2);
    cases.emplace_back(m, RecordInsert::kCorruptData);
  }
  {
    ImageMessage m = message(2.1);
    cv::imencode(".png", test::testCard(kWidth, kHeight), m.jpeg);
    cases.emplace_back(m, RecordInsert::kNotJpeg);
  }
  {
    ImageMessage m = message(2.2);
    m.jpeg.clear();
    cases.emplace_back(m, RecordInsert::kEmptyImage);
  }
  {
    ImageMessage m = message(2.3);
    m.jpeg = encodeJpeg(test::testCard(kWidth * 2, kHeight), 50);
    cases.emplace_back(m, RecordInsert::kCameraSizeMismatch);
  }
  {
    ImageMessage m = message(2.4);
    m.jpeg = encodeJpeg(test::testCard(5000, 16), 50);
    cases.emplace_back(m, RecordInsert::kDimensionsTooLarge);
  }
  {
    ImageMessage m = message(2.5);
    m.world_T_robot->translation().x() = std::nan("");
    cases.emplace_back(m, RecordInsert::kNonFinitePose);
  }
  {
    ImageMessage m = message(2.6);
    m.robot_T_camera.linear() *= 2.0;
    cases.emplace_back(m, RecordInsert::kNonUnitRotation);
  }
  {
    ImageMessage m = message(2.7);
    m.stamp = robotTime(std::nan(""));
    cases.emplace_back(m, RecordInsert::kNonFiniteStamp);
  }
  cases.emplace_back(message(1.0), RecordInsert::kDuplicate);
  cases.emplace_back(message(1.0, 2), RecordInsert::kConflict);

  for (auto& [m, expected] : cases) {
    const auto result = store.insert(m);
    EXPECT_EQ(result.outcome, expected)
        << "got '" << toString(result.outcome) << "': " << result.detail;
    EXPECT_FALSE(result.detail.empty());
    EXPECT_EQ(store.count(expected), 1u) << toString(expected);
  }
  EXPECT_EQ(stamps(store), before);
  EXPECT_EQ(store.bytes(), bytes_before);
  EXPECT_EQ(store.rejected(), cases.size());
  EXPECT_EQ(store.evicted(), 0u);
  // The store keeps working on its last good state.
  EXPECT_TRUE(store.insert(message(3.0)).ok());
}

TEST(RecordStore, OutOfOrderRecordsAreKeptInStampOrder) {
  RecordStore store;
  for (double t : {3.0, 1.0, 2.0, 5.0, 4.0}) ASSERT_TRUE(store.insert(message(t)).ok());
  EXPECT_EQ(stamps(store), (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_DOUBLE_EQ(toSeconds(store.newest()->stamp), 5.0);
}

TEST(RecordStore, EvictsOldestFirstByCount) {
  RecordStore::Options options;
  options.max_records = 3;
  RecordStore store(options);
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(store.insert(message(i)).ok());
  EXPECT_EQ(stamps(store), (std::vector<double>{3, 4, 5}));
  EXPECT_EQ(store.evicted(), 3u);
  // Evicted records leave the decoded cache as well.
  EXPECT_EQ(store.cache().size(), 3u);
  // A late record older than everything it could evict is refused, and the
  // store stays as it was.
  const auto late = store.insert(message(0.5));
  EXPECT_EQ(late.outcome, RecordInsert::kOlderThanStore);
  EXPECT_EQ(stamps(store), (std::vector<double>{3, 4, 5}));
  // A late record that is newer than the oldest displaces it.
  ASSERT_TRUE(store.insert(message(3.5)).ok());
  EXPECT_EQ(stamps(store), (std::vector<double>{3.5, 4, 5}));
}

TEST(RecordStore, ByteBudgetNeverEvictsTheRecordOnScreen) {
  const std::size_t one = jpegBytes().size();
  RecordStore::Options options;
  options.max_bytes = 3 * one + one / 2;  // room for three
  RecordStore store(options);
  const auto first = store.insert(message(0.0));
  ASSERT_TRUE(first.ok());
  ASSERT_TRUE(store.setOnScreen(first.id));
  for (int i = 1; i <= 10; ++i) ASSERT_TRUE(store.insert(message(i)).ok());
  // The pinned record is held on top of the budget; the rest is the newest three.
  EXPECT_EQ(stamps(store), (std::vector<double>{0, 8, 9, 10}));
  EXPECT_TRUE(store.find(first.id));
  EXPECT_LE(store.bytes() - one, options.max_bytes);
  // Moving the screen to another record releases the old one to eviction.
  const RecordId second = store.newest()->id;
  ASSERT_TRUE(store.setOnScreen(second));
  ASSERT_TRUE(store.insert(message(11)).ok());
  EXPECT_FALSE(store.find(first.id));
  // 10 is on screen now, on top of the three newest others.
  EXPECT_EQ(stamps(store), (std::vector<double>{8, 9, 10, 11}));
  // Unknown ids are refused.
  EXPECT_FALSE(store.setOnScreen(RecordId{999999}));
  EXPECT_EQ(store.onScreen(), second);
}

TEST(RecordStore, AnImageLargerThanTheWholeBudgetIsRefused) {
  RecordStore::Options options;
  options.max_bytes = jpegBytes().size() - 1;
  RecordStore store(options);
  EXPECT_EQ(store.insert(message(0.0)).outcome, RecordInsert::kTooLarge);
  EXPECT_EQ(store.size(), 0u);
}

TEST(RecordStore, DecodedCacheIsBoundedAndDecodesAgainOnAMiss) {
  RecordStore::Options options;
  // Room for two decoded 160x120 BGR images.
  options.decoded_cache_bytes = 2 * kWidth * kHeight * 3 + 100;
  RecordStore store(options);
  std::vector<RecordId> ids;
  for (int i = 0; i < 4; ++i) ids.push_back(store.insert(message(i, i + 1)).id);
  EXPECT_EQ(store.cache().size(), 2u);
  EXPECT_LE(store.cache().bytes(), options.decoded_cache_bytes);
  const DecodedImage oldest = store.decoded(ids[0]);  // evicted from cache: decoded now
  ASSERT_TRUE(oldest);
  EXPECT_EQ(store.cache().misses(), 1u);
  const JpegDecodeResult direct = decodeJpeg(store.find(ids[0])->jpeg, {});
  EXPECT_EQ(cv::norm(*oldest, direct.image, cv::NORM_INF), 0.0);
  EXPECT_TRUE(store.decoded(ids[0]));  // now a hit
  EXPECT_EQ(store.cache().hits(), 1u);
  EXPECT_FALSE(store.decoded(RecordId{424242}));
}

// Writers insert (forcing evictions) while readers walk snapshots, look up
// records and decode images. Run under the TSan build too (CONTRIBUTING.md).
TEST(RecordStore, ConcurrentInsertAndReadStayConsistent) {
  RecordStore::Options options;
  options.max_records = 16;
  options.decoded_cache_bytes = 4 * kWidth * kHeight * 3;
  RecordStore store(options);
  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  auto reader = [&] {
    while (!done.load() || reads.load() < 50) {
      const std::vector<RecordPtr> records = store.snapshot();
      for (std::size_t i = 1; i < records.size(); ++i) {
        ASSERT_LT(records[i - 1]->stamp, records[i]->stamp);
      }
      ASSERT_LE(records.size(), options.max_records + 1);
      if (!records.empty()) {
        const RecordPtr r = records[records.size() / 2];
        const DecodedImage image = store.decoded(r->id);
        // The record may have been evicted meanwhile; then there is no image.
        if (image) {
          ASSERT_EQ(image->cols, kWidth);
        }
        ASSERT_EQ(r->jpeg.size(),
                  jpegBytes(1 + static_cast<unsigned>(toSeconds(r->stamp)) % 3).size());
        if (const RecordPtr newest = store.newest()) store.setOnScreen(newest->id);
      }
      reads.fetch_add(1);
    }
  };
  for (unsigned s = 1; s <= 3; ++s) jpegBytes(s);  // build the shared inputs first
  std::thread r1(reader);
  std::thread r2(reader);
  while (reads.load() == 0) std::this_thread::yield();  // readers run before writers start
  std::thread w1([&] {
    for (int i = 0; i < 300; i += 2) store.insert(message(i, 1 + i % 3));
  });
  std::thread w2([&] {
    for (int i = 1; i < 300; i += 2) store.insert(message(i, 1 + i % 3));
  });
  w1.join();
  w2.join();
  done = true;
  r1.join();
  r2.join();
  EXPECT_GE(reads.load(), 50);
  EXPECT_EQ(store.count(RecordInsert::kStored) + store.rejected(), 300u);
  EXPECT_EQ(store.count(RecordInsert::kStored) - store.evicted(), store.size());
  std::size_t total = 0;
  for (const RecordPtr& r : store.snapshot()) total += r->bytes();
  EXPECT_EQ(total, store.bytes());
}

}  // namespace
}  // namespace spir
